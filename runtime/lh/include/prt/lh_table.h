// The per-frame lighting x clamped-cosine table ("LHn texture", docs/design.md section 1).
//
//     LH_i(n) = Σ_k M_L[i][k] h_k(n),   M_L[i][k] = Σ_j Γ_ijk L_j
//
// with i < N² (visibility order N), k < N_H² (cosine order N_H, default 3) and the lighting
// L of order N + N_H - 1, the order at which M_L h(n) is exact for the truncated cosine.
// h(n) for every table texel is constant and tabulated once; per frame only M_L changes,
// so an update is: build M_L (three colours) from the lighting, then one small matrix
// product, texels x N_H² times N_H² x (3 N²). That product is the hot loop, with a scalar
// reference and SSE, AVX2/FMA and AVX-512 paths chosen at run time by what the CPU has.
//
// Output layout: per texel a row of `row_stride` floats, coefficient-major with the three
// colours interleaved (i * 3 + colour); the row is zero padded to a multiple of 16 floats.
//
// The PCA path needs no table: c_m = M_L^T b_m for the mean and each basis vector is an
// N_H²-coefficient (irradiance-like) RGB function that the shader evaluates at n.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <string>
#include <vector>

#include "prt/lh_parameterization.h"

namespace prt {

enum class LhPath { scalar, sse, avx2, avx512, best };

const char* lh_path_name(LhPath path);  // "scalar", "sse", "avx2", "avx512", "best"
std::optional<LhPath> parse_lh_path(std::string_view name);
bool lh_path_available(LhPath path);  // scalar and sse always; avx2 needs AVX2+FMA; avx512 needs AVX-512F

// The plane stride (texels, whole rows of the layout) an upload buffer should give the LH
// table's planes (LhTable::update_layers): the packed one, height rows, unless that puts
// planes within 256 bytes of a multiple of 2 KiB apart, where the stores to the planes a
// kernel writes together slow one another; then the fewest rows more that do not.
std::size_t lh_upload_plane_stride(const LhLayout& layout, bool half);

// Expanded Gaunt entries of M_L for one (N, N_H): M[i][k] += value * L[j].
struct ProductMatrixTerms {
  int visibility_order = 0, cosine_order = 0, lighting_order = 0;
  std::vector<std::uint16_t> i, k, j;
  std::vector<float> value;
};
ProductMatrixTerms product_matrix_terms(int visibility_order, int cosine_order);

class LhTable {
 public:
  LhTable(const LhLayout& layout, int visibility_order, int cosine_order = 3);

  const LhLayout& layout() const { return layout_; }
  int visibility_order() const { return visibility_order_; }
  int cosine_order() const { return cosine_order_; }
  int lighting_order() const { return terms_.lighting_order; }
  std::size_t row_stride() const { return row_stride_; }
  std::size_t texel_count() const { return layout_.texel_count(); }
  const std::vector<float>& cosine_basis() const { return h_; }  // texels x N_H²

  // M_L as the kernel's right-hand side: N_H² rows of row_stride floats (i * 3 + colour).
  // lighting: lighting_order² x 3 (RGB), row-major.
  void build_product_matrix(const float* lighting, float* matrix) const;

  // out: texel_count x row_stride. threads <= 1 runs on the calling thread; the split of
  // texels between threads does not change any value.
  void update(const float* lighting, float* out, LhPath path = LhPath::best, int threads = 1) const;

  // The update written straight in the texture's layout, once: plane_count() planes
  // p = colour * L + g (L = ceil(N²/4)) of texel_count RGBA texels, lane l holding
  // coefficient 4g + l (zero past N²), as float32, or as IEEE half (F16C where the CPU has
  // it) when `half`. Blocks of texels go through the kernel into a scratch row block that
  // stays in the L1 cache and are scattered from there, so the full row table is never
  // stored. Every value equals update()'s (the same kernel sums), rounded to half if asked.
  // Plane p starts p * plane_stride texels into `planes` (0: texel_count, packed); the
  // texels between a plane's end and the next plane are not written.
  void update_layers(const float* lighting, void* planes, bool half, LhPath path = LhPath::best,
                     std::size_t plane_stride = 0) const;
  std::size_t plane_count() const { return 3 * layers_; }

 private:
  LhLayout layout_;
  int visibility_order_, cosine_order_;
  std::size_t row_stride_;
  std::size_t layers_;             // ceil(N² / 4)
  std::size_t layer_row_stride_;   // 12 L rounded up to a multiple of 16: the layer-ordered rows
  ProductMatrixTerms terms_;
  std::vector<float> h_transposed_;  // N_H² x texels: the AVX2 and AVX-512 layers kernels run over texels
  void build_layer_matrix(const float* lighting, float* matrix) const;
  std::vector<float> h_;
};

// PCA path: c_m = M_L^T b_m for every row of `vectors` (count x N², e.g. the mean then
// the basis), out count x N_H² x 3.
void pca_lighting_vectors(const float* lighting, int visibility_order, int cosine_order, const float* vectors,
                          std::size_t count, float* out);

// Measured single-thread arithmetic throughput of a path's own instruction mix (GFLOP/s):
// SSE multiply then add into the accumulator, AVX2 and AVX-512 FMA, each with enough
// independent accumulators for latency x ports; for the benchmark's roofline.
double lh_measure_fma_peak(LhPath path);
// Measured single-thread store bandwidth (GB/s) into a buffer of `bytes` (memset, the
// fastest stores the library has), so the roofline's other side at the table's own size.
double lh_measure_store_bandwidth(std::size_t bytes);

}  // namespace prt
