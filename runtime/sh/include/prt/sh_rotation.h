// SH rotation matrices, band by band (Ivanic & Ruedenberg 1996, with the 1998 errata).
//
// Meaning. For a rotation R of directions, the rotated function is g(w) = f(R^T w),
// so g(R w) = f(w): "rotate the coefficients, then evaluate at the rotated direction"
// equals evaluating the original. With g = D(R) f, D is a homomorphism:
// D(A) D(B) = D(A B), and D(R^T) = D(R)^T (each band block is orthogonal).
//
// Construction. D is block diagonal; band l's (2l+1)^2 block follows from band 1's
// (which is R itself, permuted to the (y, z, x) order of m = -1, 0, 1) and band l-1's
// by the Ivanic-Ruedenberg recurrence, in double. That recurrence is stated for real
// SH without the Condon-Shortley phase; ours carry (-1)^m, so the blocks are
// conjugated by diag((-1)^m): D_cs[m][n] = (-1)^(m+n) D[m][n]. Cost O(order^3).
#pragma once

#include <cstddef>
#include <vector>

namespace prt {

// Row-major 3x3 matrix; for a rotation, rows are the images' axes: (R v)_a = Σ_b m[3a+b] v_b.
struct Matrix3 {
  double m[9];
};

struct ShRotation {
  int order = 0;
  // Band blocks concatenated: band l starts at offsets[l], (2l+1)^2 values, row-major
  // over (m, n) from -l to l.
  std::vector<double> blocks;
  std::vector<std::size_t> offsets;

  const double* band(int l) const { return blocks.data() + offsets[l]; }

  // out (order^2 x channels) = D in (order^2 x channels); in and out must not alias.
  void apply(const double* in, int channels, double* out) const;
  void apply(const float* in, int channels, float* out) const;

  // Dense order^2 x order^2 matrix, row-major.
  std::vector<double> dense() const;
};

// Throws std::invalid_argument unless R is orthogonal with det +1 to 1e-6.
ShRotation sh_rotation(const Matrix3& rotation, int order);

// Rotation by angle (radians) about a unit axis (right-handed).
Matrix3 rotation_about_axis(const double axis[3], double angle);

}  // namespace prt
