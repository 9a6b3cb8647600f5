# The runtime, one static library per layer (each folder: include/prt/ and src/):
#
#   prt_sh        SH core: evaluation, quadrature, projection, Gaunt, clamped cosine,
#                 rotation, windows, the shared limits. No dependencies.
#   prt_lh        LH table: parameterisations and the SIMD update kernels      -> prt_sh
#   prt_bundle    bundle format and mmap reader                                 -> prt_sh, zlib
#   prt_lighting  Preetham sky, EXR light probes, the probe day cycle           -> prt_sh, OpenEXR
#   prt_gl        GL context (EGL / OSMesa), renderer, scene view, shaders      -> prt_lh, prt_bundle, EGL, OSMesa
#
# A target's headers are visible only to what links it, so the layering is checked by the
# compiler: the baker (pipeline/baker) links prt_sh and cannot include a GL header.
set(PRT_RUNTIME_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

add_subdirectory(sh)
add_subdirectory(lh)
add_subdirectory(bundle)
add_subdirectory(lighting)
add_subdirectory(gl)

# The demo: GLFW window, headless PNG (EGL), talk-style benchmark.
find_package(glfw3 3.3 REQUIRED)
find_package(PNG REQUIRED)
add_executable(prt-demo demo/main.cpp)
target_link_libraries(prt-demo PRIVATE prt_gl prt_lighting glfw PNG::PNG)
target_compile_options(prt-demo PRIVATE -Wall -Wextra -Wpedantic)

if(PRT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
