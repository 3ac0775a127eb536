# The contracts: protobuf messages for the public API (their JSON mapping is
# the API's JSON) and for the service/worker protocol.
file(GLOB_RECURSE tessera_protos CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tessera/*.proto)
# The standard gRPC health protocol, for server reflection to describe.
list(APPEND tessera_protos ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)

add_library(tessera_api STATIC ${tessera_protos})
protobuf_generate(TARGET tessera_api
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(tessera_api PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tessera_api PUBLIC protobuf::libprotobuf)
