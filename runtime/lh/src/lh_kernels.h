// Kernels of the LH update: out[t][o] = Σ_k h[t][k] B[k][o] for texels [begin, end),
// o < stride (a multiple of 16), k < K. One translation unit per instruction set, each
// compiled with its own flags; the caller checks the CPU before calling.
#pragma once

#include <cstddef>

namespace prt::lh_kernels {

// The texture's planes as a kernel's output (LhTable::update_layers): outputs o..o+3 of
// texel t go to plane o / 4, if below plane_count, at texel t: four floats, or four IEEE
// halves when `half`. The matrix's columns are in that order (plane-major groups of four).
// Plane p starts p * plane_stride texels into `planes` (plane_stride >= texels: an upload
// buffer pads its planes, LhTable::upload_plane_stride).
struct LayerTarget {
  void* planes;
  std::size_t texels, plane_count;
  bool half;
  std::size_t plane_stride;
};

void scalar(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out);
void sse(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out);
void avx2(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out);
void avx512(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end, float* out);
// The same products stored straight into the planes (the half conversion in the store).
void avx2_layers(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end,
                 const LayerTarget& target);
void avx512_layers(const float* h, int K, const float* B, std::size_t stride, std::size_t begin, std::size_t end,
                   const LayerTarget& target);
// The planes vectorised over texels instead of outputs, from the cosine basis transposed
// (hT: K rows of target.texels floats): texels [0, 32 floor(texels / 32)), returns how many
// it did (the caller finishes the rest with avx512_layers). The same FMA chain per output
// as avx512_layers, so the same bits.
std::size_t avx512_layers_by_texel(const float* hT, int K, const float* B, std::size_t stride,
                                   const LayerTarget& target);
// The same with AVX2, texels [0, 8 floor(texels / 8)) (the caller finishes with avx2_layers),
// three planes at a time: for planes whose starts are clear of 2 KiB multiples apart
// (lh_upload_plane_stride's rule).
std::size_t avx2_layers_by_texel(const float* hT, int K, const float* B, std::size_t stride, const LayerTarget& target);
// The same one plane at a time, texels [0, 16 floor(texels / 16)): for planes packed 2 KiB
// multiples apart, where stores to three planes at once queue on one another.
std::size_t avx2_layers_by_lane(const float* hT, int K, const float* B, std::size_t stride, const LayerTarget& target);

// Seconds-independent peak probes: GFLOP/s of back-to-back independent FMAs (or
// multiply + add for SSE) on one thread.
double fma_peak_sse();
double fma_peak_avx2();
double fma_peak_avx512();

}  // namespace prt::lh_kernels
