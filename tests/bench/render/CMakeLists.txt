# tessera-bench-render: draw and readback per task, per backend, at 1280x1024.
if(TARGET tessera_render)
  add_executable(tessera-bench-render bench_render.cpp)
  target_link_libraries(tessera-bench-render PRIVATE tessera_render benchmark::benchmark tessera_warnings)
endif()
