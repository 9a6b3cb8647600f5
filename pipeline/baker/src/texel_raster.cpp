#include "texel_raster.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <cstring>
#include <utility>

namespace prt::baker {

using namespace raytrace;  // Vec3, Tracer, the sample sequences, the Embree scene
namespace {

struct Point2 {
  double x, y;
};

// Clip a convex polygon against x >= bound (axis 0) or x <= bound, etc.
template <class Inside, class Intersect>
int clip(const Point2* in, int count, Point2* out, Inside inside, Intersect intersect) {
  int n = 0;
  for (int i = 0; i < count; ++i) {
    const Point2& a = in[i];
    const Point2& b = in[(i + 1) % count];
    const bool ia = inside(a), ib = inside(b);
    if (ia) out[n++] = a;
    if (ia != ib) out[n++] = intersect(a, b);
  }
  return n;
}

// Area and centroid of the triangle clipped to the unit square at (x0, y0).
bool clip_to_texel(const Point2 triangle[3], double x0, double y0, double* area, Point2* centroid) {
  Point2 a[10], b[10];
  std::copy(triangle, triangle + 3, a);
  int n = 3;
  const double x1 = x0 + 1, y1 = y0 + 1;
  auto lerp_x = [](double bound) {
    return [bound](const Point2& p, const Point2& q) {
      const double t = (bound - p.x) / (q.x - p.x);
      return Point2{bound, p.y + t * (q.y - p.y)};
    };
  };
  auto lerp_y = [](double bound) {
    return [bound](const Point2& p, const Point2& q) {
      const double t = (bound - p.y) / (q.y - p.y);
      return Point2{p.x + t * (q.x - p.x), bound};
    };
  };
  n = clip(a, n, b, [&](const Point2& p) { return p.x >= x0; }, lerp_x(x0));
  n = clip(b, n, a, [&](const Point2& p) { return p.x <= x1; }, lerp_x(x1));
  n = clip(a, n, b, [&](const Point2& p) { return p.y >= y0; }, lerp_y(y0));
  n = clip(b, n, a, [&](const Point2& p) { return p.y <= y1; }, lerp_y(y1));
  if (n < 3) return false;
  double twice_area = 0, cx = 0, cy = 0;
  for (int i = 0; i < n; ++i) {
    const Point2& p = a[i];
    const Point2& q = a[(i + 1) % n];
    const double c = p.x * q.y - q.x * p.y;
    twice_area += c;
    cx += (p.x + q.x) * c;
    cy += (p.y + q.y) * c;
  }
  if (std::fabs(twice_area) < 1e-14) return false;
  *area = std::fabs(twice_area) * 0.5;
  *centroid = {cx / (3.0 * twice_area), cy / (3.0 * twice_area)};
  return true;
}

struct Union {
  std::vector<std::int32_t> parent;
  explicit Union(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::int32_t find(std::int32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(std::int32_t a, std::int32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

std::uint64_t uv_key(const float* uv) {
  std::uint32_t u, v;
  std::memcpy(&u, uv, 4);
  std::memcpy(&v, uv + 1, 4);
  return std::uint64_t(u) << 32 | v;
}

bool finite3(const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

}  // namespace

std::vector<std::int32_t> lightmap_charts(const TriangleMesh& mesh, const std::vector<std::uint8_t>& usable) {
  // Triangles sharing an edge with identical lightmap UVs at both ends. The edges are grouped
  // by one sort of their UV keys (a hash map took most of a 1M-triangle level's raster
  // phase); each group is joined, and a chart's id is its lowest triangle (Union's root),
  // whatever the order of the joins.
  std::vector<std::int32_t> triangle_chart(mesh.triangle_count, -1);
  struct UvEdge {
    std::uint64_t a, b;
    std::int32_t triangle;
  };
  std::vector<UvEdge> edges;
  edges.reserve(mesh.triangle_count * 3);
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    if (!usable[t]) continue;
    const std::uint32_t* tri = mesh.indices + 3 * t;
    for (int k = 0; k < 3; ++k) {
      std::uint64_t a = uv_key(mesh.lightmap_uvs + 2 * std::size_t(tri[k]));
      std::uint64_t b = uv_key(mesh.lightmap_uvs + 2 * std::size_t(tri[(k + 1) % 3]));
      if (a > b) std::swap(a, b);
      edges.push_back({a, b, std::int32_t(t)});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const UvEdge& x, const UvEdge& y) {
    return x.a != y.a ? x.a < y.a : x.b != y.b ? x.b < y.b : x.triangle < y.triangle;
  });
  Union charts(mesh.triangle_count);
  for (std::size_t i = 1; i < edges.size(); ++i)
    if (edges[i].a == edges[i - 1].a && edges[i].b == edges[i - 1].b) charts.join(edges[i - 1].triangle, edges[i].triangle);
  for (std::size_t t = 0; t < mesh.triangle_count; ++t)
    if (usable[t]) triangle_chart[t] = charts.find(std::int32_t(t));
  return triangle_chart;
}

std::vector<std::int32_t> lightmap_pieces(const TriangleMesh& mesh, const std::vector<std::int32_t>& triangle_chart) {
  // the triangles' corners sorted by UV key; corners with one key join their charts
  struct Corner {
    std::uint64_t key;
    std::int32_t triangle;
  };
  std::vector<Corner> corners;
  corners.reserve(mesh.triangle_count * 3);
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    if (triangle_chart[t] < 0) continue;
    for (int k = 0; k < 3; ++k)
      corners.push_back({uv_key(mesh.lightmap_uvs + 2 * std::size_t(mesh.indices[3 * t + std::size_t(k)])),
                         std::int32_t(t)});
  }
  std::sort(corners.begin(), corners.end(), [](const Corner& x, const Corner& y) {
    return x.key != y.key ? x.key < y.key : x.triangle < y.triangle;
  });
  Union pieces(mesh.triangle_count);
  for (std::size_t t = 0; t < mesh.triangle_count; ++t)
    if (triangle_chart[t] >= 0) pieces.join(std::int32_t(t), triangle_chart[t]);
  for (std::size_t i = 1; i < corners.size(); ++i)
    if (corners[i].key == corners[i - 1].key) pieces.join(corners[i - 1].triangle, corners[i].triangle);
  std::vector<std::int32_t> triangle_piece(mesh.triangle_count, -1);
  for (std::size_t t = 0; t < mesh.triangle_count; ++t)
    if (triangle_chart[t] >= 0) triangle_piece[t] = pieces.find(std::int32_t(t));
  return triangle_piece;
}

RasterResult rasterize_texels(const TriangleMesh& mesh, const BakeSettings& settings) {
  const int s = settings.supersamples;
  RasterResult result;
  result.width = settings.lightmap_width * s;
  result.height = settings.lightmap_height * s;
  result.samples.assign(std::size_t(result.width) * result.height, TexelSample{});
  std::vector<double> best_area(result.samples.size(), 0.0);
  std::vector<Point2> best_centroid(result.samples.size());
  result.triangle_chart.assign(mesh.triangle_count, -1);
  std::vector<std::uint8_t> usable(mesh.triangle_count, 0);

  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    if (!bakes_triangle(settings, t)) continue;
    const std::uint32_t* tri = mesh.indices + 3 * t;
    bool finite = true;
    Point2 uv[3];
    for (int k = 0; k < 3; ++k) {
      const float* p = mesh.positions + 3 * std::size_t(tri[k]);
      const float* q = mesh.lightmap_uvs + 2 * std::size_t(tri[k]);
      finite = finite && finite3(p) && std::isfinite(q[0]) && std::isfinite(q[1]);
      uv[k] = {double(q[0]) * result.width, double(q[1]) * result.height};
    }
    if (!finite) {
      ++result.nan_triangles;
      continue;
    }
    const double uv_area = 0.5 * std::fabs((uv[1].x - uv[0].x) * (uv[2].y - uv[0].y) -
                                           (uv[2].x - uv[0].x) * (uv[1].y - uv[0].y));
    if (!(uv_area > 1e-12)) {
      ++result.degenerate_uv_triangles;
      continue;
    }
    usable[t] = 1;
    const int x_begin = std::max(0, int(std::floor(std::min({uv[0].x, uv[1].x, uv[2].x}))));
    const int x_end = std::min(result.width - 1, int(std::floor(std::max({uv[0].x, uv[1].x, uv[2].x}))));
    const int y_begin = std::max(0, int(std::floor(std::min({uv[0].y, uv[1].y, uv[2].y}))));
    const int y_end = std::min(result.height - 1, int(std::floor(std::max({uv[0].y, uv[1].y, uv[2].y}))));
    for (int y = y_begin; y <= y_end; ++y)
      for (int x = x_begin; x <= x_end; ++x) {
        double area;
        Point2 centroid;
        if (!clip_to_texel(uv, x, y, &area, &centroid)) continue;
        const std::size_t at = std::size_t(y) * result.width + x;
        if (area > best_area[at]) {
          best_area[at] = area;
          best_centroid[at] = centroid;
          result.samples[at].triangle = std::int32_t(t);
        }
      }
  }

  // World-space sample at each owner's covered centroid (barycentric in UV).
  for (std::size_t at = 0; at < result.samples.size(); ++at) {
    TexelSample& sample = result.samples[at];
    if (sample.triangle < 0) continue;
    const std::uint32_t* tri = mesh.indices + 3 * std::size_t(sample.triangle);
    Point2 uv[3];
    Vec3 p[3];
    for (int k = 0; k < 3; ++k) {
      const float* q = mesh.lightmap_uvs + 2 * std::size_t(tri[k]);
      uv[k] = {double(q[0]) * result.width, double(q[1]) * result.height};
      p[k] = load3(mesh.positions + 3 * std::size_t(tri[k]));
    }
    const Point2 c = best_centroid[at];
    const double det = (uv[1].x - uv[0].x) * (uv[2].y - uv[0].y) - (uv[2].x - uv[0].x) * (uv[1].y - uv[0].y);
    const double b1 = ((c.x - uv[0].x) * (uv[2].y - uv[0].y) - (uv[2].x - uv[0].x) * (c.y - uv[0].y)) / det;
    const double b2 = ((uv[1].x - uv[0].x) * (c.y - uv[0].y) - (c.x - uv[0].x) * (uv[1].y - uv[0].y)) / det;
    const double b0 = 1.0 - b1 - b2;
    sample.position = {float(b0 * p[0].x + b1 * p[1].x + b2 * p[2].x), float(b0 * p[0].y + b1 * p[1].y + b2 * p[2].y),
                       float(b0 * p[0].z + b1 * p[1].z + b2 * p[2].z)};
    const Vec3 face = cross(p[1] - p[0], p[2] - p[0]);
    sample.normal = normalize(face);
    sample.coverage = float(best_area[at]);
    sample.texel_size = float(std::sqrt(0.5 * double(length(face)) / (0.5 * std::fabs(det))));
  }

  result.triangle_chart = lightmap_charts(mesh, usable);
  return result;
}

}  // namespace prt::baker
