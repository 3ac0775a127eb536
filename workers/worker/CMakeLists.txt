# tessera-worker: the render worker's executable; all logic is in tessera_render.
add_executable(tessera-worker main.cpp)
target_link_libraries(tessera-worker PRIVATE tessera_render tessera_agent CLI11::CLI11 spdlog::spdlog tessera_warnings)
