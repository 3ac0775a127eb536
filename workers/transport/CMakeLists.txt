# tessera_transport: protobuf-headed multipart messages over ZeroMQ, frame
# transfer between peers, and the compositing communicator over them.
file(GLOB tessera_transport_sources CONFIGURE_DEPENDS src/*.cpp)

pkg_check_modules(tessera_zmq REQUIRED IMPORTED_TARGET GLOBAL libzmq)

add_library(tessera_transport STATIC ${tessera_transport_sources})
target_include_directories(tessera_transport PUBLIC include)
target_link_libraries(tessera_transport
  PUBLIC tessera_api tessera_composite PkgConfig::tessera_zmq
  PRIVATE spdlog::spdlog tessera_warnings)
