#include "prt/sh.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace prt {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Coefficients of the fully normalised associated-Legendre recurrence
// (K_lm P_l^m with the Condon-Shortley phase, divided by sin^m t):
//   N(m, m)   = -sqrt((2m + 1) / (2m)) N(m-1, m-1),   N(0, 0) = 1 / sqrt(4 pi)
//   N(m+1, m) = sqrt(2m + 3) z N(m, m)
//   N(l, m)   = a_lm (z N(l-1, m) - b_lm N(l-2, m)),
//   a_lm = sqrt((4l^2 - 1) / (l^2 - m^2)),  b_lm = sqrt(((l-1)^2 - m^2) / (4 (l-1)^2 - 1)).
// Computed once in double; the float path rounds them.
struct LegendreTable {
  double diagonal[kMaxShOrder];                 // N(m, m)
  double first[kMaxShOrder];                    // sqrt(2m + 3)
  double a[kMaxShOrder][kMaxShOrder];           // a[l][m]
  double b[kMaxShOrder][kMaxShOrder];           // b[l][m]

  LegendreTable() {
    diagonal[0] = 1.0 / std::sqrt(4.0 * kPi);
    for (int m = 1; m < kMaxShOrder; ++m)
      diagonal[m] = -std::sqrt((2.0 * m + 1.0) / (2.0 * m)) * diagonal[m - 1];
    for (int m = 0; m < kMaxShOrder; ++m) first[m] = std::sqrt(2.0 * m + 3.0);
    for (int l = 0; l < kMaxShOrder; ++l) {
      for (int m = 0; m < kMaxShOrder; ++m) {
        a[l][m] = b[l][m] = 0.0;
        if (m + 2 <= l) {
          const double l2 = double(l) * l, m2 = double(m) * m, lm1 = double(l - 1) * (l - 1);
          a[l][m] = std::sqrt((4.0 * l2 - 1.0) / (l2 - m2));
          b[l][m] = std::sqrt((lm1 - m2) / (4.0 * lm1 - 1.0));
        }
      }
    }
  }
};

const LegendreTable& legendre_table() {
  static const LegendreTable table;
  return table;
}

template <class Real>
struct RealTable {
  Real diagonal[kMaxShOrder], first[kMaxShOrder];
  Real a[kMaxShOrder][kMaxShOrder], b[kMaxShOrder][kMaxShOrder];
  explicit RealTable(const LegendreTable& t) {
    for (int m = 0; m < kMaxShOrder; ++m) {
      diagonal[m] = Real(t.diagonal[m]);
      first[m] = Real(t.first[m]);
      for (int l = 0; l < kMaxShOrder; ++l) {
        a[l][m] = Real(t.a[l][m]);
        b[l][m] = Real(t.b[l][m]);
      }
    }
  }
};

template <class Real>
const RealTable<Real>& real_table() {
  static const RealTable<Real> table(legendre_table());
  return table;
}

// Walks band l = m .. order-1 at fixed m with the three-term recurrence, calling
// emit(l, N(l, m)) for each band.
template <class Real, class Emit>
void walk_bands(const RealTable<Real>& t, int order, int m, Real z, Emit&& emit) {
  Real previous = Real(0);
  Real current = t.diagonal[m];
  for (int l = m; l < order; ++l) {
    if (l == m + 1) {
      previous = current;
      current = t.first[m] * z * current;
    } else if (l >= m + 2) {
      const Real next = t.a[l][m] * (z * current - t.b[l][m] * previous);
      previous = current;
      current = next;
    }
    emit(l, current);
  }
}

}  // namespace

void check_sh_order(int order, const char* what) {
  if (order < 1 || order > kMaxShOrder)
    throw std::invalid_argument(std::string(what) + ": SH order " + std::to_string(order) +
                                " outside 1.." + std::to_string(kMaxShOrder));
}


template <class Real>
void sh_evaluate(int order, Real x, Real y, Real z, Real* out) {
  const RealTable<Real>& t = real_table<Real>();
  const Real sqrt2 = Real(1.41421356237309504880);
  // cos_m + i sin_m = (x + i y)^m = sin^m(t) e^{i m p}
  Real cos_m = Real(1), sin_m = Real(0);
  walk_bands(t, order, 0, z, [&](int l, Real value) { out[sh_index(l, 0)] = value; });
  for (int m = 1; m < order; ++m) {
    const Real next_cos = x * cos_m - y * sin_m;
    sin_m = x * sin_m + y * cos_m;
    cos_m = next_cos;
    walk_bands(t, order, m, z, [&](int l, Real value) {
      out[sh_index(l, m)] = sqrt2 * value * cos_m;
      out[sh_index(l, -m)] = sqrt2 * value * sin_m;
    });
  }
}

template <class Real>
void sh_evaluate_batch(int order, const Real* directions, std::size_t count, Real* out) {
  check_sh_order(order, "sh_evaluate_batch");
  const std::size_t stride = std::size_t(order) * order;
  for (std::size_t i = 0; i < count; ++i)
    sh_evaluate<Real>(order, directions[3 * i], directions[3 * i + 1], directions[3 * i + 2],
                      out + i * stride);
}

void sh_polar_factors(int order, double z, double s, double* out) {
  double sin_power = 1.0;  // s^m
  for (int m = 0; m < order; ++m) {
    walk_bands(real_table<double>(), order, m, z,
               [&](int l, double value) { out[sh_polar_index(l, m)] = value * sin_power; });
    sin_power *= s;
  }
}

double sh_azimuthal_factor(int m, double phi) {
  if (m == 0) return 1.0;
  const double sqrt2 = 1.41421356237309504880;
  return m > 0 ? sqrt2 * std::cos(m * phi) : sqrt2 * std::sin(-m * phi);
}

namespace {

// Compile-time copy of the recurrence coefficients for the fixed-order evaluators.
constexpr double constexpr_sqrt(double x) {
  if (x <= 0.0) return 0.0;
  double r = x > 1.0 ? x : 1.0;
  for (int i = 0; i < 64; ++i) r = 0.5 * (r + x / r);
  return r;
}

struct ConstantTable {
  double diagonal[kMaxShOrder], first[kMaxShOrder], a[kMaxShOrder][kMaxShOrder], b[kMaxShOrder][kMaxShOrder];
};

constexpr ConstantTable make_constant_table() {
  ConstantTable t{};
  t.diagonal[0] = 0.28209479177387814347;  // 1 / sqrt(4 pi)
  for (int m = 1; m < kMaxShOrder; ++m)
    t.diagonal[m] = -constexpr_sqrt((2.0 * m + 1.0) / (2.0 * m)) * t.diagonal[m - 1];
  for (int m = 0; m < kMaxShOrder; ++m) t.first[m] = constexpr_sqrt(2.0 * m + 3.0);
  for (int l = 0; l < kMaxShOrder; ++l)
    for (int m = 0; m + 2 <= l; ++m) {
      const double l2 = double(l) * l, m2 = double(m) * m, lm1 = double(l - 1) * (l - 1);
      t.a[l][m] = constexpr_sqrt((4.0 * l2 - 1.0) / (l2 - m2));
      t.b[l][m] = constexpr_sqrt((lm1 - m2) / (4.0 * lm1 - 1.0));
    }
  return t;
}

constexpr ConstantTable kConstants = make_constant_table();

template <int Order, class Real>
void sh_evaluate_fixed(Real x, Real y, Real z, Real* out) {
  const Real sqrt2 = Real(1.41421356237309504880);
  Real cos_m = Real(1), sin_m = Real(0);
#pragma GCC unroll 16
  for (int m = 0; m < Order; ++m) {
    if (m > 0) {
      const Real next_cos = x * cos_m - y * sin_m;
      sin_m = x * sin_m + y * cos_m;
      cos_m = next_cos;
    }
    Real previous = Real(0), current = Real(kConstants.diagonal[m]);
#pragma GCC unroll 16
    for (int l = m; l < Order; ++l) {
      if (l == m + 1) {
        previous = current;
        current = Real(kConstants.first[m]) * z * current;
      } else if (l >= m + 2) {
        const Real next = Real(kConstants.a[l][m]) * (z * current - Real(kConstants.b[l][m]) * previous);
        previous = current;
        current = next;
      }
      if (m == 0) {
        out[sh_index(l, 0)] = current;
      } else {
        out[sh_index(l, m)] = sqrt2 * current * cos_m;
        out[sh_index(l, -m)] = sqrt2 * current * sin_m;
      }
    }
  }
}

template <class Real, int... Orders>
ShEvaluator<Real> pick_evaluator(int order, std::integer_sequence<int, Orders...>) {
  static constexpr ShEvaluator<Real> table[] = {&sh_evaluate_fixed<Orders + 1, Real>...};
  return table[order - 1];
}

}  // namespace

template <class Real>
ShEvaluator<Real> sh_evaluator(int order) {
  check_sh_order(order, "sh_evaluator");
  return pick_evaluator<Real>(order, std::make_integer_sequence<int, kMaxShOrder>{});
}

template ShEvaluator<float> sh_evaluator<float>(int);
template ShEvaluator<double> sh_evaluator<double>(int);
template void sh_evaluate<float>(int, float, float, float, float*);
template void sh_evaluate<double>(int, double, double, double, double*);
template void sh_evaluate_batch<float>(int, const float*, std::size_t, float*);
template void sh_evaluate_batch<double>(int, const double*, std::size_t, double*);

}  // namespace prt
