# tessera_composite: pure pixel kernels, compositing schedules and codecs.
file(GLOB tessera_composite_sources CONFIGURE_DEPENDS src/*.cpp src/*/*.cpp)

add_library(tessera_composite STATIC ${tessera_composite_sources})
target_include_directories(tessera_composite PUBLIC include PRIVATE src)
target_link_libraries(tessera_composite
  PUBLIC tessera_core_headers Threads::Threads
  PRIVATE tessera_warnings)

# Codecs (src/codecs/): LZ4, zstd and TurboJPEG.
pkg_check_modules(tessera_codec_libs REQUIRED IMPORTED_TARGET GLOBAL liblz4 libzstd libturbojpeg)
target_link_libraries(tessera_composite PRIVATE PkgConfig::tessera_codec_libs)
# The kernels' clamps and selects on floats only become vector min, max
# and blends when comparisons may not trap; no kernel reads FP exceptions,
# and results are unchanged.
target_compile_options(tessera_composite PRIVATE -fno-trapping-math)
