#include "prt/sh_window.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "prt/sh.h"

namespace prt {
namespace {

constexpr double kPi = 3.14159265358979323846;

double evaluate(const double* coefficients, int order, const double d[3], std::vector<double>& basis) {
  sh_evaluate<double>(order, d[0], d[1], d[2], basis.data());
  double sum = 0.0;
  for (int i = 0; i < order * order; ++i) sum += coefficients[i] * basis[i];
  return sum;
}

void normalize(double d[3]) {
  const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  d[0] /= n;
  d[1] /= n;
  d[2] /= n;
}

// Orthonormal tangents of a unit vector (Duff et al. 2017 branchless basis).
void tangent_frame(const double n[3], double t1[3], double t2[3]) {
  const double sign = std::copysign(1.0, n[2]);
  const double a = -1.0 / (sign + n[2]);
  const double b = n[0] * n[1] * a;
  t1[0] = 1.0 + sign * n[0] * n[0] * a;
  t1[1] = sign * b;
  t1[2] = -sign * n[0];
  t2[0] = b;
  t2[1] = sign + n[1] * n[1] * a;
  t2[2] = -n[1];
}

// Newton descent on f(normalize(d + u t1 + v t2)) with central differences.
ShMinimum refine(const double* coefficients, int order, const double start[3], std::vector<double>& basis) {
  double d[3] = {start[0], start[1], start[2]};
  double best = evaluate(coefficients, order, d, basis);
  double h = 1e-3;
  for (int iteration = 0; iteration < 100; ++iteration) {
    double t1[3], t2[3];
    tangent_frame(d, t1, t2);
    auto at = [&](double u, double v) {
      double p[3] = {d[0] + u * t1[0] + v * t2[0], d[1] + u * t1[1] + v * t2[1], d[2] + u * t1[2] + v * t2[2]};
      normalize(p);
      return evaluate(coefficients, order, p, basis);
    };
    const double fpu = at(h, 0), fmu = at(-h, 0), fpv = at(0, h), fmv = at(0, -h);
    const double fpp = at(h, h), fpm = at(h, -h), fmp = at(-h, h), fmm = at(-h, -h);
    const double gu = (fpu - fmu) / (2 * h), gv = (fpv - fmv) / (2 * h);
    const double huu = (fpu - 2 * best + fmu) / (h * h), hvv = (fpv - 2 * best + fmv) / (h * h);
    const double huv = (fpp - fpm - fmp + fmm) / (4 * h * h);
    const double det = huu * hvv - huv * huv;
    double su, sv;
    if (huu > 0 && det > 0) {
      su = -(hvv * gu - huv * gv) / det;
      sv = -(huu * gv - huv * gu) / det;
    } else {
      const double g = std::hypot(gu, gv);
      if (g == 0.0) break;
      su = -gu / g * 0.1;
      sv = -gv / g * 0.1;
    }
    // Backtrack until the step decreases the function.
    bool improved = false;
    for (int halving = 0; halving < 40; ++halving) {
      const double value = at(su, sv);
      if (value < best) {
        double p[3] = {d[0] + su * t1[0] + sv * t2[0], d[1] + su * t1[1] + sv * t2[1], d[2] + su * t1[2] + sv * t2[2]};
        normalize(p);
        d[0] = p[0];
        d[1] = p[1];
        d[2] = p[2];
        best = value;
        improved = true;
        break;
      }
      su *= 0.5;
      sv *= 0.5;
    }
    const double step = std::hypot(su, sv);
    if (!improved || step < 1e-13) {
      if (h <= 1e-5) break;
      h = 1e-5;  // finish with a finer stencil: smaller truncation error in the gradient
      continue;
    }
    h = std::max(1e-5, std::min(1e-3, 10.0 * step));
  }
  ShMinimum result;
  result.value = best;
  std::copy(d, d + 3, result.direction);
  return result;
}

}  // namespace

const char* sh_window_name(ShWindowKind kind) {
  switch (kind) {
    case ShWindowKind::none: return "none";
    case ShWindowKind::hann: return "hann";
    case ShWindowKind::lanczos: return "lanczos";
    case ShWindowKind::sinc4: return "sinc4";
    case ShWindowKind::nonnegative: return "nonnegative";
  }
  return "unknown";
}

std::optional<ShWindowKind> parse_sh_window(std::string_view name) {
  for (ShWindowKind kind : {ShWindowKind::none, ShWindowKind::hann, ShWindowKind::lanczos, ShWindowKind::sinc4,
                            ShWindowKind::nonnegative})
    if (name == sh_window_name(kind)) return kind;
  return std::nullopt;
}

std::vector<double> sh_window_weights(ShWindowKind kind, int order, double width) {
  check_sh_order(order, "sh_window_weights");
  if (kind == ShWindowKind::nonnegative)
    throw std::invalid_argument("sh_window_weights: the nonnegative window depends on the function (nonnegative_window)");
  if (std::isnan(width)) throw std::invalid_argument("sh_window_weights: width is NaN");
  if (width <= 0.0) width = order;
  std::vector<double> weights(order, 1.0);
  if (kind == ShWindowKind::none) return weights;
  for (int l = 0; l < order; ++l) {
    if (l >= width) {
      weights[l] = 0.0;
      continue;
    }
    const double x = kPi * l / width;
    const double sinc = l == 0 ? 1.0 : std::sin(x) / x;
    switch (kind) {
      case ShWindowKind::hann: weights[l] = 0.5 * (1.0 + std::cos(x)); break;
      case ShWindowKind::lanczos: weights[l] = sinc; break;
      case ShWindowKind::sinc4: weights[l] = sinc * sinc * sinc * sinc; break;
      case ShWindowKind::none:
      case ShWindowKind::nonnegative: break;
    }
  }
  return weights;
}

void apply_band_weights(const double* weights, int order, const double* in, int channels, double* out) {
  check_sh_order(order, "apply_band_weights");
  for (int l = 0; l < order; ++l)
    for (int m = -l; m <= l; ++m)
      for (int ch = 0; ch < channels; ++ch) {
        const std::size_t at = std::size_t(sh_index(l, m)) * channels + ch;
        out[at] = weights[l] * in[at];
      }
}

ShMinimum sh_minimum(const double* coefficients, int order) {
  check_sh_order(order, "sh_minimum");
  std::vector<double> basis(order * order);
  const int grid = std::max(2000, 200 * order * order);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  // Keep the 12 best grid points as Newton starts.
  constexpr int kStarts = 12;
  std::vector<std::pair<double, int>> best;
  best.reserve(kStarts + 1);
  auto grid_point = [&](int i, double d[3]) {
    const double z = 1.0 - (2.0 * i + 1.0) / grid;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    d[0] = r * std::cos(golden * i);
    d[1] = r * std::sin(golden * i);
    d[2] = z;
  };
  for (int i = 0; i < grid; ++i) {
    double d[3];
    grid_point(i, d);
    const double value = evaluate(coefficients, order, d, basis);
    if (int(best.size()) < kStarts || value < best.back().first) {
      best.emplace_back(value, i);
      std::sort(best.begin(), best.end());
      if (int(best.size()) > kStarts) best.pop_back();
    }
  }
  ShMinimum result;
  result.value = std::numeric_limits<double>::infinity();
  for (const auto& candidate : best) {
    double d[3];
    grid_point(candidate.second, d);
    const ShMinimum refined = refine(coefficients, order, d, basis);
    if (refined.value < result.value) result = refined;
  }
  return result;
}

NonNegativeWindow nonnegative_window(const double* coefficients, int order, const double* kernel) {
  check_sh_order(order, "nonnegative_window");
  const int count = order * order;
  std::vector<double> scaled(count), windowed(count);
  for (int l = 0; l < order; ++l)
    for (int m = -l; m <= l; ++m)
      scaled[sh_index(l, m)] = coefficients[sh_index(l, m)] * (kernel ? kernel[l] : 1.0);
  if (!(scaled[0] >= 0.0))
    throw std::invalid_argument("nonnegative_window: the mean (DC) is negative or not finite; no window makes it non-negative");

  auto minimum_at = [&](double width, std::vector<double>& weights) {
    weights = sh_window_weights(ShWindowKind::hann, order, width);
    apply_band_weights(weights.data(), order, scaled.data(), 1, windowed.data());
    return sh_minimum(windowed.data(), order).value;
  };

  NonNegativeWindow result;
  const double unwindowed = sh_minimum(scaled.data(), order).value;
  if (unwindowed >= 0.0) {
    result.width = std::numeric_limits<double>::infinity();
    result.weights.assign(order, 1.0);
    result.minimum = unwindowed;
    return result;
  }
  std::vector<double> weights;
  double infeasible = 64.0 * order, feasible = 0.0, feasible_minimum = 0.0;
  const double factor = std::pow(2.0, -0.125);
  for (double width = infeasible * factor;; width *= factor) {
    if (width <= 1.0) width = 1.0;  // Hann at width 1 keeps only DC: feasible
    const double value = minimum_at(width, weights);
    if (value >= 0.0) {
      feasible = width;
      feasible_minimum = value;
      break;
    }
    infeasible = width;
    if (width == 1.0) {
      feasible = 1.0;  // rounding: DC alone is non-negative by the check above
      feasible_minimum = value;
      break;
    }
  }
  for (int iteration = 0; iteration < 40 && infeasible / feasible > 1.0 + 1e-9; ++iteration) {
    const double middle = std::sqrt(infeasible * feasible);
    const double value = minimum_at(middle, weights);
    if (value >= 0.0) {
      feasible = middle;
      feasible_minimum = value;
    } else {
      infeasible = middle;
    }
  }
  result.width = feasible;
  result.weights = sh_window_weights(ShWindowKind::hann, order, feasible);
  result.minimum = feasible_minimum;
  return result;
}

}  // namespace prt
