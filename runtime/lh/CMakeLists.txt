# LH table: the per-frame lighting x clamped-cosine product over a normal parameterisation.
add_library(prt_lh STATIC
  src/lh_parameterization.cpp
  src/lh_table.cpp
  src/lh_kernels_sse.cpp
  src/lh_kernels_avx2.cpp
  src/lh_kernels_avx512.cpp
)
# One instruction set per kernel file; lh_table.cpp picks among them at run time.
set_source_files_properties(src/lh_kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mf16c")
set_source_files_properties(src/lh_kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f")
target_include_directories(prt_lh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(prt_lh PUBLIC prt_sh)
target_compile_options(prt_lh PRIVATE ${PRT_RUNTIME_WARNINGS})
