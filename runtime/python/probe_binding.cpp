#include "prt/probe.h"

#include "bindings.h"

namespace prt::python {

namespace {

py::array_t<float> to_array(const LatLongImage& image) {
  py::array_t<float> out({py::ssize_t(image.height), py::ssize_t(image.width), py::ssize_t(3)});
  std::copy(image.rgb.begin(), image.rgb.end(), out.mutable_data());
  return out;
}

// The C++ loader without the GIL; ValueError naming the file; one UserWarning for repairs.
LatLongImage load(const std::string& path, bool warn, ProbeRepairs* repairs, ProbeFormat* format) {
  LatLongImage image;
  {
    py::gil_scoped_release release;
    try {
      image = load_exr_probe(path, repairs, format);
    } catch (const std::runtime_error& error) {
      py::gil_scoped_acquire acquire;
      throw py::value_error(error.what());
    }
  }
  if (warn && repairs->total() > 0) {
    const std::string message = path + ": repaired " + std::to_string(repairs->nan) + " NaN, " +
                                std::to_string(repairs->infinite) + " infinite and " +
                                std::to_string(repairs->negative) + " negative texel values";
    if (PyErr_WarnEx(PyExc_UserWarning, message.c_str(), 1) != 0) throw py::error_already_set();
  }
  return image;
}

py::dict repair_counts(const ProbeRepairs& repairs) {
  py::dict counts;
  counts["nan"] = repairs.nan;
  counts["infinite"] = repairs.infinite;
  counts["negative"] = repairs.negative;
  return counts;
}

}  // namespace

LatLongImage latlong_image(const Array<float>& image, const char* what) {
  if (image.ndim() != 3 || image.shape(2) != 3 || image.shape(1) != 2 * image.shape(0) || image.shape(0) < 1)
    throw py::value_error(std::string(what) + ": image must be (height, 2 * height, 3)");
  LatLongImage probe;
  probe.height = int(image.shape(0));
  probe.width = int(image.shape(1));
  probe.rgb.assign(image.data(), image.data() + image.size());
  return probe;
}

void bind_probe(py::module_& m) {
  m.def(
      "read_probe",
      [](const std::string& path, bool warn) {
        ProbeRepairs repairs;
        ProbeFormat format;
        const LatLongImage image = load(path, warn, &repairs, &format);
        py::dict out;
        out["image"] = to_array(image);
        out["repairs"] = repair_counts(repairs);
        out["pixel_type"] = format.pixel_type;
        out["compression"] = format.compression;
        return out;
      },
      py::arg("path"), py::kw_only(), py::arg("warn") = true,
      "Read a lat-long OpenEXR probe (the C++ loader, probe.h): {'image': (height, width, 3) float32,\n"
      "'repairs': {'nan', 'infinite', 'negative'}, 'pixel_type', 'compression'}; repaired texels raise\n"
      "one UserWarning when warn=True. ValueError names the file.");
  m.def(
      "load_probe",
      [](const std::string& path) {
        ProbeRepairs repairs;
        const LatLongImage image = load(path, true, &repairs, nullptr);
        return py::make_tuple(to_array(image), repair_counts(repairs));
      },
      py::arg("path"),
      "Read a lat-long OpenEXR probe as (height, width, 3) float32, repairing NaN/Inf/negative\n"
      "texels (with a UserWarning): (image, {'nan', 'infinite', 'negative'}). ValueError names the file.");
  m.def(
      "probe_light_moment",
      [](const Array<float>& image) {
        const std::array<double, 3> moment = probe_light_moment(latlong_image(image, "probe_light_moment"));
        return py::array_t<double>(3, moment.data());
      },
      py::arg("image"),
      "Luminance-weighted mean direction of a y_up lat-long probe's light (length: 0 uniform, 1 one source).");
  m.def(
      "extract_dominant_light",
      [](const Array<float>& image, double radius_degrees, double min_fraction) -> py::object {
        const ExtractedLight found = extract_dominant_light(latlong_image(image, "extract_dominant_light"),
                                                            radius_degrees, min_fraction);
        if (!found.has_light) return py::none();
        py::dict out;
        out["image"] = to_array(found.image);
        out["direction"] = py::array_t<double>(3, found.direction.data());
        out["irradiance"] = py::array_t<double>(3, found.irradiance.data());
        out["fraction"] = found.fraction;
        out["solid_angle"] = found.solid_angle;
        return out;
      },
      py::arg("image"), py::kw_only(), py::arg("radius_degrees") = 4.0, py::arg("min_fraction") = 0.05,
      "A probe's dominant light taken out (probe.h extract_dominant_light): None, or {'image', 'direction',\n"
      "'irradiance', 'fraction', 'solid_angle'}.");
  m.def(
      "azimuth_turn",
      [](std::array<double, 3> from, std::array<double, 3> to) { return azimuth_turn(from.data(), to.data()); },
      py::arg("from_direction"), py::arg("to_direction"),
      "Right-handed turn about +Y (radians) taking the azimuth of from_direction to that of to_direction.");
  m.def(
      "day_blend_weights",
      [](const std::vector<double>& hours, double hour) {
        const std::vector<double> w = day_blend_weights(hours, hour);
        return py::array_t<double>(py::ssize_t(w.size()), w.data());
      },
      py::arg("hours"), py::arg("hour"),
      "Blend weights of probes keyed at `hours` (increasing, in [0, 24)) at time of day `hour`,\n"
      "linear between the two neighbouring keys, wrapping past midnight.");
}

}  // namespace prt::python
