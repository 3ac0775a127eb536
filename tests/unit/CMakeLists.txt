# One test executable per library; one test file per source file, named
# after it.
function(tessera_unit_tests name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_LABEL)
    set(ARG_LABEL unit)
  endif()
  if(NOT ARG_SOURCES)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock tessera_warnings
                                        tessera_test_support)
  target_compile_definitions(${name} PRIVATE
    TESSERA_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    TESSERA_SHARED_DIR="${TESSERA_SHARED_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name}
    PROPERTIES LABELS ${ARG_LABEL}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB core_tests CONFIGURE_DEPENDS core/*_test.cpp)
tessera_unit_tests(tessera_core_tests SOURCES ${core_tests} LIBS tessera_core)
# Private headers (the lexer) are specified by their own tests.
if(TARGET tessera_core_tests)
  target_include_directories(tessera_core_tests PRIVATE ${CMAKE_SOURCE_DIR}/service/core/src)
endif()

file(GLOB composite_tests CONFIGURE_DEPENDS composite/*_test.cpp)
tessera_unit_tests(tessera_composite_tests SOURCES ${composite_tests} LIBS tessera_composite)

# Render tests need a GL context (EGL surfaceless or OSMesa on Mesa).
if(TARGET tessera_render)
  file(GLOB render_tests CONFIGURE_DEPENDS render/*_test.cpp)
  tessera_unit_tests(tessera_render_tests SOURCES ${render_tests} LIBS tessera_render tessera_core tessera_composite tessera_test_support LABEL render)
  target_include_directories(tessera_render_tests PRIVATE ${CMAKE_SOURCE_DIR}/workers/render/src)
endif()

foreach(lib cli transport agent server)
  if(TARGET tessera_${lib})
    file(GLOB ${lib}_tests CONFIGURE_DEPENDS ${lib}/*_test.cpp)
    tessera_unit_tests(tessera_${lib}_tests SOURCES ${${lib}_tests} LIBS tessera_${lib})
  endif()
endforeach()
# PNGs the server writes are read back with libspng's decoder.
if(TARGET tessera_server_tests)
  # The state store's tests write a store of an earlier schema themselves.
  find_package(SQLiteCpp REQUIRED)
  # The gRPC server's tests are gRPC clients.
  find_package(gRPC CONFIG REQUIRED)
  target_link_libraries(tessera_server_tests PRIVATE PkgConfig::TESSERA_SERVER_SPNG SQLiteCpp
                                                     gRPC::grpc++)
endif()
