add_subdirectory(composite)
# The VTK render worker: rendering backends, scenes, and the executable.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/worker/CMakeLists.txt)
  add_subdirectory(worker)
endif()
