// Windows reduce ringing of a delta light; the global minimum search; the
// non-negative window for order-3 irradiance.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "prt/clamped_cosine.h"
#include "prt/sh.h"
#include "prt/sh_window.h"
#include "test_support.h"

namespace prt {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Delta at +z truncated to `order`, windowed: (min over the sphere) / (peak at +z).
double minimum_to_peak(int order, const std::vector<double>& weights) {
  std::vector<double> f(order * order);
  const double z[3] = {0, 0, 1};
  sh_evaluate<double>(order, 0, 0, 1, f.data());
  apply_band_weights(weights.data(), order, f.data(), 1, f.data());
  return sh_minimum(f.data(), order).value / test::reconstruct(f, order, z);
}

TEST(ShWindow, EveryWindowReducesRingingOfADelta) {
  for (int order = 3; order <= 8; ++order) {
    const double none = minimum_to_peak(order, sh_window_weights(ShWindowKind::none, order));
    ASSERT_LT(none, -0.1) << order;  // the delta really rings
    for (ShWindowKind kind : {ShWindowKind::hann, ShWindowKind::lanczos, ShWindowKind::sinc4})
      EXPECT_LT(std::fabs(minimum_to_peak(order, sh_window_weights(kind, order))), std::fabs(none))
          << "order " << order << " kind " << int(kind);
  }
}

TEST(ShMinimum, FindsTheMinimumOfBandOne) {
  // f = y_1,0 + 0.5 y_1,1 has minimum -sqrt(3/4pi) |(−0.5, 0, 1)| along -(−0.5, 0, 1)/|.|.
  std::vector<double> f(4, 0.0);
  f[2] = 1.0;
  f[3] = 0.5;
  const ShMinimum m = sh_minimum(f.data(), 2);
  const double c = std::sqrt(3 / (4 * kPi));
  EXPECT_NEAR(m.value, -c * std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(m.direction[0], 0.5 / std::sqrt(1.25), 1e-6);
  EXPECT_NEAR(m.direction[2], -1.0 / std::sqrt(1.25), 1e-6);
}

TEST(NonNegativeWindow, MakesSunDominatedIrradianceNonNegative) {
  // Sky: uniform radiance 0.05 plus a sun of power 10 (a delta) 20 degrees up.
  const int order = 3;
  std::vector<double> light(9);
  const double elevation = 20.0 * kPi / 180.0;
  sh_evaluate<double>(order, std::cos(elevation), 0.0, std::sin(elevation), light.data());
  for (double& v : light) v *= 10.0;
  light[0] += 0.05 * std::sqrt(4 * kPi);
  const std::vector<double> kernel = [&] {
    std::vector<double> z = clamped_cosine_zonal(order);
    for (int l = 0; l < order; ++l) z[l] *= std::sqrt(4 * kPi / (2 * l + 1));
    return z;
  }();
  std::vector<double> irradiance(9);
  for (int l = 0; l < order; ++l)
    for (int m = -l; m <= l; ++m) irradiance[sh_index(l, m)] = kernel[l] * light[sh_index(l, m)];
  ASSERT_LT(sh_minimum(irradiance.data(), order).value, 0.0);  // unwindowed it rings negative

  const NonNegativeWindow window = nonnegative_window(light.data(), order, kernel.data());
  EXPECT_TRUE(std::isfinite(window.width));
  EXPECT_GE(window.minimum, 0.0);
  apply_band_weights(window.weights.data(), order, irradiance.data(), 1, irradiance.data());
  EXPECT_GE(sh_minimum(irradiance.data(), order).value, -1e-12);
  // The widest such window: 1% wider is infeasible.
  std::vector<double> wider = sh_window_weights(ShWindowKind::hann, order, window.width * 1.01);
  std::vector<double> check(9);
  for (int l = 0; l < order; ++l)
    for (int m = -l; m <= l; ++m)
      check[sh_index(l, m)] = wider[l] * kernel[l] * light[sh_index(l, m)];
  EXPECT_LT(sh_minimum(check.data(), order).value, 0.0);
}

}  // namespace
}  // namespace prt

namespace prt {

TEST(ShWindow, NamesParseBackAndNonnegativeHasNoFixedWeights) {
  for (ShWindowKind kind :
       {ShWindowKind::none, ShWindowKind::hann, ShWindowKind::lanczos, ShWindowKind::sinc4, ShWindowKind::nonnegative})
    EXPECT_EQ(parse_sh_window(sh_window_name(kind)), kind);
  EXPECT_FALSE(parse_sh_window("gauss").has_value());
  EXPECT_THROW(sh_window_weights(ShWindowKind::nonnegative, 4), std::invalid_argument);
}

}  // namespace prt
