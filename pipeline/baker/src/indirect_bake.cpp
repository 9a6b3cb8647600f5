// Indirect light: the order-3 transfer of diffusely bounced light per lightmap texel
// (prt_baker/baker.h, bake_indirect; docs/baker.md, "Indirect light").
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "prt/sh.h"
#include "prt_baker/baker.h"
#include "prt_raytrace/embree_scene.h"
#include "prt_raytrace/geometry.h"
#include "prt_raytrace/ray_tracer.h"
#include "prt_raytrace/sample_sequence.h"
#include "prt_raytrace/threads.h"

namespace prt::baker {

using namespace raytrace;  // Vec3, Tracer, the sample sequences, the Embree scene
namespace {

constexpr int kCoefficients = 9;  // order 3
constexpr int kTransfer = 3 * kCoefficients;
constexpr double kPi = 3.14159265358979323846;
constexpr std::uint32_t kIndirectSeed = 0x1d1ec7u;
constexpr std::size_t kRaysPerBatch = 64;  // traced in 16-wide packets  // keeps these directions apart from the visibility bake's

void validate(const TriangleMesh& mesh, const float* positions, const float* normals, const std::uint8_t* validity,
              int width, int height, const IndirectSettings& settings) {
  auto require = [](bool ok, const std::string& message) {
    if (!ok) throw std::invalid_argument("indirect bake: " + message);
  };
  require(mesh.positions && mesh.indices && mesh.vertex_count > 0 && mesh.triangle_count > 0, "the scene has no triangles");
  require(mesh.lightmap_uvs != nullptr, "the scene needs its lightmap UVs");
  for (std::size_t i = 0; i < mesh.triangle_count * 3; ++i)
    require(mesh.indices[i] < mesh.vertex_count, "index " + std::to_string(mesh.indices[i]) + " out of range");
  for (std::size_t i = 0; i < mesh.vertex_count * 2; ++i)
    require(std::isfinite(mesh.lightmap_uvs[i]), "lightmap UVs must be finite");
  require(width >= 1 && height >= 1 && width <= 16384 && height <= 16384, "the lightmap must be 1..16384 texels a side");
  require(positions && normals && validity, "the bake's sample arrays are missing");
  require(settings.rays_per_texel >= 1 && settings.rays_per_texel <= 65536, "rays_per_texel must be 1..65536");
  require(settings.bounces >= 1 && settings.bounces <= 64, "bounces must be 1..64");
  require(std::isfinite(settings.bias_scale) && settings.bias_scale > 0.0f, "bias scale must be a positive number");
  require(settings.threads >= 0 && settings.threads <= kMaxThreads,
          "threads must be 0 (every core) to " + std::to_string(kMaxThreads));
}

// Where a texel's rays land, found once and reused by every pass: the hit's lightmap texel
// corners and bilinear weights (over valid texels only, normalised) and its albedo.
struct Landing {
  std::uint32_t texel[4];
  float weight[4];
  float albedo[3];
};

class LightmapReader {
 public:
  LightmapReader(const TriangleMesh& mesh, const std::uint8_t* validity, int width, int height)
      : mesh_(mesh), validity_(validity), width_(width), height_(height) {}

  // False when none of the four texels around the hit's lightmap UV is valid.
  bool land(const Tracer::Hit& hit, Landing* out) const {
    const std::uint32_t* tri = mesh_.indices + 3 * std::size_t(hit.triangle);
    const float w0 = 1.0f - hit.u - hit.v;
    float uv[2];
    for (int a = 0; a < 2; ++a)
      uv[a] = w0 * mesh_.lightmap_uvs[2 * tri[0] + a] + hit.u * mesh_.lightmap_uvs[2 * tri[1] + a] +
              hit.v * mesh_.lightmap_uvs[2 * tri[2] + a];
    // texel (x, y) is centred at ((x + 1/2)/W, (y + 1/2)/H) (docs/bundle-format.md)
    const float x = std::min(std::max(uv[0] * width_ - 0.5f, 0.0f), float(width_ - 1));
    const float y = std::min(std::max(uv[1] * height_ - 0.5f, 0.0f), float(height_ - 1));
    const int x0 = std::min(int(x), width_ - 1), y0 = std::min(int(y), height_ - 1);
    const int x1 = std::min(x0 + 1, width_ - 1), y1 = std::min(y0 + 1, height_ - 1);
    const float fx = x - float(x0), fy = y - float(y0);
    const int xs[4] = {x0, x1, x0, x1}, ys[4] = {y0, y0, y1, y1};
    const float ws[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    float total = 0.0f;
    for (int k = 0; k < 4; ++k) {
      out->texel[k] = std::uint32_t(ys[k]) * std::uint32_t(width_) + std::uint32_t(xs[k]);
      out->weight[k] = validity_[out->texel[k]] ? ws[k] : 0.0f;
      total += out->weight[k];
    }
    if (!(total > 0.0f)) return false;
    for (float& w : out->weight) w /= total;
    return true;
  }

 private:
  const TriangleMesh& mesh_;
  const std::uint8_t* validity_;
  int width_, height_;
};

}  // namespace

IndirectResult bake_indirect(const TriangleMesh& mesh, const SceneAlbedo& albedo, const float* sample_positions,
                             const float* sample_normals, const std::uint8_t* validity, int width, int height,
                             const IndirectSettings& settings, BakeProgress* progress) {
  validate(mesh, sample_positions, sample_normals, validity, width, height, settings);
  check_scene_albedo(albedo, mesh, "indirect bake: ");
  const auto start = std::chrono::steady_clock::now();
  EmbreeDevice device(settings.embree_config);
  EmbreeScene scene(device, mesh);
  device.check("scene build");
  const Tracer tracer{scene.get(), mesh};
  const AlbedoLookup albedo_at(&albedo, mesh);
  const LightmapReader reader(mesh, validity, width, height);
  const ShEvaluator<float> evaluate = sh_evaluator<float>(3);
  const std::size_t texels = std::size_t(width) * height, rays = std::size_t(settings.rays_per_texel);

  IndirectResult result;
  result.width = width;
  result.height = height;
  result.direct.assign(texels * kCoefficients, 0.0f);
  result.transfer.assign(texels * kTransfer, 0.0f);
  // Per texel, the landings of its blocked rays (offsets into one array, filled per tile):
  // found in the first pass with D, reused by every bounce.
  std::vector<std::vector<Landing>> landings(texels);
  std::atomic<std::uint64_t> traced{0}, unlit{0}, hit_count{0};
  if (progress) {
    progress->phase = 3;
    progress->total = texels * std::uint64_t(settings.bounces + 1);
    progress->done = 0;
  }
  auto cancelled = [&] { return progress && progress->cancel.load(std::memory_order_relaxed); };
  tbb::task_arena arena(arena_concurrency(settings.threads));
  arena.execute([&] {
    // Pass 0: D by K cosine-distributed rays (pdf cos/π: D_j = (1/K) Σ V_k Y_j(ω_k)), and where
    // the blocked rays land.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, texels, 256), [&](const tbb::blocked_range<std::size_t>& range) {
      std::uint64_t local_rays = 0, local_unlit = 0, local_hits = 0;
      for (std::size_t t = range.begin(); t != range.end(); ++t) {
        if (cancelled()) return;
        if (!validity[t]) continue;
        const Vec3 x = load3(sample_positions + 3 * t), n = normalize(load3(sample_normals + 3 * t));
        const Vec3 origin = offset_ray_origin(x, n, settings.bias_scale);
        Vec3 tangent, bitangent;
        tangent_frame(n, &tangent, &bitangent);
        const TexelSequence sequence(t, settings.seed ^ kIndirectSeed);
        double direct[kCoefficients] = {};
        for (std::size_t first = 0; first < rays; first += kRaysPerBatch) {
          const int batch = int(std::min(kRaysPerBatch, rays - first));
          Vec3 origins[kRaysPerBatch], directions[kRaysPerBatch];
          Tracer::Hit hits[kRaysPerBatch];
          std::uint8_t found[kRaysPerBatch];
          for (int k = 0; k < batch; ++k) {
            float u0, u1;
            sequence.point(std::uint32_t(first + std::size_t(k)), &u0, &u1);
            const float r = std::sqrt(u0), phi = float(2.0 * kPi) * u1;
            directions[k] = normalize(tangent * (r * std::cos(phi)) + bitangent * (r * std::sin(phi)) +
                                      n * std::sqrt(std::max(0.0f, 1.0f - u0)));
            origins[k] = origin;
          }
          tracer.closest_hit_batch(origins, directions, batch, hits, found);
          local_rays += std::uint64_t(batch);
          for (int k = 0; k < batch; ++k) {
            const Vec3 d = directions[k];
            if (!found[k]) {
              float y[kCoefficients];
              evaluate(d.x, d.y, d.z, y);
              for (int j = 0; j < kCoefficients; ++j) direct[j] += y[j];
              continue;
            }
            ++local_hits;
            Landing landing;
            if (!reader.land(hits[k], &landing)) {
              ++local_unlit;
              continue;
            }
            double a[3];
            albedo_at.at(hits[k], a);
            if (!(a[0] > 0.0 || a[1] > 0.0 || a[2] > 0.0)) continue;  // reflects nothing
            for (int c = 0; c < 3; ++c) landing.albedo[c] = float(a[c]);
            landings[t].push_back(landing);
          }
        }
        for (int j = 0; j < kCoefficients; ++j) result.direct[t * kCoefficients + j] = float(direct[j] / double(rays));
      }
      traced += local_rays;
      unlit += local_unlit;
      hit_count += local_hits;
      if (progress) progress->done += range.size();
    });
    // Bounces: T^(b+1)(x) = (1/K) Σ_blocked a(y) (D(y) + T^b(y)), T^0 = 0.
    std::vector<float> previous(texels * kTransfer, 0.0f);
    for (int bounce = 1; bounce <= settings.bounces && !cancelled(); ++bounce) {
      previous.swap(result.transfer);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, texels, 256), [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t t = range.begin(); t != range.end(); ++t) {
          if (cancelled()) return;
          double sum[kTransfer] = {};
          for (const Landing& landing : landings[t])
            for (int k = 0; k < 4; ++k) {
              if (landing.weight[k] == 0.0f) continue;
              const float* d = &result.direct[std::size_t(landing.texel[k]) * kCoefficients];
              const float* p = &previous[std::size_t(landing.texel[k]) * kTransfer];
              for (int c = 0; c < 3; ++c)
                for (int j = 0; j < kCoefficients; ++j)
                  sum[c * kCoefficients + j] +=
                      double(landing.weight[k]) * landing.albedo[c] * (d[j] + p[c * kCoefficients + j]);
            }
          for (int i = 0; i < kTransfer; ++i) result.transfer[t * kTransfer + i] = float(sum[i] / double(rays));
        }
        if (progress) progress->done += range.size();
      });
    }
  });
  if (cancelled()) throw std::runtime_error("bake cancelled");
  device.check("indirect rays");
  result.rays = traced.load();
  result.unlit_hits = unlit.load();
  result.hits = hit_count.load();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (progress) progress->phase = 5;
  return result;
}

}  // namespace prt::baker
