# What the integration tests, the hostile suite and the benches that run a
# real server share, and the configs that run every compositing schedule:
# header-only helpers.
add_library(tessera_test_support INTERFACE)
target_include_directories(tessera_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
