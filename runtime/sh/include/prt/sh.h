// Real spherical harmonics: the one place that fixes the project's convention.
//
// Basis. Real, orthonormal SH y_i with i = l(l+1) + m, l = 0..order-1, |m| <= l.
// "Order N" means N bands and N*N coefficients (order 3 = 9, order 6 = 36), as in
// Iwanicki & Sloan 2009.
//
// Phase. The Condon-Shortley phase is included (the DirectXMath / Sloan "Stupid SH
// Tricks" convention). For a unit direction (x, y, z) = (sin t cos p, sin t sin p, cos t):
//
//     y_lm = sqrt(2) K_lm P_l^m(cos t) cos(m p)      m > 0
//     y_l0 =         K_l0 P_l^0(cos t)
//     y_lm = sqrt(2) K_l|m| P_l^|m|(cos t) sin(|m| p) m < 0
//     K_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!)
//
// with P_l^m carrying (-1)^m. Band 1 is therefore y_1,-1 = -c y, y_1,0 = c z,
// y_1,1 = -c x with c = sqrt(3/(4 pi)). Relation to SciPy's complex sph_harm_y, which
// carries the same phase: y_lm = sqrt(2) Re Y_l^m (m > 0), Y_l^0 (m = 0),
// sqrt(2) Im Y_l^|m| (m < 0).
//
// Frame. SH are functions of unit vectors; the polar axis of the formulas is +z of
// whatever frame the coefficients live in. Baked visibility and lighting use world
// space (glTF: +Y up); lat-long images are projected in their own frame and rotated
// (see sh_projection.h).
//
// Evaluation avoids trigonometry: sin^m(t) cos(m p) and sin^m(t) sin(m p) are the real
// and imaginary parts of (x + i y)^m, and the remaining factor is a polynomial in z
// evaluated by the fully normalised associated-Legendre recurrence, which is stable
// upward in l.
#pragma once

#include <cstddef>

namespace prt {

// Highest order any part of the project uses: lighting and product tables need
// visibility order (<= 8) + cosine order (<= 7) - 1 = 14 <= 15.
constexpr int kMaxShOrder = 15;

constexpr int sh_coefficient_count(int order) { return order * order; }
constexpr int sh_index(int band, int m) { return band * (band + 1) + m; }
constexpr int sh_band_of(int index) {
  int band = 0;
  while ((band + 1) * (band + 1) <= index) ++band;
  return band;
}

// Throws std::invalid_argument unless 1 <= order <= kMaxShOrder.
void check_sh_order(int order, const char* what);

// y_i(direction) for i < order^2 into out[0 .. order^2). The direction must be unit
// length; it is not normalised here (callers batch-normalise once).
template <class Real>
void sh_evaluate(int order, Real x, Real y, Real z, Real* out);

// The same evaluation compiled for one fixed order (loops unrolled, coefficients
// folded in): for hot loops that evaluate many directions at one order, such as the
// baker's rays. Returns a function pointer; order must be 1..kMaxShOrder.
template <class Real>
using ShEvaluator = void (*)(Real x, Real y, Real z, Real* out);
template <class Real>
ShEvaluator<Real> sh_evaluator(int order);

// Row-major batch: directions is count x 3, out is count x order^2.
template <class Real>
void sh_evaluate_batch(int order, const Real* directions, std::size_t count, Real* out);

// The polar factor of y_lm: y_lm(t, p) = polar(l, |m|) * azimuthal(m, p), where
// azimuthal is 1 (m = 0), sqrt(2) cos(m p) (m > 0), sqrt(2) sin(|m| p) (m < 0) and
// polar(l, m) = K_lm P_l^m(z) (with the phase), evaluated from z = cos t and
// s = sin t >= 0. Layout: out[l (l + 1) / 2 + m] for 0 <= m <= l < order.
// Used where a separable grid (lat-long images, Gauss-Legendre x uniform-phi
// quadrature) makes the two factors cheaper apart.
void sh_polar_factors(int order, double z, double s, double* out);
constexpr int sh_polar_index(int band, int m) { return band * (band + 1) / 2 + m; }

// azimuthal(m, p) as defined above.
double sh_azimuthal_factor(int m, double phi);

}  // namespace prt
