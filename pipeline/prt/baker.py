"""The Embree visibility baker (C++ extension prt._baker): per lightmap texel, the SH
projection of binary visibility, with sample placement, back-face classification,
dilation and seam stitching. See pipeline/baker/include/prt_baker/baker.h for the
phases and conventions.

bake_visibility(positions, normals, lightmap_uvs, indices, *, lightmap_size=(W, H),
                order=4, rays_per_texel=256, seed=0, supersamples=1, bias_scale=1.0,
                push_out=True, classification_rays=64, invalid_threshold=0.5, gutter=2,
                stitch_seams=True, seam_regularization=1e-3, threads=0, embree_config="",
                progress=None, seam_solver="direct", triangle_pages=None, page=0,
                noise_tolerance=0.0, seam_direct_limit=8192, seam_direct_work=2e9, scene=None) -> dict
    positions, normals: (V, 3) float32; lightmap_uvs: (V, 2) float32; indices: (T, 3)
    uint32 with counter-clockwise front faces. progress(done, total, phase) is called
    from the calling thread about every 50 ms. triangle_pages ((T,) uint32) with page:
    only that page's triangles are rasterised and stitched; all occlude. noise_tolerance > 0:
    each texel stops tracing at the first of 256, 512, ... rays (<= rays_per_texel) where its
    cosine-weighted visibility moved by at most that fraction (of itself, or of 0.1 pi) over
    each of the last two doublings (baker.h); stats "occlusion_rays" counts the rays traced. seam_direct_limit,
    seam_direct_work: a seam component with more unknowns is solved by preconditioned conjugate
    gradients instead of sparse LDL^T unless the symbolic analysis predicts at most that many
    multiply-adds for its factor. Returns "coefficients" (H, W, order^2)
    float32 in world space, "validity", "coverage" (H, W) bool, "charts" (H, W) int32,
    "sample_positions", "sample_normals" (H, W, 3) float32 and "stats" (counts, rays,
    seconds, seam mismatch before/after). scene: a PrebuiltScene of these positions and
    indices, traced instead of a scene built for this call (the same bits).

bake_point_visibility(positions, normals, indices, *, sample_positions, sample_normals, order=4,
                      rays_per_point=256, seed=0, bias_scale=1.0, noise_tolerance=0.0, threads=0,
                      embree_config="", progress=None, scene=None) -> dict
    Visibility at points (S, 3) with normals (S, 3), against the triangles (positions, indices):
    per point the same SH projection the lightmap bake makes at a texel sample, traced from the
    point along its normal, with point p's own ray sequence; no placement, classification or
    filters. For vertex representation sets (format 1.5). Returns "coefficients" (S, order^2)
    float32, "occlusion_rays" and "seconds".

PrebuiltScene(positions, indices, *, embree_config="")
    The Embree scene of (V, 3) float32 positions and (T, 3) uint32 indices, built once (its
    own copy of both) for several bakes of that geometry: a paged lightmap's pages, a cluster
    worker's tasks. A bake given one checks that its positions, indices and embree_config are
    those the scene was built from (ValueError otherwise).

bake_indirect(positions, normals, lightmap_uvs, indices, bake, albedo, *, rays_per_texel=128,
              bounces=1, seed=0, bias_scale=1.0, threads=0, embree_config="", progress=None) -> dict
    The order-3 world-SH transfer of diffusely bounced light at every valid texel of `bake`
    (a bake_visibility result of the same unpaged lightmap), over `albedo` (prt.albedo.SceneAlbedo):
    "transfer" (H, W, 3, 9) colour-major, so the bounced S at a texel under lighting with SH
    coefficients L (9, 3) is Σ_j L[j, c] transfer[c, j]; "direct" (H, W, 9), the direct
    transfer the bounces start from; "rays", "hits", "unlit_hits" (hits whose four lightmap
    texels are all invalid), "seconds" (baker.h, bake_indirect).
"""

from __future__ import annotations

from ._baker import (MAX_THREADS, PrebuiltScene, bake_point_visibility, bake_visibility, footprint_stats,
                     raw_occlusion_throughput)
from ._baker import bake_indirect as _bake_indirect
from .albedo import SceneAlbedo

__all__ = ["MAX_THREADS", "PrebuiltScene", "bake_indirect", "bake_point_visibility", "bake_visibility",
           "footprint_stats", "raw_occlusion_throughput"]


def bake_indirect(positions, normals, lightmap_uvs, indices, bake: dict, albedo: SceneAlbedo, *,
                  rays_per_texel: int = 128, bounces: int = 1, seed: int = 0, bias_scale: float = 1.0,
                  threads: int = 0, embree_config: str = "", progress=None) -> dict:
    return _bake_indirect(positions, normals, lightmap_uvs, indices, sample_positions=bake["sample_positions"],
                          sample_normals=bake["sample_normals"], validity=bake["validity"], **albedo.arguments(),
                          rays_per_texel=rays_per_texel, bounces=bounces, seed=seed, bias_scale=bias_scale,
                          threads=threads, embree_config=embree_config, progress=progress)
