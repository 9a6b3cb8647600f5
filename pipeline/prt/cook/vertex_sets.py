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

A mesh is stored at vertices when its entry says `visibility_at = "vertices"`; with
`"auto"`, each of its connected pieces is, when it has at least as many vertices as texels
of surface at the mesh's density (texels_per_metre x lightmap_scale): its vertices then
sample it as densely as its texels would, and its chart would be mostly gutter (the bolts
and small parts of a mechanical model, the blades of a grass mesh). The cook then has two
sets: the lightmap of every other triangle (raw or PCA, as [visibility] says; unwrapped and
baked with the vertex triangles occluding) and one vertex set of raw visibility at the
scene's order, capped at format.MAX_VERTEX_VISIBILITY_ORDER (6)."""

from __future__ import annotations

import dataclasses
import hashlib
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..bundle import RepresentationSet
from ..bundle import format as fmt
from . import unwrap
from .errors import CookError


def pieces_at_vertices(positions: np.ndarray, indices: np.ndarray, texels_per_metre: float) -> np.ndarray:
    """(T,) bool: the triangles of the connected pieces (triangles that share vertices) that
    have at least as many vertices as texels of surface at `texels_per_metre`: there the
    vertices sample the piece as densely as its texels would, and its chart would be mostly
    gutter (a 2-texel padding around a piece of A texels leaves it A / (sqrt(A) + 4)² of its cell)."""
    if not len(indices):
        return np.zeros(0, bool)
    used, local = np.unique(indices, return_inverse=True)
    local = local.reshape(-1, 3)
    count, vertex_piece = unwrap.connected(np.concatenate([local[:, :2], local[:, 1:]]), len(used))
    triangle_piece = vertex_piece[local[:, 0]]
    corners = positions[indices].astype(np.float64)
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    texels = np.bincount(triangle_piece, weights=area, minlength=count) * texels_per_metre ** 2
    vertices = np.bincount(vertex_piece, minlength=count)
    return (vertices >= texels)[triangle_piece]


def triangles_at_vertices(manifest, imported) -> np.ndarray:
    """(T,) bool: the triangles whose visibility is stored at their vertices: every triangle
    of a mesh with visibility_at = "vertices"; with "auto", those of its pieces_at_vertices at
    the mesh's density (texels_per_metre x lightmap_scale)."""
    chosen = np.zeros(len(imported.indices), bool)
    density = manifest.texels_per_metre
    for number, entry in enumerate(manifest.meshes):
        triangles = np.flatnonzero(imported.entry == number)
        if entry.visibility_at == "vertices":
            chosen[triangles] = True
        elif entry.visibility_at == "auto" and len(triangles):
            if density is None:  # an explicit resolution: the density it gives the whole scene
                density = unwrap.density_for_resolution(imported.positions, imported.indices, manifest.resolution,
                                                        imported.entry, [e.lightmap_scale for e in manifest.meshes])
            chosen[triangles] = pieces_at_vertices(imported.positions, imported.indices[triangles],
                                                   density * entry.lightmap_scale)
    if chosen.all():
        raise CookError(f"{manifest.path}: every triangle would be stored at its vertices, leaving no lightmap; "
                        'set visibility_at = "texels" on at least one mesh')
    return chosen


def vertex_order(manifest) -> int:
    return min(manifest.visibility_order, fmt.MAX_VERTEX_VISIBILITY_ORDER)


def lightmap_subset(imported, triangles: np.ndarray, key: str):
    """The imported scene without the vertex meshes' triangles (what the lightmap holds)."""
    return dataclasses.replace(imported, key=key, indices=imported.indices[triangles],
                               material=imported.material[triangles], entry=imported.entry[triangles])


def bake_vertices(manifest, cache, imported, triangles: np.ndarray, jobs: int, quiet: bool, cancel=None,
                  bar_position: int = 0):
    """Raw visibility at every vertex the `triangles` use (ascending vertex number), against
    every triangle of the scene; cached. Returns (RepresentationSet of kind vertex with
    first_vertex 0, the bake's statistics)."""
    from tqdm import tqdm

    from ..baker import bake_point_visibility

    order = vertex_order(manifest)
    used = np.unique(imported.indices[triangles])
    # which triangles, not only how many: another mesh of the same size moved to vertices is another bake
    chosen = hashlib.sha256(np.ascontiguousarray(triangles, np.int64).tobytes()).hexdigest()
    key = cache.key("vertex_bake", {"import": imported.key, "triangles": chosen, "order": order,
                                    "rays": manifest.rays_per_texel, "seed": manifest.seed,
                                    "bias_scale": manifest.baker.get("bias_scale", 1.0),
                                    "noise_tolerance": manifest.noise_tolerance})
    data = cache.load("vertex_bake", key)
    if data is None:
        with tqdm(total=len(used), unit="vertex", unit_scale=True, desc="vertex bake", disable=quiet,
                  leave=False, position=bar_position) as bar:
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
    # no timings: these go into the bundle, which must be the same bytes on every cook
    stats = {"vertices": int(len(used)), "occlusion_rays": int(data["rays"])}
    return RepresentationSet("vertex", order, visibility=data["coefficients"].astype(dtype)), stats


class _Stopped(Exception):
    """Raised in the background bake's progress callback when the cook has stopped."""


class BackgroundVertexBake:
    """bake_vertices on a thread of its own, started once the scene is imported. It needs
    only the imported triangles, so it runs while the lightmap's charts are built and packed,
    work that holds one core (Python and the single-threaded xatlas packer) and would leave the
    others idle; it takes the cook's threads less that one. On the generated 1M-triangle level
    the stage that waits for it takes 0.2-0.4 s, against 7.8 s for its 45 M rays as a stage of
    their own (docs/cooker.md). The baker releases the GIL and draws
    each vertex's rays from its own seeded stream, so the result is the same bits as a bake in
    the foreground. Use as a context manager: leaving it by an exception stops the bake (at
    its next progress report) and waits for the thread, so nothing runs past the cook."""

    def __init__(self, manifest, cache, imported, triangles: np.ndarray, jobs: int, quiet: bool, cancel=None):
        self._stop = threading.Event()

        def check():
            if self._stop.is_set():
                raise _Stopped
            if cancel is not None:
                cancel()

        # one core fewer than the cook's: the unwrap beside it holds one (the same bits for any count)
        threads = max(1, (jobs or os.cpu_count() or 1) - 1)
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vertex-bake")
        self._future = self._executor.submit(bake_vertices, manifest, cache, imported, triangles, threads, quiet,
                                             check, 1)  # its progress bar under the unwrap's and the bake's

    def result(self):
        """(RepresentationSet, statistics) of bake_vertices; waits for the bake, and raises
        what it raised."""
        return self._future.result()

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        if kind is not None:
            self._stop.set()
        try:
            self._future.exception()  # waits; a failure after the cook's own is not the one to report
        finally:
            self._executor.shutdown(wait=True)
        return False
