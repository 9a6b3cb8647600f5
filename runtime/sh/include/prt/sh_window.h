// Windowing against ringing, and the minimum of an SH function on the sphere.
//
// Truncating a function with sharp features (a sun) to N bands rings: the
// reconstruction goes negative away from the peak. A window scales band l by w_l
// (a convolution with a zonal kernel, so it commutes with rotation). With
// x = pi l / width (width defaults to the order, so band `order` would be the first
// to vanish) and w_l = 0 for l >= width:
//     hann      w_l = (1 + cos x) / 2
//     lanczos   w_l = sin x / x                 (1 at l = 0)
//     sinc4     w_l = (sin x / x)^4
// (Sloan, "Stupid Spherical Harmonics Tricks", 2008, discusses Hann and Lanczos.)
//
// The non-negative window searches the Hann family for the widest window (least
// blur) whose reconstruction is >= 0 everywhere, optionally after a zonal kernel
// (the clamped cosine for irradiance): a geometric scan down from 64 x order to the
// width 1 (DC only, non-negative whenever the mean is) finds the first feasible
// width, then bisection between it and the last infeasible one narrows the bracket,
// keeping the feasible end.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

namespace prt {

// The fixed windows, and `nonnegative`: the widest Hann window that keeps a given function
// >= 0 (nonnegative_window below), which depends on the function, so sh_window_weights
// refuses it. The sky's sun window (sky.h) is one of these.
enum class ShWindowKind { none, hann, lanczos, sinc4, nonnegative };

const char* sh_window_name(ShWindowKind kind);  // "none", "hann", ...
std::optional<ShWindowKind> parse_sh_window(std::string_view name);
inline constexpr const char* kShWindowNames = "none, hann, lanczos, sinc4, nonnegative";

// w_0 .. w_{order-1}. width <= 0 means width = order. Throws std::invalid_argument for
// `nonnegative` (use nonnegative_window).
std::vector<double> sh_window_weights(ShWindowKind kind, int order, double width = 0.0);

// out (order^2 x channels) = w_l in; in and out may alias.
void apply_band_weights(const double* weights, int order, const double* in, int channels, double* out);

struct ShMinimum {
  double value = 0.0;
  double direction[3] = {0.0, 0.0, 1.0};
};

// Global minimum of Σ_i coefficients[i] y_i over the unit sphere: a Fibonacci grid of
// max(2000, 200 order^2) points, then Newton refinement (finite differences in the
// tangent plane, step shrinking with convergence) from the 12 best grid points.
ShMinimum sh_minimum(const double* coefficients, int order);

struct NonNegativeWindow {
  double width = 0.0;            // +infinity when no window is needed
  std::vector<double> weights;   // w_l to apply to the coefficients
  double minimum = 0.0;          // minimum of the windowed (and kernel-scaled) function
};

// kernel: zonal band factors k_0 .. k_{order-1} applied before the non-negativity
// test (nullptr for none). Throws std::invalid_argument when even DC is negative.
NonNegativeWindow nonnegative_window(const double* coefficients, int order, const double* kernel = nullptr);

}  // namespace prt
