// The clamped cosine H_n(w) = max(0, n . w) in SH, and rotated zonal projection.
//
// H is zonal about n. Its zonal coefficients (about +z) are
//     z_l = 2 pi sqrt((2l + 1) / (4 pi)) ∫_0^1 t P_l(t) dt
// with ∫_0^1 t P_0 = 1/2, ∫_0^1 t P_1 = 1/3, zero for odd l >= 3, and for even l >= 2
//     ∫_0^1 t P_l(t) dt = (-1)^(l/2 + 1) (l - 2)! / (2^l (l/2 - 1)! (l/2 + 1)!)
// (Ramamoorthi & Hanrahan 2001; docs/design.md section 1): z_0 = sqrt(pi)/2,
// z_1 = sqrt(pi/3), z_2 = sqrt(5 pi)/8, z_4 = -sqrt(pi)/16, z_6 = sqrt(13 pi)/128.
//
// A zonal function with coefficients z_l rotated to point along n has
//     h_lm(n) = z_l sqrt(4 pi / (2l + 1)) y_lm(n),
// the "h(n)" that the LH table tabulates; irradiance is E(n) = Σ_lm L_lm h_lm(n).
#pragma once

#include <cstddef>
#include <vector>

namespace prt {

// z_0 .. z_{order-1}; any order >= 1 (not limited to kMaxShOrder).
std::vector<double> clamped_cosine_zonal(int order);

// h(n) for one unit direction: out[order^2].
void zonal_rotate(const double* zonal, int order, const double direction[3], double* out);

// Batch: directions count x 3 -> out count x order^2, row-major.
template <class Real>
void zonal_rotate_batch(const double* zonal, int order, const Real* directions, std::size_t count, Real* out);

}  // namespace prt
