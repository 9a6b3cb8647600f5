// Light probes: lat-long (equirectangular) HDR images in OpenEXR files, repaired and
// projected onto SH, and blends of several probes across the day.
//
// Orientation: the image follows sh_projection.h's lat-long convention (top row +Y in the
// y_up world frame, left edge +X, a quarter of the width -Z).
// Repairs: non-finite and negative texels are not light; NaN and negative texels become
// 0, +Inf becomes the image's largest finite value in that channel. They are counted so
// callers can warn.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "prt/sh_projection.h"

namespace prt {

struct LatLongImage {
  int width = 0, height = 0;
  std::vector<float> rgb;  // height x width x 3, row 0 at the top
};

struct ProbeRepairs {
  std::size_t nan = 0, infinite = 0, negative = 0;
  std::size_t total() const { return nan + infinite + negative; }
};

// The widest probe the loader decodes (height: half of it): 16384 x 8192 texels, 1.5 GiB
// as float RGB. Larger images are refused from the header, before any allocation.
inline constexpr int kMaxProbeWidth = 16384;

// What the file held, for tools that report it (prt-probe).
struct ProbeFormat {
  std::string pixel_type;   // of the R, G and B channels: "half", "float", "uint", or "mixed"
  std::string compression;  // OpenEXR's name for it: "NO_COMPRESSION", "ZIP_COMPRESSION", "PIZ_COMPRESSION", ...
};

// Reads the R, G and B channels of an OpenEXR file (half or float, any compression,
// scanline or tiled, over its data window) as float. Throws std::runtime_error naming the
// file and the problem (missing file, not a regular file, not an EXR, no RGB channels, not
// a 2:1 lat-long image, wider than kMaxProbeWidth, truncated or corrupt data). `format`,
// when given, receives the channels' pixel type and the compression.
LatLongImage load_exr_probe(const std::string& path, ProbeRepairs* repairs, ProbeFormat* format = nullptr);

// In place; returns what was repaired.
ProbeRepairs repair_probe(LatLongImage& image);

// A probe's dominant light taken out of it (the sun of an outdoor probe, a lamp): the texels
// within `radius_degrees` of its brightest texel that are brighter than their surround (the
// per-channel median of the ring out to twice the radius) give up their excess over it, as a
// distant light of direction their excess-luminance-weighted mean and irradiance their
// Σ (L - surround) Ω; the probe keeps the surround in their place, so probe and light hold
// the original's energy exactly. Nothing (has_light false) when that light carries less than
// `min_fraction` of the probe's ∫ Y dΩ. For Renderer::set_sun: the light gets an exact
// cosine and a sharp shadow, and the probe's SH rings less (docs/accuracy.md).
struct ExtractedLight {
  bool has_light = false;
  LatLongImage image;                         // the probe without the light
  std::array<double, 3> direction{0, 1, 0};   // unit, towards the light (the probe's frame)
  std::array<double, 3> irradiance{0, 0, 0};  // RGB
  double fraction = 0.0;                      // of the probe's luminance the light carries
  double solid_angle = 0.0;                   // of the texels taken
};
ExtractedLight extract_dominant_light(const LatLongImage& image, double radius_degrees = 4.0,
                                      double min_fraction = 0.05, LatLongFrame frame = LatLongFrame::y_up);


// The luminance-weighted first moment of the probe's light, ∫ Y(w) w dw / ∫ Y(w) dw, with
// Rec. 709 luminance Y and exact texel solid angles: it points where the light comes from
// on average (what the SH linear band carries) and its length is 0 for uniform light and 1
// for a single distant source. Zero for a black probe.
std::array<double, 3> probe_light_moment(const LatLongImage& image, LatLongFrame frame = LatLongFrame::y_up);

// The right-handed turn about +Y (radians) that brings the horizontal part of `from` to the
// azimuth of `to`; 0 when either is vertical. Used to put a probe's sun where the sky's is.
double azimuth_turn(const double from[3], const double to[3]);

// RGB SH coefficients (order^2 x 3, row-major) of the probe.
std::vector<double> project_probe(const LatLongImage& image, int order, LatLongFrame frame = LatLongFrame::y_up);

// Weights of probes keyed at `hours` (sorted, in [0, 24)) for the time of day `hour`: the
// two keys around it, linearly, wrapping past midnight; weights sum to 1.
std::vector<double> day_blend_weights(const std::vector<double>& hours, double hour);

}  // namespace prt
