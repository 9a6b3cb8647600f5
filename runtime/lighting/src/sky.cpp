#include "prt/sky.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "prt/sh.h"
#include "prt/sh_projection.h"
#include "prt/sh_window.h"

namespace prt {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Perez {
  double a, b, c, d, e;
  double operator()(double cos_theta, double gamma) const {
    const double c_theta = std::max(cos_theta, 1e-3);  // the model is undefined at the horizon itself
    return (1.0 + a * std::exp(b / c_theta)) * (1.0 + c * std::exp(d * gamma) + e * std::cos(gamma) * std::cos(gamma));
  }
};

// Preetham et al. 1999, appendix A.2: distribution coefficients linear in turbidity.
Perez luminance_coefficients(double t) {
  return {0.1787 * t - 1.4630, -0.3554 * t + 0.4275, -0.0227 * t + 5.3251, 0.1206 * t - 2.5771, -0.0670 * t + 0.3703};
}
Perez x_coefficients(double t) {
  return {-0.0193 * t - 0.2592, -0.0665 * t + 0.0008, -0.0004 * t + 0.2125, -0.0641 * t - 0.8989, -0.0033 * t + 0.0452};
}
Perez y_coefficients(double t) {
  return {-0.0167 * t - 0.2608, -0.0950 * t + 0.0092, -0.0079 * t + 0.2102, -0.0441 * t - 1.6537, -0.0109 * t + 0.0529};
}

// Zenith luminance (kcd/m^2) and chromaticity for turbidity t and sun zenith angle s.
double zenith_luminance(double t, double s) {
  const double chi = (4.0 / 9.0 - t / 120.0) * (kPi - 2.0 * s);
  return (4.0453 * t - 4.9710) * std::tan(chi) - 0.2155 * t + 2.4192;
}
double zenith_chromaticity(const double (&m)[3][4], double t, double s) {
  const double s2 = s * s, s3 = s2 * s;
  double row[3];
  for (int r = 0; r < 3; ++r) row[r] = m[r][0] * s3 + m[r][1] * s2 + m[r][2] * s + m[r][3];
  return t * t * row[0] + t * row[1] + row[2];
}
constexpr double kZenithX[3][4] = {{0.00166, -0.00375, 0.00209, 0.0}, {-0.02903, 0.06377, -0.03202, 0.00394},
                                   {0.11693, -0.21196, 0.06052, 0.25886}};
constexpr double kZenithY[3][4] = {{0.00275, -0.00610, 0.00317, 0.0}, {-0.04214, 0.08970, -0.04153, 0.00516},
                                   {0.15346, -0.26756, 0.06670, 0.26688}};

void xyY_to_linear_srgb(double x, double y, double luminance, double rgb[3]) {
  const double X = x / y * luminance, Z = (1.0 - x - y) / y * luminance, Y = luminance;
  rgb[0] = 3.2406 * X - 1.5372 * Y - 0.4986 * Z;
  rgb[1] = -0.9689 * X + 1.8758 * Y + 0.0415 * Z;
  rgb[2] = 0.0557 * X - 0.2040 * Y + 1.0570 * Z;
}

// Below the horizon the paper's model has no sun. The sky keeps the distribution of a sun
// on the horizon, dimmed by the clear-sky twilight falloff of horizontal illuminance in the
// AMS Glossary of Meteorology ("civil twilight", "astronomical twilight"): about 500 lux
// with the sun's centre on the horizon (585..410), 2.75 lux at -6 degrees (3.5..2), 0.008 lux
// at -12 and 6e-4 lux at -18, where scattered sunlight falls below starlight and airglow;
// log-linear between those points, held below -18.
double twilight_factor(double elevation_degrees) {
  if (elevation_degrees >= 0.0) return 1.0;
  constexpr double depression[4] = {0.0, 6.0, 12.0, 18.0};
  const double log_lux[4] = {std::log10(497.5), std::log10(2.75), std::log10(0.008), std::log10(6e-4)};
  const double d = std::min(-elevation_degrees, 18.0);
  int k = 0;
  while (k < 2 && d > depression[k + 1]) ++k;
  const double t = (d - depression[k]) / (depression[k + 1] - depression[k]);
  return std::pow(10.0, log_lux[k] + t * (log_lux[k + 1] - log_lux[k]) - log_lux[0]);
}

void check(const SkySettings& s) {
  if (!(s.turbidity >= 1.7 && s.turbidity <= 12.0)) throw std::invalid_argument("sky: turbidity must be in 1.7..12");
  if (!(s.latitude_degrees >= -90.0 && s.latitude_degrees <= 90.0)) throw std::invalid_argument("sky: latitude must be in -90..90");
  if (!std::isfinite(s.hour) || !std::isfinite(s.day_of_year)) throw std::invalid_argument("sky: hour and day must be finite");
}

}  // namespace

void sun_direction(const SkySettings& settings, double out[3]) {
  check(settings);
  const double declination = 0.4093 * std::sin(2.0 * kPi * (settings.day_of_year - 81.0) / 368.0);
  const double hour_angle = kPi * (settings.hour - 12.0) / 12.0;
  const double l = settings.latitude_degrees * kPi / 180.0;
  const double east = -std::cos(declination) * std::sin(hour_angle);
  const double north = std::sin(declination) * std::cos(l) - std::cos(declination) * std::sin(l) * std::cos(hour_angle);
  const double up = std::sin(l) * std::sin(declination) + std::cos(l) * std::cos(declination) * std::cos(hour_angle);
  out[0] = east;
  out[1] = up;
  out[2] = -north;
}

void sky_radiance(const SkySettings& settings, const double direction[3], double rgb[3]) {
  if (direction[1] < 0.0) {
    std::copy(settings.ground, settings.ground + 3, rgb);
    return;
  }
  double sun[3];
  sun_direction(settings, sun);
  // Below the horizon: the sky of a sun on the horizon, dimmed by twilight (above).
  const double sun_zenith = std::acos(std::clamp(sun[1], 0.0, 1.0));
  const double twilight = twilight_factor(std::asin(std::clamp(sun[1], -1.0, 1.0)) * 180.0 / kPi);
  if (sun[1] < 0.0) {  // the sun on the horizon at its azimuth
    const double across = std::hypot(sun[0], sun[2]);
    sun[0] = across > 0.0 ? sun[0] / across : 1.0;
    sun[1] = 0.0;
    sun[2] = across > 0.0 ? sun[2] / across : 0.0;
  }
  const double t = settings.turbidity;
  const double cos_theta = direction[1];
  const double gamma = std::acos(std::clamp(direction[0] * sun[0] + direction[1] * sun[1] + direction[2] * sun[2], -1.0, 1.0));
  const Perez fy = luminance_coefficients(t), fx = x_coefficients(t), fyy = y_coefficients(t);
  const double luminance = zenith_luminance(t, sun_zenith) * fy(cos_theta, gamma) / fy(1.0, sun_zenith);
  const double x = zenith_chromaticity(kZenithX, t, sun_zenith) * fx(cos_theta, gamma) / fx(1.0, sun_zenith);
  const double y = zenith_chromaticity(kZenithY, t, sun_zenith) * fyy(cos_theta, gamma) / fyy(1.0, sun_zenith);
  xyY_to_linear_srgb(x, y, twilight * std::max(luminance, 0.0) / 10.0, rgb);  // 1 unit = 10 kcd/m^2
  for (int c = 0; c < 3; ++c) rgb[c] = std::max(rgb[c], 0.0);
}

void sun_radiance(const SkySettings& settings, double rgb[3]) {
  double sun[3];
  sun_direction(settings, sun);
  if (sun[1] <= 0.0) {
    rgb[0] = rgb[1] = rgb[2] = 0.0;
    return;
  }
  const double zenith_degrees = std::acos(sun[1]) * 180.0 / kPi;
  // Kasten's relative optical air mass, as in Preetham's appendix.
  const double mass = 1.0 / (sun[1] + 0.15 * std::pow(93.885 - zenith_degrees, -1.253));
  const double beta = 0.04608 * settings.turbidity - 0.04586, alpha = 1.3;
  const double wavelengths[3] = {0.650, 0.550, 0.450};  // micrometres, for R, G, B
  const double outside = 2.0e9 / 1.0e4;                  // cd/m^2 in sky units
  for (int c = 0; c < 3; ++c) {
    const double l = wavelengths[c];
    const double rayleigh = 0.008735 * std::pow(l, -4.08);
    const double haze = beta * std::pow(l, -alpha);
    rgb[c] = outside * std::exp(-mass * (rayleigh + haze));
  }
}

std::vector<double> sky_lighting(const SkySettings& settings, int order, int height) {
  check_sh_order(order, "sky_lighting");
  if (height < 4) throw std::invalid_argument("sky_lighting: image height must be >= 4");
  const int width = 2 * height;
  const std::vector<double> directions = latlong_directions(height, width, LatLongFrame::y_up);
  std::vector<double> image(std::size_t(height) * width * 3);
  for (std::size_t p = 0; p < std::size_t(height) * width; ++p) sky_radiance(settings, &directions[3 * p], &image[3 * p]);
  std::vector<double> sky(std::size_t(order) * order * 3);
  project_latlong(order, image.data(), height, width, 3, LatLongFrame::y_up, sky.data());
  if (!settings.include_sun) return sky;  // the dome alone (no window: it has no delta to ring)

  double sun[3], radiance[3];
  sun_direction(settings, sun);
  sun_radiance(settings, radiance);
  std::vector<double> delta(std::size_t(order) * order);
  sh_evaluate<double>(order, sun[0], sun[1], sun[2], delta.data());
  std::vector<double> disc(std::size_t(order) * order * 3);
  for (std::size_t i = 0; i < delta.size(); ++i)
    for (int c = 0; c < 3; ++c) disc[i * 3 + std::size_t(c)] = kSunSolidAngle * radiance[c] * delta[i];
  std::vector<double> weights(std::size_t(order), 1.0);
  switch (settings.sun_window) {
    case ShWindowKind::none: break;
    case ShWindowKind::hann:
    case ShWindowKind::lanczos:
    case ShWindowKind::sinc4: weights = sh_window_weights(settings.sun_window, order); break;
    case ShWindowKind::nonnegative: {
      // The widest Hann window that keeps the sky-plus-sun radiance (luminance channel) >= 0.
      std::vector<double> green(std::size_t(order) * order);
      for (std::size_t i = 0; i < green.size(); ++i) green[i] = sky[i * 3 + 1] + disc[i * 3 + 1];
      if (green[0] > 0.0) weights = nonnegative_window(green.data(), order).weights;
      apply_band_weights(weights.data(), order, sky.data(), 3, sky.data());  // the window applies to all of it
      break;
    }
  }
  apply_band_weights(weights.data(), order, disc.data(), 3, disc.data());
  for (std::size_t i = 0; i < sky.size(); ++i) sky[i] += disc[i];
  return sky;
}

}  // namespace prt
