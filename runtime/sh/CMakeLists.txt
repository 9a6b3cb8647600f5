# SH core: stateless math, no dependencies (the baker links only this).
add_library(prt_sh STATIC
  src/sh.cpp
  src/quadrature.cpp
  src/sh_projection.cpp
  src/gaunt.cpp
  src/clamped_cosine.cpp
  src/sh_rotation.cpp
  src/sh_window.cpp
)
target_include_directories(prt_sh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(prt_sh PRIVATE ${PRT_RUNTIME_WARNINGS})
