# tessera-bench-transport: frame transfer over TCP loopback, per codec.
if(TARGET tessera_transport)
  add_executable(tessera-bench-transport bench_frame_transfer.cpp)
  target_link_libraries(tessera-bench-transport PRIVATE tessera_transport benchmark::benchmark_main tessera_warnings)
endif()
