// Monte Carlo ground truth of what the runtime approximates (docs/design.md, section 3 and docs/accuracy.md): at a
// surface point x with geometric normal n_g and normal-mapped shading normal n_s,
//
//   S(x) = 1/pi ∫ L(w) V(x, w) [n_g . w > 0] max(n_s . w, 0) dw,    I = albedo * S,
//
// with V the exact Embree visibility of the scene, the surface itself blocking everything
// below its geometric horizon, and L a distant lat-long environment (sh_projection.h's
// y_up convention, row 0 at +Y, piecewise constant per texel: the function the SH
// projection integrates) plus an optional small distant disc (the sun) of irradiance E_sun
// at normal incidence from direction s, added as E_sun V(x, s) max(n_s . s, 0) / pi.
//
// Estimator: per iteration one cosine-weighted direction about n_s and one direction drawn
// from the environment's luminance x texel solid angle (a row marginal and per-row
// conditionals, uniform in solid angle inside the texel), combined with the balance
// heuristic (Veach 1997). Each point's stream is seeded from (point index, seed) with
// independent pseudo-random numbers, so results do not depend on the thread count, and
// the standard error is the iid one: sqrt(sample variance of the iterations / N).
//
// Diffuse inter-reflection (GroundTruthSettings::bounces > 0, SceneAlbedo given): the light
// arriving from a surface is its outgoing radiance albedo(y) S(y), so S solves
//
//   S(x) = 1/pi ∫ [ L(w) V(x, w) + (1 - V(x, w)) albedo(y) S(y) ] [n_g . w > 0] max(n . w, 0) dw,
//
// y the first hit along w. The cosine direction of each iteration that is blocked becomes a
// path: at each hit y (two-sided, its face normal turned towards the ray) the path takes
// albedo(y) into its throughput and estimates S(y)'s environment and sun terms there as at x
// (the same two strategies and balance heuristic, plus a sun shadow ray), then goes on along a
// cosine direction about the face normal. Russian roulette after three bounces keeps it
// unbiased (survival q = min(0.95, largest throughput component), throughput / q), and a path
// stops after `bounces` hits. Bounce random numbers come from a second stream per point, so
// albedo 0 (or bounces 0) gives the direct-only estimate bit for bit.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "prt_raytrace/albedo.h"
#include "prt_raytrace/mesh.h"

namespace prt::ground_truth {

using raytrace::AlbedoMaterial;
using raytrace::AlbedoTexture;
using raytrace::SceneAlbedo;
using raytrace::TriangleMesh;

struct Environment {
  const float* rgb = nullptr;  // height x width x 3 radiance
  int width = 0, height = 0;   // width = 2 height
  bool has_sun = false;
  float sun_direction[3] = {0, 1, 0};   // unit, towards the sun
  float sun_irradiance[3] = {0, 0, 0};  // radiance x solid angle of the disc
};

struct GroundTruthSettings {
  int samples = 256;          // iterations per point (two rays each)
  int bounces = 0;            // diffuse bounces per path: 0 = direct light only
  const SceneAlbedo* albedo = nullptr;  // required when bounces > 0
  std::uint32_t seed = 0;
  float bias_scale = 1.0f;    // ray-origin offset, as in the bake
  int threads = 0;            // 0: all cores (at most raytrace::kMaxThreads)
  std::string embree_config;
  // Checked before each point; when set, ground_truth_shading throws
  // std::runtime_error("ground truth cancelled").
  const std::atomic<bool>* cancel = nullptr;
};

struct GroundTruthResult {
  std::vector<float> mean, standard_error;  // count x 3 each: S per colour
  std::uint64_t rays = 0;
  double seconds = 0;
};

// Throws std::invalid_argument for bad input and std::runtime_error for Embree errors.
GroundTruthResult ground_truth_shading(const TriangleMesh& mesh, const float* positions, const float* geometric_normals,
                                       const float* shading_normals, std::size_t count, const Environment& environment,
                                       const GroundTruthSettings& settings);

}  // namespace prt::ground_truth
