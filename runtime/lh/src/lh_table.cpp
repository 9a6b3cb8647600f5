#include "prt/lh_table.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <immintrin.h>

#include "lh_kernels.h"
#include "prt/half_float.h"
#include "prt/clamped_cosine.h"
#include "prt/gaunt.h"
#include "prt/limits.h"
#include "prt/sh.h"

namespace prt {
namespace {

void check_orders(int visibility_order, int cosine_order) {
  if (visibility_order < kMinVisibilityOrder || visibility_order > kMaxVisibilityOrder)
    throw std::invalid_argument("LH table: visibility order must be " + std::to_string(kMinVisibilityOrder) + ".." +
                                std::to_string(kMaxVisibilityOrder));
  if (!is_cosine_order(cosine_order))
    throw std::invalid_argument("LH table: cosine order must be 3, 5 or 7");
}

using Kernel = void (*)(const float*, int, const float*, std::size_t, std::size_t, std::size_t, float*);

Kernel kernel_for(LhPath path) {
  switch (path) {
    case LhPath::scalar: return &lh_kernels::scalar;
    case LhPath::sse: return &lh_kernels::sse;
    case LhPath::avx2: return &lh_kernels::avx2;
    case LhPath::avx512: return &lh_kernels::avx512;
    case LhPath::best: break;
  }
  return nullptr;
}

LhPath resolve(LhPath path) {
  if (path == LhPath::best) {
    if (lh_path_available(LhPath::avx512)) return LhPath::avx512;
    if (lh_path_available(LhPath::avx2)) return LhPath::avx2;
    return LhPath::sse;
  }
  if (!lh_path_available(path))
    throw std::invalid_argument(std::string("LH path '") + lh_path_name(path) + "' is not supported by this CPU");
  return path;
}

}  // namespace

const char* lh_path_name(LhPath path) {
  switch (path) {
    case LhPath::scalar: return "scalar";
    case LhPath::sse: return "sse";
    case LhPath::avx2: return "avx2";
    case LhPath::avx512: return "avx512";
    case LhPath::best: return "best";
  }
  return "unknown";
}

std::optional<LhPath> parse_lh_path(std::string_view name) {
  for (LhPath path : {LhPath::scalar, LhPath::sse, LhPath::avx2, LhPath::avx512, LhPath::best})
    if (name == lh_path_name(path)) return path;
  return std::nullopt;
}

bool lh_path_available(LhPath path) {
  switch (path) {
    case LhPath::scalar:
    case LhPath::sse:
    case LhPath::best: return true;
    case LhPath::avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case LhPath::avx512: return __builtin_cpu_supports("avx512f");
  }
  return false;
}

ProductMatrixTerms product_matrix_terms(int visibility_order, int cosine_order) {
  ProductMatrixTerms terms;
  terms.visibility_order = visibility_order;
  terms.cosine_order = cosine_order;
  terms.lighting_order = visibility_order + cosine_order - 1;
  const int out_count = visibility_order * visibility_order, in_count = cosine_order * cosine_order;
  const int light_count = terms.lighting_order * terms.lighting_order;
  const GauntTensor& tensor = gaunt_tensor();
  const int limit = std::max(terms.lighting_order, std::max(visibility_order, cosine_order));
  for (std::size_t e = 0; e < tensor.order_end[limit]; ++e)
    gaunt_for_each_permutation(tensor.entries[e], out_count, in_count, light_count, [&](int i, int k, int j, double value) {
      terms.i.push_back(std::uint16_t(i));
      terms.k.push_back(std::uint16_t(k));
      terms.j.push_back(std::uint16_t(j));
      terms.value.push_back(float(value));
    });
  return terms;
}

LhTable::LhTable(const LhLayout& layout, int visibility_order, int cosine_order)
    : layout_(layout), visibility_order_(visibility_order), cosine_order_(cosine_order) {
  check_orders(visibility_order, cosine_order);
  row_stride_ = (std::size_t(visibility_order) * visibility_order * 3 + 15) / 16 * 16;
  layers_ = (std::size_t(visibility_order) * visibility_order + 3) / 4;
  layer_row_stride_ = (12 * layers_ + 15) / 16 * 16;
  terms_ = product_matrix_terms(visibility_order, cosine_order);
  const std::vector<float> directions = lh_texel_directions(layout);
  const std::vector<double> zonal = clamped_cosine_zonal(cosine_order);
  h_.resize(layout.texel_count() * std::size_t(cosine_order) * cosine_order);
  zonal_rotate_batch<float>(zonal.data(), cosine_order, directions.data(), layout.texel_count(), h_.data());
  const std::size_t K = std::size_t(cosine_order) * cosine_order, texels = layout.texel_count();
  h_transposed_.resize(h_.size());
  for (std::size_t t = 0; t < texels; ++t)
    for (std::size_t k = 0; k < K; ++k) h_transposed_[k * texels + t] = h_[t * K + k];
}

void LhTable::build_product_matrix(const float* lighting, float* matrix) const {
  const std::size_t rows = std::size_t(cosine_order_) * cosine_order_;
  std::fill(matrix, matrix + rows * row_stride_, 0.0f);
  for (std::size_t t = 0; t < terms_.value.size(); ++t) {
    float* row = matrix + std::size_t(terms_.k[t]) * row_stride_ + 3 * std::size_t(terms_.i[t]);
    const float* light = lighting + 3 * std::size_t(terms_.j[t]);
    const float v = terms_.value[t];
    row[0] += v * light[0];
    row[1] += v * light[1];
    row[2] += v * light[2];
  }
}

// M_L with its columns in the texture's order: column (colour * L + i / 4) * 4 + i % 4.
void LhTable::build_layer_matrix(const float* lighting, float* matrix) const {
  const std::size_t rows = std::size_t(cosine_order_) * cosine_order_;
  std::fill(matrix, matrix + rows * layer_row_stride_, 0.0f);
  for (std::size_t t = 0; t < terms_.value.size(); ++t) {
    const std::size_t i = terms_.i[t];
    float* row = matrix + std::size_t(terms_.k[t]) * layer_row_stride_ + (i / 4) * 4 + i % 4;
    const float* light = lighting + 3 * std::size_t(terms_.j[t]);
    const float v = terms_.value[t];
    for (std::size_t colour = 0; colour < 3; ++colour) row[colour * layers_ * 4] += v * light[colour];
  }
}

namespace {

// One block's rows (count x stride, groups of four floats in plane order) to the planes of
// RGBA texels, plane_stride texels from one plane's start to the next's, from texel `first`.
void scatter_float(const float* block, std::size_t count, std::size_t stride, std::size_t planes,
                   std::size_t plane_stride, std::size_t first, float* out) {
  for (std::size_t p = 0; p < planes; ++p) {
    float* plane = out + (p * plane_stride + first) * 4;
    for (std::size_t r = 0; r < count; ++r) std::memcpy(plane + r * 4, block + r * stride + p * 4, 16);
  }
}

void scatter_half_scalar(const float* block, std::size_t count, std::size_t stride, std::size_t planes,
                         std::size_t plane_stride, std::size_t first, std::uint16_t* out) {
  for (std::size_t p = 0; p < planes; ++p) {
    std::uint16_t* plane = out + (p * plane_stride + first) * 4;
    for (std::size_t r = 0; r < count; ++r)
      for (std::size_t lane = 0; lane < 4; ++lane) plane[r * 4 + lane] = float_to_half(block[r * stride + p * 4 + lane]);
  }
}

__attribute__((target("f16c"))) void scatter_half_f16c(const float* block, std::size_t count, std::size_t stride,
                                                       std::size_t planes, std::size_t plane_stride, std::size_t first,
                                                       std::uint16_t* out) {
  for (std::size_t p = 0; p < planes; ++p) {
    std::uint16_t* plane = out + (p * plane_stride + first) * 4;
    for (std::size_t r = 0; r < count; ++r) {
      const __m128i packed = _mm_cvtps_ph(_mm_loadu_ps(block + r * stride + p * 4), _MM_FROUND_TO_NEAREST_INT);
      _mm_storel_epi64(reinterpret_cast<__m128i*>(plane + r * 4), packed);
    }
  }
}

// Texels a block: 32 rows of at most 192 floats (order 8) is 24 KiB, inside the L1 cache.
constexpr std::size_t kLayerBlock = 32;

// Whether planes this many bytes apart keep clear of the offsets where the stores to the
// planes a kernel writes together slow one another (within 256 bytes of a multiple of 2 KiB).
bool planes_clear(std::size_t stride_bytes) {
  const std::size_t offset = stride_bytes % 2048;
  return offset >= 256 && offset <= 2048 - 256;
}

}  // namespace

std::size_t lh_upload_plane_stride(const LhLayout& layout, bool half) {
  // Planes 4 KiB apart (or 2 KiB: every other one) put the stores of the planes a kernel
  // writes together at the same offsets within their pages, and the CPU's stores then
  // queue on one another: on a 2-core AMD EPYC the AVX2 planes took 1.7-2x as long with a
  // stride 64 bytes or 2 KiB past a 4 KiB multiple, and 2.3-3.1x with the dual paraboloid's
  // 32 KiB planes packed, as with a stride 128 bytes to 1.5 KiB past one (docs/runtime.md).
  // Whole rows, so that the texture is filled from the buffer in one call
  // (GL_UNPACK_IMAGE_HEIGHT); rows of a multiple of 2 KiB cannot be padded so.
  const std::size_t row_bytes = std::size_t(layout.width) * (half ? 8 : 16);
  for (std::size_t rows = std::size_t(layout.height); rows <= std::size_t(layout.height) + 64; ++rows)
    if (planes_clear(rows * row_bytes)) return rows * std::size_t(layout.width);
  return layout.texel_count();
}

void LhTable::update_layers(const float* lighting, void* planes, bool half, LhPath path, std::size_t plane_stride) const {
  const LhPath chosen = resolve(path);
  const Kernel kernel = kernel_for(chosen);
  const int K = cosine_order_ * cosine_order_;
  thread_local std::vector<float> matrix, block;
  matrix.resize(std::size_t(K) * layer_row_stride_);
  build_layer_matrix(lighting, matrix.data());
  const std::size_t texels = layout_.texel_count(), count_planes = plane_count();
  if (plane_stride == 0) plane_stride = texels;
  if (plane_stride < texels) throw std::invalid_argument("update_layers: a plane stride below the table's texel count");
  // AVX2 and AVX-512 store each finished vector straight into its planes (converted there
  // for a half table); the other paths go through a block of rows that stays in L1
  if (chosen == LhPath::avx512) {  // over texels, blocks of 32; the rest over outputs
    const lh_kernels::LayerTarget target{planes, texels, count_planes, half, plane_stride};
    const std::size_t done =
        lh_kernels::avx512_layers_by_texel(h_transposed_.data(), K, matrix.data(), layer_row_stride_, target);
    if (done < texels) lh_kernels::avx512_layers(h_.data(), K, matrix.data(), layer_row_stride_, done, texels, target);
    return;
  }
  if (chosen == LhPath::avx2) {
    const lh_kernels::LayerTarget target{planes, texels, count_planes, half, plane_stride};
    const std::size_t done =
        planes_clear(plane_stride * (half ? 8 : 16))
            ? lh_kernels::avx2_layers_by_texel(h_transposed_.data(), K, matrix.data(), layer_row_stride_, target)
            : lh_kernels::avx2_layers_by_lane(h_transposed_.data(), K, matrix.data(), layer_row_stride_, target);
    if (done < texels) lh_kernels::avx2_layers(h_.data(), K, matrix.data(), layer_row_stride_, done, texels, target);
    return;
  }
  block.resize(kLayerBlock * layer_row_stride_);
  static const bool f16c = __builtin_cpu_supports("f16c");
  for (std::size_t first = 0; first < texels; first += kLayerBlock) {
    const std::size_t count = std::min(kLayerBlock, texels - first);
    kernel(h_.data() + first * std::size_t(K), K, matrix.data(), layer_row_stride_, 0, count, block.data());
    if (!half)
      scatter_float(block.data(), count, layer_row_stride_, count_planes, plane_stride, first, static_cast<float*>(planes));
    else if (f16c)
      scatter_half_f16c(block.data(), count, layer_row_stride_, count_planes, plane_stride, first,
                        static_cast<std::uint16_t*>(planes));
    else
      scatter_half_scalar(block.data(), count, layer_row_stride_, count_planes, plane_stride, first,
                          static_cast<std::uint16_t*>(planes));
  }
}

void LhTable::update(const float* lighting, float* out, LhPath path, int threads) const {
  const Kernel kernel = kernel_for(resolve(path));
  const int K = cosine_order_ * cosine_order_;
  // Per-thread scratch for M_L (at most 49 x 192 floats): no allocation per frame, and
  // concurrent updates from different threads do not share it.
  thread_local std::vector<float> matrix;
  matrix.resize(std::size_t(K) * row_stride_);
  build_product_matrix(lighting, matrix.data());
  const std::size_t texels = layout_.texel_count();
  if (threads <= 1) {
    kernel(h_.data(), K, matrix.data(), row_stride_, 0, texels, out);
    return;
  }
  std::vector<std::thread> workers;
  const std::size_t chunk = (texels + std::size_t(threads) - 1) / std::size_t(threads);
  for (int w = 0; w < threads; ++w) {
    const std::size_t begin = std::min(texels, chunk * std::size_t(w)), end = std::min(texels, begin + chunk);
    if (begin < end) workers.emplace_back(kernel, h_.data(), K, matrix.data(), row_stride_, begin, end, out);
  }
  for (std::thread& worker : workers) worker.join();
}

namespace {

// The terms of each (N, N_H), built once per process: pca_lighting_vectors runs every frame
// for every PCA and CPCA set, and building the terms (a walk over the Gaunt tensor) cost
// more than using them (51 sets of the per-mesh house: 4-7 ms a frame before).
const ProductMatrixTerms& shared_product_matrix_terms(int visibility_order, int cosine_order) {
  static std::once_flag built[kMaxVisibilityOrder + 1][8];
  static ProductMatrixTerms terms[kMaxVisibilityOrder + 1][8];
  std::call_once(built[visibility_order][cosine_order], [&] {
    terms[visibility_order][cosine_order] = product_matrix_terms(visibility_order, cosine_order);
  });
  return terms[visibility_order][cosine_order];
}

}  // namespace

void pca_lighting_vectors(const float* lighting, int visibility_order, int cosine_order, const float* vectors,
                          std::size_t count, float* out) {
  check_orders(visibility_order, cosine_order);
  const ProductMatrixTerms& terms = shared_product_matrix_terms(visibility_order, cosine_order);
  const std::size_t in_count = std::size_t(cosine_order) * cosine_order;
  const std::size_t coefficients = std::size_t(visibility_order) * visibility_order;
  // M_L densely first, [i][k][colour], once per call; then c_m[k][colour] = Σ_i b_m[i]
  // M_L[i][k][colour] per vector: N² N_H² 3 multiply-adds a vector instead of three per
  // Gaunt term (a CPCA set has K (M + 1) vectors)
  thread_local std::vector<float> matrix;
  matrix.assign(coefficients * in_count * 3, 0.0f);
  for (std::size_t t = 0; t < terms.value.size(); ++t) {
    const float* light = lighting + 3 * std::size_t(terms.j[t]);
    float* entry = matrix.data() + (std::size_t(terms.i[t]) * in_count + terms.k[t]) * 3;
    for (int c = 0; c < 3; ++c) entry[c] += terms.value[t] * light[c];
  }
  const std::size_t row = in_count * 3;
  std::fill(out, out + count * row, 0.0f);
  for (std::size_t m = 0; m < count; ++m) {
    float* c = out + m * row;
    for (std::size_t i = 0; i < coefficients; ++i) {
      const float b = vectors[m * coefficients + i];
      const float* entry = matrix.data() + i * row;
      for (std::size_t e = 0; e < row; ++e) c[e] += b * entry[e];
    }
  }
}

double lh_measure_store_bandwidth(std::size_t bytes) {
  std::vector<float> buffer((bytes + sizeof(float) - 1) / sizeof(float) + 16);
  const std::size_t size = buffer.size() * sizeof(float);
  // as many passes as make about 30 ms, after one to fault the pages in
  std::memset(buffer.data(), 0, size);
  const auto probe = std::chrono::steady_clock::now();
  std::memset(buffer.data(), 1, size);
  const double once = std::max(std::chrono::duration<double>(std::chrono::steady_clock::now() - probe).count(), 1e-7);
  const long passes = std::max(8L, long(0.03 / once));
  const auto start = std::chrono::steady_clock::now();
  for (long pass = 0; pass < passes; ++pass) {
    std::memset(buffer.data(), int(pass & 0x7f), size);
    asm volatile("" : : "r"(buffer.data()) : "memory");  // the stores are observed: not elided
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return double(size) * double(passes) / seconds / 1e9;
}

double lh_measure_fma_peak(LhPath path) {
  switch (resolve(path)) {
    case LhPath::avx512: return lh_kernels::fma_peak_avx512();
    case LhPath::avx2: return lh_kernels::fma_peak_avx2();
    default: return lh_kernels::fma_peak_sse();
  }
}

}  // namespace prt
