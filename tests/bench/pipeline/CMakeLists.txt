# tessera-bench-pipeline: the distributed frame loop measured end to end, on
# real tessera-server and tessera-worker processes (the paper's Fig. 23 and
# Fig. 28a, and the load equalizer on an unbalanced scene).
if(NOT (TARGET tessera-server AND TARGET tessera-worker))
  return()
endif()

file(GLOB bench_pipeline_sources CONFIGURE_DEPENDS *.cpp)
list(FILTER bench_pipeline_sources EXCLUDE REGEX "_test\\.cpp$")
add_executable(tessera-bench-pipeline ${bench_pipeline_sources})
target_link_libraries(tessera-bench-pipeline PRIVATE
  tessera_bench_server tessera_server tessera_test_support CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
  tessera_warnings)
target_compile_definitions(tessera-bench-pipeline PRIVATE
  TESSERA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The benchmark runs the executables, so building it builds them.
add_dependencies(tessera-bench-pipeline tessera-server tessera-worker)

# One small case of every measurement: the pipeline renders frames in each.
add_test(NAME bench_pipeline_quick COMMAND tessera-bench-pipeline --quick)
set_tests_properties(bench_pipeline_quick PROPERTIES LABELS bench TIMEOUT 300)

# The figures computed from the frames, as pure functions (label unit).
add_executable(tessera_bench_pipeline_tests imbalance_test.cpp imbalance.cpp)
target_link_libraries(tessera_bench_pipeline_tests PRIVATE GTest::gtest_main tessera_warnings)
set_target_properties(tessera_bench_pipeline_tests PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(tessera_bench_pipeline_tests PROPERTIES LABELS unit)
