find_package(GTest REQUIRED)
include(GoogleTest)

# Where tests find the sample configs and the shared compatibility corpus.
set(TESSERA_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared CACHE PATH "the shared/ folder beside the checkout")

# Helpers of the test processes, for the suites below.
add_subdirectory(support)
add_subdirectory(unit)
add_subdirectory(bench)
add_subdirectory(fuzz)
# Real server and worker processes on loopback (label integration).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
# Attacks on a real server (label hostile).
add_subdirectory(hostile)
# Multi-host test in network namespaces (cluster), deploy/ files checked offline (deploy).
add_subdirectory(cluster)
# The HTTP API from outside: schemathesis and the README's examples (label api).
add_subdirectory(api)
add_subdirectory(browser)
