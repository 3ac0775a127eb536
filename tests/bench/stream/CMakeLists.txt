# tessera-bench-stream: a continuous session's render rate with one viewer
# and with many WebSocket viewers, the API's latency meanwhile and the
# server's memory, on real tessera-server and tessera-worker processes.
if(NOT (TARGET tessera-server AND TARGET tessera-worker))
  return()
endif()

file(GLOB bench_stream_sources CONFIGURE_DEPENDS *.cpp)
add_executable(tessera-bench-stream ${bench_stream_sources})
# The WatchFrames client speaks gRPC.
find_package(gRPC CONFIG REQUIRED)
target_link_libraries(tessera-bench-stream PRIVATE
  tessera_bench_server tessera_server gRPC::grpc++ CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads tessera_warnings)
# The benchmark runs the executables, so building it builds them.
add_dependencies(tessera-bench-stream tessera-server tessera-worker)

# A few seconds and a few viewers: the streams, the pacing and the
# measurement run end to end.
add_test(NAME bench_stream_quick COMMAND tessera-bench-stream --quick)
add_test(NAME bench_stream_watch_quick COMMAND tessera-bench-stream --quick --compare-watch)
set_tests_properties(bench_stream_quick bench_stream_watch_quick PROPERTIES LABELS bench TIMEOUT 300)
