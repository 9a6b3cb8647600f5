#include "prt/sh_projection.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "prt/quadrature.h"
#include "prt/sh.h"
#include "prt/sh_rotation.h"

namespace prt {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotation taking the image frame to the world frame of the given convention.
Matrix3 latlong_frame_rotation(LatLongFrame frame) {
  if (frame == LatLongFrame::z_up) return Matrix3{{1, 0, 0, 0, 1, 0, 0, 0, 1}};
  // world = (x, z, -y): rows of the matrix are the world axes in image coordinates.
  return Matrix3{{1, 0, 0, 0, 0, 1, 0, -1, 0}};
}

void check_image(int order, int height, int width, int channels) {
  check_sh_order(order, "project_latlong");
  if (height < 1 || width < 1 || channels < 1)
    throw std::invalid_argument("project_latlong: image must be at least 1 x 1 x 1");
}

// Integral of azimuthal(m)(p) over [p0, p1] for m in -(order-1) .. order-1, stored at
// m + order - 1.
void azimuthal_integrals(int order, double p0, double p1, double* out) {
  const double sqrt2 = 1.41421356237309504880;
  for (int m = -(order - 1); m < order; ++m) {
    double value;
    if (m == 0) value = p1 - p0;
    else if (m > 0) value = sqrt2 * (std::sin(m * p1) - std::sin(m * p0)) / m;
    else value = sqrt2 * (std::cos(-m * p0) - std::cos(-m * p1)) / (-m);
    out[m + order - 1] = value;
  }
}

template <class Pixel>
void project_latlong_impl(int order, const Pixel* image, int height, int width, int channels,
                          LatLongFrame frame, double* out) {
  check_image(order, height, width, channels);
  const int azimuth_terms = 2 * order - 1;
  const int polar_terms = order * (order + 1) / 2;
  const int coefficients = order * order;

  std::vector<double> azimuth(std::size_t(width) * azimuth_terms);
  for (int c = 0; c < width; ++c)
    azimuthal_integrals(order, 2.0 * kPi * c / width, 2.0 * kPi * (c + 1) / width,
                        &azimuth[std::size_t(c) * azimuth_terms]);

  // The polar integrand is a trig polynomial of degree <= order in t over a row of
  // height h = pi / H. Gauss-Legendre's error there falls like (h order / 2)^(2n) / (2n)!,
  // so n = ceil(e h order / 2) + 10 nodes reach rounding for every H >= 1.
  const double row_height = kPi / height;
  const int nodes = int(std::ceil(std::exp(1.0) * row_height * order / 2.0)) + 10;
  const GaussLegendreRule rule = gauss_legendre(nodes);
  std::vector<double> polar(polar_terms), row_polar(polar_terms);
  std::vector<double> row_sum(std::size_t(azimuth_terms) * channels);

  std::vector<double> image_frame(std::size_t(coefficients) * channels, 0.0);
  for (int r = 0; r < height; ++r) {
    // ∫ polar(l, m)(t) sin t dt over the row.
    std::fill(row_polar.begin(), row_polar.end(), 0.0);
    const double t0 = r * row_height;
    for (int k = 0; k < nodes; ++k) {
      const double t = t0 + 0.5 * row_height * (rule.nodes[k] + 1.0);
      sh_polar_factors(order, std::cos(t), std::sin(t), polar.data());
      const double weight = 0.5 * row_height * rule.weights[k] * std::sin(t);
      for (int p = 0; p < polar_terms; ++p) row_polar[p] += weight * polar[p];
    }
    // Σ_c image[r, c] ∫ azimuthal(m) over column c.
    std::fill(row_sum.begin(), row_sum.end(), 0.0);
    const Pixel* row = image + std::size_t(r) * width * channels;
    for (int c = 0; c < width; ++c) {
      const double* az = &azimuth[std::size_t(c) * azimuth_terms];
      const Pixel* pixel = row + std::size_t(c) * channels;
      for (int m = 0; m < azimuth_terms; ++m)
        for (int ch = 0; ch < channels; ++ch)
          row_sum[std::size_t(m) * channels + ch] += az[m] * double(pixel[ch]);
    }
    for (int l = 0; l < order; ++l)
      for (int m = -l; m <= l; ++m) {
        const double p = row_polar[sh_polar_index(l, m < 0 ? -m : m)];
        const double* s = &row_sum[std::size_t(m + order - 1) * channels];
        double* o = &image_frame[std::size_t(sh_index(l, m)) * channels];
        for (int ch = 0; ch < channels; ++ch) o[ch] += p * s[ch];
      }
  }

  if (frame == LatLongFrame::z_up) {
    std::copy(image_frame.begin(), image_frame.end(), out);
    return;
  }
  const ShRotation rotation = sh_rotation(latlong_frame_rotation(frame), order);
  rotation.apply(image_frame.data(), channels, out);
}

}  // namespace

void project_samples(int order, const double* directions, const double* values,
                     const double* weights, std::size_t count, int channels, double* out) {
  check_sh_order(order, "project_samples");
  if (channels < 1) throw std::invalid_argument("project_samples: channels must be >= 1");
  const int coefficients = order * order;
  std::fill(out, out + std::size_t(coefficients) * channels, 0.0);
  std::vector<double> basis(coefficients);
  for (std::size_t k = 0; k < count; ++k) {
    sh_evaluate<double>(order, directions[3 * k], directions[3 * k + 1], directions[3 * k + 2],
                        basis.data());
    const double* value = values + k * channels;
    for (int i = 0; i < coefficients; ++i) {
      const double w = weights[k] * basis[i];
      for (int ch = 0; ch < channels; ++ch) out[std::size_t(i) * channels + ch] += w * value[ch];
    }
  }
}

void project_latlong(int order, const float* image, int height, int width, int channels,
                     LatLongFrame frame, double* out) {
  project_latlong_impl(order, image, height, width, channels, frame, out);
}

void project_latlong(int order, const double* image, int height, int width, int channels,
                     LatLongFrame frame, double* out) {
  project_latlong_impl(order, image, height, width, channels, frame, out);
}

std::vector<double> latlong_row_solid_angles(int height, int width) {
  if (height < 1 || width < 1)
    throw std::invalid_argument("latlong_row_solid_angles: image must be at least 1 x 1");
  std::vector<double> solid_angles(height);
  for (int r = 0; r < height; ++r)
    solid_angles[r] = 2.0 * kPi / width *
                      (std::cos(r * kPi / height) - std::cos((r + 1) * kPi / height));
  return solid_angles;
}

std::vector<double> latlong_directions(int height, int width, LatLongFrame frame) {
  if (height < 1 || width < 1)
    throw std::invalid_argument("latlong_directions: image must be at least 1 x 1");
  const Matrix3 rotation = latlong_frame_rotation(frame);
  std::vector<double> directions(std::size_t(height) * width * 3);
  for (int r = 0; r < height; ++r) {
    const double t = (r + 0.5) * kPi / height;
    for (int c = 0; c < width; ++c) {
      const double p = (c + 0.5) * 2.0 * kPi / width;
      const double d[3] = {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
      double* o = &directions[(std::size_t(r) * width + c) * 3];
      for (int a = 0; a < 3; ++a)
        o[a] = rotation.m[3 * a] * d[0] + rotation.m[3 * a + 1] * d[1] + rotation.m[3 * a + 2] * d[2];
    }
  }
  return directions;
}

}  // namespace prt
