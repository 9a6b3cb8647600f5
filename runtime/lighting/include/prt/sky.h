// Analytic daylight: the Preetham, Shirley & Smits (1999) sky with the sun, driven by time
// of day, day of year, latitude and turbidity, as SH lighting for the runtime.
//
// Sky: the Perez distribution F(t, g) = (1 + A e^(B / cos t)) (1 + C e^(D g) + E cos^2 g)
// for luminance Y and chromaticities x, y, each coefficient linear in turbidity T, scaled
// so the zenith has Preetham's Y_z(T, t_s) and x_z, y_z(T, t_s) (the paper's published
// coefficient tables, cited as facts); xyY -> XYZ -> linear sRGB (D65).
// Sun position (Preetham's appendix A.6, solar time): declination
// d = 0.4093 sin(2 pi (J - 81) / 368), hour angle H = pi (t - 12) / 12, latitude l.
// World frame: +Y up, +X east, +Z south (so -Z is north).
// Sun: 2.0e9 cd/m^2 outside the atmosphere (white), attenuated at 650/550/450 nm by
// Rayleigh scattering and Angstrom haze with Preetham's beta = 0.04608 T - 0.04586,
// alpha = 1.3, over Kasten's relative optical mass; ozone, water and mixed-gas absorption
// are left out (they are small in the visible except ozone's Chappuis band). The disc
// (6.87e-5 sr) becomes a delta in SH, windowed by the setting.
// Units: 1 = 10 kcd/m^2 of luminance (so a T = 3 sky with the sun 21.6 degrees from the
// zenith, 45N at midsummer noon, has a zenith luminance of 1.30). Below the horizon: a constant ground radiance.
// Sun below the horizon (outside the paper's model): the sky of a sun on the horizon,
// dimmed by the clear-sky twilight falloff of horizontal illuminance (AMS Glossary: about
// 500 lux at sunset, 2.75 at -6 degrees, 0.008 at -12, 6e-4 at -18; log-linear between, held
// below -18); no sun disc.
#pragma once

#include <string>
#include <vector>

#include "prt/sh_window.h"

namespace prt {

struct SkySettings {
  double hour = 12.0;            // solar time, hours
  double day_of_year = 172.0;    // 1..365
  double latitude_degrees = 45.0;
  double turbidity = 3.0;        // 2 (clear) .. 10 (hazy); the model is fitted for 2..10
  double ground[3] = {0.05, 0.05, 0.05};
  ShWindowKind sun_window = ShWindowKind::hann;  // sh_window.h; nonnegative: of the sky plus the sun
  // false: sky_lighting is the dome alone, for a renderer that adds the sun analytically
  // (Renderer::set_sun: sun_direction, and sun_radiance x kSunSolidAngle as its irradiance)
  bool include_sun = true;
};

constexpr double kSunSolidAngle = 6.87e-5;  // steradians (0.53 degree disc)

// Unit direction towards the sun (world frame above).
void sun_direction(const SkySettings& settings, double out[3]);
// Linear sRGB sky radiance (sky units) in a unit direction; the ground below the horizon.
void sky_radiance(const SkySettings& settings, const double direction[3], double rgb[3]);
// Linear sRGB radiance of the sun's disc after the atmosphere (zero below the horizon).
void sun_radiance(const SkySettings& settings, double rgb[3]);
// SH lighting (order^2 x 3): the sky projected from a lat-long image of `height` rows,
// plus the sun's disc as a windowed delta.
std::vector<double> sky_lighting(const SkySettings& settings, int order, int height = 128);

}  // namespace prt
