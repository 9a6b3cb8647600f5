// AVX-512F (compiled with -mavx512f): two 16-wide output vectors x 8 texels per step (a
// third vector, when the row has an odd count, one x 8). Per k the step loads 2 vectors of
// the matrix and broadcasts 8 weights for 16 FMAs: 10 loads for 16 FMAs keeps the two load
// ports behind the two FMA ports. (One vector x 8 texels loaded 9 for 8 FMAs, broadcasting
// every weight again for each 16 outputs: load-bound, at 24-35% of the roofline.) Sixteen
// accumulators, a multiple of the FMA latency (4) x ports (2).
#include <immintrin.h>

#include <algorithm>
#include <chrono>

#include "lh_kernels.h"

namespace prt::lh_kernels {

namespace {

// 8 texels from t, one output vector at o.
void avx512_one_vector(const float* h, int K, const float* B, std::size_t stride, std::size_t t, std::size_t o,
                       float* out) {
  __m512 acc[8];
  for (int r = 0; r < 8; ++r) acc[r] = _mm512_setzero_ps();
  const float* h0 = h + t * K;
  for (int k = 0; k < K; ++k) {
    const __m512 b = _mm512_loadu_ps(B + std::size_t(k) * stride + o);
    for (int r = 0; r < 8; ++r) acc[r] = _mm512_fmadd_ps(_mm512_set1_ps(h0[r * K + k]), b, acc[r]);
  }
  for (int r = 0; r < 8; ++r) _mm512_storeu_ps(out + (t + r) * stride + o, acc[r]);
}

}  // namespace

void avx512(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out) {
  std::size_t t = begin;
  for (; t + 8 <= end; t += 8) {
    std::size_t o = 0;
    for (; o + 32 <= stride; o += 32) {
      __m512 acc0[8], acc1[8];
      for (int r = 0; r < 8; ++r) acc0[r] = acc1[r] = _mm512_setzero_ps();
      const float* h0 = h + t * K;
      for (int k = 0; k < K; ++k) {
        const __m512 b0 = _mm512_loadu_ps(B + std::size_t(k) * stride + o);
        const __m512 b1 = _mm512_loadu_ps(B + std::size_t(k) * stride + o + 16);
        for (int r = 0; r < 8; ++r) {
          const __m512 w = _mm512_set1_ps(h0[r * K + k]);
          acc0[r] = _mm512_fmadd_ps(w, b0, acc0[r]);
          acc1[r] = _mm512_fmadd_ps(w, b1, acc1[r]);
        }
      }
      for (int r = 0; r < 8; ++r) {
        _mm512_storeu_ps(out + (t + r) * stride + o, acc0[r]);
        _mm512_storeu_ps(out + (t + r) * stride + o + 16, acc1[r]);
      }
    }
    if (o < stride) avx512_one_vector(h, K, B, stride, t, o, out);  // rows are whole vectors (a multiple of 16)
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
  // 20 bursts of about 0.5 ms, the fastest kept: a burst the OS interrupts (a busy, shared
  // machine) does not lower the peak, as one long probe's average would
  const long iterations = 100'000;
  double best = 1e30;
  for (int burst = 0; burst < 20; ++burst) {
    const auto start = std::chrono::steady_clock::now();
    for (long n = 0; n < iterations; ++n)
      for (int i = 0; i < 12; ++i) {
        a[i] = _mm512_fmadd_ps(a[i], m, c);
      }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    best = std::min(best, seconds);
  }
  __m512 total = a[0];
  for (int i = 1; i < 12; ++i) total = _mm512_add_ps(total, a[i]);
  volatile float keep = _mm512_reduce_add_ps(total);
  (void)keep;
  return double(iterations) * 12 * 16 * 2 / best / 1e9;
}

}  // namespace prt::lh_kernels
