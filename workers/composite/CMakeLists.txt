# tessera_composite: pure pixel kernels, compositing schedules and codecs.
file(GLOB tessera_composite_sources CONFIGURE_DEPENDS src/*.cpp src/*/*.cpp)

add_library(tessera_composite STATIC ${tessera_composite_sources})
target_include_directories(tessera_composite PUBLIC include PRIVATE src)
target_link_libraries(tessera_composite
  PUBLIC tessera_core_headers Threads::Threads
  PRIVATE tessera_warnings)
