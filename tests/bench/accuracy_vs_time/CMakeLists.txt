# tessera-bench-accuracy measures every codec setting; the plot script draws
# the PNG. `cmake --build build --target accuracy_vs_time` runs both and
# writes build/bench/accuracy_vs_time.{json,md,png}.
add_executable(tessera-bench-accuracy accuracy_vs_time.cpp alpha_slabs.cpp)
target_link_libraries(tessera-bench-accuracy PRIVATE tessera_composite CLI11::CLI11 nlohmann_json::nlohmann_json tessera_warnings)
target_compile_definitions(tessera-bench-accuracy PRIVATE TESSERA_BENCH_OUT_DIR="${CMAKE_BINARY_DIR}/bench")

# Debian's interpreter, where python3-matplotlib is installed; a python3
# earlier on PATH (a virtual environment, pyenv) may lack it.
find_program(TESSERA_PLOT_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT TESSERA_PLOT_PYTHON)
  find_program(TESSERA_PLOT_PYTHON python3 REQUIRED)
endif()

set(out ${CMAKE_BINARY_DIR}/bench)
add_custom_target(accuracy_vs_time
  COMMAND tessera-bench-accuracy --out ${out}
  COMMAND ${TESSERA_PLOT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/plot_accuracy_vs_time.py
          ${out}/accuracy_vs_time.json ${out}/accuracy_vs_time.png
  DEPENDS tessera-bench-accuracy
  COMMENT "Measuring codec accuracy against time"
  VERBATIM)

add_test(NAME bench_accuracy_vs_time
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target accuracy_vs_time)
set_tests_properties(bench_accuracy_vs_time PROPERTIES LABELS bench TIMEOUT 600)
