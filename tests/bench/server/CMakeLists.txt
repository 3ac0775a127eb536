# A tessera-server child process for the benches that measure a real server
# (tessera-bench-pipeline, tessera-bench-stream, tessera-bench-recovery).
if(NOT TARGET tessera-server)
  return()
endif()
add_library(tessera_bench_server STATIC server_process.cpp)
target_include_directories(tessera_bench_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_bench_server PUBLIC tessera_server PRIVATE tessera_test_support tessera_warnings)
