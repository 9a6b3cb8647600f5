// The AVX-512 LH kernels on a CPU without AVX-512: runtime/lh/src/lh_kernels_avx512.cpp
// compiled against SIMDe's portable AVX-512 (every intrinsic made of AVX2, FMA and F16C
// instructions here: the same single-rounding FMA, the same round-to-nearest halves), so
// that the path `best` takes on an AVX-512 machine is checked where CI runs. Each output of
// every kernel (rows, planes over outputs, planes over texels with its tail, packed and
// padded planes, float32 and half) must equal, bit for bit, a scalar FMA chain over k from
// zero: fmaf(h, b, acc), k ascending, as every SIMD path computes it. Timing means nothing
// here: the emulation is several times slower than the hardware.
#define SIMDE_ENABLE_NATIVE_ALIASES
#include <simde/x86/avx512.h>
#include <simde/x86/f16c.h>

// What SIMDe 0.7 does not provide: the native name of its 128-bit-lane shuffle, the
// streaming store (a plain aligned store writes the same bytes) and the masked half
// conversion (the kernel converts all 16 lanes: the two halves' F16C conversions).
#define _mm512_shuffle_f32x4(a, b, imm8) simde_mm512_shuffle_f32x4(a, b, imm8)
#define _mm512_stream_ps(at, value) _mm512_store_ps(at, value)
static __m256i emulated_cvtps_ph(__m512 value) {
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, value);
  return _mm256_set_m128i(_mm256_cvtps_ph(_mm256_load_ps(lanes + 8), _MM_FROUND_TO_NEAREST_INT),
                          _mm256_cvtps_ph(_mm256_load_ps(lanes), _MM_FROUND_TO_NEAREST_INT));
}
#define _mm512_maskz_cvtps_ph(mask, value, rounding) emulated_cvtps_ph(value)

// in a namespace of its own: the test links none of prt_lh's kernels
#define lh_kernels lh_kernels_emulated
#include "../../runtime/lh/src/lh_kernels_avx512.cpp"
#undef lh_kernels

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "prt/half_float.h"

namespace prt {
namespace {

namespace kernels = lh_kernels_emulated;

bool emulation_runs() {
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("f16c");
}

struct Problem {
  int K;
  std::size_t texels, stride, planes;
  std::vector<float> h, hT, B, reference;  // reference: texels x stride, the scalar FMA chains

  Problem(int cosine_terms, std::size_t texel_count, std::size_t plane_count)
      : K(cosine_terms), texels(texel_count), stride((4 * plane_count + 15) / 16 * 16), planes(plane_count) {
    std::mt19937 rng(unsigned(texel_count * 31 + plane_count));
    std::normal_distribution<float> normal;
    h.resize(texels * std::size_t(K));
    B.resize(std::size_t(K) * stride);
    for (float& v : h) v = normal(rng);
    for (float& v : B) v = normal(rng);
    hT.resize(h.size());
    for (std::size_t t = 0; t < texels; ++t)
      for (int k = 0; k < K; ++k) hT[std::size_t(k) * texels + t] = h[t * std::size_t(K) + std::size_t(k)];
    reference.resize(texels * stride);
    for (std::size_t t = 0; t < texels; ++t)
      for (std::size_t o = 0; o < stride; ++o) {
        float sum = 0.0f;
        for (int k = 0; k < K; ++k) sum = std::fmaf(h[t * std::size_t(K) + std::size_t(k)], B[std::size_t(k) * stride + o], sum);
        reference[t * stride + o] = sum;
      }
  }
};

TEST(LhAvx512Emulated, RowsAreTheScalarFmaChains) {
  if (!emulation_runs()) GTEST_SKIP() << "SIMDe's AVX-512 is built here from AVX2, FMA and F16C, which this CPU lacks";
  for (int K : {9, 25, 49})
    for (std::size_t planes : {9, 27, 48}) {
      const Problem p(K, 77, planes);
      std::vector<float> rows(p.texels * p.stride, -1.0f);
      kernels::avx512(p.h.data(), p.K, p.B.data(), p.stride, 0, p.texels, rows.data());
      for (std::size_t i = 0; i < rows.size(); ++i) ASSERT_EQ(rows[i], p.reference[i]) << "K " << K << " at " << i;
    }
}

TEST(LhAvx512Emulated, PlanesAreTheRowsPackedOrPadded) {
  if (!emulation_runs()) GTEST_SKIP() << "SIMDe's AVX-512 is built here from AVX2, FMA and F16C, which this CPU lacks";
  for (int K : {9, 25})
    for (std::size_t planes : {9, 27})
      for (std::size_t texels : {std::size_t(64), std::size_t(100)}) {  // 100: a tail past the 32-texel blocks
        const Problem p(K, texels, planes);
        for (std::size_t plane_stride : {texels, texels + 64, texels + 3})
          for (bool half : {false, true})
            for (bool by_texel : {false, true}) {
              const std::size_t values = planes * plane_stride * 4;
              std::vector<float> single(values + 16, -1.0f);
              std::vector<std::uint16_t> halves(values + 32, 0xFFFF);
              // 64-byte aligned planes, as in the upload buffer: the streamed lines are taken
              float* aligned_single = single.data() + (-reinterpret_cast<std::uintptr_t>(single.data()) / 4 % 16);
              std::uint16_t* aligned_halves = halves.data() + (-reinterpret_cast<std::uintptr_t>(halves.data()) / 2 % 32);
              void* out = half ? static_cast<void*>(aligned_halves) : static_cast<void*>(aligned_single);
              const kernels::LayerTarget target{out, texels, planes, half, plane_stride};
              std::size_t done = 0;
              if (by_texel) done = kernels::avx512_layers_by_texel(p.hT.data(), p.K, p.B.data(), p.stride, target);
              if (done < texels) kernels::avx512_layers(p.h.data(), p.K, p.B.data(), p.stride, done, texels, target);
              for (std::size_t plane = 0; plane < planes; ++plane)
                for (std::size_t t = 0; t < plane_stride; ++t)
                  for (std::size_t lane = 0; lane < 4; ++lane) {
                    const std::size_t at = (plane * plane_stride + t) * 4 + lane;
                    const bool padding = t >= texels;
                    const float expected = padding ? -1.0f : p.reference[t * p.stride + 4 * plane + lane];
                    if (half)
                      ASSERT_EQ(aligned_halves[at], padding ? std::uint16_t(0xFFFF) : float_to_half(expected))
                          << "K " << K << " planes " << planes << " stride " << plane_stride << " texel " << t;
                    else
                      ASSERT_EQ(aligned_single[at], expected)
                          << "K " << K << " planes " << planes << " stride " << plane_stride << " texel " << t;
                  }
            }
      }
}

}  // namespace
}  // namespace prt
