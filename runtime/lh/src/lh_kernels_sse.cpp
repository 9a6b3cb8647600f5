// SSE (baseline x86-64): 4-wide multiply + add, 2 output vectors x 4 texels per step.
#include <immintrin.h>

#include <algorithm>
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

// The SSE kernel's own mix: a multiply whose inputs do not depend on the accumulator, then
// an add into it (acc += w b), one multiply per add, everything in registers (SSE has 16:
// 8 accumulators, 6 distinct factors, 2 multipliers). Eight add chains of latency 4 keep two
// ports busy. The empty asm makes the multipliers opaque each iteration, so the compiler
// neither hoists the multiplies out of the loop nor merges equal products. (An earlier probe
// chained each add on its multiply: latency-bound at the ports' edge, it measured less than
// the kernel reached, which then showed 101-104% of "peak".)
double fma_peak_sse() {
  __m128 acc[8], x[6];
  for (int i = 0; i < 8; ++i) acc[i] = _mm_setzero_ps();
  for (int i = 0; i < 6; ++i) x[i] = _mm_set1_ps(1.0f + float(i + 1) / 64.0f);  // distinct, exact, not 1
  volatile float multiplier = 0.9999999f;  // unknown to the compiler
  __m128 m0 = _mm_set1_ps(multiplier), m1 = _mm_set1_ps(multiplier * 0.5f);
  // 20 bursts of about 0.5 ms, the fastest kept: a burst the OS interrupts (a busy, shared
  // machine) does not lower the peak, as one long probe's average would
  const long iterations = 200'000;
  double best = 1e30;
  for (int burst = 0; burst < 20; ++burst) {
    const auto start = std::chrono::steady_clock::now();
    for (long n = 0; n < iterations; ++n) {
      asm volatile("" : "+x"(m0), "+x"(m1));
      acc[0] = _mm_add_ps(acc[0], _mm_mul_ps(x[0], m0));
      acc[1] = _mm_add_ps(acc[1], _mm_mul_ps(x[1], m0));
      acc[2] = _mm_add_ps(acc[2], _mm_mul_ps(x[2], m0));
      acc[3] = _mm_add_ps(acc[3], _mm_mul_ps(x[3], m0));
      acc[4] = _mm_add_ps(acc[4], _mm_mul_ps(x[4], m0));
      acc[5] = _mm_add_ps(acc[5], _mm_mul_ps(x[5], m0));
      acc[6] = _mm_add_ps(acc[6], _mm_mul_ps(x[0], m1));
      acc[7] = _mm_add_ps(acc[7], _mm_mul_ps(x[1], m1));
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    best = std::min(best, seconds);
  }
  float sink[4];
  __m128 total = acc[0];
  for (int i = 1; i < 8; ++i) total = _mm_add_ps(total, acc[i]);
  _mm_storeu_ps(sink, total);
  volatile float keep = sink[0];
  (void)keep;
  return double(iterations) * 8 * 4 * 2 / best / 1e9;
}

}  // namespace prt::lh_kernels
