// Parameterisations of the LH table over the sphere of normals.
//
// Both use a corner-sampled grid: texel centres lie on each tile's boundary, so a value
// on a tile edge is stored exactly once per side and bilinear lookups clamped inside a
// tile are C0 across the seams (docs/design.md, "The lighting × cosine table").
//
// Dual paraboloid (the talk's choice): two R x R tiles side by side, tile 0 for the
// hemisphere n.y >= 0 (world up), tile 1 for n.y < 0. A tile's square [-1, 1]^2 maps to
// the unit disc by Shirley & Chiu's concentric mapping (1997), and the disc to the
// hemisphere by the paraboloid d = (2 a, +-(1 - r^2), 2 b) / (1 + r^2). Tile 1 is the
// mirror image of tile 0 through the equator, so equator points coincide.
//
// Octahedral (Engelhardt & Dachsbacher 2008; Cigolle et al. 2014): one R x R tile; the
// square [-1, 1]^2 is the octahedron |x| + |y| + |z| = 1 unfolded with +Y as the centre,
// lower half folded out to the corners. The square's boundary is the fold: opposite edge
// points that are mirror images hold the same direction.
//
// Cube map: six R x R tiles in a 3R x 2R atlas, tile f = 0..5 for the faces +X, -X, +Y, -Y,
// +Z, -Z at (f mod 3, f div 3). Face (axis a, sign σ) holds d ∝ σ e_a + s e_u + t e_v with
// (u, v) the next two axes in cyclic order (x: y, z; y: z, x; z: x, y) and (s, t) in
// [-1, 1]^2; a direction goes to the face of its largest |component|. Kept as tiles of one
// 2D texture, not a GL cube map, so every layout shares the upload and the layer fetch; the
// corner sampling stands in for seamless cube filtering.
//
// Latitude-longitude (the naive baseline): one 2R x R tile, column i at azimuth
// φ = 2π i / (2R - 1) about +Y (φ = atan2(z, x)), row j at polar angle θ = π j / (R - 1); the
// first and last columns are the same meridian and every texel of a pole row is the pole.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

namespace prt {

// The values are the fragment shader's lh_layout numbers.
enum class LhParameterization { dual_paraboloid = 0, octahedral = 1, cube_map = 2, latitude_longitude = 3 };

// "dual_paraboloid", "octahedral", "cube_map", "latitude_longitude"
const char* lh_parameterization_name(LhParameterization parameterization);
std::optional<LhParameterization> parse_lh_parameterization(std::string_view name);

struct LhLayout {
  LhParameterization parameterization = LhParameterization::dual_paraboloid;
  int resolution = 32;       // R: texels per tile side
  int width = 0, height = 0; // whole table in texels
  std::size_t texel_count() const { return std::size_t(width) * height; }
};

// Throws std::invalid_argument unless 2 <= resolution <= 1024.
LhLayout make_lh_layout(LhParameterization parameterization, int resolution);

// Unit direction of every texel centre (texel_count x 3, row-major texels).
std::vector<float> lh_texel_directions(const LhLayout& layout);

// Continuous texel coordinates (x, y) of a unit direction, in the convention where
// texel (i, j) has its centre at (i, j); a bilinear lookup of (x, y) stays inside the
// direction's tile.
void lh_lookup_coordinates(const LhLayout& layout, const float direction[3], float* x, float* y);

}  // namespace prt
