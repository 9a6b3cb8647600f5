#include "prt/sky.h"

#include "prt/sh.h"

#include <pybind11/stl.h>

#include "bindings.h"

namespace prt::python {

namespace {

SkySettings make_settings(double hour, double day_of_year, double latitude, double turbidity,
                          std::array<double, 3> ground, const std::string& sun_window) {
  SkySettings s;
  s.hour = hour;
  s.day_of_year = day_of_year;
  s.latitude_degrees = latitude;
  s.turbidity = turbidity;
  std::copy(ground.begin(), ground.end(), s.ground);
const auto window = parse_sh_window(sun_window);
  if (!window) throw py::value_error(std::string("sun_window must be one of ") + kShWindowNames + "; got '" + sun_window + "'");
  s.sun_window = *window;
  return s;
}

}  // namespace

void bind_sky(py::module_& m) {
  m.attr("SUN_SOLID_ANGLE") = kSunSolidAngle;
  m.def("sun_direction", [](double hour, double day_of_year, double latitude) {
    double d[3];
    sun_direction(make_settings(hour, day_of_year, latitude, 3.0, {0, 0, 0}, "none"), d);
    return py::array_t<double>(3, d);
  }, py::kw_only(), py::arg("hour"), py::arg("day_of_year") = 172.0, py::arg("latitude") = 45.0,
     "Unit direction towards the sun (+Y up, +X east, +Z south), solar time.");
  m.def("sky_radiance", [](const Array<double>& directions, double hour, double day_of_year, double latitude,
                           double turbidity, std::array<double, 3> ground) {
    const py::ssize_t count = check_directions(directions, "sky_radiance");
    const SkySettings s = make_settings(hour, day_of_year, latitude, turbidity, ground, "none");
    py::array_t<double> out(shape_with_last(directions, 3));
    for (py::ssize_t i = 0; i < count; ++i) sky_radiance(s, directions.data() + 3 * i, out.mutable_data() + 3 * i);
    return out;
  }, py::arg("directions"), py::kw_only(), py::arg("hour") = 12.0, py::arg("day_of_year") = 172.0,
     py::arg("latitude") = 45.0, py::arg("turbidity") = 3.0, py::arg("ground") = std::array<double, 3>{0.05, 0.05, 0.05},
     "Preetham sky radiance (linear sRGB, 1 = 10 kcd/m^2) in unit directions (..., 3).");
  m.def("sun_radiance", [](double hour, double day_of_year, double latitude, double turbidity) {
    double rgb[3];
    sun_radiance(make_settings(hour, day_of_year, latitude, turbidity, {0, 0, 0}, "none"), rgb);
    return py::array_t<double>(3, rgb);
  }, py::kw_only(), py::arg("hour") = 12.0, py::arg("day_of_year") = 172.0, py::arg("latitude") = 45.0,
     py::arg("turbidity") = 3.0, "Radiance of the sun's disc after the atmosphere (linear sRGB, sky units).");
  m.def("sky_lighting", [](int order, double hour, double day_of_year, double latitude, double turbidity,
                           std::array<double, 3> ground, const std::string& sun_window, int height, bool sun) {
    SkySettings settings = make_settings(hour, day_of_year, latitude, turbidity, ground, sun_window);
    settings.include_sun = sun;
    const std::vector<double> c = sky_lighting(settings, order, height);
    py::array_t<double> out({py::ssize_t(order) * order, py::ssize_t(3)});
    std::copy(c.begin(), c.end(), out.mutable_data());
    return out;
  }, py::arg("order"), py::kw_only(), py::arg("hour") = 12.0, py::arg("day_of_year") = 172.0,
     py::arg("latitude") = 45.0, py::arg("turbidity") = 3.0,
     py::arg("ground") = std::array<double, 3>{0.05, 0.05, 0.05}, py::arg("sun_window") = "hann",
     py::arg("height") = 128, py::arg("sun") = true,
     "SH lighting (order^2, 3) of the Preetham sky plus the windowed sun (sun=False: the dome alone, for "
     "Renderer.set_sun).");
}

}  // namespace prt::python
