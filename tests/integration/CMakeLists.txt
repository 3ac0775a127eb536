# Real tessera-server, tessera-worker and tessera processes on loopback, on
# ports chosen free at run time (label integration).
if(NOT (TARGET tessera-server AND TARGET tessera-worker AND TARGET tessera))
  return()
endif()
pkg_check_modules(TESSERA_INTEGRATION_ZMQ REQUIRED IMPORTED_TARGET libzmq)
pkg_check_modules(TESSERA_INTEGRATION_OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

file(GLOB integration_tests CONFIGURE_DEPENDS *_test.cpp)
list(FILTER integration_tests EXCLUDE REGEX "/(viewer|chaos)_test\\.cpp$")
add_executable(tessera_integration_tests ${integration_tests} process.cpp recovery_client.cpp
  session_client.cpp test_server.cpp ws_viewer.cpp)
target_link_libraries(tessera_integration_tests PRIVATE
  tessera_server tessera_test_support PkgConfig::TESSERA_INTEGRATION_ZMQ PkgConfig::TESSERA_INTEGRATION_OIIO GTest::gtest_main GTest::gmock tessera_warnings)
target_compile_definitions(tessera_integration_tests PRIVATE
  TESSERA_BIN_DIR="$<TARGET_FILE_DIR:tessera-server>"
  TESSERA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The tests run the executables, so building the tests builds them.
add_dependencies(tessera_integration_tests tessera-server tessera-worker tessera)
set_target_properties(tessera_integration_tests PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(tessera_integration_tests
  PROPERTIES LABELS integration TIMEOUT 120
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  DISCOVERY_TIMEOUT 60)

# Sessions of three applications through seeded faults of their agents
# (label chaos).
add_executable(tessera_chaos_tests chaos_test.cpp process.cpp session_client.cpp test_server.cpp)
target_link_libraries(tessera_chaos_tests PRIVATE
  tessera_server tessera_test_support PkgConfig::TESSERA_INTEGRATION_OIIO nlohmann_json::nlohmann_json
  GTest::gtest_main GTest::gmock tessera_warnings)
target_compile_definitions(tessera_chaos_tests PRIVATE
  TESSERA_BIN_DIR="$<TARGET_FILE_DIR:tessera-server>"
  TESSERA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(tessera_chaos_tests tessera-server tessera-worker tessera)
set_target_properties(tessera_chaos_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(tessera_chaos_tests
  PROPERTIES LABELS chaos TIMEOUT 300
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  DISCOVERY_TIMEOUT 60)

# `tessera view` in an Xvfb of its own, read back through Xlib and driven by
# xdotool (labels integration and viewer).
pkg_check_modules(TESSERA_VIEWER_X11 REQUIRED IMPORTED_TARGET x11)
add_executable(tessera_viewer_tests viewer_test.cpp process.cpp test_server.cpp)
target_link_libraries(tessera_viewer_tests PRIVATE
  tessera_server tessera_test_support PkgConfig::TESSERA_INTEGRATION_OIIO PkgConfig::TESSERA_VIEWER_X11 GTest::gtest_main GTest::gmock tessera_warnings)
target_compile_definitions(tessera_viewer_tests PRIVATE TESSERA_BIN_DIR="$<TARGET_FILE_DIR:tessera-server>")
add_dependencies(tessera_viewer_tests tessera-server tessera-worker tessera)
set_target_properties(tessera_viewer_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
# Added from the source rather than discovered, as discovered tests take
# only one label.
gtest_add_tests(TARGET tessera_viewer_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  TEST_LIST viewer_tests)
set_tests_properties(${viewer_tests} PROPERTIES LABELS "integration;viewer" TIMEOUT 120)
