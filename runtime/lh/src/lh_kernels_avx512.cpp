// AVX-512F (compiled with -mavx512f): two 16-wide output vectors x 8 texels per step (a
// third vector, when the row has an odd count, one x 8). Per k the step loads 2 vectors of
// the matrix and broadcasts 8 weights for 16 FMAs: 10 loads for 16 FMAs keeps the two load
// ports behind the two FMA ports. (One vector x 8 texels loaded 9 for 8 FMAs, broadcasting
// every weight again for each 16 outputs: load-bound, at 24-35% of the roofline.) Sixteen
// accumulators, a multiple of the FMA latency (4) x ports (2).
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cstdint>

#include "lh_kernels.h"

namespace prt::lh_kernels {

namespace {

// A whole line of planes: streamed (non-temporal) where it is aligned, as in the mapped
// upload buffer, stored plainly where it is not.
void store_line(float* at, __m512 value) {
  if ((reinterpret_cast<std::uintptr_t>(at) & 63) == 0) _mm512_stream_ps(at, value);
  else _mm512_storeu_ps(at, value);
}

void store_line(std::uint16_t* at, __m256i halves) {
  __m256i* line = reinterpret_cast<__m256i*>(at);
  if ((reinterpret_cast<std::uintptr_t>(at) & 31) == 0) _mm256_stream_si256(line, halves);
  else _mm256_storeu_si256(line, halves);
}

// The kernel, storing each finished 16-output vector through store(t, o, value), and the
// 8-texel blocks through store.block(t, o, acc) (texels t..t+7, outputs o..o+15).
template <class Store>
void avx512_kernel(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end,
                   Store store) {
  std::size_t t = begin;
  for (; t + 8 <= end; t += 8) {
    std::size_t o = 0;
    const float* h0 = h + t * K;
    for (; o + 32 <= stride; o += 32) {
      __m512 acc0[8], acc1[8];
      for (int r = 0; r < 8; ++r) acc0[r] = acc1[r] = _mm512_setzero_ps();
      for (int k = 0; k < K; ++k) {
        const __m512 b0 = _mm512_loadu_ps(B + std::size_t(k) * stride + o);
        const __m512 b1 = _mm512_loadu_ps(B + std::size_t(k) * stride + o + 16);
        for (int r = 0; r < 8; ++r) {
          const __m512 w = _mm512_set1_ps(h0[r * K + k]);
          acc0[r] = _mm512_fmadd_ps(w, b0, acc0[r]);
          acc1[r] = _mm512_fmadd_ps(w, b1, acc1[r]);
        }
      }
      store.block(t, o, acc0);
      store.block(t, o + 16, acc1);
    }
    if (o < stride) {  // rows are whole vectors (a multiple of 16): one left, 8 texels x 1 vector
      __m512 acc[8];
      for (int r = 0; r < 8; ++r) acc[r] = _mm512_setzero_ps();
      for (int k = 0; k < K; ++k) {
        const __m512 b = _mm512_loadu_ps(B + std::size_t(k) * stride + o);
        for (int r = 0; r < 8; ++r) acc[r] = _mm512_fmadd_ps(_mm512_set1_ps(h0[r * K + k]), b, acc[r]);
      }
      store.block(t, o, acc);
    }
  }
  for (; t < end; ++t)
    for (std::size_t o = 0; o < stride; o += 16) {
      __m512 acc = _mm512_setzero_ps();
      for (int k = 0; k < K; ++k)
        acc = _mm512_fmadd_ps(_mm512_set1_ps(h[t * K + k]), _mm512_loadu_ps(B + std::size_t(k) * stride + o), acc);
      store(t, o, acc);
    }
}

struct RowStore {
  float* out;
  std::size_t stride;
  void operator()(std::size_t t, std::size_t o, __m512 value) const { _mm512_storeu_ps(out + t * stride + o, value); }
  void block(std::size_t t, std::size_t o, const __m512* acc) const {
    for (int r = 0; r < 8; ++r) (*this)(t + std::size_t(r), o, acc[r]);
  }
};

// Planes as float32: a vector holds planes o/4 .. o/4 + 3 of one texel. A block's four
// texels at a time are transposed in 128-bit lanes (two shuffle stages), so that each
// store writes one plane's four texels, 64 bytes, instead of four 16-byte pieces. Those
// are whole cache lines where the planes are 64-byte aligned (an upload buffer is), and
// are streamed (store_line, non-temporal): the table is written for the GPU's copy, not
// read back, so the lines need not be read for ownership nor kept in cache. The stores of an aligned
// table would otherwise cost as much as the arithmetic at orders 6 and 8, where the 27
// to 48 planes, 32 KiB apart, contend for the same cache sets.
// (GCC 12 reports the shuffle intrinsic's own _mm512_undefined_ps source as maybe
// uninitialised; every lane of the result is defined.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
struct PlaneStore {
  float* out;
  std::size_t plane_stride, planes;  // texels from one plane to the next
  void operator()(std::size_t t, std::size_t o, __m512 value) const {
    const std::size_t p = o / 4;
    if (p < planes) _mm_storeu_ps(out + (p * plane_stride + t) * 4, _mm512_castps512_ps128(value));
    if (p + 1 < planes) _mm_storeu_ps(out + ((p + 1) * plane_stride + t) * 4, _mm512_extractf32x4_ps(value, 1));
    if (p + 2 < planes) _mm_storeu_ps(out + ((p + 2) * plane_stride + t) * 4, _mm512_extractf32x4_ps(value, 2));
    if (p + 3 < planes) _mm_storeu_ps(out + ((p + 3) * plane_stride + t) * 4, _mm512_extractf32x4_ps(value, 3));
  }
  void block(std::size_t t, std::size_t o, const __m512* acc) const {
    const std::size_t p = o / 4;
    for (int half = 0; half < 2; ++half) {
      const __m512* a = acc + 4 * half;
      const __m512 t0 = _mm512_shuffle_f32x4(a[0], a[1], 0x44), t1 = _mm512_shuffle_f32x4(a[0], a[1], 0xEE);
      const __m512 t2 = _mm512_shuffle_f32x4(a[2], a[3], 0x44), t3 = _mm512_shuffle_f32x4(a[2], a[3], 0xEE);
      const __m512 lanes[4] = {_mm512_shuffle_f32x4(t0, t2, 0x88), _mm512_shuffle_f32x4(t0, t2, 0xDD),
                               _mm512_shuffle_f32x4(t1, t3, 0x88), _mm512_shuffle_f32x4(t1, t3, 0xDD)};
      for (std::size_t q = 0; q < 4; ++q)
        if (p + q < planes) store_line(out + ((p + q) * plane_stride + t + 4 * std::size_t(half)) * 4, lanes[q]);
    }
  }
};

#pragma GCC diagnostic pop

// Planes as half: each vector converted to 16 halves (four planes' 64 bits), then four
// texels transposed in 64-bit elements, so that each store writes one plane's four texels.
struct HalfPlaneStore {
  std::uint16_t* out;
  std::size_t plane_stride, planes;  // texels from one plane to the next
  static __m256i halves(__m512 value) {
    return _mm512_maskz_cvtps_ph(__mmask16(0xFFFF), value, _MM_FROUND_TO_NEAREST_INT);
  }
  void operator()(std::size_t t, std::size_t o, __m512 value) const {
    const __m256i h = halves(value);
    const __m128i low = _mm256_castsi256_si128(h), high = _mm256_extracti128_si256(h, 1);
    const std::size_t p = o / 4;
    if (p < planes) _mm_storel_epi64(reinterpret_cast<__m128i*>(out + (p * plane_stride + t) * 4), low);
    if (p + 1 < planes)
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out + ((p + 1) * plane_stride + t) * 4), _mm_srli_si128(low, 8));
    if (p + 2 < planes) _mm_storel_epi64(reinterpret_cast<__m128i*>(out + ((p + 2) * plane_stride + t) * 4), high);
    if (p + 3 < planes)
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out + ((p + 3) * plane_stride + t) * 4), _mm_srli_si128(high, 8));
  }
  void block(std::size_t t, std::size_t o, const __m512* acc) const {
    const std::size_t p = o / 4;
    for (int half = 0; half < 2; ++half) {
      const __m512* a = acc + 4 * half;
      const __m256i h0 = halves(a[0]), h1 = halves(a[1]), h2 = halves(a[2]), h3 = halves(a[3]);
      const __m256i t0 = _mm256_unpacklo_epi64(h0, h1), t1 = _mm256_unpackhi_epi64(h0, h1);
      const __m256i t2 = _mm256_unpacklo_epi64(h2, h3), t3 = _mm256_unpackhi_epi64(h2, h3);
      const __m256i lanes[4] = {_mm256_permute2x128_si256(t0, t2, 0x20), _mm256_permute2x128_si256(t1, t3, 0x20),
                                _mm256_permute2x128_si256(t0, t2, 0x31), _mm256_permute2x128_si256(t1, t3, 0x31)};
      for (std::size_t q = 0; q < 4; ++q)
        if (p + q < planes) store_line(out + ((p + q) * plane_stride + t + 4 * std::size_t(half)) * 4, lanes[q]);
    }
  }
};

}  // namespace

void avx512(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out) {
  avx512_kernel(h, K, B, stride, begin, end, RowStore{out, stride});
}

void avx512_layers(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end,
                   const LayerTarget& target) {
  if (target.half)
    avx512_kernel(h, K, B, stride, begin, end,
                  HalfPlaneStore{static_cast<std::uint16_t*>(target.planes), target.plane_stride, target.plane_count});
  else
    avx512_kernel(h, K, B, stride, begin, end,
                  PlaneStore{static_cast<float*>(target.planes), target.plane_stride, target.plane_count});
}

// (GCC 12 again reports the unpack and shuffle intrinsics' own undefined sources.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace {

// Four lanes' accumulators of 16 texels each -> the plane's texel-major RGBA: four vectors,
// texels 4q..4q+3 in vector q. unpacklo/hi pair the lanes within each 128-bit block, then
// two stages of 128-bit shuffles gather each four texels.
void interleave_lanes(const __m512* a, __m512* out) {
  const __m512 t0 = _mm512_unpacklo_ps(a[0], a[1]), t1 = _mm512_unpackhi_ps(a[0], a[1]);
  const __m512 t2 = _mm512_unpacklo_ps(a[2], a[3]), t3 = _mm512_unpackhi_ps(a[2], a[3]);
  const __m512 u0 = _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(t0), _mm512_castps_pd(t2)));
  const __m512 u1 = _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(t0), _mm512_castps_pd(t2)));
  const __m512 u2 = _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(t1), _mm512_castps_pd(t3)));
  const __m512 u3 = _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(t1), _mm512_castps_pd(t3)));
  const __m512 v0 = _mm512_shuffle_f32x4(u0, u1, 0x44), v1 = _mm512_shuffle_f32x4(u2, u3, 0x44);
  const __m512 v2 = _mm512_shuffle_f32x4(u0, u1, 0xEE), v3 = _mm512_shuffle_f32x4(u2, u3, 0xEE);
  out[0] = _mm512_shuffle_f32x4(v0, v1, 0x88);
  out[1] = _mm512_shuffle_f32x4(v0, v1, 0xDD);
  out[2] = _mm512_shuffle_f32x4(v2, v3, 0x88);
  out[3] = _mm512_shuffle_f32x4(v2, v3, 0xDD);
}

}  // namespace

// Per plane and 32 texels: 8 accumulators (4 lanes x 2 texel vectors); a k step loads the
// two texel vectors of hT once and broadcasts the plane's four entries of M_L, 6 loads for
// 8 FMAs (the per-output kernel needs 10 for 16 but stores each vector four ways). Measured
// 1.7-2x the per-output layers kernel at order 6 (docs/runtime.md).
std::size_t avx512_layers_by_texel(const float* hT, int K, const float* B, std::size_t stride,
                                   const LayerTarget& target) {
  const std::size_t texels = target.texels, done = texels / 32 * 32;
  for (std::size_t t = 0; t < done; t += 32)
    for (std::size_t p = 0; p < target.plane_count; ++p) {
      __m512 a[2][4];
      for (int v = 0; v < 2; ++v)
        for (int l = 0; l < 4; ++l) a[v][l] = _mm512_setzero_ps();
      for (int k = 0; k < K; ++k) {
        const __m512 h0 = _mm512_loadu_ps(hT + std::size_t(k) * texels + t);
        const __m512 h1 = _mm512_loadu_ps(hT + std::size_t(k) * texels + t + 16);
        const float* b = B + std::size_t(k) * stride + 4 * p;
        for (int l = 0; l < 4; ++l) {
          const __m512 w = _mm512_set1_ps(b[l]);
          a[0][l] = _mm512_fmadd_ps(w, h0, a[0][l]);
          a[1][l] = _mm512_fmadd_ps(w, h1, a[1][l]);
        }
      }
      for (int v = 0; v < 2; ++v) {
        __m512 rgba[4];
        interleave_lanes(a[v], rgba);
        const std::size_t first = (p * target.plane_stride + t + 16 * std::size_t(v)) * 4;  // this vector's 16 texels
        for (int q = 0; q < 4; ++q) {
          if (target.half)
            store_line(static_cast<std::uint16_t*>(target.planes) + first + 16 * q, HalfPlaneStore::halves(rgba[q]));
          else
            store_line(static_cast<float*>(target.planes) + first + 16 * q, rgba[q]);
        }
      }
    }
  return done;
}

#pragma GCC diagnostic pop

double fma_peak_avx512() {
  __m512 a[12];
  for (int i = 0; i < 12; ++i) a[i] = _mm512_set1_ps(1.0f + 1e-7f * float(i));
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
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, total);
  volatile float keep = lanes[0];
  (void)keep;
  return double(iterations) * 12 * 16 * 2 / best / 1e9;
}

}  // namespace prt::lh_kernels
