// Conservative rasterisation of triangles in lightmap space.
//
// Every triangle is clipped against every texel square its UV bounding box touches
// (Sutherland-Hodgman); the clipped polygon's area is the triangle's coverage of the
// texel and its centroid is where the texel's sample goes. The triangle with the most
// coverage owns the texel (ties: the lower triangle index). Triangles smaller than a
// texel still cover (and may own) the texel they fall in. Triangles with non-finite
// coordinates, or with zero area in UV (they have no lightmap footprint), are skipped
// and counted.
#pragma once

#include <cstdint>
#include <vector>

#include "prt_raytrace/geometry.h"
#include "prt_baker/baker.h"

namespace prt::baker {

using namespace raytrace;  // Vec3 and the geometry helpers

struct TexelSample {
  std::int32_t triangle = -1;   // owner, -1 when uncovered
  float coverage = 0.0f;        // covered area in texel units (0..1)
  Vec3 position, normal;        // world position at the covered part's centroid; unit geometric normal
  float texel_size = 0.0f;      // world length of a texel edge on the owner (sqrt of area ratio)
};

struct RasterResult {
  int width = 0, height = 0;    // of the sample grid (lightmap size x supersamples)
  std::vector<TexelSample> samples;
  std::vector<std::int32_t> triangle_chart;  // chart id per triangle (-1: skipped triangle)
  std::uint64_t degenerate_uv_triangles = 0, nan_triangles = 0;
};

// Chart id of each triangle (-1 where not `usable`): triangles sharing an edge with
// identical lightmap UVs at both ends are one chart, named by its lowest triangle.
std::vector<std::int32_t> lightmap_charts(const TriangleMesh& mesh, const std::vector<std::uint8_t>& usable);

// Piece id of each triangle (-1 where its chart is -1): charts whose triangles touch in UV
// at a point (a corner's UV equal to another's) are one piece, named by its lowest triangle.
std::vector<std::int32_t> lightmap_pieces(const TriangleMesh& mesh, const std::vector<std::int32_t>& triangle_chart);

// Samples on a (width * s) x (height * s) grid, s = settings.supersamples.
RasterResult rasterize_texels(const TriangleMesh& mesh, const BakeSettings& settings);

}  // namespace prt::baker
