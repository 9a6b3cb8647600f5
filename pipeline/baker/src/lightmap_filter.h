// Post-process of baked visibility, in this order: dilate -> seams -> dilate (docs/baker.md).
//
// Dilation (Jacobi passes, so the result does not depend on visiting order): an
// invalid covered texel takes the average of its filled 8-neighbours of the same chart,
// repeated until nothing changes; a gutter texel (covered by no triangle) takes the
// average of its filled neighbours of their most common chart and joins that chart,
// for `gutter` passes (the first pass before stitching, so that bilinear footprints at
// chart borders have values; the rest after). A gutter texel that lies in the bilinear
// footprint of one chart's triangles (the texels a lookup inside them reads) takes that
// chart instead, so charts whose footprints touch (padding 0) keep their lookups apart;
// `triangle_chart` is the raster's chart of each triangle.
//
// Seams: edges shared by two triangles with equal positions and equal shading normals
// at both ends but different lightmap UVs. Along each such edge pair, constraint points
// every half texel require the bilinear lookups on both sides to agree; the stitched
// texels x minimise Σ_c (lookup_a(x) - lookup_b(x))² + λ Σ_i (x_i - baked_i)², solved by
// conjugate gradients for every coefficient layer (the system is the same for all).
#pragma once

#include "prt_baker/baker.h"

namespace prt::baker {

using namespace raytrace;  // Vec3 and the geometry helpers

void filter_lightmap(const TriangleMesh& mesh, const BakeSettings& settings,
                     const std::vector<std::int32_t>& triangle_chart, BakeResult& result);

}  // namespace prt::baker
