// AVX2 + FMA (compiled with -mavx2 -mfma): 2 output vectors of 8 x 4 texels per step,
// eight independent FMA chains to cover the FMA latency.
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <type_traits>

#include "lh_kernels.h"
#include "prt/limits.h"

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
  const std::size_t plane_stride = target.plane_stride, planes = target.plane_count;
  if (target.half) {
    std::uint16_t* out = static_cast<std::uint16_t*>(target.planes);
    avx2_kernel(h, K, B, stride, begin, end, [&](std::size_t t, std::size_t o, __m256 value) {
      const __m128i halves = _mm256_cvtps_ph(value, _MM_FROUND_TO_NEAREST_INT);
      const std::size_t p = o / 4;  // two planes, four halves each
      if (p < planes) _mm_storel_epi64(reinterpret_cast<__m128i*>(out + (p * plane_stride + t) * 4), halves);
      if (p + 1 < planes) _mm_storel_epi64(reinterpret_cast<__m128i*>(out + ((p + 1) * plane_stride + t) * 4),
                                           _mm_srli_si128(halves, 8));
    });
    return;
  }
  float* out = static_cast<float*>(target.planes);
  avx2_kernel(h, K, B, stride, begin, end, [&](std::size_t t, std::size_t o, __m256 value) {
    const std::size_t p = o / 4;
    if (p < planes) _mm_storeu_ps(out + (p * plane_stride + t) * 4, _mm256_castps256_ps128(value));
    if (p + 1 < planes) _mm_storeu_ps(out + ((p + 1) * plane_stride + t) * 4, _mm256_extractf128_ps(value, 1));
  });
}

namespace {

// One plane group's 8 texels: P planes x 4 texel pairs of accumulators, each the RGBA of two
// texels of one plane, so that it is stored as it stands (no transposition). A k step
// broadcasts each plane's four entries of M_L to both halves of a vector (vbroadcastf128, a
// load) and loads the 4 pairs' cosine vectors [h_t x 4, h_t+1 x 4] from the block's scratch:
// P + 4 loads for 4P FMAs. Out is float or (half) std::uint16_t; Stream where every store is
// aligned. (A choice of store made per store instead cost 2x: measured.)
template <int P, class Out, bool Stream>
void plane_group(const float (*pairs)[8], int K, const float* B, std::size_t stride, std::size_t p, std::size_t t,
                 Out* planes, std::size_t plane_stride) {
  __m256 a[P][4];
  for (int i = 0; i < P; ++i)
    for (int j = 0; j < 4; ++j) a[i][j] = _mm256_setzero_ps();
  for (int k = 0; k < K; ++k) {
    __m256 b[P];
    for (int i = 0; i < P; ++i)
      b[i] = _mm256_broadcast_ps(reinterpret_cast<const __m128*>(B + std::size_t(k) * stride + 4 * (p + std::size_t(i))));
    for (int j = 0; j < 4; ++j) {
      const __m256 h = _mm256_load_ps(pairs[std::size_t(j) * std::size_t(K) + std::size_t(k)]);
      for (int i = 0; i < P; ++i) a[i][j] = _mm256_fmadd_ps(h, b[i], a[i][j]);
    }
  }
  for (int i = 0; i < P; ++i)
    for (int j = 0; j < 4; ++j) {
      Out* at = planes + ((p + std::size_t(i)) * plane_stride + t + 2 * std::size_t(j)) * 4;
      if constexpr (std::is_same_v<Out, float>) {
        if constexpr (Stream) _mm256_stream_ps(at, a[i][j]);
        else _mm256_storeu_ps(at, a[i][j]);
      } else {
        const __m128i halves = _mm256_cvtps_ph(a[i][j], _MM_FROUND_TO_NEAREST_INT);
        if constexpr (Stream) _mm_stream_si128(reinterpret_cast<__m128i*>(at), halves);
        else _mm_storeu_si128(reinterpret_cast<__m128i*>(at), halves);
      }
    }
}

template <class Out, bool Stream>
void layers_by_texel(const float* hT, int K, const float* B, std::size_t stride, std::size_t texels, std::size_t done,
                     std::size_t planes, Out* out, std::size_t plane_stride) {
  constexpr int kMaxK = kMaxCosineOrder * kMaxCosineOrder;
  alignas(64) float pairs[4 * kMaxK][8];  // pair j, step k at j K + k: 6.3 KB at most
  const __m256i spread[4] = {_mm256_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1), _mm256_setr_epi32(2, 2, 2, 2, 3, 3, 3, 3),
                             _mm256_setr_epi32(4, 4, 4, 4, 5, 5, 5, 5), _mm256_setr_epi32(6, 6, 6, 6, 7, 7, 7, 7)};
  for (std::size_t t = 0; t < done; t += 8) {
    for (int k = 0; k < K; ++k) {
      const __m256 h = _mm256_loadu_ps(hT + std::size_t(k) * texels + t);
      for (int j = 0; j < 4; ++j) _mm256_store_ps(pairs[j * K + k], _mm256_permutevar8x32_ps(h, spread[j]));
    }
    std::size_t p = 0;
    for (; p + 3 <= planes; p += 3) plane_group<3, Out, Stream>(pairs, K, B, stride, p, t, out, plane_stride);
    for (; p < planes; ++p) plane_group<1, Out, Stream>(pairs, K, B, stride, p, t, out, plane_stride);
  }
}

}  // namespace

// Per 8 texels: first the four texel pairs' cosine vectors [h_t x 4, h_t+1 x 4] for every k
// (one load of the transposed basis and four permutes a k, into a scratch kept in L1 for
// all the planes), then the planes three at a time: 12 accumulators (enough to cover the
// FMA latency on both ports) for 7 loads. The planes of a layer's three colours come in
// threes (plane_count = 3 L); a remainder goes one plane at a time. Stores are streamed
// (non-temporal: the upload buffer is written for the GPU's copy) where the planes are
// aligned for it. Each output is the same FMA chain over k as avx2_layers', so the same
// bits.
std::size_t avx2_layers_by_texel(const float* hT, int K, const float* B, std::size_t stride, const LayerTarget& target) {
  const std::size_t texels = target.texels, done = texels / 8 * 8, planes = target.plane_count;
  if (K > kMaxCosineOrder * kMaxCosineOrder) return 0;  // beyond the scratch: the per-output kernel does it all
  const std::size_t alignment = target.half ? 16 : 32, texel_bytes = target.half ? 8 : 16;
  const bool aligned = reinterpret_cast<std::uintptr_t>(target.planes) % alignment == 0 &&
                       target.plane_stride * texel_bytes % alignment == 0;
  const std::size_t plane_stride = target.plane_stride;
  if (target.half) {
    auto* out = static_cast<std::uint16_t*>(target.planes);
    if (aligned) layers_by_texel<std::uint16_t, true>(hT, K, B, stride, texels, done, planes, out, plane_stride);
    else layers_by_texel<std::uint16_t, false>(hT, K, B, stride, texels, done, planes, out, plane_stride);
  } else {
    auto* out = static_cast<float*>(target.planes);
    if (aligned) layers_by_texel<float, true>(hT, K, B, stride, texels, done, planes, out, plane_stride);
    else layers_by_texel<float, false>(hT, K, B, stride, texels, done, planes, out, plane_stride);
  }
  return done;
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

// The kernel for planes packed 2 KiB-multiples apart (lh_table.cpp), where writing three
// planes at once stalls: one plane at a time. Per plane and 16 texels, 8 accumulators (4
// lanes x 2 texel vectors of 8); a k step loads the two texel vectors of the transposed
// cosine basis and broadcasts the plane's four entries of M_L (6 loads for 8 FMAs). The four lanes are then interleaved into texel-major
// RGBA: unpacks pair and gather the lanes within each 128-bit half (texels t and t + 4),
// then 128-bit permutes put two consecutive texels in each vector. Whole vectors are
// streamed where aligned, as in the AVX-512 kernel. Each output is the same FMA chain over
// k as avx2_layers', so the same bits. At order 6 on a 2-core AMD EPYC, with the dual
// paraboloid's 32 KiB planes packed: 2.0-2.4x faster than avx2_layers_by_texel there, 1.3x
// slower than it on planes padded to lh_upload_plane_stride.
std::size_t avx2_layers_by_lane(const float* hT, int K, const float* B, std::size_t stride, const LayerTarget& target) {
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
        const std::size_t first = (p * target.plane_stride + t + 8 * std::size_t(v)) * 4;  // this vector's 8 texels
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
