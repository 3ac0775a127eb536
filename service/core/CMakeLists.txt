# tessera_core: config language, compound semantics, planner, equalizers.
# Pure: no I/O, no globals, no clock.
file(GLOB tessera_core_sources CONFIGURE_DEPENDS src/*.cpp)

add_library(tessera_core STATIC ${tessera_core_sources})
target_include_directories(tessera_core PUBLIC include PRIVATE src)
target_link_libraries(tessera_core PUBLIC tessera_api PRIVATE tessera_warnings)

# The plain value types (pixel_viewport.hpp and friends) for libraries that
# share them without linking the planner.
add_library(tessera_core_headers INTERFACE)
target_include_directories(tessera_core_headers INTERFACE include)
