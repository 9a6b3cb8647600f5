pybind11_add_module(_runtime
  module.cpp
  limits_binding.cpp
  sh_binding.cpp
  quadrature_binding.cpp
  sh_projection_binding.cpp
  gaunt_binding.cpp
  clamped_cosine_binding.cpp
  sh_rotation_binding.cpp
  sh_window_binding.cpp
  bundle_binding.cpp
  lh_table_binding.cpp
  renderer_binding.cpp
  probe_binding.cpp
  sky_binding.cpp
  day_cycle_binding.cpp
  scene_view_binding.cpp
)
target_link_libraries(_runtime PRIVATE prt_gl prt_lighting)
target_compile_options(_runtime PRIVATE -Wall -Wextra)
target_compile_definitions(_runtime PRIVATE PRT_VERSION="${PROJECT_VERSION}")
install(TARGETS _runtime LIBRARY DESTINATION prt COMPONENT python)
