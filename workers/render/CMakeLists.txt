# tessera_render: GL backends (EGL, OSMesa, GLFW), VTK scenes, data-range
# partitioning, the execution of a plan's tasks, and the whole plan in one
# process.
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonSystem CommonTransforms FiltersCore FiltersGeneral FiltersSources
  FiltersModeling ImagingCore ImagingSources IOGeometry IOImage IOLegacy IOPLY IOXML
  RenderingCore RenderingOpenGL2 RenderingVolume RenderingVolumeOpenGL2)
find_package(OpenGL REQUIRED COMPONENTS EGL)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(ZLIB REQUIRED)

set(TESSERA_DATA_DIR "/var/cache/tessera/data" CACHE PATH
  "Where deploy/fetch-data.sh puts the data sets that scene files name by relative path")

# The GL entry points VTK reaches through GLEW (glewInit, glXGetProcAddress*)
# are replaced by gl_hooks.cpp. They must be defined in the executable itself
# so the dynamic linker resolves VTK's references to them, hence an object
# library that every target linking tessera_render compiles in.
add_library(tessera_render_gl_hooks OBJECT src/gl_hooks.cpp)
target_link_libraries(tessera_render_gl_hooks PRIVATE PkgConfig::OSMESA ${CMAKE_DL_LIBS} tessera_warnings)

# Scene files parsed without VTK: the server reads a session's scene (its
# cameras, whether it is opaque, what its compounds must not decompose)
# before any worker loads it.
add_library(tessera_scene STATIC src/scene.cpp src/scene_effects.cpp src/compound_check.cpp)
target_include_directories(tessera_scene PUBLIC include)
target_compile_definitions(tessera_scene PRIVATE TESSERA_DATA_DIR="${TESSERA_DATA_DIR}")
target_link_libraries(tessera_scene
  PUBLIC tessera_core
  PRIVATE nlohmann_json::nlohmann_json spdlog::spdlog tessera_warnings)

file(GLOB tessera_render_sources CONFIGURE_DEPENDS src/*.cpp)
list(REMOVE_ITEM tessera_render_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/gl_hooks.cpp
                                        ${CMAKE_CURRENT_SOURCE_DIR}/src/scene.cpp
                                        ${CMAKE_CURRENT_SOURCE_DIR}/src/scene_effects.cpp
                                        ${CMAKE_CURRENT_SOURCE_DIR}/src/compound_check.cpp)
add_library(tessera_render STATIC ${tessera_render_sources})
target_include_directories(tessera_render PUBLIC include PRIVATE src)
target_compile_definitions(tessera_render PRIVATE TESSERA_DATA_DIR="${TESSERA_DATA_DIR}")
# OSMesa ahead of VTK: its gl* entry points must be the process's, since VTK
# calls the OpenGL 1.1 functions directly, not through GLEW's pointers.
target_link_libraries(tessera_render
  PUBLIC tessera_core tessera_scene tessera_composite Threads::Threads
         PkgConfig::OSMESA ${VTK_LIBRARIES}
         $<TARGET_OBJECTS:tessera_render_gl_hooks> ${CMAKE_DL_LIBS}
  PRIVATE OpenGL::EGL PkgConfig::GLFW PkgConfig::OIIO ZLIB::ZLIB
          spdlog::spdlog nlohmann_json::nlohmann_json tessera_warnings)
vtk_module_autoinit(TARGETS tessera_render MODULES ${VTK_LIBRARIES})
