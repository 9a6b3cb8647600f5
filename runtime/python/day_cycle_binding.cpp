#include "prt/day_cycle.h"

#include "bindings.h"

namespace prt::python {

namespace {

SkySettings sun_position(double day_of_year, double latitude) {
  SkySettings sky;
  sky.day_of_year = day_of_year;
  sky.latitude_degrees = latitude;
  return sky;
}

py::array_t<double> lighting_array(const std::vector<double>& c) {
  py::array_t<double> out({py::ssize_t(c.size() / 3), py::ssize_t(3)});
  std::copy(c.begin(), c.end(), out.mutable_data());
  return out;
}

}  // namespace

void bind_day_cycle(py::module_& m) {
  py::tuple keys(kDayCycleKeyCount);
  for (std::size_t k = 0; k < kDayCycleKeyCount; ++k) keys[k] = py::make_tuple(kDayCycleKeys[k].hour, kDayCycleKeys[k].probe);
  m.attr("DAY_CYCLE_KEYS") = keys;
  m.def("sun_alignment", [](std::array<double, 3> light_moment, double hour, double day_of_year, double latitude) {
    SkySettings sky = sun_position(day_of_year, latitude);
    sky.hour = hour;
    const Matrix3 r = sun_alignment(light_moment, sky);
    py::array_t<double> out({3, 3});
    std::copy(r.m, r.m + 9, out.mutable_data());
    return out;
  }, py::arg("light_moment"), py::kw_only(), py::arg("hour"), py::arg("day_of_year") = 172.0, py::arg("latitude") = 45.0,
     "The 3x3 turn about +Y bringing a probe's light moment to the sun's azimuth at `hour`;\n"
     "the identity while the sun is below the horizon (day_cycle.h).");
  py::class_<DayCycle>(m, "DayCycle",
                       "The probe day cycle (day_cycle.h): one probe image per DAY_CYCLE_KEYS entry, each turned to\n"
                       "the sun's azimuth at its key hour, blended linearly between neighbouring keys.")
      .def(py::init([](const std::vector<Array<float>>& probes, int order, double day_of_year, double latitude) {
             std::vector<LatLongImage> images;
             for (const Array<float>& probe : probes) images.push_back(latlong_image(probe, "DayCycle"));
             try {
               return DayCycle(images, order, sun_position(day_of_year, latitude));
             } catch (const std::invalid_argument& error) {
               throw py::value_error(error.what());
             }
           }),
           py::arg("probes"), py::arg("order"), py::kw_only(), py::arg("day_of_year") = 172.0, py::arg("latitude") = 45.0)
      .def_property_readonly("order", &DayCycle::order)
      .def("lighting", [](const DayCycle& cycle, double hour) { return lighting_array(cycle.lighting(hour)); },
           py::arg("hour"), "RGB SH lighting (order^2, 3) at solar time `hour`.")
      .def("key_lighting", [](const DayCycle& cycle, std::size_t key) {
        if (key >= kDayCycleKeyCount) throw py::index_error("day cycle key out of range");
        return lighting_array(cycle.key_lighting(key));
      }, py::arg("key"), "The aligned SH of key `key` (order^2, 3).");
}

}  // namespace prt::python
