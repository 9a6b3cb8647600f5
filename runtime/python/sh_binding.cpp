#include "prt/sh.h"

#include "bindings.h"

namespace prt::python {

namespace {

template <class Real>
py::array_t<Real> evaluate(int order, const Array<Real>& directions) {
  check_sh_order(order, "sh_evaluate");
  const py::ssize_t count = check_directions(directions, "sh_evaluate");
  py::array_t<Real> out(shape_with_last(directions, py::ssize_t(order) * order));
  {
    py::gil_scoped_release release;
    sh_evaluate_batch<Real>(order, directions.data(), std::size_t(count), out.mutable_data());
  }
  return out;
}

}  // namespace

void bind_sh(py::module_& m) {
  m.attr("MAX_SH_ORDER") = kMaxShOrder;
  m.def("sh_coefficient_count", &sh_coefficient_count, py::arg("order"),
        "Number of coefficients of an order-N SH function: N^2.");
  m.def("sh_index", &sh_index, py::arg("band"), py::arg("m"), "Flat index l(l+1)+m of y_lm.");
  // The C++ argument order (sh.h: order, then directions). float32 first so float32 input
  // stays float32; anything else converts to float64.
  m.def("sh_evaluate", &evaluate<float>, py::arg("order"), py::arg("directions").noconvert());
  m.def("sh_evaluate", &evaluate<double>, py::arg("order"), py::arg("directions"),
        "Real SH y_i(d) of the given order for unit directions of shape (..., 3); returns\n"
        "(..., order^2) in the input's precision (float32 stays float32, everything else is float64).");
  // The earlier (directions, order) order, kept for one release.
  m.def("sh_evaluate", [](const py::array& directions, int order) -> py::object {
    if (PyErr_WarnEx(PyExc_DeprecationWarning, "sh_evaluate(directions, order) is deprecated: call sh_evaluate(order, directions)", 1) < 0)
      throw py::error_already_set();
    if (directions.dtype().is(py::dtype::of<float>())) return evaluate<float>(order, directions);
    return evaluate<double>(order, directions);
  }, py::arg("directions"), py::arg("order"));
}

}  // namespace prt::python
