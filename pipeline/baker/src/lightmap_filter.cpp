#include "lightmap_filter.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>
#include <vector>

#include "prt_raytrace/geometry.h"
#include "prt_raytrace/threads.h"
#include "texel_raster.h"

namespace prt::baker {

using namespace raytrace;  // Vec3, Tracer, the sample sequences, the Embree scene
namespace {

struct Lightmap {
  int width, height, channels;
  std::vector<float>& values;
  std::vector<std::int32_t>& charts;
  std::vector<std::uint8_t> filled;
  float* at(std::size_t texel) { return values.data() + texel * channels; }
};

// Dilation by Jacobi passes. Each pass fills, from the state before it, every unfilled
// texel of the kind it fills (covered texels without a valid sample, or gutter texels) that
// has a filled neighbour of its chart with the mean of those neighbours. A gutter texel
// inside one chart's bilinear footprint (footprint_charts) takes that chart; any other takes
// the chart most common among its filled neighbours, ties to the lowest id. A texel's
// verdict changes only when a neighbour is filled, so after one pass over the whole map each
// pass visits just the neighbours of the texels the previous pass filled: the work is linear
// in the texels filled, not passes x map (the terrain under a building's footprint is some
// 20 passes deep). Candidates go in blocks of a fixed size to the threads, each block's
// updates kept in block order, so the result is the same for any thread count.
class Dilation {
 public:
  Dilation(Lightmap& map, const std::vector<std::uint8_t>& coverage, bool gutter,
           const std::vector<std::int32_t>* footprint = nullptr)
      : map_(map), coverage_(coverage), gutter_(gutter), footprint_(footprint), queued_(coverage.size(), 0) {
    for (std::size_t texel = 0; texel < coverage.size(); ++texel)
      if (eligible(texel)) candidates_.push_back(texel);
  }

  // One pass; returns the number of texels it filled.
  std::size_t pass() {
    constexpr std::size_t kBlock = 4096;
    const std::size_t blocks = (candidates_.size() + kBlock - 1) / kBlock;
    std::vector<Updates> updates(blocks);
    tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t block) {
      const std::size_t end = std::min(candidates_.size(), (block + 1) * kBlock);
      for (std::size_t i = block * kBlock; i < end; ++i) dilated(candidates_[i], updates[block]);
    });
    std::size_t filled = 0;
    for (const Updates& block : updates)
      for (std::size_t k = 0; k < block.texels.size(); ++k) {
        const std::size_t texel = block.texels[k];
        std::copy(&block.values[k * map_.channels], &block.values[(k + 1) * map_.channels], map_.at(texel));
        map_.charts[texel] = block.charts[k];
        map_.filled[texel] = 1;
        ++filled;
      }
    for (std::size_t texel : candidates_) queued_[texel] = 0;
    candidates_.clear();
    for (const Updates& block : updates)
      for (std::size_t texel : block.texels)
        for_each_neighbour(texel, [&](std::size_t n) {
          if (eligible(n) && !queued_[n]) {
            queued_[n] = 1;
            candidates_.push_back(n);
          }
        });
    std::sort(candidates_.begin(), candidates_.end());  // raster order: the neighbours' rows stay in cache
    return filled;
  }

 private:
  struct Updates {
    std::vector<std::size_t> texels;
    std::vector<std::int32_t> charts;
    std::vector<float> values;
  };

  bool eligible(std::size_t texel) const { return !map_.filled[texel] && bool(coverage_[texel]) != gutter_; }

  template <typename Visit>
  void for_each_neighbour(std::size_t texel, Visit&& visit) const {
    const int x = int(texel % std::size_t(map_.width)), y = int(texel / std::size_t(map_.width));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= map_.width || ny >= map_.height) continue;
        visit(std::size_t(ny) * map_.width + nx);
      }
  }

  // The texel's dilated value and chart, appended to `out` when it has a filled neighbour
  // of its chart.
  void dilated(std::size_t texel, Updates& out) const {
    std::int32_t neighbours[8];
    int count = 0;
    for_each_neighbour(texel, [&](std::size_t n) {
      if (map_.filled[n]) neighbours[count++] = std::int32_t(n);
    });
    if (count == 0) return;
    std::int32_t chart = map_.charts[texel];
    if (gutter_ && footprint_ && (*footprint_)[texel] >= 0) {
      chart = (*footprint_)[texel];
    } else if (gutter_) {
      int best = 0;
      for (int i = 0; i < count; ++i) {
        const std::int32_t id = map_.charts[std::size_t(neighbours[i])];
        int votes = 0;
        for (int j = 0; j < count; ++j) votes += map_.charts[std::size_t(neighbours[j])] == id;
        if (votes > best || (votes == best && id < chart)) best = votes, chart = id;
      }
    }
    const std::size_t first = out.values.size();
    out.values.resize(first + std::size_t(map_.channels), 0.0f);
    float* value = &out.values[first];
    int used = 0;
    for (int i = 0; i < count; ++i) {
      if (map_.charts[std::size_t(neighbours[i])] != chart) continue;
      const float* v = map_.at(std::size_t(neighbours[i]));
      for (int c = 0; c < map_.channels; ++c) value[c] += v[c];
      ++used;
    }
    if (used == 0) {
      out.values.resize(first);
      return;
    }
    for (int c = 0; c < map_.channels; ++c) value[c] /= float(used);
    out.texels.push_back(texel);
    out.charts.push_back(chart);
  }

  Lightmap& map_;
  const std::vector<std::uint8_t>& coverage_;
  bool gutter_;
  const std::vector<std::int32_t>* footprint_;
  std::vector<std::size_t> candidates_;
  std::vector<std::uint8_t> queued_;
};

// Bilinear footprint of a lightmap UV (texel centres at (x + 1/2) / W, clamp to edge).
struct Footprint {
  std::size_t texel[4];
  float weight[4];
};

Footprint bilinear(float u, float v, int width, int height) {
  const float px = u * width - 0.5f, py = v * height - 0.5f;
  const float fx0 = std::floor(px), fy0 = std::floor(py);
  const float fx = px - fx0, fy = py - fy0;
  auto clamp_x = [&](float value) { return std::size_t(std::min(std::max(int(value), 0), width - 1)); };
  auto clamp_y = [&](float value) { return std::size_t(std::min(std::max(int(value), 0), height - 1)); };
  const std::size_t x0 = clamp_x(fx0), x1 = clamp_x(fx0 + 1), y0 = clamp_y(fy0), y1 = clamp_y(fy0 + 1);
  return {{y0 * width + x0, y0 * width + x1, y1 * width + x0, y1 * width + x1},
          {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy}};
}

// Which chart's bilinear footprint each texel lies in. A lookup at u (in texels, centres at
// x + 1/2) reads texels floor(u - 1/2) and floor(u - 1/2) + 1, the second at weight
// u - 1/2 - floor(u - 1/2), so texel x is read at a weight above 0 by the lookups in the
// open (x - 1/2, x + 3/2): texel (x, y) is in the footprint of a triangle that meets the
// open 2 x 2 square about its centre (a triangle that only touches it reads it at weight 0).
// The square is taken kFootprintMargin smaller each way: charts whose corners sit on texel
// centres touch those squares to within float32 rounding of the UVs (1e-5 texel), and a
// lookup reads a texel at a weight below the margin there, under the float16 step (2^-11)
// of the values it reads.
// Per texel: -1 in no footprint, c in chart c's alone (a covered texel starts in its own),
// kFootprintJoined in several charts of one piece (charts that touch in UV at a point, one
// surface: a pinch, a fan split at a vertex), kFootprintShared in the footprints of two
// pieces. A gutter texel in one chart's footprint takes that chart rather than its
// neighbours' majority, which a neighbouring chart's covered texel can sway when the
// footprints are packed edge to edge (padding 0). Triangles in parallel; each texel's final
// state does not depend on their order.
constexpr std::int32_t kFootprintShared = -2;
constexpr std::int32_t kFootprintJoined = -3;
constexpr float kFootprintMargin = 1.0f / 1024.0f;  // texels

bool meets_square(const float (*p)[2], float cx, float cy) {
  // separating axes: the square's two, then the triangle's three edge normals
  const float low_x = std::min({p[0][0], p[1][0], p[2][0]}), high_x = std::max({p[0][0], p[1][0], p[2][0]});
  const float low_y = std::min({p[0][1], p[1][1], p[2][1]}), high_y = std::max({p[0][1], p[1][1], p[2][1]});
  constexpr float half = 1.0f - kFootprintMargin;  // half the square's side
  if (high_x <= cx - half || low_x >= cx + half || high_y <= cy - half || low_y >= cy + half) return false;
  const float orientation = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
  const float sign = orientation > 0.0f ? 1.0f : -1.0f;
  for (int k = 0; k < 3; ++k) {
    const float* a = p[k];
    const float* b = p[(k + 1) % 3];
    const float ex = b[0] - a[0], ey = b[1] - a[1];
    // the largest inside-ward distance over the square's corners: half (|ex| + |ey|) about its centre
    const float centre = sign * (ex * (cy - a[1]) - ey * (cx - a[0]));
    if (centre + half * (std::fabs(ex) + std::fabs(ey)) <= 0.0f) return false;
  }
  return true;
}

// On the lightmap of `settings` (its size, page and threads); `texel_charts` its covered texels' charts.
std::vector<std::int32_t> footprint_charts(const TriangleMesh& mesh, const BakeSettings& settings,
                                           const std::vector<std::int32_t>& triangle_chart,
                                           const std::vector<std::int32_t>& triangle_piece,
                                           const std::vector<std::int32_t>& texel_charts) {
  const int width = settings.lightmap_width, height = settings.lightmap_height;
  // a texel's state: kEmpty, kShared, or its piece (high half) and its chart or kSeveral (low half)
  constexpr std::int64_t kEmpty = -1, kShared = -2;
  constexpr std::uint32_t kSeveral = 0xFFFFFFFFu;
  auto state_of = [](std::int32_t piece, std::uint32_t chart) {
    return std::int64_t((std::uint64_t(std::uint32_t(piece)) << 32) | chart);
  };
  std::vector<std::atomic<std::int64_t>> state(texel_charts.size());
  for (std::size_t t = 0; t < texel_charts.size(); ++t) {
    const std::int32_t chart = texel_charts[t];
    state[t].store(chart < 0 ? kEmpty : state_of(triangle_piece[std::size_t(chart)], std::uint32_t(chart)),
                   std::memory_order_relaxed);
  }
  const float* uv = mesh.lightmap_uvs;
  tbb::task_arena arena(arena_concurrency(settings.threads));
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), mesh.triangle_count, [&](std::size_t t) {
      const std::int32_t chart = triangle_chart[t];
      if (chart < 0 || !bakes_triangle(settings, t)) return;
      const std::int32_t piece = triangle_piece[t];
      const std::int64_t own = state_of(piece, std::uint32_t(chart));
      float p[3][2];
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = mesh.indices[3 * t + std::size_t(k)];
        p[k][0] = uv[2 * std::size_t(v)] * float(width);
        p[k][1] = uv[2 * std::size_t(v) + 1] * float(height);
      }
      const float low_x = std::min({p[0][0], p[1][0], p[2][0]}), high_x = std::max({p[0][0], p[1][0], p[2][0]});
      const float low_y = std::min({p[0][1], p[1][1], p[2][1]}), high_y = std::max({p[0][1], p[1][1], p[2][1]});
      // texel x's square is [x - 1/2, x + 3/2]
      const int x0 = std::max(0, int(std::ceil(low_x - 1.5f))), x1 = std::min(width - 1, int(std::floor(high_x + 0.5f)));
      const int y0 = std::max(0, int(std::ceil(low_y - 1.5f))), y1 = std::min(height - 1, int(std::floor(high_y + 0.5f)));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          if (!meets_square(p, float(x) + 0.5f, float(y) + 0.5f)) continue;
          std::atomic<std::int64_t>& texel = state[std::size_t(y) * std::size_t(width) + std::size_t(x)];
          std::int64_t seen = texel.load(std::memory_order_relaxed);
          for (;;) {
            if (seen == own || seen == kShared) break;
            std::int64_t next;
            if (seen == kEmpty) next = own;
            else if ((seen >> 32) != std::int64_t(std::uint32_t(piece))) next = kShared;
            else if (std::uint32_t(seen) == kSeveral) break;
            else next = state_of(piece, kSeveral);
            if (texel.compare_exchange_weak(seen, next, std::memory_order_relaxed)) break;
          }
        }
    });
  });
  std::vector<std::int32_t> result(texel_charts.size());
  for (std::size_t t = 0; t < result.size(); ++t) {
    const std::int64_t value = state[t].load(std::memory_order_relaxed);
    result[t] = value == kEmpty    ? -1
                : value == kShared ? kFootprintShared
                : std::uint32_t(value) == kSeveral ? kFootprintJoined
                                                   : std::int32_t(std::uint32_t(value));
  }
  return result;
}

FootprintStats counted(const std::vector<std::int32_t>& footprint) {
  FootprintStats stats;
  for (std::int32_t state : footprint) {
    stats.footprint_texels += state != -1;
    stats.shared_footprint_texels += state == kFootprintShared;
  }
  return stats;
}

struct Constraint {
  std::int32_t unknown[8];
  float weight[8];
  int count = 0;
};

std::uint64_t bits3(const float* p) {
  std::uint32_t a, b, c;
  std::memcpy(&a, p, 4);
  std::memcpy(&b, p + 1, 4);
  std::memcpy(&c, p + 2, 4);
  return (std::uint64_t(a) * 0x9E3779B97F4A7C15ull) ^ (std::uint64_t(b) << 21) ^ (std::uint64_t(c) * 0xC2B2AE3D27D4EB4Full);
}

bool same_position(const float* a, const float* b) { return std::memcmp(a, b, 3 * sizeof(float)) == 0; }

struct SeamEdge {
  std::uint32_t a0, a1, b0, b1;  // vertex indices; a0 and b0 share a position, as do a1 and b1
};

// Seams between the triangles of the lightmap being baked (a seam between two pages is
// not stitched: each page bakes on its own).
std::vector<SeamEdge> find_seams(const TriangleMesh& mesh, const BakeSettings& settings) {
  struct EdgeRef {
    std::uint64_t key;  // of its (unordered) end positions
    std::uint32_t v0, v1;
  };
  // Edges grouped by their end positions: sorted by key, stable so that each group keeps
  // the triangles' order (one sort: a hash map of vectors took seconds on a 1M-triangle level)
  std::vector<EdgeRef> edges;
  edges.reserve(3 * mesh.triangle_count);
  for (std::size_t t = 0; t < mesh.triangle_count; ++t)
    for (int k = 0; k < 3 && bakes_triangle(settings, t); ++k) {
      const std::uint32_t v0 = mesh.indices[3 * t + k], v1 = mesh.indices[3 * t + (k + 1) % 3];
      const std::uint64_t h0 = bits3(mesh.positions + 3 * std::size_t(v0)), h1 = bits3(mesh.positions + 3 * std::size_t(v1));
      edges.push_back({std::min(h0, h1) * 31 + std::max(h0, h1), v0, v1});
    }
  std::stable_sort(edges.begin(), edges.end(), [](const EdgeRef& a, const EdgeRef& b) { return a.key < b.key; });
  auto uv_equal = [&](std::uint32_t a, std::uint32_t b) {
    return mesh.lightmap_uvs[2 * a] == mesh.lightmap_uvs[2 * b] && mesh.lightmap_uvs[2 * a + 1] == mesh.lightmap_uvs[2 * b + 1];
  };
  auto normal_equal = [&](std::uint32_t a, std::uint32_t b) {
    return dot(normalize(load3(mesh.normals + 3 * std::size_t(a))), normalize(load3(mesh.normals + 3 * std::size_t(b)))) >
           0.999f;
  };
  std::vector<SeamEdge> seams;
  for (std::size_t begin = 0, end = 0; begin < edges.size(); begin = end) {
    for (end = begin + 1; end < edges.size() && edges[end].key == edges[begin].key;) ++end;
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t j = i + 1; j < end; ++j) {
        EdgeRef a = edges[i], b = edges[j];
        const float* pa0 = mesh.positions + 3 * std::size_t(a.v0);
        const float* pa1 = mesh.positions + 3 * std::size_t(a.v1);
        if (same_position(pa0, mesh.positions + 3 * std::size_t(b.v1)) &&
            same_position(pa1, mesh.positions + 3 * std::size_t(b.v0)))
          std::swap(b.v0, b.v1);
        if (!same_position(pa0, mesh.positions + 3 * std::size_t(b.v0)) ||
            !same_position(pa1, mesh.positions + 3 * std::size_t(b.v1)))
          continue;  // hash collision, not the same edge
        if (uv_equal(a.v0, b.v0) && uv_equal(a.v1, b.v1)) continue;  // same chart: not a seam
        if (!normal_equal(a.v0, b.v0) || !normal_equal(a.v1, b.v1)) continue;  // a hard edge
        seams.push_back({a.v0, a.v1, b.v0, b.v1});
      }
  }
  return seams;
}

double mismatch_rms(const std::vector<Constraint>& constraints, const std::vector<float>& x, int channels) {
  if (constraints.empty()) return 0.0;
  double sum = 0.0;
  for (const Constraint& c : constraints)
    for (int ch = 0; ch < channels; ++ch) {
      double r = 0.0;
      for (int i = 0; i < c.count; ++i) r += double(c.weight[i]) * x[std::size_t(c.unknown[i]) * channels + ch];
      sum += r * r;
    }
  return std::sqrt(sum / (double(constraints.size()) * channels));
}

// The seam system (C^T C + λ I) x = λ baked: C holds one row per constraint (bilinear
// weights of the two sides' footprints, a - b), λ keeps stitched texels near their baked
// values. Solved for every coefficient channel at once; x is n x channels, texel-major.

// The reference: conjugate gradients over all unknowns, per channel, to a 1e-20 relative
// residual (the solver before the direct one; kept to test it against).
std::vector<double> solve_seams_cg(const std::vector<Constraint>& constraints, const std::vector<float>& baked,
                                   std::size_t n, int channels, double lambda) {
  auto apply = [&](const std::vector<double>& x, std::vector<double>& y) {
    for (std::size_t i = 0; i < n * channels; ++i) y[i] = lambda * x[i];
    for (const Constraint& c : constraints)
      for (int ch = 0; ch < channels; ++ch) {
        double r = 0.0;
        for (int i = 0; i < c.count; ++i) r += c.weight[i] * x[std::size_t(c.unknown[i]) * channels + ch];
        for (int i = 0; i < c.count; ++i) y[std::size_t(c.unknown[i]) * channels + ch] += c.weight[i] * r;
      }
  };
  std::vector<double> x(baked.begin(), baked.end()), r(n * channels), p(n * channels), q(n * channels);
  apply(x, q);
  for (std::size_t i = 0; i < n * channels; ++i) r[i] = lambda * baked[i] - q[i];
  p = r;
  std::vector<double> rho(channels, 0.0), rho0(channels, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int ch = 0; ch < channels; ++ch) rho[ch] += r[i * channels + ch] * r[i * channels + ch];
  rho0 = rho;
  for (int iteration = 0; iteration < 2000; ++iteration) {
    bool converged = true;
    for (int ch = 0; ch < channels; ++ch) converged = converged && rho[ch] <= 1e-20 * std::max(rho0[ch], 1e-30);
    if (converged) break;
    apply(p, q);
    std::vector<double> pq(channels, 0.0), next(channels, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      for (int ch = 0; ch < channels; ++ch) pq[ch] += p[i * channels + ch] * q[i * channels + ch];
    for (std::size_t i = 0; i < n; ++i)
      for (int ch = 0; ch < channels; ++ch) {
        const double alpha = pq[ch] > 0 ? rho[ch] / pq[ch] : 0.0;
        x[i * channels + ch] += alpha * p[i * channels + ch];
        r[i * channels + ch] -= alpha * q[i * channels + ch];
        next[ch] += r[i * channels + ch] * r[i * channels + ch];
      }
    for (std::size_t i = 0; i < n; ++i)
      for (int ch = 0; ch < channels; ++ch)
        p[i * channels + ch] = r[i * channels + ch] + (rho[ch] > 0 ? next[ch] / rho[ch] : 0.0) * p[i * channels + ch];
    rho = next;
  }
  return x;
}

// Sparse LDL^T whose symbolic analysis tells the numeric factorisation's cost first.
class SeamFactor : public Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> {
 public:
  // Σ_j c_j² over the columns of L (c_j its entries below the diagonal, after the AMD
  // ordering): the multiply-adds of the numeric factorisation, up to a constant.
  double factor_work() const {
    double work = 0.0;
    for (Eigen::Index j = 0; j < m_nonZerosPerCol.size(); ++j) work += double(m_nonZerosPerCol[j]) * m_nonZerosPerCol[j];
    return work;
  }
};

// Direct: the constraint graph falls into connected components (one per seam, mostly a few
// dozen texels); each component's normal matrix is factorised once by sparse LDL^T (Eigen,
// AMD ordering) and solved for all channels, components in parallel. A component above
// seam_direct_limit unknowns is factorised too when its symbolic analysis predicts at most
// seam_direct_work multiply-adds (the seam network of a terrain cut into parts: 77,804
// unknowns, 6e6, a second; the cuts through a dense mechanical model: 91,726 unknowns,
// 3.4e11, past ten minutes), else solved by preconditioned conjugate gradients. Components
// touch disjoint texels, so the result does not depend on the thread count.
std::vector<double> solve_seams_direct(const std::vector<Constraint>& constraints, const std::vector<float>& baked,
                                       std::size_t n, int channels, double lambda, int threads, int direct_limit,
                                       double direct_work) {
  std::vector<std::int32_t> parent(n);
  for (std::size_t i = 0; i < n; ++i) parent[i] = std::int32_t(i);
  auto root = [&](std::int32_t i) {
    while (parent[std::size_t(i)] != i) i = parent[std::size_t(i)] = parent[std::size_t(parent[std::size_t(i)])];
    return i;
  };
  for (const Constraint& c : constraints)
    for (int i = 1; i < c.count; ++i) {
      const std::int32_t a = root(c.unknown[0]), b = root(c.unknown[i]);
      if (a != b) parent[std::size_t(std::max(a, b))] = std::min(a, b);
    }
  // Components in order of their smallest unknown; unknowns and constraints in order.
  std::vector<std::int32_t> component_of(n, -1), local(n, -1);
  std::vector<std::vector<std::int32_t>> members;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t r = root(std::int32_t(i));
    if (component_of[std::size_t(r)] < 0) {
      component_of[std::size_t(r)] = std::int32_t(members.size());
      members.emplace_back();
    }
    const std::int32_t c = component_of[std::size_t(r)];
    component_of[i] = c;
    local[i] = std::int32_t(members[std::size_t(c)].size());
    members[std::size_t(c)].push_back(std::int32_t(i));
  }
  std::vector<std::vector<std::size_t>> rows(members.size());
  for (std::size_t k = 0; k < constraints.size(); ++k)
    rows[std::size_t(component_of[std::size_t(constraints[k].unknown[0])])].push_back(k);

  std::vector<double> x(baked.begin(), baked.end());
  std::atomic<bool> failed{false};
  tbb::task_arena arena(arena_concurrency(threads));
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), members.size(), [&](std::size_t component) {
      const std::vector<std::int32_t>& unknowns = members[component];
      const Eigen::Index m = Eigen::Index(unknowns.size());
      std::vector<Eigen::Triplet<double>> entries;
      entries.reserve(std::size_t(m) + rows[component].size() * 16);
      for (Eigen::Index i = 0; i < m; ++i) entries.emplace_back(i, i, lambda);
      for (std::size_t k : rows[component]) {
        const Constraint& c = constraints[k];
        for (int i = 0; i < c.count; ++i)
          for (int j = 0; j < c.count; ++j)
            entries.emplace_back(local[std::size_t(c.unknown[i])], local[std::size_t(c.unknown[j])],
                                 double(c.weight[i]) * double(c.weight[j]));
      }
      Eigen::SparseMatrix<double> normal(m, m);
      normal.setFromTriplets(entries.begin(), entries.end());
      Eigen::MatrixXd rhs(m, channels);
      for (Eigen::Index i = 0; i < m; ++i)
        for (int ch = 0; ch < channels; ++ch)
          rhs(i, ch) = lambda * double(baked[std::size_t(unknowns[std::size_t(i)]) * std::size_t(channels) + std::size_t(ch)]);
      Eigen::MatrixXd solution;
      SeamFactor factor;
      bool direct = m <= Eigen::Index(direct_limit);
      if (!direct && direct_work > 0.0) {
        factor.analyzePattern(normal);
        direct = factor.factor_work() <= direct_work;
      }
      if (direct) {
        factor.compute(normal);
        if (factor.info() != Eigen::Success) {
          failed = true;
          return;
        }
        solution = factor.solve(rhs);
      } else {
        // A large component (cuts through dense geometry join many seams into one). A
        // relative residual of 1e-8 times the condition number (at most (λ + 4) / λ ≈ 4,000,
        // docs/baker.md) bounds the relative error by 4e-5, a sixth of half the float16 step
        // (2^-12) of the stored values.
        Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                                 Eigen::IncompleteCholesky<double>> solver;
        solver.setTolerance(1e-8);
        solver.setMaxIterations(4000);
        solver.compute(normal);
        if (solver.info() != Eigen::Success) {
          failed = true;
          return;
        }
        solution = solver.solveWithGuess(rhs, rhs / lambda);  // the baked values: where stitching starts
      }
      for (Eigen::Index i = 0; i < m; ++i)
        for (int ch = 0; ch < channels; ++ch)
          x[std::size_t(unknowns[std::size_t(i)]) * std::size_t(channels) + std::size_t(ch)] = solution(i, ch);
    });
  });
  // C^T C + λ I is symmetric positive definite for λ > 0, so this does not happen.
  if (failed) throw std::runtime_error("seam stitching: a component's factorisation failed");
  return x;
}

void stitch_seams(const TriangleMesh& mesh, const BakeSettings& settings, Lightmap& map, BakeStats& stats) {
  const std::vector<SeamEdge> seams = find_seams(mesh, settings);
  stats.seam_edges = seams.size();
  if (seams.empty()) return;
  const int channels = map.channels;
  std::vector<std::int32_t> unknown_of(std::size_t(map.width) * map.height, -1);  // -1: not an unknown
  std::vector<std::size_t> texels;
  std::vector<Constraint> constraints;
  auto unknown = [&](std::size_t texel) {
    if (unknown_of[texel] < 0) {
      unknown_of[texel] = std::int32_t(texels.size());
      texels.push_back(texel);
    }
    return unknown_of[texel];
  };
  const float* uv = mesh.lightmap_uvs;
  for (const SeamEdge& seam : seams) {
    auto texel_length = [&](std::uint32_t p, std::uint32_t q) {
      return std::hypot((uv[2 * q] - uv[2 * p]) * map.width, (uv[2 * q + 1] - uv[2 * p + 1]) * map.height);
    };
    const float length = std::max(texel_length(seam.a0, seam.a1), texel_length(seam.b0, seam.b1));
    const int points = std::max(2, int(std::ceil(2.0f * length)));
    for (int j = 0; j < points; ++j) {
      const float t = (j + 0.5f) / points;
      const Footprint a = bilinear(uv[2 * seam.a0] + t * (uv[2 * seam.a1] - uv[2 * seam.a0]),
                                   uv[2 * seam.a0 + 1] + t * (uv[2 * seam.a1 + 1] - uv[2 * seam.a0 + 1]), map.width, map.height);
      const Footprint b = bilinear(uv[2 * seam.b0] + t * (uv[2 * seam.b1] - uv[2 * seam.b0]),
                                   uv[2 * seam.b0 + 1] + t * (uv[2 * seam.b1 + 1] - uv[2 * seam.b0 + 1]), map.width, map.height);
      bool usable = true;
      for (int k = 0; k < 4; ++k) usable = usable && map.filled[a.texel[k]] && map.filled[b.texel[k]];
      if (!usable) continue;
      Constraint c;
      auto add = [&](std::size_t texel, float w) {
        const std::int32_t u = unknown(texel);
        for (int i = 0; i < c.count; ++i)
          if (c.unknown[i] == u) {
            c.weight[i] += w;
            return;
          }
        c.unknown[c.count] = u;
        c.weight[c.count++] = w;
      };
      for (int k = 0; k < 4; ++k) add(a.texel[k], a.weight[k]);
      for (int k = 0; k < 4; ++k) add(b.texel[k], -b.weight[k]);
      constraints.push_back(c);
    }
  }
  stats.seam_constraints = constraints.size();
  if (constraints.empty()) return;

  const std::size_t n = texels.size();
  std::vector<float> baked(n * channels);
  for (std::size_t i = 0; i < n; ++i) std::copy(map.at(texels[i]), map.at(texels[i]) + channels, &baked[i * channels]);
  stats.seam_mismatch_before = mismatch_rms(constraints, baked, channels);

  const std::vector<double> x = settings.seam_solver == SeamSolver::conjugate_gradient
                                     ? solve_seams_cg(constraints, baked, n, channels, settings.seam_regularization)
                                     : solve_seams_direct(constraints, baked, n, channels, settings.seam_regularization,
                                                          settings.threads, settings.seam_direct_limit,
                                                          settings.seam_direct_work);
  std::vector<float> stitched(x.begin(), x.end());
  stats.seam_mismatch_after = mismatch_rms(constraints, stitched, channels);
  for (std::size_t i = 0; i < n; ++i) std::copy(&stitched[i * channels], &stitched[(i + 1) * channels], map.at(texels[i]));
}

}  // namespace

FootprintStats footprint_stats(const TriangleMesh& mesh, const BakeSettings& settings) {
  if (settings.lightmap_width <= 0 || settings.lightmap_height <= 0)
    throw std::invalid_argument("footprint_stats: lightmap_size must be positive");
  if (!settings.triangle_pages.empty() && settings.triangle_pages.size() != mesh.triangle_count)
    throw std::invalid_argument("footprint_stats: triangle_pages must have one page per triangle");
  // the raster's triangles: this page's, with finite UVs that span an area
  std::vector<std::uint8_t> usable(mesh.triangle_count, 0);
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    if (!bakes_triangle(settings, t)) continue;
    float p[3][2];
    bool finite = true;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.indices[3 * t + std::size_t(k)];
      if (v >= mesh.vertex_count) throw std::invalid_argument("footprint_stats: an index is out of range");
      p[k][0] = mesh.lightmap_uvs[2 * std::size_t(v)] * float(settings.lightmap_width);
      p[k][1] = mesh.lightmap_uvs[2 * std::size_t(v) + 1] * float(settings.lightmap_height);
      finite = finite && std::isfinite(p[k][0]) && std::isfinite(p[k][1]);
    }
    const double area = 0.5 * std::fabs(double(p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) -
                                        double(p[2][0] - p[0][0]) * (p[1][1] - p[0][1]));
    usable[t] = finite && area > 1e-12;
  }
  const std::vector<std::int32_t> charts = lightmap_charts(mesh, usable);
  const std::vector<std::int32_t> none(std::size_t(settings.lightmap_width) * settings.lightmap_height, -1);
  return counted(footprint_charts(mesh, settings, charts, lightmap_pieces(mesh, charts), none));
}

void filter_lightmap(const TriangleMesh& mesh, const BakeSettings& settings,
                     const std::vector<std::int32_t>& triangle_chart, BakeResult& result) {
  Lightmap map{result.width, result.height, result.coefficient_count, result.coefficients, result.charts, {}};
  const std::size_t texels = std::size_t(result.width) * result.height;
  map.filled.resize(texels);
  for (std::size_t t = 0; t < texels; ++t) map.filled[t] = result.coverage[t] && result.validity[t];

  tbb::task_arena arena(arena_concurrency(settings.threads));
  // Invalid covered texels, until nothing changes; then the first gutter ring.
  arena.execute([&] {
    Dilation covered(map, result.coverage, false);
    while (covered.pass() > 0) {
    }
  });
  const std::vector<std::int32_t> footprint =
      footprint_charts(mesh, settings, triangle_chart, lightmap_pieces(mesh, triangle_chart), result.charts);
  const FootprintStats footprints = counted(footprint);
  result.stats.footprint_texels = footprints.footprint_texels;
  result.stats.shared_footprint_texels = footprints.shared_footprint_texels;
  Dilation gutter(map, result.coverage, true, &footprint);  // its candidates once the covered texels are filled
  int gutter_passes = 0;
  if (settings.gutter > 0) {
    arena.execute([&] { gutter.pass(); });
    ++gutter_passes;
  }
  if (settings.stitch_seams) stitch_seams(mesh, settings, map, result.stats);
  for (; gutter_passes < settings.gutter; ++gutter_passes) arena.execute([&] { gutter.pass(); });

  for (std::size_t t = 0; t < texels; ++t) result.stats.unfilled_texels += result.coverage[t] && !map.filled[t];
}

}  // namespace prt::baker
