// Monte Carlo ground truth of the shading S(x) (prt_ground_truth/ground_truth.h).
#include "prt_ground_truth/ground_truth.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "prt_raytrace/embree_scene.h"
#include "prt_raytrace/geometry.h"
#include "prt_raytrace/ray_tracer.h"
#include "prt_raytrace/sample_sequence.h"
#include "prt_raytrace/threads.h"

namespace prt::ground_truth {

using namespace raytrace;  // Vec3, Tracer, the sample sequences, the Embree scene
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kIterationsPerBatch = 32;  // 64 rays traced together

// PCG32 (O'Neill 2014): independent pseudo-random streams, one per point.
struct Random {
  std::uint64_t state, increment;
  Random(std::uint64_t stream, std::uint32_t seed)
      : state(0), increment((std::uint64_t(hash32(std::uint32_t(stream) ^ hash32(seed))) << 1) | 1u) {
    next();
    state += std::uint64_t(hash32(std::uint32_t(stream >> 32) ^ 0x9e3779b9u)) << 32 | hash32(std::uint32_t(stream));
    next();
  }
  std::uint32_t next() {
    const std::uint64_t old = state;
    state = old * 6364136223846793005ull + increment;
    const std::uint32_t xorshifted = std::uint32_t(((old >> 18u) ^ old) >> 27u);
    const std::uint32_t rotation = std::uint32_t(old >> 59u);
    return (xorshifted >> rotation) | (xorshifted << ((32u - rotation) & 31u));
  }
  double uniform() { return double(next()) * (1.0 / 4294967296.0); }  // [0, 1)
};

// The environment as a piecewise-constant function of direction and a sampling
// distribution proportional to luminance x texel solid angle.
class EnvironmentSampler {
 public:
  explicit EnvironmentSampler(const Environment& environment) : env_(environment) {
    const int h = env_.height, w = env_.width;
    row_cdf_.assign(std::size_t(h) + 1, 0.0);
    column_cdf_.assign(std::size_t(h) * (w + 1), 0.0);
    for (int r = 0; r < h; ++r) {
      const double t0 = kPi * r / h, t1 = kPi * (r + 1) / h;
      const double texel_solid_angle = (std::cos(t0) - std::cos(t1)) * 2.0 * kPi / w;
      double* cdf = &column_cdf_[std::size_t(r) * (w + 1)];
      for (int c = 0; c < w; ++c) cdf[c + 1] = cdf[c] + luminance(r, c) * texel_solid_angle;
      row_cdf_[std::size_t(r) + 1] = row_cdf_[std::size_t(r)] + cdf[w];
    }
    total_ = row_cdf_[std::size_t(h)];
  }

  bool empty() const { return !(total_ > 0.0); }

  const float* radiance(Vec3 d) const {
    int r, c;
    texel_of(d, &r, &c);
    return env_.rgb + (std::size_t(r) * env_.width + c) * 3;
  }

  // Probability density (per steradian) of drawing d.
  double pdf(Vec3 d) const {
    if (empty()) return 0.0;
    int r, c;
    texel_of(d, &r, &c);
    return luminance(r, c) / total_;  // (L Ω / total) / Ω
  }

  Vec3 sample(double u_row, double u_column, double u_theta, double u_phi) const {
    const int h = env_.height, w = env_.width;
    const int r = int(std::upper_bound(row_cdf_.begin() + 1, row_cdf_.end(), u_row * total_) - row_cdf_.begin()) - 1;
    const int row = std::clamp(r, 0, h - 1);
    const double* cdf = &column_cdf_[std::size_t(row) * (w + 1)];
    const int c = int(std::upper_bound(cdf + 1, cdf + w + 1, u_column * cdf[w]) - cdf) - 1;
    const int column = std::clamp(c, 0, w - 1);
    // uniform in solid angle inside the texel: cos(theta) and phi uniform
    const double t0 = kPi * row / h, t1 = kPi * (row + 1) / h;
    const double cos_theta = std::cos(t0) + u_theta * (std::cos(t1) - std::cos(t0));
    const double phi = 2.0 * kPi * (column + u_phi) / w;
    const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
    // image (sin t cos p, sin t sin p, cos t) -> world (x, z, -y), as sh_projection.cpp
    return {float(sin_theta * std::cos(phi)), float(cos_theta), float(-sin_theta * std::sin(phi))};
  }

 private:
  double luminance(int r, int c) const {
    const float* p = env_.rgb + (std::size_t(r) * env_.width + c) * 3;
    return std::max(0.0, 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]);
  }
  void texel_of(Vec3 d, int* r, int* c) const {
    const double theta = std::acos(std::clamp(double(d.y), -1.0, 1.0));
    double phi = std::atan2(-double(d.z), double(d.x));
    if (phi < 0.0) phi += 2.0 * kPi;
    *r = std::clamp(int(theta / kPi * env_.height), 0, env_.height - 1);
    *c = std::clamp(int(phi / (2.0 * kPi) * env_.width), 0, env_.width - 1);
  }

  const Environment& env_;
  std::vector<double> row_cdf_, column_cdf_;
  double total_ = 0.0;
};

Vec3 cosine_direction(double u0, double u1, Vec3 n, Vec3 t, Vec3 b) {
  const double r = std::sqrt(u0), phi = 2.0 * kPi * u1;
  const double z = std::sqrt(std::max(0.0, 1.0 - u0));
  return normalize(t * float(r * std::cos(phi)) + b * float(r * std::sin(phi)) + n * float(z));
}

// What a path adds after its first blocked cosine direction (header, "Diffuse
// inter-reflection"): `throughput` x the environment and sun terms at each hit, estimated as at
// the first vertex, with Russian roulette after three bounces. Returns the rays it traced.
std::uint64_t add_bounces(const Tracer& tracer, const EnvironmentSampler& sampler, const Environment& environment,
                          const AlbedoLookup& albedo, const GroundTruthSettings& settings, Vec3 origin,
                          Vec3 direction, Random& random, double estimate[3]) {
  const Vec3 sun = normalize(load3(environment.sun_direction));
  std::uint64_t rays = 1;
  Tracer::Hit hit;
  if (!tracer.closest_hit(origin, direction, std::numeric_limits<float>::infinity(), &hit)) return rays;
  double throughput[3] = {1, 1, 1};
  for (int bounce = 1;; ++bounce) {
    double reflectance[3];
    albedo.at(hit, reflectance);
    for (int c = 0; c < 3; ++c) throughput[c] *= reflectance[c];
    const double largest = std::max({throughput[0], throughput[1], throughput[2]});
    if (!(largest > 0.0)) return rays;
    if (bounce > 3) {
      const double survival = std::min(0.95, largest);
      if (random.uniform() >= survival) return rays;
      for (double& value : throughput) value /= survival;
    }
    const Vec3 normal = dot(hit.face_normal, direction) < 0.0f ? hit.face_normal : hit.face_normal * -1.0f;
    const Vec3 at = offset_ray_origin(origin + direction * hit.t, normal, settings.bias_scale);
    Vec3 t, b;
    tangent_frame(normal, &t, &b);
    const double u0 = random.uniform(), u1 = random.uniform();
    const double v0 = random.uniform(), v1 = random.uniform(), v2 = random.uniform(), v3 = random.uniform();
    auto add = [&](const float* radiance, double weight) {
      for (int c = 0; c < 3; ++c) estimate[c] += throughput[c] * double(radiance[c]) * weight;
    };
    if (!sampler.empty()) {
      const Vec3 d = sampler.sample(v0, v1, v2, v3);
      const float cosine = dot(normal, d);
      ++rays;
      if (cosine > 0.0f && !tracer.occluded(at, d))
        add(sampler.radiance(d), cosine / kPi / (cosine / kPi + sampler.pdf(d)));
    }
    if (environment.has_sun && dot(normal, sun) > 0.0f) {
      ++rays;
      if (!tracer.occluded(at, sun)) add(environment.sun_irradiance, dot(normal, sun) / kPi);
    }
    const Vec3 next = cosine_direction(u0, u1, normal, t, b);
    ++rays;
    if (!tracer.closest_hit(at, next, std::numeric_limits<float>::infinity(), &hit)) {
      const float cosine = dot(normal, next);
      if (cosine > 0.0f) add(sampler.radiance(next), cosine / kPi / (cosine / kPi + sampler.pdf(next)));
      return rays;
    }
    if (bounce >= settings.bounces) return rays;
    origin = at;
    direction = next;
  }
}

void validate(const TriangleMesh& mesh, const float* positions, const float* geometric, const float* shading, std::size_t count,
              const Environment& env, const GroundTruthSettings& s) {
  auto require = [](bool ok, const std::string& message) {
    if (!ok) throw std::invalid_argument("ground truth: " + message);
  };
  require(mesh.positions && mesh.indices && mesh.vertex_count > 0 && mesh.triangle_count > 0, "the scene has no triangles");
  for (std::size_t i = 0; i < mesh.triangle_count * 3; ++i)
    require(mesh.indices[i] < mesh.vertex_count, "index " + std::to_string(mesh.indices[i]) + " out of range");
  require(count == 0 || (positions && geometric && shading), "point arrays are missing");
  require(env.rgb && env.height >= 1 && env.width == 2 * env.height, "the environment must be a (H, 2H, 3) image");
  for (std::size_t i = 0; i < std::size_t(env.width) * env.height * 3; ++i)
    require(std::isfinite(env.rgb[i]) && env.rgb[i] >= 0.0f, "the environment must be finite and non-negative");
  if (env.has_sun)
    for (int a = 0; a < 3; ++a)
      require(std::isfinite(env.sun_irradiance[a]) && env.sun_irradiance[a] >= 0.0f && std::isfinite(env.sun_direction[a]),
              "the sun must be finite and non-negative");
  require(s.samples >= 1 && s.samples <= (1 << 24), "samples must be 1..2^24");
  require(s.bounces >= 0 && s.bounces <= 1024, "bounces must be 0..1024");
  if (s.bounces > 0) {
    require(s.albedo != nullptr, "bounces need the scene's albedo");
    check_scene_albedo(*s.albedo, mesh, "ground truth: ");
  }
  require(std::isfinite(s.bias_scale) && s.bias_scale > 0.0f, "bias scale must be a positive number");
  require(s.threads >= 0 && s.threads <= kMaxThreads,
          "threads must be 0 (every core) to " + std::to_string(kMaxThreads));
}

}  // namespace

GroundTruthResult ground_truth_shading(const TriangleMesh& mesh, const float* positions, const float* geometric_normals,
                                       const float* shading_normals, std::size_t count, const Environment& environment,
                                       const GroundTruthSettings& settings) {
  validate(mesh, positions, geometric_normals, shading_normals, count, environment, settings);
  const auto start = std::chrono::steady_clock::now();
  EmbreeDevice device(settings.embree_config);
  EmbreeScene scene(device, mesh);
  device.check("scene build");
  const Tracer tracer{scene.get(), mesh};
  const EnvironmentSampler sampler(environment);
  const Vec3 sun = normalize(load3(environment.sun_direction));
  const bool bouncing = settings.bounces > 0;
  const AlbedoLookup albedo(settings.albedo, mesh);
  std::atomic<std::uint64_t> bounce_rays{0};

  GroundTruthResult result;
  result.mean.assign(count * 3, 0.0f);
  result.standard_error.assign(count * 3, 0.0f);
  tbb::task_arena arena(arena_concurrency(settings.threads));
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t p = range.begin(); p != range.end(); ++p) {
        if (settings.cancel && settings.cancel->load(std::memory_order_relaxed)) return;
        const Vec3 x = load3(positions + 3 * p);
        const Vec3 ng = normalize(load3(geometric_normals + 3 * p)), ns = normalize(load3(shading_normals + 3 * p));
        const Vec3 origin = offset_ray_origin(x, ng, settings.bias_scale);
        Vec3 t, b;
        tangent_frame(ns, &t, &b);
        Random random(p, settings.seed);
        Random bounce_random(p, hash32(settings.seed ^ 0x2545f491u));  // its own stream: albedo 0 changes nothing
        std::uint64_t rays_of_bounces = 0;
        double sum[3] = {0, 0, 0}, sum_squares[3] = {0, 0, 0};
        for (int first = 0; first < settings.samples; first += kIterationsPerBatch) {
          const int n = std::min(kIterationsPerBatch, settings.samples - first);
          Vec3 origins[2 * kIterationsPerBatch], directions[2 * kIterationsPerBatch];
          std::uint8_t blocked[2 * kIterationsPerBatch];
          for (int j = 0; j < n; ++j) {
            const double u0 = random.uniform(), u1 = random.uniform();
            const double v0 = random.uniform(), v1 = random.uniform(), v2 = random.uniform(), v3 = random.uniform();
            directions[2 * j] = cosine_direction(u0, u1, ns, t, b);
            directions[2 * j + 1] = sampler.empty() ? directions[2 * j] : sampler.sample(v0, v1, v2, v3);
            origins[2 * j] = origins[2 * j + 1] = origin;
          }
          tracer.occluded_batch(origins, directions, 2 * n, blocked);
          for (int j = 0; j < n; ++j) {
            double estimate[3] = {0, 0, 0};
            for (int k = 0; k < 2; ++k) {
              const Vec3 d = directions[2 * j + k];
              const float cosine = dot(ns, d);
              if (k == 1 && sampler.empty()) continue;
              if (blocked[2 * j + k] || cosine <= 0.0f || dot(ng, d) <= 0.0f) continue;
              // balance heuristic over the two strategies: f / (pdf_cos + pdf_env)
              const double density = cosine / kPi + sampler.pdf(d);
              const float* radiance = sampler.radiance(d);
              for (int c = 0; c < 3; ++c) estimate[c] += double(radiance[c]) * cosine / kPi / density;
            }
            // the blocked cosine direction sees the surface it hit, of radiance albedo(y) S(y); drawn
            // with density cos/pi, that integrand's estimate is albedo(y) S(y) itself (weight 1)
            const Vec3 d = directions[2 * j];
            if (bouncing && blocked[2 * j] && dot(ns, d) > 0.0f && dot(ng, d) > 0.0f)
              rays_of_bounces += add_bounces(tracer, sampler, environment, albedo, settings, origin, d, bounce_random,
                                             estimate);
            for (int c = 0; c < 3; ++c) sum[c] += estimate[c], sum_squares[c] += estimate[c] * estimate[c];
          }
        }
        double sun_term[3] = {0, 0, 0};
        if (environment.has_sun && dot(ns, sun) > 0.0f && dot(ng, sun) > 0.0f && !tracer.occluded(origin, sun))
          for (int c = 0; c < 3; ++c) sun_term[c] = double(environment.sun_irradiance[c]) * dot(ns, sun) / kPi;
        bounce_rays.fetch_add(rays_of_bounces, std::memory_order_relaxed);
        const double k = settings.samples;
        for (int c = 0; c < 3; ++c) {
          const double mean = sum[c] / k;
          const double variance = k > 1 ? std::max(0.0, (sum_squares[c] - k * mean * mean) / (k - 1)) : 0.0;
          result.mean[3 * p + c] = float(mean + sun_term[c]);
          result.standard_error[3 * p + c] = float(std::sqrt(variance / k));
        }
      }
    });
  });
  if (settings.cancel && settings.cancel->load()) throw std::runtime_error("ground truth cancelled");
  device.check("ground truth rays");
  result.rays = std::uint64_t(count) * (2 * std::uint64_t(settings.samples) + (environment.has_sun ? 1 : 0)) +
                bounce_rays.load();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace prt::ground_truth
