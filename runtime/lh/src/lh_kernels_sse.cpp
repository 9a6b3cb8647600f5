// SSE (baseline x86-64): 4-wide multiply + add, 2 output vectors x 4 texels per step.
#include <immintrin.h>

#include <chrono>

#include "lh_kernels.h"

namespace prt::lh_kernels {

void scalar(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out) {
  for (std::size_t t = begin; t < end; ++t) {
    float* row = out + t * stride;
    for (std::size_t o = 0; o < stride; ++o) row[o] = 0.0f;
    for (int k = 0; k < K; ++k) {
      const float weight = h[t * K + k];
      const float* b = B + std::size_t(k) * stride;
      for (std::size_t o = 0; o < stride; ++o) row[o] += weight * b[o];
    }
  }
}

void sse(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out) {
  std::size_t t = begin;
  for (; t + 4 <= end; t += 4)
    for (std::size_t o = 0; o < stride; o += 8) {
      __m128 acc[4][2];
      for (int r = 0; r < 4; ++r) acc[r][0] = acc[r][1] = _mm_setzero_ps();
      for (int k = 0; k < K; ++k) {
        const __m128 b0 = _mm_loadu_ps(B + std::size_t(k) * stride + o);
        const __m128 b1 = _mm_loadu_ps(B + std::size_t(k) * stride + o + 4);
        for (int r = 0; r < 4; ++r) {
          const __m128 w = _mm_set1_ps(h[(t + r) * K + k]);
          acc[r][0] = _mm_add_ps(acc[r][0], _mm_mul_ps(w, b0));
          acc[r][1] = _mm_add_ps(acc[r][1], _mm_mul_ps(w, b1));
        }
      }
      for (int r = 0; r < 4; ++r) {
        _mm_storeu_ps(out + (t + r) * stride + o, acc[r][0]);
        _mm_storeu_ps(out + (t + r) * stride + o + 4, acc[r][1]);
      }
    }
  scalar(h, K, B, stride, t, end, out);
}

double fma_peak_sse() {
  __m128 a[8];
  for (int i = 0; i < 8; ++i) a[i] = _mm_set1_ps(1.0f + 1e-7f * i);
  volatile float multiplier = 0.9999999f, addend = 1e-7f;  // unknown to the compiler
  const __m128 m = _mm_set1_ps(multiplier), c = _mm_set1_ps(addend);
  const long iterations = 20'000'000;
  const auto start = std::chrono::steady_clock::now();
  for (long n = 0; n < iterations; ++n)
    for (int i = 0; i < 8; ++i) {
      a[i] = _mm_add_ps(_mm_mul_ps(a[i], m), c);
    }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  float sink[4];
  __m128 total = a[0];
  for (int i = 1; i < 8; ++i) total = _mm_add_ps(total, a[i]);
  _mm_storeu_ps(sink, total);
  volatile float keep = sink[0];
  (void)keep;
  return double(iterations) * 8 * 4 * 2 / seconds / 1e9;
}

}  // namespace prt::lh_kernels
