// Quadrature rules that integrate SH products exactly.
//
// A product of SH of bands l1 + l2 + ... <= D is a polynomial of total degree D in
// (x, y, z) restricted to the sphere. Writing it in (z = cos t, p), it is a polynomial
// of degree <= D in z (times sin^|m| t, which pairs up into polynomials once the
// azimuthal integral has selected matching |m|) and a trigonometric polynomial of
// degree <= D in p. Gauss-Legendre with n nodes is exact in z up to degree 2n - 1, and
// the uniform rule with n points is exact for trigonometric degree < n, so
//     n_z = ceil((D + 1) / 2),  n_phi = D + 1
// integrates every such product exactly (up to rounding).
#pragma once

#include <vector>

namespace prt {

struct GaussLegendreRule {
  std::vector<double> nodes;    // ascending, in (-1, 1)
  std::vector<double> weights;  // sum to 2
};

// Nodes by Newton iteration on P_n from Tricomi's initial guesses, to full double
// precision.
GaussLegendreRule gauss_legendre(int count);

// Product rule on the unit sphere (Gauss-Legendre in z = cos t times uniform p) exact
// for polynomials of total degree <= degree.
struct SphereQuadrature {
  int degree = 0;
  int polar_count = 0;      // n_z
  int azimuth_count = 0;    // n_phi
  std::vector<double> directions;  // point count x 3, z-major: point = iz * n_phi + ip
  std::vector<double> weights;     // sum to 4 pi
  GaussLegendreRule polar;         // the z rule
  std::size_t size() const { return weights.size(); }
};

SphereQuadrature sphere_quadrature(int degree);

}  // namespace prt
