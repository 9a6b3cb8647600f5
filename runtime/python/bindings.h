// Shared helpers for the pybind11 bindings of the runtime (one binding file per header).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <array>

#include <cmath>
#include <string>
#include <vector>

namespace prt {
struct LatLongImage;
}

namespace prt::python {

namespace py = pybind11;

template <class Real>
using Array = py::array_t<Real, py::array::c_style | py::array::forcecast>;

// Order N from a coefficient count N^2; ValueError otherwise.
inline int order_of_count(py::ssize_t count, const char* what) {
  const int order = int(std::lround(std::sqrt(double(count))));
  if (order < 1 || py::ssize_t(order) * order != count)
    throw py::value_error(std::string(what) + ": coefficient count " + std::to_string(count) +
                          " is not a square N^2 with N >= 1");
  return order;
}

// Shape of an array as a vector, with the last axis replaced by `last`.
inline std::vector<py::ssize_t> shape_with_last(const py::array& a, py::ssize_t last) {
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim());
  shape.back() = last;
  return shape;
}

// Checks a (..., 3) array of unit directions; returns the number of directions.
template <class Real>
py::ssize_t check_directions(const Array<Real>& directions, const char* what) {
  if (directions.ndim() < 1 || directions.shape(directions.ndim() - 1) != 3)
    throw py::value_error(std::string(what) + ": directions must have shape (..., 3)");
  const py::ssize_t count = directions.size() / 3;
  const Real* d = directions.data();
  // Float32 inputs carry ~1e-7 relative rounding; anything far beyond that is a caller bug.
  const double tolerance = sizeof(Real) == 4 ? 1e-5 : 1e-9;
  for (py::ssize_t i = 0; i < count; ++i) {
    const double length2 = double(d[3 * i]) * d[3 * i] + double(d[3 * i + 1]) * d[3 * i + 1] +
                           double(d[3 * i + 2]) * d[3 * i + 2];
    if (!(std::fabs(length2 - 1.0) <= 2.0 * tolerance))
      throw py::value_error(std::string(what) + ": direction " + std::to_string(i) +
                            " is not a unit vector (squared length " + std::to_string(length2) + ")");
  }
  return count;
}

// Raises prt.bundle.BundleError (a ValueError), the type the Python reader raises too.
[[noreturn]] inline void raise_bundle_error(const std::string& message) {
  py::object error_type = py::module_::import("prt.bundle.model").attr("BundleError");
  PyErr_SetString(error_type.ptr(), message.c_str());
  throw py::error_already_set();
}

void bind_limits(py::module_& m);
// A (height, 2 height, 3) float32 lat-long array as the lighting library's image (probe_binding.cpp).
LatLongImage latlong_image(const Array<float>& image, const char* what);

void bind_sh(py::module_& m);
void bind_quadrature(py::module_& m);
void bind_sh_projection(py::module_& m);
void bind_gaunt(py::module_& m);
void bind_clamped_cosine(py::module_& m);
void bind_sh_rotation(py::module_& m);
void bind_sh_window(py::module_& m);
void bind_bundle_reader(py::module_& m);
void bind_lh_table(py::module_& m);
void bind_camera(py::module_& m);
void bind_renderer(py::module_& m);
void bind_probe(py::module_& m);
void bind_sky(py::module_& m);
void bind_day_cycle(py::module_& m);
void bind_scene_view(py::module_& m);

}  // namespace prt::python
