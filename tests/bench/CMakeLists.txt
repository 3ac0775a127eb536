# Benchmarks print figures; they are built with the project and run by hand
# (or by the `bench` ctest label, which CI does not run by default).
find_package(benchmark REQUIRED)

# tessera-bench-composite: kernels (bench_composite_*.cpp) and codecs
# (bench_codec_*.cpp) in one Google Benchmark binary.
file(GLOB bench_composite_sources CONFIGURE_DEPENDS bench_composite*.cpp bench_codec*.cpp)
if(bench_composite_sources)
  add_executable(tessera-bench-composite ${bench_composite_sources})
  target_link_libraries(tessera-bench-composite PRIVATE tessera_composite benchmark::benchmark_main tessera_warnings)
endif()

file(GLOB bench_subdir_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(list ${bench_subdir_lists})
  get_filename_component(dir ${list} DIRECTORY)
  add_subdirectory(${dir})
endforeach()
