# tessera-bench-recovery: how long a session stalls when an agent that
# renders part of it is killed, on a real tessera-server with local agents.
if(NOT (TARGET tessera-server AND TARGET tessera-worker))
  return()
endif()
add_executable(tessera-bench-recovery main.cpp)
target_link_libraries(tessera-bench-recovery PRIVATE
  tessera_bench_server tessera_server CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
  tessera_warnings)
target_compile_definitions(tessera-bench-recovery PRIVATE
  TESSERA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(tessera-bench-recovery tessera-server tessera-worker)

# One kill: the session comes back and renders again.
add_test(NAME bench_recovery_quick COMMAND tessera-bench-recovery --kills 1)
set_tests_properties(bench_recovery_quick PROPERTIES LABELS bench TIMEOUT 300)
