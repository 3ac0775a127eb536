# `tessera`: the user's command line. Each subcommand is a *_command.cpp in
# the library tessera_cli, which the tests drive without a process; main.cpp
# only parses flags.
file(GLOB tessera_cli_sources CONFIGURE_DEPENDS *_command.cpp)
add_library(tessera_cli STATIC ${tessera_cli_sources})
target_include_directories(tessera_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_cli
  PUBLIC tessera_core
  PRIVATE tessera_server tessera_api nlohmann_json::nlohmann_json spdlog::spdlog tessera_warnings)

add_executable(tessera main.cpp)
target_link_libraries(tessera PRIVATE tessera_cli CLI11::CLI11 spdlog::spdlog tessera_warnings)
