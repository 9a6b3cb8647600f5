"""Visibility a vertex for sub-texel geometry (`[[meshes]] visibility_at`, format 1.5).

Foliage and other thin, many-piece meshes are a poor fit for a lightmap: at a level's texel
density a grass blade is a sliver a tenth of a texel wide, yet each of its charts takes a
padded cell of some 5 x 5 texels, and thousands of them fill the atlas with gutter (the
generated 1M-triangle level: about 16,600 blade charts, 0.3 texel² of surface in some 0.5 M
texels of page) and its packing with work. Such a mesh is stored as a *vertex set* instead:
the baker's visibility at each of its vertices (prt.baker.bake_point_visibility, the same SH
projection as at a texel sample, traced from the vertex along its normal against the whole
scene), which the renderer interpolates across each triangle (the classic per-vertex PRT of
Sloan et al. 2002, here beside the normal-mapped lightmap of the rest of the scene).

A mesh is stored at vertices when its entry says `visibility_at = "vertices"`, or with
`"auto"` when its connected pieces average less than one texel of surface at its density
(texels_per_metre x lightmap_scale): then every chart would be mostly gutter, and its
vertices sample it more densely than its texels would. The cook then has two sets: the
lightmap of every other mesh (raw or PCA, as [visibility] says; unwrapped and baked with the
vertex meshes occluding) and one vertex set of raw visibility at the scene's order, capped
at format.MAX_VERTEX_VISIBILITY_ORDER (6)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..bundle import RepresentationSet
from ..bundle import format as fmt
from . import unwrap
from .errors import CookError

AUTO_TEXELS_PER_PIECE = 1.0  # "auto": vertices below this mean surface a connected piece, in texels


def mean_piece_texels(positions: np.ndarray, indices: np.ndarray, texels_per_metre: float) -> float:
    """The surface of a mesh's connected pieces (triangles that share vertices), on average,
    in texels at `texels_per_metre`."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if not len(indices):
        return math.inf
    used, local = np.unique(indices, return_inverse=True)
    local = local.reshape(-1, 3)
    edges = np.concatenate([local[:, :2], local[:, 1:]])
    graph = coo_matrix((np.ones(len(edges), np.int8), (edges[:, 0], edges[:, 1])), shape=(len(used), len(used)))
    pieces, _ = connected_components(graph, directed=False)
    return unwrap.surface_area(positions, indices) * texels_per_metre ** 2 / pieces


def entries_at_vertices(manifest, imported) -> list[int]:
    """The manifest meshes whose visibility is stored at their vertices."""
    numbers = [number for number, entry in enumerate(manifest.meshes) if entry.visibility_at == "vertices"]
    automatic = [number for number, entry in enumerate(manifest.meshes) if entry.visibility_at == "auto"]
    if automatic:
        density = manifest.texels_per_metre
        if density is None:  # an explicit resolution: the density it gives the whole scene
            density = unwrap.density_for_resolution(imported.positions, imported.indices, manifest.resolution,
                                                    imported.entry, [e.lightmap_scale for e in manifest.meshes])
        for number in automatic:
            triangles = imported.indices[imported.entry == number]
            texels = density * manifest.meshes[number].lightmap_scale
            if len(triangles) and mean_piece_texels(imported.positions, triangles, texels) < AUTO_TEXELS_PER_PIECE:
                numbers.append(number)
    numbers = sorted(set(numbers) & set(int(n) for n in np.unique(imported.entry)))
    if numbers and np.isin(imported.entry, numbers).all():
        raise CookError(f"{manifest.path}: every mesh would be stored at its vertices, leaving no lightmap; "
                        'set visibility_at = "texels" on at least one mesh')
    return numbers


def vertex_order(manifest) -> int:
    return min(manifest.visibility_order, fmt.MAX_VERTEX_VISIBILITY_ORDER)


def lightmap_subset(imported, triangles: np.ndarray, key: str):
    """The imported scene without the vertex meshes' triangles (what the lightmap holds)."""
    return dataclasses.replace(imported, key=key, indices=imported.indices[triangles],
                               material=imported.material[triangles], entry=imported.entry[triangles])


def bake_vertices(manifest, cache, imported, triangles: np.ndarray, jobs: int, quiet: bool, cancel=None):
    """Raw visibility at every vertex the `triangles` use (ascending vertex number), against
    every triangle of the scene; cached. Returns (RepresentationSet of kind vertex with
    first_vertex 0, the bake's statistics)."""
    from tqdm import tqdm

    from ..baker import bake_point_visibility

    order = vertex_order(manifest)
    used = np.unique(imported.indices[triangles])
    key = cache.key("vertex_bake", {"import": imported.key, "vertices": int(len(used)),
                                    "triangles": int(len(triangles)), "order": order,
                                    "rays": manifest.rays_per_texel, "seed": manifest.seed,
                                    "bias_scale": manifest.baker.get("bias_scale", 1.0),
                                    "noise_tolerance": manifest.noise_tolerance})
    data = cache.load("vertex_bake", key)
    if data is None:
        with tqdm(total=len(used), unit="vertex", unit_scale=True, desc="vertex bake", disable=quiet,
                  leave=False) as bar:
            def progress(done, total, phase):
                if cancel is not None:
                    cancel()
                bar.update(done - bar.n)

            normals = imported.normals[used].astype(np.float32)
            result = bake_point_visibility(
                imported.positions.astype(np.float32), imported.normals.astype(np.float32),
                imported.indices.astype(np.uint32), sample_positions=imported.positions[used].astype(np.float32),
                sample_normals=normals, order=order, rays_per_point=manifest.rays_per_texel, seed=manifest.seed,
                bias_scale=float(manifest.baker.get("bias_scale", 1.0)), noise_tolerance=manifest.noise_tolerance,
                threads=jobs, progress=progress)
        data = {"coefficients": result["coefficients"], "rays": np.array(result["occlusion_rays"]),
                "seconds": np.array(result["seconds"])}
        cache.store("vertex_bake", key, data)
    dtype = np.float16 if manifest.storage == "float16" else np.float32
    stats = {"vertices": int(len(used)), "occlusion_rays": int(data["rays"]), "seconds": float(data["seconds"])}
    return RepresentationSet("vertex", order, visibility=data["coefficients"].astype(dtype)), stats
