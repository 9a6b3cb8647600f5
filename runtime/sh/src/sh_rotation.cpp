#include "prt/sh_rotation.h"

#include <cmath>
#include <stdexcept>

#include "prt/sh.h"

namespace prt {
namespace {

// Index of an axis for band-1 order m = -1, 0, 1: y, z, x.
constexpr int kBandOneAxis[3] = {1, 2, 0};

void check_rotation(const Matrix3& r) {
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double dot = 0.0;
      for (int k = 0; k < 3; ++k) dot += r.m[3 * a + k] * r.m[3 * b + k];
      if (!std::isfinite(dot) || std::fabs(dot - (a == b ? 1.0 : 0.0)) > 1e-6)
        throw std::invalid_argument("sh_rotation: matrix is not orthogonal (R R^T != I to 1e-6)");
    }
  const double* m = r.m;
  const double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                     m[2] * (m[3] * m[7] - m[4] * m[6]);
  if (det < 0.0) throw std::invalid_argument("sh_rotation: matrix is a reflection (det < 0)");
}

// The recurrence of Ivanic & Ruedenberg, in the basis without the Condon-Shortley
// phase. band_one is indexed [i + 1][j + 1], previous is band l-1's block.
class BandRecurrence {
 public:
  BandRecurrence(const double (&band_one)[3][3], const double* previous, int band)
      : r1_(band_one), previous_(previous), l_(band) {}

  double element(int m, int n) const {
    const int l = l_;
    const int abs_m = m < 0 ? -m : m;
    const double d = m == 0 ? 1.0 : 0.0;
    const double denominator = (n == l || n == -l) ? double(2 * l) * (2 * l - 1) : double(l + n) * (l - n);
    const double u = std::sqrt(double(l + m) * (l - m) / denominator);
    const double v = 0.5 * std::sqrt((1.0 + d) * (l + abs_m - 1) * (l + abs_m) / denominator) * (1.0 - 2.0 * d);
    const double w = -0.5 * std::sqrt(double(l - abs_m - 1) * (l - abs_m) / denominator) * (1.0 - d);
    double value = 0.0;
    if (u != 0.0) value += u * p(0, m, n);
    if (v != 0.0) value += v * big_v(m, n);
    if (w != 0.0) value += w * big_w(m, n);
    return value;
  }

 private:
  double r1(int i, int j) const { return r1_[i + 1][j + 1]; }
  double prev(int a, int b) const {
    const int size = 2 * l_ - 1;
    return previous_[(a + l_ - 1) * size + (b + l_ - 1)];
  }
  double p(int i, int a, int b) const {
    if (b == l_) return r1(i, 1) * prev(a, l_ - 1) - r1(i, -1) * prev(a, -l_ + 1);
    if (b == -l_) return r1(i, 1) * prev(a, -l_ + 1) + r1(i, -1) * prev(a, l_ - 1);
    return r1(i, 0) * prev(a, b);
  }
  double big_v(int m, int n) const {
    if (m == 0) return p(1, 1, n) + p(-1, -1, n);
    if (m > 0) {
      const double d = m == 1 ? 1.0 : 0.0;
      return p(1, m - 1, n) * std::sqrt(1.0 + d) - (d != 0.0 ? 0.0 : p(-1, -m + 1, n));
    }
    const double d = m == -1 ? 1.0 : 0.0;
    return (d != 0.0 ? 0.0 : p(1, m + 1, n)) + p(-1, -m - 1, n) * std::sqrt(1.0 + d);
  }
  double big_w(int m, int n) const {
    if (m > 0) return p(1, m + 1, n) + p(-1, -m - 1, n);
    return p(1, m - 1, n) - p(-1, -m + 1, n);
  }

  const double (&r1_)[3][3];
  const double* previous_;
  int l_;
};

template <class Real>
void apply_blocks(const ShRotation& rotation, const Real* in, int channels, Real* out) {
  for (int l = 0; l < rotation.order; ++l) {
    const int size = 2 * l + 1;
    const double* block = rotation.band(l);
    const std::size_t first = std::size_t(l) * l;  // sh_index(l, -l)
    for (int row = 0; row < size; ++row)
      for (int ch = 0; ch < channels; ++ch) {
        double sum = 0.0;
        for (int col = 0; col < size; ++col)
          sum += block[row * size + col] * double(in[(first + col) * channels + ch]);
        out[(first + row) * channels + ch] = Real(sum);
      }
  }
}

}  // namespace

ShRotation sh_rotation(const Matrix3& rotation, int order) {
  check_sh_order(order, "sh_rotation");
  check_rotation(rotation);
  ShRotation result;
  result.order = order;
  result.offsets.resize(order);
  std::size_t total = 0;
  for (int l = 0; l < order; ++l) {
    result.offsets[l] = total;
    total += std::size_t(2 * l + 1) * (2 * l + 1);
  }
  result.blocks.assign(total, 0.0);
  result.blocks[0] = 1.0;
  if (order == 1) return result;

  double band_one[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) band_one[i][j] = rotation.m[3 * kBandOneAxis[i] + kBandOneAxis[j]];

  // Recur in the phase-free basis, then flip signs band by band.
  std::vector<double> phase_free(total, 0.0);
  phase_free[0] = 1.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) phase_free[result.offsets[1] + 3 * i + j] = band_one[i][j];
  for (int l = 2; l < order; ++l) {
    const BandRecurrence recurrence(band_one, phase_free.data() + result.offsets[l - 1], l);
    double* block = phase_free.data() + result.offsets[l];
    const int size = 2 * l + 1;
    for (int m = -l; m <= l; ++m)
      for (int n = -l; n <= l; ++n) block[(m + l) * size + (n + l)] = recurrence.element(m, n);
  }
  for (int l = 0; l < order; ++l) {
    const int size = 2 * l + 1;
    for (int m = -l; m <= l; ++m)
      for (int n = -l; n <= l; ++n) {
        const std::size_t at = result.offsets[l] + std::size_t(m + l) * size + (n + l);
        result.blocks[at] = ((m + n) % 2 == 0) ? phase_free[at] : -phase_free[at];
      }
  }
  return result;
}

void ShRotation::apply(const double* in, int channels, double* out) const {
  apply_blocks(*this, in, channels, out);
}

void ShRotation::apply(const float* in, int channels, float* out) const {
  apply_blocks(*this, in, channels, out);
}

std::vector<double> ShRotation::dense() const {
  const std::size_t n = std::size_t(order) * order;
  std::vector<double> matrix(n * n, 0.0);
  for (int l = 0; l < order; ++l) {
    const int size = 2 * l + 1;
    const std::size_t first = std::size_t(l) * l;
    for (int row = 0; row < size; ++row)
      for (int col = 0; col < size; ++col)
        matrix[(first + row) * n + first + col] = band(l)[row * size + col];
  }
  return matrix;
}

Matrix3 rotation_about_axis(const double axis[3], double angle) {
  const double norm = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(norm > 0.0) || !std::isfinite(norm))
    throw std::invalid_argument("rotation_about_axis: axis must be a finite non-zero vector");
  const double x = axis[0] / norm, y = axis[1] / norm, z = axis[2] / norm;
  const double c = std::cos(angle), s = std::sin(angle), t = 1.0 - c;
  // Rodrigues: R = c I + s [k]x + t k k^T.
  return Matrix3{{c + t * x * x, t * x * y - s * z, t * x * z + s * y,
                  t * x * y + s * z, c + t * y * y, t * y * z - s * x,
                  t * x * z - s * y, t * y * z + s * x, c + t * z * z}};
}

}  // namespace prt
