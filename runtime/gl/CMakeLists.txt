# OpenGL 4.5 renderer: contexts (EGL surfaceless, OSMesa), the renderer, the scene view and
# the GLSL sources compiled into the library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(OSMESA REQUIRED osmesa)  # its header only: the library is loaded when asked for (gl_context.cpp)
find_package(nlohmann_json 3 REQUIRED)  # the bundle's JSON metadata (camera hint)

# OpenGL 4.5 core function loading: a glad 2 loader generated from the specification
# glad ships (no download), filled by each context backend's own GetProcAddress (EGL,
# OSMesa, GLFW) - libepoxy cannot dispatch to OSMesa contexts.
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/glad/src/gl.c ${CMAKE_CURRENT_BINARY_DIR}/glad/include/glad/gl.h
  COMMAND ${Python_EXECUTABLE} -m glad --quiet --reproducible --api gl:core=4.5
          --out-path ${CMAKE_CURRENT_BINARY_DIR}/glad c
  COMMENT "Generating the OpenGL 4.5 core loader (glad)"
  VERBATIM)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/glad/src/gl.c PROPERTIES COMPILE_OPTIONS "-w")

# The GLSL sources are compiled into the library (edits re-run the configure step).
file(READ shaders/prt.vert PRT_VERTEX_SHADER)
file(READ shaders/prt.frag PRT_FRAGMENT_SHADER)
file(READ shaders/depth.frag PRT_DEPTH_SHADER)
configure_file(src/shaders_embedded.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS shaders/prt.vert shaders/prt.frag shaders/depth.frag)

add_library(prt_gl STATIC
  src/environment.cpp
  src/frame_timer.cpp
  src/gl_context.cpp
  src/gl_program.cpp
  src/render_method.cpp
  src/renderer.cpp
  src/scene_view.cpp
  src/sun_shadow.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/glad/src/gl.c
  ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp
)
target_include_directories(prt_gl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_BINARY_DIR}/glad/include)
target_include_directories(prt_gl PRIVATE ${OSMESA_INCLUDE_DIRS})
target_link_libraries(prt_gl PUBLIC prt_lh prt_bundle PRIVATE prt_lighting PkgConfig::EGL ${CMAKE_DL_LIBS} nlohmann_json::nlohmann_json)
target_compile_options(prt_gl PRIVATE ${PRT_RUNTIME_WARNINGS})
