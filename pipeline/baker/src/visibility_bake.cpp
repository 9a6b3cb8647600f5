// The passes that trace rays: sample placement, classification, occlusion.
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "prt_raytrace/embree_scene.h"
#include "prt_raytrace/ray_tracer.h"
#include "prt_raytrace/geometry.h"
#include "lightmap_filter.h"
#include "prt/limits.h"
#include "prt/sh.h"
#include "prt_baker/baker.h"
#include "prt_raytrace/sample_sequence.h"
#include "prt_raytrace/threads.h"
#include "texel_raster.h"

namespace prt::baker {

using namespace raytrace;  // Vec3, Tracer, the sample sequences, the Embree scene
namespace {

constexpr float kTwoPi = 6.283185307179586f;
constexpr double kPi = 3.141592653589793;
constexpr int kTile = 8;    // texels per tile side
constexpr int kBatch = 64;  // rays generated, then traced in packets, per step

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void validate(const TriangleMesh& mesh, const BakeSettings& s) {
  auto require = [](bool ok, const std::string& message) {
    if (!ok) throw std::invalid_argument("bake: " + message);
  };
  require(mesh.positions && mesh.normals && mesh.lightmap_uvs && mesh.indices, "mesh arrays are missing");
  require(mesh.vertex_count > 0 && mesh.triangle_count > 0, "mesh has no vertices or no triangles");
  require(mesh.vertex_count < (std::size_t(1) << 32) && mesh.triangle_count < (std::size_t(1) << 31), "mesh too large");
  for (std::size_t i = 0; i < mesh.triangle_count * 3; ++i)
    require(mesh.indices[i] < mesh.vertex_count, "index " + std::to_string(mesh.indices[i]) + " out of range");
  require(s.lightmap_width >= 1 && s.lightmap_height >= 1 && s.lightmap_width <= kMaxTextureSize &&
              s.lightmap_height <= kMaxTextureSize,
          "lightmap size must be 1.." + std::to_string(kMaxTextureSize) + " per side");
  require(s.visibility_order >= kMinVisibilityOrder && s.visibility_order <= kMaxVisibilityOrder,
          "visibility order must be " + std::to_string(kMinVisibilityOrder) + ".." + std::to_string(kMaxVisibilityOrder));
  require(s.rays_per_texel >= 1 && s.rays_per_texel <= (1 << 20), "rays per texel must be 1..2^20");
  require(s.supersamples >= 1 && s.supersamples <= 8, "supersamples must be 1..8");
  require(std::isfinite(s.noise_tolerance) && s.noise_tolerance >= 0.0f && s.noise_tolerance <= 1.0f,
          "noise tolerance must be in [0, 1]");
  require(s.classification_rays >= 0 && s.classification_rays <= s.rays_per_texel,
          "classification rays must be 0..rays_per_texel");
  require(s.invalid_threshold >= 0.0f && s.invalid_threshold <= 1.0f, "invalid threshold must be in [0, 1]");
  require(std::isfinite(s.bias_scale) && s.bias_scale > 0.0f, "bias scale must be a positive number");
  require(s.gutter >= 0 && s.gutter <= 64, "gutter must be 0..64 texels");
  require(s.threads >= 0 && s.threads <= kMaxThreads,
          "threads must be 0 (every core) to " + std::to_string(kMaxThreads));
  require(std::isfinite(s.seam_regularization) && s.seam_regularization > 0.0f, "seam regularization must be > 0");
  require(s.triangle_pages.empty() || s.triangle_pages.size() == mesh.triangle_count,
          "triangle pages must be empty or one per triangle");
}

// Sub-samples of one lightmap texel that some triangle covers.
struct TexelSamples {
  const TexelSample* sample[64];
  int count = 0;
};

TexelSamples texel_samples(const RasterResult& raster, int supersamples, int x, int y) {
  TexelSamples result;
  for (int sy = 0; sy < supersamples; ++sy)
    for (int sx = 0; sx < supersamples; ++sx) {
      const TexelSample& s = raster.samples[std::size_t(y * supersamples + sy) * raster.width + x * supersamples + sx];
      if (s.triangle >= 0) result.sample[result.count++] = &s;
    }
  return result;
}

Vec3 hemisphere_direction(const TexelSequence& sequence, std::uint32_t index, Vec3 n, Vec3 t, Vec3 b) {
  float u0, u1;
  sequence.point(index, &u0, &u1);
  // Uniform in solid angle over the hemisphere: cos(theta) = u0 (not cosine-warped).
  const float z = u0, r = std::sqrt(std::max(0.0f, 1.0f - z * z)), phi = kTwoPi * u1;
  return t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + n * z;
}

template <class Body>
void for_each_tile(const BakeSettings& settings, BakeProgress* progress, Body&& body) {
  const int tiles_x = (settings.lightmap_width + kTile - 1) / kTile;
  const int tiles_y = (settings.lightmap_height + kTile - 1) / kTile;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y, 1), [&](const tbb::blocked_range<int>& range) {
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      if (progress && progress->cancel.load(std::memory_order_relaxed)) return;
      const int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
      const int x1 = std::min(settings.lightmap_width, x0 + kTile), y1 = std::min(settings.lightmap_height, y0 + kTile);
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) body(x, y);
      if (progress) progress->done.fetch_add(std::uint64_t(x1 - x0) * (y1 - y0), std::memory_order_relaxed);
    }
  });
  if (progress && progress->cancel.load()) throw std::runtime_error("bake cancelled");
}

// Every lightmap texel some triangle covers, tile by tile: body(texel index, its
// sub-samples, its ray sequence).
template <class Body>
void for_each_covered_texel(const BakeSettings& settings, BakeProgress* progress, const RasterResult& raster,
                            Body&& body) {
  for_each_tile(settings, progress, [&](int x, int y) {
    const TexelSamples subs = texel_samples(raster, settings.supersamples, x, y);
    if (subs.count == 0) return;
    const std::uint64_t texel = std::uint64_t(y) * settings.lightmap_width + x;
    body(texel, subs, TexelSequence(texel, settings.seed));
  });
}

// Move a sample out of geometry: tangent-plane rays over the texel footprint; the
// nearest back-face hit moves the sample just in front of that face.
bool push_out(const Tracer& tracer, TexelSample& sample, float bias_scale) {
  Vec3 t, b;
  tangent_frame(sample.normal, &t, &b);
  const Vec3 origin = offset_ray_origin(sample.position, sample.normal, bias_scale);
  const float reach = sample.texel_size * 0.7072f;  // half the texel diagonal
  float nearest = std::numeric_limits<float>::infinity();
  Vec3 moved{};
  for (int k = 0; k < 8; ++k) {
    const float angle = kTwoPi * k / 8.0f;
    const Vec3 direction = t * std::cos(angle) + b * std::sin(angle);
    Vec3 face;
    const float hit = tracer.intersect(origin, direction, reach, &face);
    if (hit < nearest && dot(direction, face) > 0.0f) {
      nearest = hit;
      moved = offset_ray_origin(origin + direction * hit, face, bias_scale);
    }
  }
  if (!std::isfinite(nearest)) return false;
  sample.position = moved;
  return true;
}

// The occlusion pass's rays [first_ray, end_ray) of one texel: directions from its
// sequence, dealt round-robin to its sub-samples, traced in batches; visit(directions,
// blocked, n) sees each batch. Shared by the bake and the raw-throughput reference so both trace the
// very same rays.
template <class Visit>
void trace_occlusion(const Tracer& tracer, const TexelSequence& sequence, const TexelSamples& subs,
                     const BakeSettings& settings, int first_ray, int end_ray, Visit&& visit) {
  Vec3 frames[64][3], origins[64];
  for (int i = 0; i < subs.count; ++i) {
    frames[i][0] = subs.sample[i]->normal;
    tangent_frame(frames[i][0], &frames[i][1], &frames[i][2]);
    origins[i] = offset_ray_origin(subs.sample[i]->position, frames[i][0], settings.bias_scale);
  }
  for (int first = first_ray; first < end_ray; first += kBatch) {
    const int n = std::min(kBatch, end_ray - first);
    Vec3 ray_origins[kBatch], directions[kBatch];
    std::uint8_t blocked[kBatch];
    for (int j = 0; j < n; ++j) {
      const int k = first + j, i = k % subs.count;
      ray_origins[j] = origins[i];
      directions[j] = hemisphere_direction(sequence, std::uint32_t(k), frames[i][0], frames[i][1], frames[i][2]);
    }
    tracer.occluded_batch(ray_origins, directions, n, blocked);
    visit(directions, blocked, n);
  }
}

// Whether the nearest surface along a ray is seen from behind (the classification's test).
bool back_face(const Tracer& tracer, Vec3 origin, Vec3 direction) {
  Vec3 face;
  const float hit = tracer.intersect(origin, direction, std::numeric_limits<float>::infinity(), &face);
  return std::isfinite(hit) && dot(direction, face) > 0.0f;
}

// The classification's verdict: most of the first `classify` rays see back faces.
bool inside_geometry(int back_faces, int classify, const BakeSettings& settings) {
  return float(back_faces) / float(classify) > settings.invalid_threshold;
}

struct OcclusionResult {
  int traced = 0;           // occlusion rays n
  int back_faces = 0;       // of the first `classify` rays, those whose nearest hit is a back face
  int intersect_rays = 0;   // closest-hit rays that took
};

// The occlusion rays of one texel or point projected onto SH: writes v_i = (2 pi / n)
// Σ_k V(w_k) y_i(w_k) to `out`; n is K, or with noise_tolerance the first of 64, 128, ...
// (<= K) at which the sample's cosine-weighted visibility E_n settled over two doublings in
// a row. It also classifies the sample by its first `classify` rays (k < classify), with no
// pass of its own: classification ray k is occlusion ray k (the same sub-sample, origin and
// direction of the texel's sequence), so a ray the occlusion test found open hits nothing,
// and only the blocked ones are traced again for their nearest hit (in 16-wide packets).
// A sample they find inside geometry stops there (n is then the classification rays,
// rounded up to a batch): it is dilated from its neighbours, whatever it traces.
OcclusionResult project_occlusion(const Tracer& tracer, const TexelSequence& sequence, const TexelSamples& subs,
                                  const BakeSettings& settings, const ShEvaluator<float>& evaluate, int classify,
                                  float* out) {
  const int count = settings.visibility_order * settings.visibility_order;
  const bool adaptive = settings.noise_tolerance > 0.0f;
  float accumulator[64] = {0};
  float basis[64];
  const Vec3 normal = subs.sample[0]->normal;
  auto origin_of = [&](int k) {
    const TexelSample& s = *subs.sample[k % subs.count];
    return offset_ray_origin(s.position, s.normal, settings.bias_scale);
  };
  OcclusionResult result;
  double cosine_sum = 0.0, settled_before = -1.0;
  int settled = 0;
  int traced = 0, end = adaptive ? std::min(kBatch, settings.rays_per_texel) : settings.rays_per_texel;
  // A fixed count stops first where the classification rays end (a whole batch, so the
  // batches, and the sums, are those of one pass): a texel they find inside geometry is
  // dilated from its neighbours later, and the rest of its rays would be thrown away (the
  // terrain under a level's buildings: a fifth of its texels).
  if (!adaptive && classify > 0 && classify < end) end = std::min(end, (classify + kBatch - 1) / kBatch * kBatch);
  for (;;) {
    int ray = traced;  // the number of the batch's first ray
    trace_occlusion(tracer, sequence, subs, settings, traced, end,
                    [&](const Vec3* directions, const std::uint8_t* blocked, int n) {
      Vec3 origins[kBatch], again[kBatch];
      int retrace = 0;
      for (int j = 0; j < n; ++j) {
        if (blocked[j]) {
          if (ray + j < classify) origins[retrace] = origin_of(ray + j), again[retrace++] = directions[j];
          continue;
        }
        evaluate(directions[j].x, directions[j].y, directions[j].z, basis);
        for (int c = 0; c < count; ++c) accumulator[c] += basis[c];
        if (adaptive) cosine_sum += std::max(0.0f, dot(directions[j], normal));
      }
      if (retrace) {
        Tracer::Hit hits[kBatch];
        std::uint8_t found[kBatch];
        tracer.closest_hit_batch(origins, again, retrace, hits, found);
        for (int j = 0; j < retrace; ++j) result.back_faces += found[j] && dot(again[j], hits[j].face_normal) > 0.0f;
        result.intersect_rays += retrace;
      }
      ray += n;
    });
    traced = end;
    if (classify > 0 && traced >= classify && inside_geometry(result.back_faces, classify, settings)) break;
    if (traced >= settings.rays_per_texel) break;
    if (!adaptive) {
      end = settings.rays_per_texel;
      continue;
    }
    // E_n against E_{n/2}: nested prefixes of one low-discrepancy sequence, so their
    // difference bounds the error left at n/2 and, converging, overestimates it at n.
    const double estimate = kTwoPi * cosine_sum / traced;
    const double scale = std::max(estimate, 0.1 * kPi);
    settled = settled_before >= 0.0 && std::abs(estimate - settled_before) <= settings.noise_tolerance * scale
                  ? settled + 1 : 0;
    if (settled == 2) break;  // two doublings in a row: one by chance is not enough
    settled_before = estimate;
    end = std::min(2 * traced, settings.rays_per_texel);
  }
  const float weight = kTwoPi / float(traced);
  for (int c = 0; c < count; ++c) out[c] = accumulator[c] * weight;
  // classification rays past those the occlusion test traced (adaptive counts stop at 256 at the least)
  for (int k = traced; k < classify; ++k) {
    const TexelSample& s = *subs.sample[k % subs.count];
    Vec3 t, b;
    tangent_frame(s.normal, &t, &b);
    result.back_faces += back_face(tracer, origin_of(k), hemisphere_direction(sequence, std::uint32_t(k), s.normal, t, b));
    ++result.intersect_rays;
  }
  result.traced = traced;
  return result;
}

void place_samples(const Tracer& tracer, const BakeSettings& settings, tbb::task_arena& arena, BakeProgress* progress,
                   RasterResult& raster, std::vector<std::uint8_t>& pushed) {
  const int ss = settings.supersamples;
  arena.execute([&] {
    for_each_tile(settings, progress, [&](int x, int y) {
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          const std::size_t at = std::size_t(y * ss + sy) * raster.width + x * ss + sx;
          if (raster.samples[at].triangle >= 0 && settings.push_out)
            pushed[at] = push_out(tracer, raster.samples[at], settings.bias_scale);
        }
    });
  });
}

}  // namespace

BakeResult bake_visibility(const TriangleMesh& mesh, const BakeSettings& settings, BakeProgress* progress,
                           const PrebuiltScene* prebuilt) {
  validate(mesh, settings);
  const auto start = std::chrono::steady_clock::now();
  const int width = settings.lightmap_width, height = settings.lightmap_height;
  const int order = settings.visibility_order, count = order * order;
  const std::uint64_t texels = std::uint64_t(width) * height;
  if (progress) {
    progress->done = 0;
    progress->total = 2 * texels;  // placement, then occlusion with the classification
    progress->phase = 0;
  }
  BakeResult result;
  result.width = width;
  result.height = height;
  result.coefficient_count = count;
  BakeStats& stats = result.stats;

  auto phase_start = std::chrono::steady_clock::now();
  RasterResult raster = rasterize_texels(mesh, settings);
  stats.raster_seconds = seconds_since(phase_start);
  stats.degenerate_uv_triangles = raster.degenerate_uv_triangles;
  stats.nan_triangles = raster.nan_triangles;

  const BakeScene scene(mesh, settings.embree_config, prebuilt);
  const EmbreeDevice& device = scene.device();
  const Tracer tracer{scene.get(), mesh};
  tbb::task_arena arena(arena_concurrency(settings.threads));

  result.coefficients.assign(texels * count, 0.0f);
  result.validity.assign(texels, 0);
  result.coverage.assign(texels, 0);
  result.charts.assign(texels, -1);
  result.sample_positions.assign(texels * 3, std::numeric_limits<float>::quiet_NaN());
  result.sample_normals.assign(texels * 3, std::numeric_limits<float>::quiet_NaN());
  std::vector<std::uint8_t> pushed(raster.samples.size(), 0);

  // Placement.
  if (progress) progress->phase = 1;
  phase_start = std::chrono::steady_clock::now();
  place_samples(tracer, settings, arena, progress, raster, pushed);
  device.check("sample placement");
  stats.placement_seconds = seconds_since(phase_start);

  // Occlusion rays projected onto SH, and the classification with them (project_occlusion):
  // a texel whose first classification rays mostly hit back faces is invalid.
  if (progress) progress->phase = 3;
  phase_start = std::chrono::steady_clock::now();
  const ShEvaluator<float> evaluate = sh_evaluator<float>(order);
  std::atomic<std::uint64_t> occlusion_rays{0}, intersect_rays{0};
  arena.execute([&] {
    for_each_covered_texel(settings, progress, raster, [&](std::uint64_t texel, const TexelSamples& subs,
                                                           const TexelSequence& sequence) {
      const OcclusionResult traced = project_occlusion(tracer, sequence, subs, settings, evaluate,
                                                       settings.classification_rays,
                                                       &result.coefficients[texel * count]);
      occlusion_rays.fetch_add(std::uint64_t(traced.traced), std::memory_order_relaxed);
      intersect_rays.fetch_add(std::uint64_t(traced.intersect_rays), std::memory_order_relaxed);
      const bool valid = settings.classification_rays == 0 ||
                         !inside_geometry(traced.back_faces, settings.classification_rays, settings);
      result.coverage[texel] = 1;
      result.validity[texel] = valid;
      result.charts[texel] = raster.triangle_chart[std::size_t(subs.sample[0]->triangle)];
      for (int a = 0; a < 3; ++a) {
        result.sample_positions[texel * 3 + a] = (&subs.sample[0]->position.x)[a];
        result.sample_normals[texel * 3 + a] = (&subs.sample[0]->normal.x)[a];
      }
    });
  });
  device.check("occlusion");
  stats.occlusion_seconds = seconds_since(phase_start);

  for (std::uint64_t texel = 0; texel < texels; ++texel) {
    stats.covered_texels += result.coverage[texel];
    stats.valid_texels += result.coverage[texel] && result.validity[texel];
  }
  stats.invalid_texels = stats.covered_texels - stats.valid_texels;
  for (std::size_t i = 0; i < raster.samples.size(); ++i) {
    stats.samples += raster.samples[i].triangle >= 0;
    stats.pushed_samples += pushed[i];
  }
  stats.placement_rays = settings.push_out ? 8 * stats.samples : 0;
  stats.classification_rays = intersect_rays.load();  // the blocked ones, traced again for their nearest hit
  stats.occlusion_rays = occlusion_rays.load();

  if (progress) progress->phase = 4;
  phase_start = std::chrono::steady_clock::now();
  filter_lightmap(mesh, settings, raster.triangle_chart, result);
  stats.filter_seconds = seconds_since(phase_start);
  stats.total_seconds = seconds_since(start);
  if (progress) progress->phase = 5;
  return result;
}

PointBakeResult bake_point_visibility(const TriangleMesh& mesh, const float* positions, const float* normals,
                                      std::size_t count, const BakeSettings& settings, BakeProgress* progress,
                                      const PrebuiltScene* prebuilt) {
  auto require = [](bool ok, const std::string& message) {
    if (!ok) throw std::invalid_argument("point bake: " + message);
  };
  require(mesh.positions && mesh.indices && mesh.vertex_count > 0 && mesh.triangle_count > 0,
          "the scene has no vertices or no triangles");
  for (std::size_t i = 0; i < mesh.triangle_count * 3; ++i)
    require(mesh.indices[i] < mesh.vertex_count, "index " + std::to_string(mesh.indices[i]) + " out of range");
  require(settings.visibility_order >= kMinVisibilityOrder && settings.visibility_order <= kMaxVisibilityOrder,
          "visibility order must be " + std::to_string(kMinVisibilityOrder) + ".." + std::to_string(kMaxVisibilityOrder));
  require(settings.rays_per_texel >= 1 && settings.rays_per_texel <= (1 << 20), "rays per point must be 1..2^20");
  require(std::isfinite(settings.noise_tolerance) && settings.noise_tolerance >= 0.0f && settings.noise_tolerance <= 1.0f,
          "noise tolerance must be in [0, 1]");
  require(std::isfinite(settings.bias_scale) && settings.bias_scale > 0.0f, "bias scale must be a positive number");
  require(settings.threads >= 0 && settings.threads <= kMaxThreads,
          "threads must be 0 (every core) to " + std::to_string(kMaxThreads));
  std::vector<TexelSample> points(count);
  for (std::size_t p = 0; p < count; ++p) {
    const Vec3 position{positions[3 * p], positions[3 * p + 1], positions[3 * p + 2]};
    const Vec3 normal{normals[3 * p], normals[3 * p + 1], normals[3 * p + 2]};
    const float length = std::sqrt(dot(normal, normal));
    require(std::isfinite(position.x + position.y + position.z) && std::isfinite(length) && length > 0.0f,
            "point " + std::to_string(p) + " has a non-finite position or a zero normal");
    points[p].position = position;
    points[p].normal = normal * (1.0f / length);
    points[p].triangle = 0;
  }
  const auto start = std::chrono::steady_clock::now();
  const int coefficients = settings.visibility_order * settings.visibility_order;
  if (progress) {
    progress->done = 0;
    progress->total = count;
    progress->phase = 3;
  }
  PointBakeResult result;
  result.coefficient_count = coefficients;
  result.coefficients.assign(count * std::size_t(coefficients), 0.0f);
  const BakeScene scene(mesh, settings.embree_config, prebuilt);
  const EmbreeDevice& device = scene.device();
  const Tracer tracer{scene.get(), mesh};
  tbb::task_arena arena(arena_concurrency(settings.threads));
  const ShEvaluator<float> evaluate = sh_evaluator<float>(settings.visibility_order);
  std::atomic<std::uint64_t> rays{0};
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64), [&](const tbb::blocked_range<std::size_t>& range) {
      if (progress && progress->cancel.load(std::memory_order_relaxed)) return;
      std::uint64_t traced = 0;
      for (std::size_t p = range.begin(); p != range.end(); ++p) {
        TexelSamples subs;
        subs.sample[0] = &points[p];
        subs.count = 1;
        traced += std::uint64_t(project_occlusion(tracer, TexelSequence(p, settings.seed), subs, settings, evaluate, 0,
                                                  &result.coefficients[p * std::size_t(coefficients)]).traced);
      }
      rays.fetch_add(traced, std::memory_order_relaxed);
      if (progress) progress->done.fetch_add(range.size(), std::memory_order_relaxed);
    });
  });
  if (progress && progress->cancel.load()) throw std::runtime_error("bake cancelled");
  device.check("point occlusion");
  result.occlusion_rays = rays.load();
  result.seconds = seconds_since(start);
  if (progress) progress->phase = 5;
  return result;
}

double raw_occlusion_throughput(const TriangleMesh& mesh, const BakeSettings& settings, std::uint64_t* rays) {
  validate(mesh, settings);
  RasterResult raster = rasterize_texels(mesh, settings);
  const EmbreeDevice device(settings.embree_config);
  const EmbreeScene scene(device, mesh);
  const Tracer tracer{scene.get(), mesh};
  tbb::task_arena arena(arena_concurrency(settings.threads));
  std::vector<std::uint8_t> pushed(raster.samples.size(), 0);
  place_samples(tracer, settings, arena, nullptr, raster, pushed);  // the same sample positions, untimed
  std::atomic<std::uint64_t> traced{0}, blocked_total{0};
  const auto start = std::chrono::steady_clock::now();
  arena.execute([&] {
    for_each_covered_texel(settings, nullptr, raster, [&](std::uint64_t, const TexelSamples& subs,
                                                          const TexelSequence& sequence) {
      std::uint64_t local = 0;
      trace_occlusion(tracer, sequence, subs, settings, 0, settings.rays_per_texel,
                      [&](const Vec3*, const std::uint8_t* blocked, int n) {
        for (int j = 0; j < n; ++j) local += blocked[j];
      });
      traced.fetch_add(std::uint64_t(settings.rays_per_texel), std::memory_order_relaxed);
      blocked_total.fetch_add(local, std::memory_order_relaxed);
    });
  });
  const double elapsed = seconds_since(start);
  device.check("raw occlusion loop");
  *rays = traced.load();
  return elapsed > 0 ? double(traced.load()) / elapsed : 0.0;
}

}  // namespace prt::baker
