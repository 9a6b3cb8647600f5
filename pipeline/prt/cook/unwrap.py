"""Lightmap UVs: the mesh's own TEXCOORD_1 when it is valid, else xatlas.

TEXCOORD_1 is valid when every vertex has one, all lie in [0, 1], and no two triangles
cover the same texel centre at the lightmap resolution (a small tolerance absorbs texel
centres that sit exactly on a shared edge). xatlas packs charts at the manifest's texel
density with its padding. It runs once per cook: that xatlas gives the same bytes for the
same mesh is checked by tests/test_unwrap.py, not by every cook (it doubled the unwrap)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .._runtime import MAX_TEXTURE_SIZE
from .errors import CookError


@dataclass
class Unwrapped:
    vertex_map: np.ndarray    # (V',) index into the input vertices
    indices: np.ndarray       # (T, 3) into the new vertices
    uv1: np.ndarray           # (V', 2) in [0, 1]
    resolution: tuple[int, int]
    source: str               # "texcoord1" or "xatlas"
    charts: int = 0


def overlapping_fraction(uv: np.ndarray, indices: np.ndarray, resolution: tuple[int, int]) -> float:
    """Fraction of covered texel centres that lie strictly inside two or more triangles."""
    width, height = resolution
    coverage = np.zeros((height, width), np.int32)
    p = uv[indices] * np.array([width, height])  # (T, 3, 2) in texels
    for tri in p:
        x0, y0 = np.maximum(np.floor(tri.min(axis=0) - 0.5).astype(int), 0)
        x1, y1 = np.minimum(np.ceil(tri.max(axis=0) - 0.5).astype(int), [width - 1, height - 1])
        if x1 < x0 or y1 < y0:
            continue
        xs, ys = np.meshgrid(np.arange(x0, x1 + 1) + 0.5, np.arange(y0, y1 + 1) + 0.5)
        a, b, c = tri
        def edge(p0, p1):
            return (p1[0] - p0[0]) * (ys - p0[1]) - (p1[1] - p0[1]) * (xs - p0[0])
        e0, e1, e2 = edge(a, b), edge(b, c), edge(c, a)
        eps = 1e-9
        inside = ((e0 > eps) & (e1 > eps) & (e2 > eps)) | ((e0 < -eps) & (e1 < -eps) & (e2 < -eps))
        coverage[y0:y1 + 1, x0:x1 + 1] += inside
    covered = (coverage > 0).sum()
    return float((coverage > 1).sum() / covered) if covered else 0.0


MAX_SIDE = MAX_TEXTURE_SIZE


def uv_area(uv, indices) -> float:
    q = uv[indices]
    return float(0.5 * np.abs((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
                              - (q[:, 2, 0] - q[:, 0, 0]) * (q[:, 1, 1] - q[:, 0, 1])).sum())


def resolution_for(positions, indices, uv, density: float) -> tuple[int, int]:
    """Square lightmap whose texels are 1/density metres on average over the mesh (the
    caller checks that the UVs have area)."""
    p = positions[indices]
    world = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    side = math.sqrt(world * density * density / uv_area(uv, indices))
    side = int(math.ceil(side / 4.0) * 4)
    return max(side, 8), max(side, 8)


def texcoord1_problem(uv1, indices, resolution) -> str | None:
    if uv1 is None:
        return "missing"
    if not np.isfinite(uv1).all() or uv1.min() < 0.0 or uv1.max() > 1.0:
        return "outside [0, 1]"
    fraction = overlapping_fraction(uv1, indices, resolution)
    if fraction > 0.001:
        return f"overlapping ({100 * fraction:.1f}% of covered texels)"
    return None


def xatlas_unwrap(positions, normals, indices, density: float, padding: int) -> Unwrapped:
    import xatlas

    atlas = xatlas.Atlas()
    atlas.add_mesh(positions.astype(np.float32), indices.astype(np.uint32), normals.astype(np.float32))
    pack = xatlas.PackOptions()
    pack.texels_per_unit = float(density)
    pack.padding = int(padding)
    pack.bilinear = True
    atlas.generate(xatlas.ChartOptions(), pack)
    vertex_map, new_indices, uvs = atlas.get_mesh(0)
    resolution, charts = (int(atlas.width), int(atlas.height)), int(atlas.chart_count)
    return Unwrapped(vertex_map.astype(np.int64), new_indices.astype(np.int64).reshape(-1, 3),
                     uvs.astype(np.float64), resolution, "xatlas", charts)


def lightmap_uvs(positions, normals, indices, uv1, *, uv_source: str, density: float | None,
                 resolution: tuple[int, int] | None, padding: int, where: str) -> Unwrapped:
    if uv_source in ("auto", "texcoord1"):
        problem, target = None, resolution
        if uv1 is None:
            problem = "missing"
        elif not np.isfinite(uv1).all() or uv1.min() < 0.0 or uv1.max() > 1.0:
            problem = "outside [0, 1]"
        elif uv_area(uv1, indices) < 1e-8:
            problem = "degenerate (zero area)"
        elif target is None:
            target = resolution_for(positions, indices, uv1, density)
            if max(target) > MAX_SIDE:
                raise CookError(f"{where}: TEXCOORD_1 at {density} texels per metre needs a {target[0]}x{target[1]} "
                                f"lightmap, above {MAX_SIDE} per side; lower lightmap.texels_per_metre")
        if problem is None:
            problem = texcoord1_problem(uv1, indices, target)
        if problem is None:
            return Unwrapped(np.arange(len(positions)), indices, uv1, target, "texcoord1")
        if uv_source == "texcoord1":
            raise CookError(f"{where}: lightmap.uv_source is 'texcoord1' but TEXCOORD_1 is {problem}")
        if problem != "missing":
            warnings.warn(f"{where}: TEXCOORD_1 is {problem}; unwrapping with xatlas instead", stacklevel=2)
    if density is None:
        # An explicit resolution: pick the density that fills it at xatlas's usual utilisation.
        p = positions[indices]
        area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
        density = 0.75 * math.sqrt(resolution[0] * resolution[1] / max(area, 1e-12))
    unwrapped = xatlas_unwrap(positions, normals, indices, density, padding)
    if resolution is not None and unwrapped.resolution != resolution:
        # Keep the manifest's size: charts are placed in its top-left, scaled to fit.
        w, h = unwrapped.resolution
        scale = min(resolution[0] / w, resolution[1] / h, 1.0)
        unwrapped.uv1 = unwrapped.uv1 * np.array([w * scale / resolution[0], h * scale / resolution[1]])
        unwrapped.resolution = resolution
    return unwrapped
