# tessera-bench-render: draw and readback per task, per backend, at 1280x1024.
if(TARGET tessera_render)
  add_executable(tessera-bench-render bench_render.cpp)
  target_link_libraries(tessera-bench-render PRIVATE tessera_render benchmark::benchmark tessera_warnings)
endif()

# tessera-bench-render-accuracy: each rendering knob's time per frame and
# picture; render_accuracy.py measures the pictures' error (PSNR, SSIM,
# FLIP) and draws the table and the plot. `cmake --build build --target
# render_accuracy` runs both into build/bench/render_accuracy/.
if(TARGET tessera_render)
  add_executable(tessera-bench-render-accuracy render_accuracy.cpp)
  target_link_libraries(tessera-bench-render-accuracy PRIVATE
    tessera_render tessera_core CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog tessera_warnings)
  target_compile_definitions(tessera-bench-render-accuracy PRIVATE
    TESSERA_BENCH_OUT_DIR="${CMAKE_BINARY_DIR}/bench" TESSERA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Debian's interpreter sees python3-skimage; /opt/tessera-metrics (made by
# deploy/install-deps.sh on it, with its site packages) adds flip-evaluator.
find_program(TESSERA_METRICS_PYTHON python PATHS /opt/tessera-metrics/bin NO_DEFAULT_PATH)
if(NOT TESSERA_METRICS_PYTHON)
  find_program(TESSERA_METRICS_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
endif()
if(TARGET tessera-bench-render-accuracy AND TESSERA_METRICS_PYTHON)
  set(out ${CMAKE_BINARY_DIR}/bench/render_accuracy)
  add_custom_target(render_accuracy
    COMMAND tessera-bench-render-accuracy --out ${out}
    COMMAND ${TESSERA_METRICS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/render_accuracy.py
            ${out}/render_accuracy.json ${out}/render_accuracy.md ${out}/render_accuracy.png
    DEPENDS tessera-bench-render-accuracy
    COMMENT "Measuring rendering accuracy against time"
    VERBATIM)
  # The same, small and once, so that the bench and its measurement keep
  # working; the figures are the full run's.
  set(smoke ${CMAKE_BINARY_DIR}/bench/render_accuracy_smoke)
  add_test(NAME bench_render_accuracy_smoke
    COMMAND tessera-bench-render-accuracy --out ${smoke} --size 160x128 --repeats 1
            --knobs "anti-aliasing" "volume sample distance")
  add_test(NAME bench_render_accuracy_smoke_metrics
    COMMAND ${TESSERA_METRICS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/render_accuracy.py
            ${smoke}/render_accuracy.json ${smoke}/render_accuracy.md ${smoke}/render_accuracy.png)
  set_tests_properties(bench_render_accuracy_smoke PROPERTIES LABELS bench TIMEOUT 600
                       FIXTURES_SETUP render_accuracy_smoke)
  set_tests_properties(bench_render_accuracy_smoke_metrics PROPERTIES LABELS bench TIMEOUT 120
                       FIXTURES_REQUIRED render_accuracy_smoke)
endif()
