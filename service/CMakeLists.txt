add_subdirectory(core)
add_subdirectory(cli)
# The resource-management server (inventory, sessions, frame loop).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
endif()
