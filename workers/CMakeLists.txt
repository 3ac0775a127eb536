add_subdirectory(composite)
# The VTK render worker: rendering backends and scenes (render), the peer
# transport (transport), the agent that joins a server (agent), and the
# executable (worker).
foreach(part render transport agent worker)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
