// prt._runtime: the C++ runtime exposed to Python (re-exported by prt/__init__.py).
#include "bindings.h"

PYBIND11_MODULE(_runtime, m) {
  m.doc() = "C++ runtime of the PRT normal-mapping toolkit: SH core, LH table, bundle reader, lighting, renderer "
            "(re-exported by prt.sh, prt.lh, prt.bundle, prt.lighting and prt.render)";
  m.attr("__version__") = PRT_VERSION;
  prt::python::bind_limits(m);
  prt::python::bind_sh(m);
  prt::python::bind_quadrature(m);
  prt::python::bind_sh_projection(m);
  prt::python::bind_gaunt(m);
  prt::python::bind_clamped_cosine(m);
  prt::python::bind_sh_rotation(m);
  prt::python::bind_sh_window(m);
  prt::python::bind_bundle_reader(m);
  prt::python::bind_lh_table(m);
  prt::python::bind_camera(m);
  prt::python::bind_renderer(m);
  prt::python::bind_probe(m);
  prt::python::bind_sky(m);
  prt::python::bind_day_cycle(m);
  prt::python::bind_scene_view(m);
}
