# The visibility baker: the SH core and the shared ray tracer, nothing else (no GL, no
# OpenEXR: tests/test_layers.py checks _baker's shared-library dependencies).
add_library(prt_baker STATIC
  src/texel_raster.cpp
  src/visibility_bake.cpp
  src/lightmap_filter.cpp
)
target_include_directories(prt_baker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(prt_baker PUBLIC prt_raytrace PRIVATE prt_sh)
target_compile_options(prt_baker PRIVATE -Wall -Wextra -Wpedantic -Wshadow)

if(PRT_BUILD_PYTHON)
  pybind11_add_module(_baker python/baker_binding.cpp)
  target_link_libraries(_baker PRIVATE prt_baker)
  target_compile_options(_baker PRIVATE -Wall -Wextra)
  install(TARGETS _baker LIBRARY DESTINATION prt COMPONENT python)
endif()
