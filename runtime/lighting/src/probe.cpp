#include "prt/probe.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfTestFile.h>
#include <Iex.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace prt {

namespace {

// The names the OpenEXR Python package and exrheader use.
const char* compression_name(Imf::Compression compression) {
  switch (compression) {
    case Imf::NO_COMPRESSION: return "NO_COMPRESSION";
    case Imf::RLE_COMPRESSION: return "RLE_COMPRESSION";
    case Imf::ZIPS_COMPRESSION: return "ZIPS_COMPRESSION";
    case Imf::ZIP_COMPRESSION: return "ZIP_COMPRESSION";
    case Imf::PIZ_COMPRESSION: return "PIZ_COMPRESSION";
    case Imf::PXR24_COMPRESSION: return "PXR24_COMPRESSION";
    case Imf::B44_COMPRESSION: return "B44_COMPRESSION";
    case Imf::B44A_COMPRESSION: return "B44A_COMPRESSION";
    case Imf::DWAA_COMPRESSION: return "DWAA_COMPRESSION";
    case Imf::DWAB_COMPRESSION: return "DWAB_COMPRESSION";
    default: return "UNKNOWN_COMPRESSION";
  }
}

const char* pixel_type_name(Imf::PixelType type) {
  switch (type) {
    case Imf::HALF: return "half";
    case Imf::FLOAT: return "float";
    case Imf::UINT: return "uint";
    default: return "other";
  }
}

}  // namespace

LatLongImage load_exr_probe(const std::string& path, ProbeRepairs* repairs, ProbeFormat* format) {
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0) throw std::runtime_error(path + ": probe file not found");
  if (!S_ISREG(status.st_mode)) throw std::runtime_error(path + ": not a regular file");  // a FIFO would block
  if (!Imf::isOpenExrFile(path.c_str())) throw std::runtime_error(path + ": not an OpenEXR file");
  LatLongImage image;
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    image.width = window.max.x - window.min.x + 1;
    image.height = window.max.y - window.min.y + 1;
    const Imf::ChannelList& channels = file.header().channels();
    for (const char* name : {"R", "G", "B"})
      if (!channels.findChannel(name)) throw std::runtime_error(std::string("no ") + name + " channel");
    if (format) {
      const Imf::PixelType type = channels.findChannel("R")->type;
      const bool same = channels.findChannel("G")->type == type && channels.findChannel("B")->type == type;
      format->pixel_type = same ? pixel_type_name(type) : "mixed";
      format->compression = compression_name(file.header().compression());
    }
    if (image.width != 2 * image.height)
      throw std::runtime_error("image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                               ", a lat-long probe is twice as wide as it is high");
    // The header's size is checked before anything is allocated: a small file can declare
    // a huge image.
    if (image.width > kMaxProbeWidth)
      throw std::runtime_error("image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                               ", wider than the " + std::to_string(kMaxProbeWidth) + " texels a probe may have");
    image.rgb.assign(std::size_t(image.width) * image.height * 3, 0.0f);
    Imf::FrameBuffer frame;
    char* base = reinterpret_cast<char*>(image.rgb.data()) -
                 (std::ptrdiff_t(window.min.x) + std::ptrdiff_t(window.min.y) * image.width) * 3 * std::ptrdiff_t(sizeof(float));
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c)
      frame.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), 3 * sizeof(float),
                                        std::size_t(image.width) * 3 * sizeof(float)));
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
  } catch (const Iex::BaseExc& error) {
    throw std::runtime_error(path + ": cannot decode the OpenEXR data, the file is truncated or corrupt (OpenEXR: " +
                             error.what() + ")");
  } catch (const std::exception& error) {
    throw std::runtime_error(path + ": " + error.what());
  }
  const ProbeRepairs done = repair_probe(image);
  if (repairs) *repairs = done;
  return image;
}

ProbeRepairs repair_probe(LatLongImage& image) {
  ProbeRepairs repairs;
  float largest[3] = {0, 0, 0};
  const std::size_t texels = std::size_t(image.width) * image.height;
  for (std::size_t t = 0; t < texels; ++t)
    for (int c = 0; c < 3; ++c) {
      const float v = image.rgb[t * 3 + c];
      if (std::isfinite(v)) largest[c] = std::max(largest[c], v);
    }
  for (std::size_t t = 0; t < texels; ++t)
    for (int c = 0; c < 3; ++c) {
      float& v = image.rgb[t * 3 + c];
      if (std::isnan(v)) {
        v = 0.0f;
        ++repairs.nan;
      } else if (std::isinf(v)) {
        v = v > 0 ? largest[c] : 0.0f;
        ++repairs.infinite;
      } else if (v < 0.0f) {
        v = 0.0f;
        ++repairs.negative;
      }
    }
  return repairs;
}

std::array<double, 3> probe_light_moment(const LatLongImage& image, LatLongFrame frame) {
  const std::vector<double> directions = latlong_directions(image.height, image.width, frame);
  const std::vector<double> solid_angles = latlong_row_solid_angles(image.height, image.width);
  double moment[3] = {0, 0, 0}, flux = 0.0;
  for (int row = 0; row < image.height; ++row)
    for (int column = 0; column < image.width; ++column) {
      const std::size_t t = std::size_t(row) * image.width + column;
      const float* rgb = &image.rgb[3 * t];
      const double weight = (0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]) * solid_angles[std::size_t(row)];
      for (int a = 0; a < 3; ++a) moment[a] += weight * directions[3 * t + a];
      flux += weight;
    }
  if (!(flux > 0.0)) return {0.0, 0.0, 0.0};
  return {moment[0] / flux, moment[1] / flux, moment[2] / flux};
}

ExtractedLight extract_dominant_light(const LatLongImage& image, double radius_degrees, double min_fraction,
                                      LatLongFrame frame) {
  ExtractedLight found;
  const std::size_t texels = std::size_t(image.width) * image.height;
  if (texels == 0) return found;
  const std::vector<double> directions = latlong_directions(image.height, image.width, frame);
  const std::vector<double> rows = latlong_row_solid_angles(image.height, image.width);
  const double weights[3] = {0.2126, 0.7152, 0.0722};
  auto luminance = [&](const float* rgb) { return weights[0] * rgb[0] + weights[1] * rgb[1] + weights[2] * rgb[2]; };
  double total = 0.0, brightest = -1.0;
  std::size_t peak = 0;
  for (std::size_t t = 0; t < texels; ++t) {
    const double y = luminance(&image.rgb[3 * t]);
    total += y * rows[t / std::size_t(image.width)];
    if (y > brightest) brightest = y, peak = t;
  }
  if (!(total > 0.0)) return found;
  const double* s = &directions[3 * peak];
  const double inner = std::cos(radius_degrees * 3.14159265358979323846 / 180.0);
  const double outer = std::cos(2.0 * radius_degrees * 3.14159265358979323846 / 180.0);
  std::vector<float> ring[3];
  for (std::size_t t = 0; t < texels; ++t) {
    const double* d = &directions[3 * t];
    const double c = d[0] * s[0] + d[1] * s[1] + d[2] * s[2];
    if (c < inner && c >= outer)
      for (int k = 0; k < 3; ++k) ring[k].push_back(image.rgb[3 * t + std::size_t(k)]);
  }
  double surround[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {  // the median (the mean of the two middle values for an even count)
    std::vector<float>& v = ring[k];
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    surround[k] = n % 2 ? double(v[n / 2]) : 0.5 * (double(v[n / 2 - 1]) + double(v[n / 2]));
  }
  const double surround_luminance = weights[0] * surround[0] + weights[1] * surround[1] + weights[2] * surround[2];
  found.image = image;
  double energy = 0.0, direction[3] = {0, 0, 0};
  for (std::size_t t = 0; t < texels; ++t) {
    const double* d = &directions[3 * t];
    if (d[0] * s[0] + d[1] * s[1] + d[2] * s[2] < inner) continue;
    float* rgb = &found.image.rgb[3 * t];
    if (!(luminance(rgb) > surround_luminance)) continue;
    const double omega = rows[t / std::size_t(image.width)];
    double excess_luminance = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double excess = std::max(double(rgb[k]) - surround[k], 0.0);
      found.irradiance[std::size_t(k)] += excess * omega;
      excess_luminance += weights[k] * excess * omega;
      rgb[k] = float(double(rgb[k]) - excess);
    }
    energy += excess_luminance;
    for (int a = 0; a < 3; ++a) direction[a] += excess_luminance * d[a];
    found.solid_angle += omega;
  }
  found.fraction = energy / total;
  const double length = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2]);
  if (found.fraction < min_fraction || !(length > 0.0)) return ExtractedLight{};
  for (int a = 0; a < 3; ++a) found.direction[std::size_t(a)] = direction[a] / length;
  found.has_light = true;
  return found;
}

double azimuth_turn(const double from[3], const double to[3]) {
  // Rotating (x, z) about +Y by t gives (x cos t + z sin t, -x sin t + z cos t): the angle
  // from `from` to `to` in that sense is atan2(z_f x_t - x_f z_t, x_f x_t + z_f z_t).
  const double cross = from[2] * to[0] - from[0] * to[2], dot = from[0] * to[0] + from[2] * to[2];
  if (std::hypot(from[0], from[2]) < 1e-12 || std::hypot(to[0], to[2]) < 1e-12) return 0.0;
  return std::atan2(cross, dot);
}

std::vector<double> project_probe(const LatLongImage& image, int order, LatLongFrame frame) {
  std::vector<double> coefficients(std::size_t(order) * order * 3);
  project_latlong(order, image.rgb.data(), image.height, image.width, 3, frame, coefficients.data());
  return coefficients;
}

std::vector<double> day_blend_weights(const std::vector<double>& hours, double hour) {
  if (hours.empty()) throw std::invalid_argument("day_blend_weights: no key hours");
  for (std::size_t i = 0; i < hours.size(); ++i) {
    if (!(hours[i] >= 0.0 && hours[i] < 24.0)) throw std::invalid_argument("day_blend_weights: key hours must be in [0, 24)");
    if (i > 0 && !(hours[i] > hours[i - 1])) throw std::invalid_argument("day_blend_weights: key hours must increase");
  }
  if (!std::isfinite(hour)) throw std::invalid_argument("day_blend_weights: hour must be finite");
  hour = std::fmod(std::fmod(hour, 24.0) + 24.0, 24.0);
  std::vector<double> weights(hours.size(), 0.0);
  if (hours.size() == 1) {
    weights[0] = 1.0;
    return weights;
  }
  // The key at or before `hour` (wrapping) and the next one.
  std::size_t before = hours.size() - 1;
  for (std::size_t i = 0; i < hours.size(); ++i)
    if (hours[i] <= hour) before = i;
  const std::size_t after = (before + 1) % hours.size();
  double span = hours[after] - hours[before], offset = hour - hours[before];
  if (span <= 0.0) span += 24.0;
  if (offset < 0.0) offset += 24.0;
  const double t = offset / span;
  weights[before] = 1.0 - t;
  weights[after] += t;
  return weights;
}

}  // namespace prt
