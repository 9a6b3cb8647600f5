// AVX-512F (compiled with -mavx512f): one 16-wide output vector x 8 texels per step.
#include <immintrin.h>

#include <chrono>

#include "lh_kernels.h"

namespace prt::lh_kernels {

void avx512(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out) {
  std::size_t t = begin;
  for (; t + 8 <= end; t += 8)
    for (std::size_t o = 0; o < stride; o += 16) {
      __m512 acc[8];
      for (int r = 0; r < 8; ++r) acc[r] = _mm512_setzero_ps();
      const float* h0 = h + t * K;
      for (int k = 0; k < K; ++k) {
        const __m512 b = _mm512_loadu_ps(B + std::size_t(k) * stride + o);
        for (int r = 0; r < 8; ++r) acc[r] = _mm512_fmadd_ps(_mm512_set1_ps(h0[r * K + k]), b, acc[r]);
      }
      for (int r = 0; r < 8; ++r) _mm512_storeu_ps(out + (t + r) * stride + o, acc[r]);
    }
  for (; t < end; ++t)
    for (std::size_t o = 0; o < stride; o += 16) {
      __m512 acc = _mm512_setzero_ps();
      for (int k = 0; k < K; ++k)
        acc = _mm512_fmadd_ps(_mm512_set1_ps(h[t * K + k]), _mm512_loadu_ps(B + std::size_t(k) * stride + o), acc);
      _mm512_storeu_ps(out + t * stride + o, acc);
    }
}

double fma_peak_avx512() {
  __m512 a[12];
  for (int i = 0; i < 12; ++i) a[i] = _mm512_set1_ps(1.0f + 1e-7f * i);
  volatile float multiplier = 0.9999999f, addend = 1e-7f;  // unknown to the compiler
  const __m512 m = _mm512_set1_ps(multiplier), c = _mm512_set1_ps(addend);
  const long iterations = 2'000'000;  // about 10 ms: short probes, many of them (the bench takes the best)
  const auto start = std::chrono::steady_clock::now();
  for (long n = 0; n < iterations; ++n)
    for (int i = 0; i < 12; ++i) {
      a[i] = _mm512_fmadd_ps(a[i], m, c);
    }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  __m512 total = a[0];
  for (int i = 1; i < 12; ++i) total = _mm512_add_ps(total, a[i]);
  volatile float keep = _mm512_reduce_add_ps(total);
  (void)keep;
  return double(iterations) * 12 * 16 * 2 / seconds / 1e9;
}

}  // namespace prt::lh_kernels
