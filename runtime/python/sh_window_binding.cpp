#include "prt/sh_window.h"

#include "prt/sh.h"

#include "bindings.h"

namespace prt::python {

namespace {

ShWindowKind parse_kind(const std::string& kind) {
  if (const auto parsed = parse_sh_window(kind); parsed && *parsed != ShWindowKind::nonnegative) return *parsed;
  throw py::value_error("window kind must be one of 'none', 'hann', 'lanczos', 'sinc4'; got '" + kind + "'");
}

py::array_t<double> to_array(const std::vector<double>& v) {
  return py::array_t<double>(py::ssize_t(v.size()), v.data());
}

}  // namespace

void bind_sh_window(py::module_& m) {
  m.def(
      "sh_window_weights",
      [](const std::string& kind, int order, double width) {
        return to_array(sh_window_weights(parse_kind(kind), order, width));
      },
      py::arg("kind"), py::arg("order"), py::arg("width") = 0.0,
      "Per-band window weights w_0 .. w_{order-1}; width <= 0 means width = order.");
  m.def(
      "apply_band_weights",
      [](const Array<double>& weights, const Array<double>& coefficients) {
        if (coefficients.ndim() != 1 && coefficients.ndim() != 2)
          throw py::value_error("apply_band_weights: coefficients must have shape (N^2,) or (N^2, C)");
        const int order = order_of_count(coefficients.shape(0), "apply_band_weights");
        if (weights.ndim() != 1 || weights.shape(0) != order)
          throw py::value_error("apply_band_weights: need one weight per band (" + std::to_string(order) + ")");
        const int channels = coefficients.ndim() == 2 ? int(coefficients.shape(1)) : 1;
        py::array_t<double> out(std::vector<py::ssize_t>(coefficients.shape(), coefficients.shape() + coefficients.ndim()));
        apply_band_weights(weights.data(), order, coefficients.data(), channels, out.mutable_data());
        return out;
      },
      py::arg("weights"), py::arg("coefficients"), "Scale band l of the coefficients by weights[l].");
  m.def(
      "sh_minimum",
      [](const Array<double>& coefficients) {
        if (coefficients.ndim() != 1) throw py::value_error("sh_minimum: coefficients must be 1-D");
        const int order = order_of_count(coefficients.shape(0), "sh_minimum");
        ShMinimum result;
        {
          py::gil_scoped_release release;
          result = sh_minimum(coefficients.data(), order);
        }
        py::array_t<double> direction(3, result.direction);
        return py::make_tuple(result.value, direction);
      },
      py::arg("coefficients"), "Global minimum over the sphere: (value, direction).");
  m.def(
      "nonnegative_window",
      [](const Array<double>& coefficients, std::optional<Array<double>> kernel) {
        if (coefficients.ndim() != 1) throw py::value_error("nonnegative_window: coefficients must be 1-D");
        const int order = order_of_count(coefficients.shape(0), "nonnegative_window");
        if (kernel && (kernel->ndim() != 1 || kernel->shape(0) != order))
          throw py::value_error("nonnegative_window: kernel needs one factor per band (" + std::to_string(order) + ")");
        NonNegativeWindow result;
        {
          py::gil_scoped_release release;
          result = nonnegative_window(coefficients.data(), order, kernel ? kernel->data() : nullptr);
        }
        py::dict out;
        out["width"] = result.width;
        out["weights"] = to_array(result.weights);
        out["minimum"] = result.minimum;
        return out;
      },
      py::arg("coefficients"), py::arg("kernel") = py::none(),
      "Widest Hann window whose reconstruction (after the optional zonal kernel, e.g. the\n"
      "clamped cosine for irradiance) is >= 0 everywhere: {'width', 'weights', 'minimum'}.");
}

}  // namespace prt::python
