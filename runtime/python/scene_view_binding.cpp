#include "prt/scene_view.h"

#include "prt/bundle_reader.h"

#include "bindings.h"

namespace prt::python {

void bind_scene_view(py::module_& m) {
  py::class_<OrbitView>(m, "OrbitView",
                        "Where a viewer of a bundle looks (scene_view.h): an orbit about `target`, the eye at\n"
                        "target + distance (cos pitch cos yaw, sin pitch, cos pitch sin yaw).")
      .def(py::init<>())
      .def_readwrite("target", &OrbitView::target)
      .def_readwrite("yaw", &OrbitView::yaw)
      .def_readwrite("pitch", &OrbitView::pitch)
      .def_readwrite("distance", &OrbitView::distance)
      .def_readwrite("vertical_fov_degrees", &OrbitView::vertical_fov_degrees)
      .def_readwrite("source", &OrbitView::source, "'bundle camera' or 'framed bounds'")
      .def_readwrite("note", &OrbitView::note, "why the bundle's camera hint was not used, when it was not")
      .def("camera", [](const OrbitView& view, std::optional<float> yaw, std::optional<float> pitch) {
        return orbit_camera(view, yaw.value_or(view.yaw), pitch.value_or(view.pitch));
      }, py::kw_only(), py::arg("yaw") = py::none(), py::arg("pitch") = py::none(),
         "The Camera of this view, turned to (yaw, pitch) radians when given (orbit_camera).")
      .def("__repr__", [](const OrbitView& v) {
        return "OrbitView(source='" + v.source + "', yaw=" + std::to_string(v.yaw) + ", pitch=" + std::to_string(v.pitch) +
               ", distance=" + std::to_string(v.distance) + ")";
      });
  m.def("orbit_camera", &orbit_camera, py::arg("view"), py::arg("yaw"), py::arg("pitch"),
        "The camera of `view` turned to (yaw, pitch); near and far planes follow the distance.");
  m.def(
      "bundle_view",
      [](const std::string& path, float aspect) {
        if (!(aspect > 0.0f && aspect < 100.0f)) throw py::value_error("bundle_view: aspect must be in (0, 100)");
        BundleResult result;
        auto reader = BundleReader::open(path, &result);
        if (!reader) raise_bundle_error(path + ": " + result.message);
        return bundle_view(*reader, aspect);
      },
      py::arg("path"), py::arg("aspect") = 16.0f / 9.0f,
      "The OrbitView prt-demo uses for a bundle: its metadata's camera hint, else the geometry\n"
      "framed for `aspect` (width / height). view.camera() is the Camera for Renderer.set_camera.");
}

}  // namespace prt::python
