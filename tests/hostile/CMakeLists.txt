# Attacks on a real tessera-server (label hostile): malformed and oversized
# input before and after authentication, escapes from the data folders,
# quotas, leaks between applications, descriptors and files that must stay
# the server's. Real agents over loopback, synthetic backend; the servers'
# processes through the integration tests' one helper.
if(NOT (TARGET tessera-server AND TARGET tessera-worker))
  return()
endif()
add_executable(tessera_hostile_tests hostile.cpp input_test.cpp load_test.cpp trust_test.cpp
  faults_test.cpp ${CMAKE_SOURCE_DIR}/tests/integration/process.cpp
  ${CMAKE_SOURCE_DIR}/tests/integration/test_server.cpp
  ${CMAKE_SOURCE_DIR}/tests/integration/ws_viewer.cpp)
target_include_directories(tessera_hostile_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/integration)
target_link_libraries(tessera_hostile_tests PRIVATE
  tessera_server tessera_test_support GTest::gtest_main GTest::gmock tessera_warnings)
target_compile_definitions(tessera_hostile_tests PRIVATE
  TESSERA_BIN_DIR="$<TARGET_FILE_DIR:tessera-server>"
  TESSERA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(tessera_hostile_tests tessera-server tessera-worker)
set_target_properties(tessera_hostile_tests PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(tessera_hostile_tests
  PROPERTIES LABELS hostile TIMEOUT 120
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  DISCOVERY_TIMEOUT 60)
