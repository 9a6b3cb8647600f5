// The visibility baker: per lightmap texel, the SH projection of binary visibility of the
// distant environment, traced with Embree 3 (docs/baker.md).
//
// Phases (src/), on the Embree scene and ray queries of pipeline/raytrace:
//   texel_raster      conservative raster of every triangle in lightmap space; each
//                     covered texel gets a sample at the centroid of the covered part of
//                     the triangle that covers most of it (optionally s x s sub-samples)
//   visibility_bake   sample placement (place_samples: short tangent-plane rays over the
//                     texel footprint push samples out of geometry; a back-face hit moves
//                     the sample in front of it), occlusion rays in 16-wide packets projected
//                     onto SH, and with them the classification (texels whose first rays
//                     mostly hit back faces are invalid: only the blocked ones are traced
//                     again for their nearest hit); visibility at points (vertex sets)
//   lightmap_filter   charts, dilation of invalid texels and gutters, seam stitching
//
// Conventions: lightmap texel (x, y) is row-major with y = 0 first and covers
// u in [x/W, (x+1)/W], v in [y/H, (y+1)/H] (docs/bundle-format.md); front faces are
// counter-clockwise (glTF); coefficients are world space (docs/sh-conventions.md).
// Same inputs and seed give bit-identical outputs for any thread count.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "prt_raytrace/albedo.h"
#include "prt_raytrace/mesh.h"
#include "prt_raytrace/prebuilt_scene.h"

namespace prt::baker {

using raytrace::PrebuiltScene;
using raytrace::SceneAlbedo;
using raytrace::TriangleMesh;


// How the seam system is solved (lightmap_filter.cpp): per connected component by sparse
// LDL^T (the default), or by the earlier whole-system conjugate gradients (a reference).
enum class SeamSolver { direct, conjugate_gradient };

struct BakeSettings {
  int lightmap_width = 0, lightmap_height = 0;
  int visibility_order = 4;           // 2..8
  int rays_per_texel = 256;           // K (with noise_tolerance: the most a texel traces)
  // > 0: adaptive ray counts. A texel traces 64, 128, 256, ... rays (each a prefix of its
  // sequence) and stops at the first count n (256 at the least) where its cosine-weighted
  // visibility E_n = (2 pi / n) Σ V(w_k) max(0, n_g . w_k) (its shading under uniform light)
  // moved by at most noise_tolerance x max(E_n, 0.1 pi) over each of the last two doublings
  // (n / 4 -> n / 2 -> n); at K rays at the latest.
  float noise_tolerance = 0.0f;
  std::uint32_t seed = 0;
  int supersamples = 1;               // s: s x s sub-samples per texel
  float bias_scale = 1.0f;            // multiplies the ray-origin offset
  bool push_out = true;               // move samples out of geometry
  int classification_rays = 64;       // intersect rays per texel (<= rays_per_texel)
  float invalid_threshold = 0.5f;     // back-face hit fraction above which a texel is invalid
  int gutter = 2;                     // texels of dilation into gutters
  bool stitch_seams = true;
  float seam_regularization = 1e-3f;  // weight keeping stitched texels near their baked values
  SeamSolver seam_solver = SeamSolver::direct;
  // direct solver: a component with more unknowns than this is solved by conjugate gradients
  // preconditioned with an incomplete Cholesky factor instead of LDL^T, whose fill-in grows
  // past minutes on large components (lightmap_filter.cpp)
  int seam_direct_limit = 8192;
  // ... and a larger component still is, when the symbolic analysis predicts at most this many
  // multiply-adds for its factor (Σ_j c_j², c_j the entries of column j of L): the seam network
  // of a terrain cut into parts is one long, thin component that factorises in a fraction of a
  // second, where conjugate gradients take minutes; 0: never by this rule
  double seam_direct_work = 2e9;
  int threads = 0;                    // 0: all cores
  std::string embree_config;          // passed to rtcNewDevice
  // Lightmap pages: when triangle_pages is given (one entry per triangle), only the
  // triangles of `page` are rasterised and stitched into this lightmap; every triangle
  // still occludes. Empty: every triangle is in the lightmap.
  std::vector<std::uint32_t> triangle_pages;
  std::uint32_t page = 0;
};

// Whether triangle t is rasterised into the lightmap `settings` bakes.
inline bool bakes_triangle(const BakeSettings& settings, std::size_t t) {
  return settings.triangle_pages.empty() || settings.triangle_pages[t] == settings.page;
}

struct BakeStats {
  std::uint64_t covered_texels = 0, valid_texels = 0, invalid_texels = 0, unfilled_texels = 0;
  std::uint64_t pushed_samples = 0, samples = 0;
  std::uint64_t occlusion_rays = 0, classification_rays = 0, placement_rays = 0;
  std::uint64_t degenerate_uv_triangles = 0, nan_triangles = 0;
  std::uint64_t seam_edges = 0, seam_constraints = 0;
  // texels in the bilinear footprints of two charts (a lookup in one reads the other's values):
  // 0 for a packing whose gutters keep footprints apart
  std::uint64_t shared_footprint_texels = 0;
  std::uint64_t footprint_texels = 0;  // texels some lookup inside a triangle reads (covered ones included)
  double seam_mismatch_before = 0.0, seam_mismatch_after = 0.0;  // RMS of bilinear differences
  double raster_seconds = 0, placement_seconds = 0, classification_seconds = 0, occlusion_seconds = 0,
         filter_seconds = 0, total_seconds = 0;
};

struct BakeResult {
  int width = 0, height = 0, coefficient_count = 0;
  std::vector<float> coefficients;     // H x W x N^2
  std::vector<std::uint8_t> validity;  // H x W: 1 valid sample
  std::vector<std::uint8_t> coverage;  // H x W: 1 covered by some triangle
  std::vector<std::int32_t> charts;    // H x W: chart id of the texel (-1 none)
  std::vector<float> sample_positions; // H x W x 3 (first sub-sample; NaN where uncovered)
  std::vector<float> sample_normals;   // H x W x 3 (geometric normal of the owner)
  BakeStats stats;
};

// The bilinear footprints of a lightmap's charts (lightmap_filter.cpp), from the mesh's
// lightmap UVs and indices alone (its positions are not read), without a bake: texels that
// some lookup inside a triangle of the lightmap's page reads, and those that lookups in two
// charts read (charts as the bake's raster finds them). Of `settings` it reads the lightmap
// size, triangle_pages, page and threads. The unwrap checks its packings with it.
struct FootprintStats {
  std::uint64_t footprint_texels = 0, shared_footprint_texels = 0;
};
FootprintStats footprint_stats(const TriangleMesh& mesh, const BakeSettings& settings);

// Progress of a running bake, readable from another thread: `done` of `total` work
// units (texels per pass), and a cancel flag checked between tiles (bake_visibility
// then throws std::runtime_error("bake cancelled")).
struct BakeProgress {
  std::atomic<std::uint64_t> done{0}, total{0};
  std::atomic<int> phase{0};  // 0 raster, 1 placement, 3 occlusion (with the classification), 4 filters, 5 finished
  std::atomic<bool> cancel{false};
};

// Throws std::invalid_argument for bad input, std::runtime_error for Embree errors.
// `prebuilt`: the scene to trace, built once for several bakes of this mesh (a paged
// lightmap's pages); it must have been built from the mesh's positions and indices and
// settings.embree_config (std::invalid_argument otherwise). The bits do not depend on it.
BakeResult bake_visibility(const TriangleMesh& mesh, const BakeSettings& settings, BakeProgress* progress = nullptr,
                           const PrebuiltScene* prebuilt = nullptr);

// Visibility at given points, for a vertex representation set (format 1.5: raw visibility a
// vertex, interpolated across each triangle): at point p with normal n, the SH projection of
// binary visibility the lightmap bake computes at a texel sample, v_i = (2 pi / n) Σ_k V(w_k)
// y_i(w_k), from p offset along n, with the point's own ray sequence (point number p, `seed`)
// and adaptive counts under noise_tolerance. Of `settings` it reads visibility_order,
// rays_per_texel (rays per point), seed, noise_tolerance, bias_scale, threads and
// embree_config. No placement or classification: a point has no texel footprint to push out
// of geometry and no neighbours to dilate from. The mesh needs no lightmap UVs. Progress:
// points done (phase 3), then phase 5. Same inputs give the same bits for any thread count.
// `prebuilt` as for bake_visibility.
struct PointBakeResult {
  int coefficient_count = 0;
  std::vector<float> coefficients;  // count x N^2
  std::uint64_t occlusion_rays = 0;
  double seconds = 0;
};
PointBakeResult bake_point_visibility(const TriangleMesh& mesh, const float* positions, const float* normals,
                                      std::size_t count, const BakeSettings& settings, BakeProgress* progress = nullptr,
                                      const PrebuiltScene* prebuilt = nullptr);

// Raw throughput reference for the benchmark: the same rays as the occlusion pass
// (same samples, directions, offsets and tiles, in the same 16-wide rtcOccluded16
// packets), traced and counted, nothing else. Returns rays per second; `rays` receives the count.
double raw_occlusion_throughput(const TriangleMesh& mesh, const BakeSettings& settings, std::uint64_t* rays);

// Indirect light (docs/baker.md, "Indirect light"): for every valid texel x of a baked
// lightmap, at its sample position with its geometric normal n_g, the order-3 world-SH transfer
// of the light that reaches x after 1..B diffuse bounces, per colour c:
//
//   D_j(x)         = 1/π ∫ Y_j(ω) V(x, ω) max(n_g·ω, 0) dω                          (direct, no albedo)
//   T^1_cj(x)      = 1/π ∫ (1 − V(x, ω)) a_c(y) D_j(y) max(n_g·ω, 0) dω              (one bounce)
//   T^(b+1)_cj(x)  = 1/π ∫ (1 − V(x, ω)) a_c(y) (D_j(y) + T^b_cj(y)) max(n_g·ω, 0) dω
//
// y the first surface along ω (diffuse, two-sided), a its albedo (SceneAlbedo). Under a distant
// lighting with SH coefficients L_cj (order 3 or more) the bounced S at x is Σ_j L_cj T^B_cj(x),
// the same quantity the Monte Carlo reference adds with its bounces (up to the order-3 cut of
// the lighting seen by D). Estimated with K cosine-distributed rays per texel, the same
// scrambled-Sobol directions in every pass (a sequence per texel: thread-independent); D and T
// at a hit are read from the lightmap at the hit's lightmap UV, bilinear over the valid texels
// of the four around it (a hit with none valid counts as unlit: `unlit_hits`). Only for an
// unpaged lightmap: every triangle's lightmap UVs address this lightmap.
struct IndirectSettings {
  int rays_per_texel = 128;   // K
  int bounces = 1;            // B: 1..64
  std::uint32_t seed = 0;
  float bias_scale = 1.0f;
  int threads = 0;            // 0: all cores
  std::string embree_config;
};

struct IndirectResult {
  int width = 0, height = 0;
  std::vector<float> direct;    // H x W x 9: D_j
  std::vector<float> transfer;  // H x W x 3 x 9: T^B_cj, colour-major
  std::uint64_t rays = 0, unlit_hits = 0, hits = 0;
  double seconds = 0;
};

// `sample_positions`, `sample_normals` (H x W x 3) and `validity` (H x W) are a bake's
// (BakeResult); the mesh needs its lightmap UVs. Progress: texels per pass (phase 3), then
// phase 5. Throws std::invalid_argument for bad input, std::runtime_error for Embree errors
// and "bake cancelled".
IndirectResult bake_indirect(const TriangleMesh& mesh, const SceneAlbedo& albedo, const float* sample_positions,
                             const float* sample_normals, const std::uint8_t* validity, int width, int height,
                             const IndirectSettings& settings, BakeProgress* progress = nullptr);

}  // namespace prt::baker
