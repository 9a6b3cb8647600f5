#include "prt/quadrature.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace prt {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

GaussLegendreRule gauss_legendre(int count) {
  if (count < 1) throw std::invalid_argument("gauss_legendre: node count must be >= 1");
  GaussLegendreRule rule;
  rule.nodes.assign(count, 0.0);
  rule.weights.assign(count, 0.0);
  const int n = count;
  // Roots are symmetric: solve for the upper half and mirror.
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double derivative = 1.0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      // P_n(x) by the Bonnet recurrence, P_n'(x) = n (x P_n - P_{n-1}) / (x^2 - 1).
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double pn = n == 1 ? x : p1;
      const double pn_1 = n == 1 ? 1.0 : p0;
      derivative = n * (x * pn - pn_1) / (x * x - 1.0);
      const double step = pn / derivative;
      x -= step;
      if (std::fabs(step) < 1e-16) break;
    }
    const double weight = 2.0 / ((1.0 - x * x) * derivative * derivative);
    rule.nodes[n - 1 - i] = x;
    rule.nodes[i] = -x;
    rule.weights[n - 1 - i] = weight;
    rule.weights[i] = weight;
  }
  if (n % 2 == 1) rule.nodes[n / 2] = 0.0;
  return rule;
}

SphereQuadrature sphere_quadrature(int degree) {
  if (degree < 0) throw std::invalid_argument("sphere_quadrature: degree must be >= 0");
  SphereQuadrature q;
  q.degree = degree;
  q.polar_count = (degree + 2) / 2;  // ceil((degree + 1) / 2)
  q.azimuth_count = degree + 1;
  q.polar = gauss_legendre(q.polar_count);
  const std::size_t points = std::size_t(q.polar_count) * q.azimuth_count;
  q.directions.resize(points * 3);
  q.weights.resize(points);
  const double azimuth_weight = 2.0 * kPi / q.azimuth_count;
  for (int iz = 0; iz < q.polar_count; ++iz) {
    const double z = q.polar.nodes[iz];
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    for (int ip = 0; ip < q.azimuth_count; ++ip) {
      const double phi = 2.0 * kPi * (ip + 0.5) / q.azimuth_count;
      const std::size_t point = std::size_t(iz) * q.azimuth_count + ip;
      q.directions[3 * point + 0] = s * std::cos(phi);
      q.directions[3 * point + 1] = s * std::sin(phi);
      q.directions[3 * point + 2] = z;
      q.weights[point] = q.polar.weights[iz] * azimuth_weight;
    }
  }
  return q;
}

}  // namespace prt
