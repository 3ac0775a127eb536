# tessera_server: the resource inventory and placement (pure), the control
# socket agents join and the CLI queries, the local agents it starts.
pkg_check_modules(TESSERA_SERVER_ZMQ REQUIRED IMPORTED_TARGET libzmq)
# PNG through libspng: the server writes files and no more, so it carries
# none of what OpenImageIO loads (GL, LLVM, GDAL) into its image.
pkg_check_modules(TESSERA_SERVER_SPNG REQUIRED IMPORTED_TARGET GLOBAL spng)
# The HTTP API: Boost.Beast on Asio, header-only.
find_package(Boost 1.74 REQUIRED)
# The state store (SQLite, WAL) and the API keys' hashes and randomness.
find_package(SQLiteCpp REQUIRED)
pkg_check_modules(TESSERA_SERVER_SODIUM REQUIRED IMPORTED_TARGET libsodium)
# gzip of the Connect protocol's bodies.
pkg_check_modules(TESSERA_SERVER_ZLIB REQUIRED IMPORTED_TARGET zlib)

# The typed API over gRPC, with the health service and reflection.
find_package(gRPC CONFIG REQUIRED)

file(GLOB tessera_server_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(tessera_server STATIC ${tessera_server_sources})
target_include_directories(tessera_server PUBLIC include PRIVATE src)
target_link_libraries(tessera_server
  PUBLIC tessera_core tessera_api tessera_composite tessera_transport
  PRIVATE tessera_scene PkgConfig::TESSERA_SERVER_ZMQ PkgConfig::TESSERA_SERVER_SPNG
          gRPC::grpc++ gRPC::grpc++_reflection
          SQLiteCpp PkgConfig::TESSERA_SERVER_SODIUM PkgConfig::TESSERA_SERVER_ZLIB
          PkgConfig::tessera_codec_libs spdlog::spdlog nlohmann_json::nlohmann_json Boost::headers
          Threads::Threads tessera_warnings)

add_executable(tessera-server main.cpp)
target_link_libraries(tessera-server PRIVATE tessera_server CLI11::CLI11 spdlog::spdlog tessera_warnings)
# `--configs` defaults to the sample configs of the tree it was built from.
target_compile_definitions(tessera-server PRIVATE TESSERA_CONFIGS_DIR="${CMAKE_SOURCE_DIR}/configs"
  TESSERA_WEB_DIR="${CMAKE_SOURCE_DIR}/web")
