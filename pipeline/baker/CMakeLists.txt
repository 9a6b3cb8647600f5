# The visibility baker: the SH core, the shared ray tracer and Eigen (headers), nothing else (no GL, no
# OpenEXR: tests/test_layers.py checks _baker's shared-library dependencies).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)  # sparse LDL^T of the seam system (Debian's libeigen3-dev)

add_library(prt_baker STATIC
  src/texel_raster.cpp
  src/visibility_bake.cpp
  src/lightmap_filter.cpp
  src/indirect_bake.cpp
)
target_include_directories(prt_baker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(prt_baker PUBLIC prt_raytrace PRIVATE prt_sh Eigen3::Eigen)
target_compile_options(prt_baker PRIVATE -Wall -Wextra -Wpedantic -Wshadow)

if(PRT_BUILD_PYTHON)
  pybind11_add_module(_baker python/baker_binding.cpp)
  target_link_libraries(_baker PRIVATE prt_baker)
  target_include_directories(_baker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../raytrace/python)  # albedo_arrays.h
  target_compile_options(_baker PRIVATE -Wall -Wextra)
  install(TARGETS _baker LIBRARY DESTINATION prt COMPONENT python)
endif()
