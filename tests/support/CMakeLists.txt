# What the integration tests, the hostile suite and the benches that run a
# real server share: header-only helpers of the test processes themselves.
add_library(tessera_test_support INTERFACE)
target_include_directories(tessera_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
