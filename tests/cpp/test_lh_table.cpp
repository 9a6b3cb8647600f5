// LH table: every available SIMD path equals the scalar reference up to float rounding,
// and the table's texel directions are unit vectors that map back to their own texels.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>
#include <random>

#include "prt/half_float.h"
#include "prt/lh_table.h"

#include <immintrin.h>

namespace prt {
namespace {

constexpr LhParameterization kParameterizations[] = {LhParameterization::dual_paraboloid, LhParameterization::octahedral,
                                                     LhParameterization::cube_map, LhParameterization::latitude_longitude};

TEST(LhTable, PathsAgreeWithScalar) {
  for (LhParameterization parameterization : kParameterizations)
    for (int order : {2, 4, 6, 8}) {
      const LhTable table(make_lh_layout(parameterization, 8), order, 3);
      std::mt19937 rng(order);
      std::normal_distribution<float> normal;
      std::vector<float> lighting(std::size_t(table.lighting_order()) * table.lighting_order() * 3);
      for (float& v : lighting) v = normal(rng);
      std::vector<float> reference(table.texel_count() * table.row_stride()), out(reference.size());
      table.update(lighting.data(), reference.data(), LhPath::scalar);
      for (LhPath path : {LhPath::sse, LhPath::avx2, LhPath::avx512}) {
        if (!lh_path_available(path)) continue;
        table.update(lighting.data(), out.data(), path);
        for (std::size_t i = 0; i < out.size(); ++i)
          EXPECT_NEAR(out[i], reference[i], 1e-4f * (1.0f + std::fabs(reference[i]))) << lh_path_name(path);
      }
    }
}

TEST(LhParameterization, TexelDirectionsMapBackToTheirTexels) {
  for (LhParameterization parameterization : kParameterizations) {
    const LhLayout layout = make_lh_layout(parameterization, 16);
    const std::vector<float> directions = lh_texel_directions(layout);
    for (int y = 1; y < layout.height - 1; ++y)
      for (int x = 0; x < layout.width; ++x) {
        if (x % layout.resolution == 0 || x % layout.resolution == layout.resolution - 1) continue;  // edges fold
        if (y % layout.resolution == 0 || y % layout.resolution == layout.resolution - 1) continue;  // cube tiles
        const float* d = &directions[(std::size_t(y) * layout.width + x) * 3];
        EXPECT_NEAR(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1.0f, 1e-5f);
        float u, v;
        lh_lookup_coordinates(layout, d, &u, &v);
        EXPECT_NEAR(u, float(x), 2e-3f);
        EXPECT_NEAR(v, float(y), 2e-3f);
      }
  }
}

}  // namespace
}  // namespace prt

namespace prt {

TEST(LhTable, PathAndParameterizationNamesParseBack) {
  for (LhPath path : {LhPath::scalar, LhPath::sse, LhPath::avx2, LhPath::avx512, LhPath::best})
    EXPECT_EQ(parse_lh_path(lh_path_name(path)), path);
  EXPECT_FALSE(parse_lh_path("neon").has_value());
  for (LhParameterization p : {LhParameterization::dual_paraboloid, LhParameterization::octahedral,
                               LhParameterization::cube_map, LhParameterization::latitude_longitude})
    EXPECT_EQ(parse_lh_parameterization(lh_parameterization_name(p)), p);
  EXPECT_FALSE(parse_lh_parameterization("cube").has_value());
}

}  // namespace prt

namespace prt {
namespace {

__attribute__((target("f16c"))) std::uint16_t hardware_half(float value) {
  return std::uint16_t(_mm_extract_epi16(_mm_cvtps_ph(_mm_set_ss(value), _MM_FROUND_TO_NEAREST_INT), 0));
}

// The software conversion rounds as F16C does: normals, ties to even, subnormals, zero,
// overflow to infinity, both signs, over a dense sweep of magnitudes.
TEST(HalfFloat, MatchesTheHardwareConversion) {
  if (!__builtin_cpu_supports("f16c")) GTEST_SKIP() << "no F16C to compare with";
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> exponent(-30.0f, 17.0f);
  std::vector<float> values = {0.0f, -0.0f, 1.0f, -1.0f, 65504.0f, 65520.0f, 1e6f, 6.1035156e-05f, 5.9604645e-08f,
                               2.9802322e-08f, 1.0f + 1.0f / 2048.0f, 1.0f + 3.0f / 2048.0f};
  for (int i = 0; i < 200000; ++i) values.push_back((i % 2 ? -1.0f : 1.0f) * std::exp2(exponent(rng)));
  for (float v : values) ASSERT_EQ(float_to_half(v), hardware_half(v)) << v;
}

__attribute__((target("f16c"))) float hardware_widened(std::uint16_t half) { return _cvtsh_ss(half); }

std::uint32_t float_bits(float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, 4);
  return bits;
}

// Widening is exact and the inverse of rounding: every finite half, both signs and the
// subnormals included, comes back bit for bit, and agrees with F16C's widening where it exists.
TEST(HalfFloat, WideningIsExactAndInvertsRounding) {
  const bool f16c = __builtin_cpu_supports("f16c");
  for (std::uint32_t bits = 0; bits < 0x10000u; ++bits) {
    const std::uint16_t half = std::uint16_t(bits);
    if ((half & 0x7C00u) == 0x7C00u && (half & 0x3FFu)) continue;  // NaN: no single value to round back to
    const float value = half_to_float(half);
    ASSERT_EQ(float_to_half(value), half) << bits;
    if (f16c) {
      ASSERT_EQ(float_bits(value), float_bits(hardware_widened(half))) << bits;
    }
  }
}

// update_layers writes the same values as update, only in the texture's planes
// (colour * L + g, texel, lane) and, for a half table, rounded to half: bit for bit, per path.
TEST(LhTable, LayersAreTheRowsInTheTexturesLayout) {
  const bool f16c = __builtin_cpu_supports("f16c");
  for (LhParameterization parameterization : kParameterizations)
    for (int order : {2, 3, 5, 8})
      for (int cosine_order : {3, 5}) {
        const LhTable table(make_lh_layout(parameterization, 7), order, cosine_order);
        std::mt19937 rng(order * 10 + cosine_order);
        std::normal_distribution<float> normal;
        std::vector<float> lighting(std::size_t(table.lighting_order()) * table.lighting_order() * 3);
        for (float& v : lighting) v = normal(rng);
        const std::size_t texels = table.texel_count(), layers = (std::size_t(order) * order + 3) / 4;
        ASSERT_EQ(table.plane_count(), 3 * layers);
        for (LhPath path : {LhPath::scalar, LhPath::sse, LhPath::avx2, LhPath::avx512}) {
          if (!lh_path_available(path)) continue;
          std::vector<float> rows(texels * table.row_stride());
          table.update(lighting.data(), rows.data(), path);
          // packed planes, and planes padded past their texels (an upload buffer's stride)
          for (std::size_t stride : {texels, texels + 5}) {
            std::vector<float> planes(3 * layers * stride * 4, -1.0f);
            std::vector<std::uint16_t> halves(planes.size(), 0xFFFF);
            table.update_layers(lighting.data(), planes.data(), false, path, stride);
            table.update_layers(lighting.data(), halves.data(), true, path, stride);
            for (std::size_t c = 0; c < 3; ++c)
              for (std::size_t g = 0; g < layers; ++g)
                for (std::size_t t = 0; t < stride; ++t)
                  for (std::size_t lane = 0; lane < 4; ++lane) {
                    const std::size_t i = 4 * g + lane, at = ((c * layers + g) * stride + t) * 4 + lane;
                    if (t >= texels) {  // the padding is not written
                      ASSERT_EQ(planes[at], -1.0f) << lh_path_name(path) << " order " << order;
                      ASSERT_EQ(halves[at], 0xFFFF) << lh_path_name(path) << " order " << order;
                      continue;
                    }
                    const float expected = i < std::size_t(order * order) ? rows[t * table.row_stride() + i * 3 + c] : 0.0f;
                    ASSERT_EQ(planes[at], expected) << lh_path_name(path) << " order " << order << " texel " << t;
                    if (f16c) ASSERT_EQ(halves[at], hardware_half(expected)) << lh_path_name(path);
                    else ASSERT_EQ(halves[at], float_to_half(expected)) << lh_path_name(path);
                  }
          }
        }
      }
}

// The upload stride: whole rows, no fewer than the layout's, and planes never within 256
// bytes of a multiple of 2 KiB apart (the offsets the AVX2 planes ran 1.7-3.1x slower at),
// except where rows are a multiple of 2 KiB themselves (no count of them helps: packed); the
// dual paraboloid at R = 32 gets one row more.
TEST(LhTable, UploadPlaneStrideKeepsPlanesOffTheSlowOffsets) {
  EXPECT_EQ(lh_upload_plane_stride(make_lh_layout(LhParameterization::dual_paraboloid, 32), false), 33u * 64u);
  EXPECT_EQ(lh_upload_plane_stride(make_lh_layout(LhParameterization::dual_paraboloid, 32), true), 33u * 64u);
  for (LhParameterization parameterization : kParameterizations)
    for (int resolution : {4, 7, 16, 18, 32, 45, 64, 100})
      for (bool half : {false, true}) {
        const LhLayout layout = make_lh_layout(parameterization, resolution);
        const std::size_t stride = lh_upload_plane_stride(layout, half);
        ASSERT_EQ(stride % std::size_t(layout.width), 0u);
        ASSERT_GE(stride, layout.texel_count());
        const std::size_t row_bytes = std::size_t(layout.width) * (half ? 8 : 16), offset = stride * (half ? 8 : 16) % 2048;
        if (row_bytes % 2048 == 0) {
          ASSERT_EQ(stride, layout.texel_count());
          continue;
        }
        ASSERT_TRUE(offset >= 256 && offset <= 2048 - 256)
            << lh_parameterization_name(parameterization) << " R = " << resolution << " offset " << offset;
      }
}

}  // namespace
}  // namespace prt
