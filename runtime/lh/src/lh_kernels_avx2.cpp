// AVX2 + FMA (compiled with -mavx2 -mfma): 2 output vectors of 8 x 4 texels per step,
// eight independent FMA chains to cover the FMA latency.
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cstdint>

#include "lh_kernels.h"

namespace prt::lh_kernels {

namespace {

// The kernel, storing each finished 8-output vector through store(t, o, value).
template <class Store>
void avx2_kernel(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end,
                 Store store) {
  std::size_t t = begin;
  for (; t + 4 <= end; t += 4)
    for (std::size_t o = 0; o < stride; o += 16) {
      __m256 a00 = _mm256_setzero_ps(), a01 = _mm256_setzero_ps(), a10 = _mm256_setzero_ps(),
             a11 = _mm256_setzero_ps(), a20 = _mm256_setzero_ps(), a21 = _mm256_setzero_ps(),
             a30 = _mm256_setzero_ps(), a31 = _mm256_setzero_ps();
      const float* h0 = h + t * K;
      for (int k = 0; k < K; ++k) {
        const __m256 b0 = _mm256_loadu_ps(B + std::size_t(k) * stride + o);
        const __m256 b1 = _mm256_loadu_ps(B + std::size_t(k) * stride + o + 8);
        __m256 w = _mm256_broadcast_ss(h0 + k);
        a00 = _mm256_fmadd_ps(w, b0, a00);
        a01 = _mm256_fmadd_ps(w, b1, a01);
        w = _mm256_broadcast_ss(h0 + K + k);
        a10 = _mm256_fmadd_ps(w, b0, a10);
        a11 = _mm256_fmadd_ps(w, b1, a11);
        w = _mm256_broadcast_ss(h0 + 2 * K + k);
        a20 = _mm256_fmadd_ps(w, b0, a20);
        a21 = _mm256_fmadd_ps(w, b1, a21);
        w = _mm256_broadcast_ss(h0 + 3 * K + k);
        a30 = _mm256_fmadd_ps(w, b0, a30);
        a31 = _mm256_fmadd_ps(w, b1, a31);
      }
      store(t, o, a00);
      store(t, o + 8, a01);
      store(t + 1, o, a10);
      store(t + 1, o + 8, a11);
      store(t + 2, o, a20);
      store(t + 2, o + 8, a21);
      store(t + 3, o, a30);
      store(t + 3, o + 8, a31);
    }
  for (; t < end; ++t)
    for (std::size_t o = 0; o < stride; o += 8) {
      __m256 acc = _mm256_setzero_ps();
      for (int k = 0; k < K; ++k)
        acc = _mm256_fmadd_ps(_mm256_broadcast_ss(h + t * K + k), _mm256_loadu_ps(B + std::size_t(k) * stride + o), acc);
      store(t, o, acc);
    }
}

}  // namespace

void avx2(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out) {
  avx2_kernel(h, K, B, stride, begin, end,
              [&](std::size_t t, std::size_t o, __m256 value) { _mm256_storeu_ps(out + t * stride + o, value); });
}

// F16C comes with every AVX2 CPU (the file is compiled with -mf16c as well).
void avx2_layers(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end,
                 const LayerTarget& target) {
  const std::size_t texels = target.texels, planes = target.plane_count;
  if (target.half) {
    std::uint16_t* out = static_cast<std::uint16_t*>(target.planes);
    avx2_kernel(h, K, B, stride, begin, end, [&](std::size_t t, std::size_t o, __m256 value) {
      const __m128i halves = _mm256_cvtps_ph(value, _MM_FROUND_TO_NEAREST_INT);
      const std::size_t p = o / 4;  // two planes, four halves each
      if (p < planes) _mm_storel_epi64(reinterpret_cast<__m128i*>(out + (p * texels + t) * 4), halves);
      if (p + 1 < planes) _mm_storel_epi64(reinterpret_cast<__m128i*>(out + ((p + 1) * texels + t) * 4),
                                           _mm_srli_si128(halves, 8));
    });
    return;
  }
  float* out = static_cast<float*>(target.planes);
  avx2_kernel(h, K, B, stride, begin, end, [&](std::size_t t, std::size_t o, __m256 value) {
    const std::size_t p = o / 4;
    if (p < planes) _mm_storeu_ps(out + (p * texels + t) * 4, _mm256_castps256_ps128(value));
    if (p + 1 < planes) _mm_storeu_ps(out + ((p + 1) * texels + t) * 4, _mm256_extractf128_ps(value, 1));
  });
}

namespace {

// Two texels of a plane: streamed (non-temporal) where aligned, as in the mapped upload
// buffer, stored plainly where not.
void store_texels(float* at, __m256 value) {
  if ((reinterpret_cast<std::uintptr_t>(at) & 31) == 0) _mm256_stream_ps(at, value);
  else _mm256_storeu_ps(at, value);
}

void store_texels(std::uint16_t* at, __m128i halves) {
  __m128i* texels = reinterpret_cast<__m128i*>(at);
  if ((reinterpret_cast<std::uintptr_t>(at) & 15) == 0) _mm_stream_si128(texels, halves);
  else _mm_storeu_si128(texels, halves);
}

}  // namespace

// Per plane and 16 texels: 8 accumulators (4 lanes x 2 texel vectors of 8); a k step loads
// the two texel vectors of the transposed cosine basis and broadcasts the plane's four
// entries of M_L (6 loads for 8 FMAs). The four lanes are then interleaved into texel-major
// RGBA: unpacks pair and gather the lanes within each 128-bit half (texels t and t + 4),
// then 128-bit permutes put two consecutive texels in each vector. Whole vectors are
// streamed where aligned, as in the AVX-512 kernel. Each output is the same FMA chain over
// k as avx2_layers', so the same bits.
std::size_t avx2_layers_by_texel(const float* hT, int K, const float* B, std::size_t stride, const LayerTarget& target) {
  const std::size_t texels = target.texels, done = texels / 16 * 16;
  for (std::size_t t = 0; t < done; t += 16)
    for (std::size_t p = 0; p < target.plane_count; ++p) {
      __m256 a[2][4];
      for (int v = 0; v < 2; ++v)
        for (int l = 0; l < 4; ++l) a[v][l] = _mm256_setzero_ps();
      for (int k = 0; k < K; ++k) {
        const __m256 h0 = _mm256_loadu_ps(hT + std::size_t(k) * texels + t);
        const __m256 h1 = _mm256_loadu_ps(hT + std::size_t(k) * texels + t + 8);
        const float* b = B + std::size_t(k) * stride + 4 * p;
        for (int l = 0; l < 4; ++l) {
          const __m256 w = _mm256_broadcast_ss(b + l);
          a[0][l] = _mm256_fmadd_ps(w, h0, a[0][l]);
          a[1][l] = _mm256_fmadd_ps(w, h1, a[1][l]);
        }
      }
      for (int v = 0; v < 2; ++v) {
        const __m256 t0 = _mm256_unpacklo_ps(a[v][0], a[v][1]), t1 = _mm256_unpackhi_ps(a[v][0], a[v][1]);
        const __m256 t2 = _mm256_unpacklo_ps(a[v][2], a[v][3]), t3 = _mm256_unpackhi_ps(a[v][2], a[v][3]);
        const __m256 u0 = _mm256_castpd_ps(_mm256_unpacklo_pd(_mm256_castps_pd(t0), _mm256_castps_pd(t2)));
        const __m256 u1 = _mm256_castpd_ps(_mm256_unpackhi_pd(_mm256_castps_pd(t0), _mm256_castps_pd(t2)));
        const __m256 u2 = _mm256_castpd_ps(_mm256_unpacklo_pd(_mm256_castps_pd(t1), _mm256_castps_pd(t3)));
        const __m256 u3 = _mm256_castpd_ps(_mm256_unpackhi_pd(_mm256_castps_pd(t1), _mm256_castps_pd(t3)));
        const __m256 rgba[4] = {_mm256_permute2f128_ps(u0, u1, 0x20), _mm256_permute2f128_ps(u2, u3, 0x20),
                                _mm256_permute2f128_ps(u0, u1, 0x31), _mm256_permute2f128_ps(u2, u3, 0x31)};
        const std::size_t first = (p * texels + t + 8 * std::size_t(v)) * 4;  // this vector's 8 texels
        for (int q = 0; q < 4; ++q) {
          if (target.half)
            store_texels(static_cast<std::uint16_t*>(target.planes) + first + 8 * q,
                         _mm256_cvtps_ph(rgba[q], _MM_FROUND_TO_NEAREST_INT));
          else
            store_texels(static_cast<float*>(target.planes) + first + 8 * q, rgba[q]);
        }
      }
    }
  return done;
}

double fma_peak_avx2() {
  __m256 a[10];
  for (int i = 0; i < 10; ++i) a[i] = _mm256_set1_ps(1.0f + 1e-7f * float(i));
  volatile float multiplier = 0.9999999f, addend = 1e-7f;  // unknown to the compiler
  const __m256 m = _mm256_set1_ps(multiplier), c = _mm256_set1_ps(addend);
  // 20 bursts of about 0.5 ms, the fastest kept: a burst the OS interrupts (a busy, shared
  // machine) does not lower the peak, as one long probe's average would
  const long iterations = 200'000;
  double best = 1e30;
  for (int burst = 0; burst < 20; ++burst) {
    const auto start = std::chrono::steady_clock::now();
    for (long n = 0; n < iterations; ++n)
      for (int i = 0; i < 10; ++i) {
        a[i] = _mm256_fmadd_ps(a[i], m, c);
      }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    best = std::min(best, seconds);
  }
  __m256 total = a[0];
  for (int i = 1; i < 10; ++i) total = _mm256_add_ps(total, a[i]);
  float sink[8];
  _mm256_storeu_ps(sink, total);
  volatile float keep = sink[0];
  (void)keep;
  return double(iterations) * 10 * 8 * 2 / best / 1e9;
}

}  // namespace prt::lh_kernels
