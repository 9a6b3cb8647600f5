#include "prt/clamped_cosine.h"

#include <cmath>
#include <stdexcept>

#include "prt/sh.h"

namespace prt {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ∫_0^1 t P_l(t) dt. For even l = 2k >= 2 the closed form equals
// (-1)^(k+1) C(l-2, k-1) / (k (k+1) 2^l), evaluated by a product that stays exact for
// small l and accurate to rounding for large l.
double moment_of_legendre(int l) {
  if (l == 0) return 0.5;
  if (l == 1) return 1.0 / 3.0;
  if (l % 2 == 1) return 0.0;
  const int k = l / 2;
  // C(2k-2, k-1) / 2^(2k-2), built up as a product of (k - 1 + i) / (4 i) ... kept
  // in [0, 1] to avoid overflow: C(2n, n) / 4^n = Π_{i=1..n} (2i - 1) / (2i).
  double central = 1.0;
  for (int i = 1; i <= k - 1; ++i) central *= (2.0 * i - 1.0) / (2.0 * i);
  const double magnitude = central / (4.0 * k * (k + 1.0));
  return (k % 2 == 1) ? magnitude : -magnitude;  // (-1)^(k+1)
}

}  // namespace

std::vector<double> clamped_cosine_zonal(int order) {
  if (order < 1) throw std::invalid_argument("clamped_cosine_zonal: order must be >= 1");
  std::vector<double> zonal(order);
  for (int l = 0; l < order; ++l)
    zonal[l] = 2.0 * kPi * std::sqrt((2.0 * l + 1.0) / (4.0 * kPi)) * moment_of_legendre(l);
  return zonal;
}

void zonal_rotate(const double* zonal, int order, const double direction[3], double* out) {
  zonal_rotate_batch<double>(zonal, order, direction, 1, out);
}

template <class Real>
void zonal_rotate_batch(const double* zonal, int order, const Real* directions, std::size_t count, Real* out) {
  check_sh_order(order, "zonal_rotate");
  std::vector<Real> band_scale(order);
  for (int l = 0; l < order; ++l) band_scale[l] = Real(zonal[l] * std::sqrt(4.0 * kPi / (2.0 * l + 1.0)));
  const std::size_t stride = std::size_t(order) * order;
  for (std::size_t n = 0; n < count; ++n) {
    Real* h = out + n * stride;
    sh_evaluate<Real>(order, directions[3 * n], directions[3 * n + 1], directions[3 * n + 2], h);
    for (int l = 0; l < order; ++l)
      for (int m = -l; m <= l; ++m) h[sh_index(l, m)] *= band_scale[l];
  }
}

template void zonal_rotate_batch<float>(const double*, int, const float*, std::size_t, float*);
template void zonal_rotate_batch<double>(const double*, int, const double*, std::size_t, double*);

}  // namespace prt
