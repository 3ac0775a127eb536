# `tessera`: the user's command line (plan now; submit, frame, sessions later).
file(GLOB tessera_cli_sources CONFIGURE_DEPENDS *.cpp)
if(tessera_cli_sources)
  add_executable(tessera ${tessera_cli_sources})
  target_link_libraries(tessera PRIVATE tessera_core CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog tessera_warnings)
endif()
