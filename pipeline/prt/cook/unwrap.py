"""Lightmap UVs: the mesh's own TEXCOORD_1 when it is valid, else xatlas.

TEXCOORD_1 is valid when every vertex has one, all lie in [0, 1], and no two triangles
cover the same texel centre at the lightmap resolution (a small tolerance absorbs texel
centres that sit exactly on a shared edge).

Unwrapping is two steps, so that it scales and caches per mesh (docs/cooker.md):

1. Charts, per manifest mesh (`chart_mesh`): the mesh is cut into parts of at most
   `PART_TRIANGLES` triangles (its connected components, small ones grouped, large ones
   split by a k-d split of triangle centroids) and xatlas charts every part, in parallel
   (its own thread pool, one task per part). xatlas grows each chart
   over its whole part, so the cost of one part is worse than linear in its size (a
   20,000-triangle heightfield as one part: 16 s; as 16 parts: 0.7 s); bounded parts make
   the unwrap linear in triangles. Parts that project onto a plane as one chart without
   overlaps (`planar_layout`: terrain) skip xatlas, and may be larger (PLANAR_PART_TRIANGLES,
   planar_chart_texels). The cuts are seams, stitched by the baker like any other. The
   result is cached by the mesh's content and its texel density, so editing one mesh
   re-charts only it.
2. Packing, for the whole scene (`pack_charts`): xatlas packs every mesh's charts as UV
   meshes, at the scene's density, into pages of at most `max_page_size` texels per side;
   "tight" packing (xatlas' brute-force placement) fills more of each page.

xatlas gives the same bytes for the same input: that is checked by tests/test_unwrap.py,
not by every cook. Every xatlas call runs in a child process (atlas_process.py), because
the xatlas wheel can hang for ever when an atlas is destroyed."""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .._runtime import MAX_TEXTURE_SIZE
from . import atlas_process
from .errors import CookError
from .meshdata import triangles_by_entry

PART_TRIANGLES = 1024  # triangles per xatlas part (module constant: tests and benchmarks change it)
PLANAR_PART_TRIANGLES = 16384  # triangles of the largest part charted by projection (planar_layout)
PLANAR_CHART_TEXELS = 512  # and the longest side of its chart, in texels
PACKINGS = ("tight", "fast")


@dataclass
class Unwrapped:
    vertex_map: np.ndarray    # (V',) index into the input vertices
    indices: np.ndarray       # (T, 3) into the new vertices, in the input's triangle order
    uv1: np.ndarray           # (V', 2) in [0, 1] of the vertex's page
    resolution: tuple[int, int]  # of every page
    source: str               # "texcoord1" or "xatlas"
    charts: int = 0
    page: np.ndarray | None = None  # (V',) lightmap page of each vertex (None: one page)
    utilisation: list = field(default_factory=list)  # per page: chart texels / page texels (xatlas)
    # < 1: an atlas that overflowed a fixed resolution, scaled down to fit: its gutters shrank by this
    gutter_scale: float = 1.0
    # a fixed resolution's search (_fit_density): the seconds its brute-force packings took and the
    # density they reached over the fast placement's best (1.0: they fitted nothing more)
    brute_force_seconds: float = 0.0
    brute_force_gain: float = 1.0
    # the gutter texels the packing has beyond the charts' footprints: the asked-for padding, or 1
    # where at 0 xatlas let footprints share texels (shared_unpadded of them)
    padding: int = 0
    shared_unpadded: int = 0

    @property
    def pages(self) -> int:
        return 1 if self.page is None or not len(self.page) else int(self.page.max()) + 1


@dataclass
class Charts:
    """One mesh's xatlas charts, before packing: `layout` places every vertex in the
    chart plane in texels of the density it was charted at, divided by that density
    (metres, scaled by the mesh's lightmap_scale)."""

    vertex_map: np.ndarray  # (V',) into the mesh's vertices
    indices: np.ndarray     # (T, 3) into the new vertices, in the mesh's triangle order
    layout: np.ndarray      # (V', 2)
    charts: int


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


def surface_area(positions, indices) -> float:
    p = positions[indices]
    return float(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum())


def resolution_for(positions, indices, uv, density: float) -> tuple[int, int]:
    """Square lightmap whose texels are 1/density metres on average over the mesh (the
    caller checks that the UVs have area)."""
    side = math.sqrt(surface_area(positions, indices) * density * density / uv_area(uv, indices))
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


def connected(pairs: np.ndarray, count: int) -> tuple[int, np.ndarray]:
    """Connected components of `count` nodes joined by the (E, 2) node `pairs`: (how many,
    each node's component)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(count, count))
    return connected_components(graph, directed=False)


def partition(positions, indices, limit: int) -> list[np.ndarray]:
    """Triangle numbers in parts of at most `limit`. Connected components (triangles that
    share vertices) are kept whole where they fit, several small ones to a part, in the
    order of their first triangle: cutting a component makes seams, and seams cost the
    baker's stitching. A component larger than `limit` is split at the median of the
    longest side of its centroids' bounding box, recursively (a k-d tree; stable sorts, so
    the same mesh always splits the same way). Each part lists its triangles in mesh order."""
    centroids = positions[indices].mean(axis=1)
    return [np.sort(np.concatenate(part)) for part in _gathered(components(indices), limit, centroids)]


def components(indices) -> list[np.ndarray]:
    """The triangle numbers of each connected component (triangles that share vertices), in
    mesh order, the components in the order of their first triangle."""
    count = int(indices.max()) + 1 if len(indices) else 0
    _, vertex_component = connected(np.concatenate([indices[:, :2], indices[:, 1:]]), count)
    component = vertex_component[indices[:, 0]]
    order = np.argsort(component, kind="stable")  # each component's triangles together, in mesh order
    starts = np.flatnonzero(np.r_[True, component[order][1:] != component[order][:-1]])
    return sorted(np.split(order, starts[1:]), key=lambda members: int(members[0]))


def _gathered(groups: list[np.ndarray], limit: int, centroids: np.ndarray) -> list[list[np.ndarray]]:
    """partition's parts as lists of groups: groups gathered in order while they fit
    `limit`, a group larger than `limit` split by _split into parts of its own."""
    parts, gathered, size = [], [], 0
    for members in groups:
        if len(members) > limit:
            parts += [[piece] for piece in _split(members, centroids, limit)]
        elif size + len(members) > limit:
            parts.append(gathered)
            gathered, size = [members], len(members)
        else:
            gathered.append(members)
            size += len(members)
    if gathered:
        parts.append(gathered)
    return parts


def _split(members: np.ndarray, centroids: np.ndarray, limit: int) -> list[np.ndarray]:
    """A k-d split of one component's triangles into parts of at most `limit`."""
    parts, pending = [], [members]
    while pending:
        members = pending.pop()
        if len(members) <= limit:
            parts.append(np.sort(members))
            continue
        points = centroids[members]
        axis = int(np.argmax(points.max(axis=0) - points.min(axis=0)))
        ordered = members[np.argsort(points[:, axis], kind="stable")]
        half = len(ordered) // 2
        pending += [np.sort(ordered[half:]), np.sort(ordered[:half])]
    return parts


def _pack_options(texels_per_unit: float, padding: int, *, tight: bool = False, page_size: int = 0):
    import xatlas

    pack = xatlas.PackOptions()
    pack.texels_per_unit = float(texels_per_unit)
    # xatlas grows each chart's conservative raster by the texels a bilinear lookup inside it
    # reads at a weight above 0 (its footprint), then by `padding` texels; grown charts never
    # overlap. At padding 0 footprints may touch but share no texel, and the baker fills a
    # footprint's uncovered ring from its own chart, so every lookup reads its own chart (the
    # lightmap has no mips; tests/test_unwrap.py). A wider padding only costs texels: the
    # 110k-triangle 2CylinderEngine's 3,492 charts cover 79% of a 512² page at padding 0,
    # 42% at 1 and 18% at 2 (docs/cooker.md).
    pack.padding = int(padding)
    pack.bilinear = True
    if tight:
        # brute-force placement, charts rotated where that fits them better: 0.70 -> 0.89 of a
        # 100k-triangle terrain's page at the same density (docs/cooker.md); without rotation the
        # 1M-triangle level's tall charts needed a second page
        pack.bruteForce = True
    if page_size:
        pack.resolution = int(page_size)
    return pack


PLANAR_COSINE = math.cos(math.radians(25.0))  # a part within 25° of one direction projects as one chart


def _split_pinches(indices: np.ndarray) -> np.ndarray:
    """The part's triangles with every vertex that joins separate fans of triangles (a pinch,
    where a k-d cut leaves two triangles touching at a corner only) split into one copy a
    fan: copies get numbers past the part's vertices. Returns (T, 3) indices."""
    count = int(indices.max()) + 1
    edges = np.concatenate([indices[:, [0, 1]], indices[:, [1, 2]], indices[:, [2, 0]]])
    owner = np.concatenate([np.arange(len(indices))] * 3)
    key = np.sort(edges, axis=1)
    code = key[:, 0].astype(np.int64) * count + key[:, 1]  # one integer an edge: 1-D sorts are fast
    order = np.argsort(code, kind="stable")
    same = code[order][1:] == code[order][:-1]
    first, second = owner[order][:-1][same], owner[order][1:][same]  # triangles across each inner edge
    shared_vertices = key[order][:-1][same]
    rows, cols = [], []
    for column in (0, 1):  # at each end of a shared edge, the two triangles' corners are one fan
        vertex = shared_vertices[:, column, None]
        rows.append(np.argmax(indices[first] == vertex, axis=1) + 3 * first)
        cols.append(np.argmax(indices[second] == vertex, axis=1) + 3 * second)
    # the fan of each corner (3 t + k)
    _, fan = connected(np.stack([np.concatenate(rows), np.concatenate(cols)], axis=1), 3 * len(indices))
    # one number a (vertex, fan); the first fan of each vertex keeps the vertex's own number
    pairs, inverse = np.unique(indices.reshape(-1).astype(np.int64) * (3 * len(indices)) + fan, return_inverse=True)
    vertex = pairs // (3 * len(indices))
    keeps = np.r_[True, vertex[1:] != vertex[:-1]]
    number = np.where(keeps, vertex, count + np.cumsum(~keeps) - 1)
    return number[inverse.reshape(-1)].reshape(-1, 3)


def _fans_overlap(layout: np.ndarray, indices: np.ndarray, split: np.ndarray) -> bool:
    """Whether, at some pinch vertex, two of its fans overlap in the projection: each
    triangle's corner there is a wedge of under 180° (the projection keeps every triangle
    counter-clockwise), and wedges of different fans must not meet. (The boundary test
    leaves segments that share a vertex out, so it cannot see this.)"""
    copies = split.reshape(-1) != indices.reshape(-1)
    for vertex in np.unique(indices.reshape(-1)[copies]):
        rows, corner = np.nonzero(indices == vertex)
        centre = layout[vertex]
        after, before = indices[rows, (corner + 1) % 3], indices[rows, (corner + 2) % 3]
        start = np.arctan2(*(layout[after] - centre)[:, ::-1].T)
        width = np.mod(np.arctan2(*(layout[before] - centre)[:, ::-1].T) - start, 2 * np.pi)
        fan = split[rows, corner]
        offset = np.mod(start[None, :] - start[:, None], 2 * np.pi)  # wedge j's start, seen from i's
        inside = (offset < width[:, None]) & (offset > 0) | (offset == 0)
        if (inside & (fan[:, None] != fan[None, :])).any():
            return True
    return False


def _halves(groups: list[np.ndarray], size: int, limit: int, centroids: np.ndarray) -> list[list[np.ndarray]]:
    """A part of `size` triangles (its groups: components, or pieces of one) as parts of at
    most half its size (at least `limit`): its groups gathered again, a group too large for
    that cut by the k-d split."""
    return _gathered(groups, max(limit, (size + 1) // 2), centroids)


def _within_cone(cross: np.ndarray) -> bool:
    """Whether every triangle's normal (its edges' cross product) lies within 25° of the
    area-weighted mean normal (planar_layout's first condition)."""
    area = np.linalg.norm(cross, axis=1)
    axis = cross.sum(axis=0)
    length = np.linalg.norm(axis)
    if len(cross) == 0 or area.min() <= 0.0 or length <= 0.0:
        return False
    return bool((cross @ (axis / length) / area).min() >= PLANAR_COSINE)


def planar_layout(positions: np.ndarray, indices: np.ndarray):
    """(vertex map, indices, layout): the part projected onto the plane across its
    area-weighted mean normal a, as a chart of its vertices (a pinch vertex once for each of
    its fans, so that no chart shares a vertex with another), the layout (V', 2) in metres;
    None when that projection is not a chart without overlaps (xatlas charts the part).

    It is, when (1) every triangle's normal is within 25° of a, so each keeps its orientation
    and its area shrinks by at most cos 25° (0.91) in the projection, (2) with its pinch
    vertices split (where a k-d cut leaves triangles touching at a corner only), the part is
    disks, each with one boundary loop (V − E + F = 1 each), (3) the loops project to simple
    polygons that meet nowhere but at the pinches (an orientation-preserving piecewise-linear
    map of a disk that is one-to-one on its boundary is one-to-one on it) and (4) no disk lies
    inside another's loop. A terrain cut into parts passes (each part is then one chart, as
    xatlas would make it, without its charting cost); a fold, a spiral ramp or a cylinder
    does not."""
    p = positions.astype(np.float64)
    corners = p[indices]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    if not _within_cone(cross):
        return None
    axis = cross.sum(axis=0)
    axis /= np.linalg.norm(axis)
    split = _split_pinches(indices)
    original = np.zeros(int(split.max()) + 1, np.int64)
    original[split.reshape(-1)] = indices.reshape(-1)
    edges = np.sort(np.concatenate([split[:, [0, 1]], split[:, [1, 2]], split[:, [2, 0]]]), axis=1)
    codes, counts = np.unique(edges[:, 0].astype(np.int64) * len(original) + edges[:, 1], return_counts=True)
    unique = np.stack([codes // len(original), codes % len(original)], axis=1)
    if counts.max() > 2:
        return None
    pieces, piece_of = connected(unique, len(original))
    used = np.unique(split)
    piece_vertices = np.bincount(piece_of[used], minlength=pieces)
    piece_edges = np.bincount(piece_of[unique[:, 0]], minlength=pieces)
    piece_triangles = np.bincount(piece_of[split[:, 0]], minlength=pieces)
    if np.any((piece_vertices - piece_edges + piece_triangles)[np.unique(piece_of[used])] != 1):
        return None
    boundary = unique[counts == 1]
    degree = np.bincount(boundary.reshape(-1), minlength=len(original))
    if len(boundary) < 3 or degree[boundary.reshape(-1)].max() != 2:
        return None
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    layout = np.stack([p @ u, p @ v], axis=1)
    ends = original[boundary]  # the segments' ends as the part's own vertices (pinches joined)
    a, b = layout[ends[:, 0]], layout[ends[:, 1]]
    shared = (ends[:, None, 0] == ends[None, :, 0]) | (ends[:, None, 0] == ends[None, :, 1]) | (
        ends[:, None, 1] == ends[None, :, 0]) | (ends[:, None, 1] == ends[None, :, 1])

    def side(p0, p1, q):  # twice the signed area of (p0, p1, q)
        return ((p1[..., 0] - p0[..., 0]) * (q[..., 1] - p0[..., 1])
                - (p1[..., 1] - p0[..., 1]) * (q[..., 0] - p0[..., 0]))

    def on(p0, p1, q, d):  # q on the segment p0 p1, given that it lies on its line (d == 0)
        inside = np.ones(d.shape, bool)
        for k in range(2):
            low, high = np.minimum(p0[..., k], p1[..., k]), np.maximum(p0[..., k], p1[..., k])
            inside &= (low <= q[..., k]) & (q[..., k] <= high)
        return (d == 0) & inside

    a1, b1, a2, b2 = a[:, None], b[:, None], a[None, :], b[None, :]
    d1, d2, d3, d4 = side(a1, b1, a2), side(a1, b1, b2), side(a2, b2, a1), side(a2, b2, b1)
    meet = (((d1 > 0) & (d2 < 0)) | ((d1 < 0) & (d2 > 0))) & (((d3 > 0) & (d4 < 0)) | ((d3 < 0) & (d4 > 0)))
    meet |= on(a1, b1, a2, d1) | on(a1, b1, b2, d2) | on(a2, b2, a1, d3) | on(a2, b2, b1, d4)
    if (meet & ~shared).any():
        return None
    if _fans_overlap(layout, indices, split):
        return None
    if pieces > 1:  # no disk inside another's loop: a triangle centroid of each, by crossings
        loop_of = piece_of[boundary[:, 0]]
        for piece in np.unique(piece_of[split[:, 0]]):
            centre = layout[indices[piece_of[split[:, 0]] == piece][0]].mean(axis=0)
            others = loop_of != piece
            y0, y1 = a[others, 1], b[others, 1]
            straddle = (y0 > centre[1]) != (y1 > centre[1])
            x = a[others, 0] + (centre[1] - y0) / np.where(straddle, y1 - y0, 1.0) * (b[others, 0] - a[others, 0])
            if np.count_nonzero(straddle & (x > centre[0])) % 2:
                return None
    kept = np.unique(split)  # the split numbering has no gaps: the part's vertices, then the copies
    return original[kept], split, layout[original[kept]]


def chart_mesh(positions, normals, indices, texels_per_unit: float, padding: int,
               part_triangles: int | None = None, max_chart_texels: float = PLANAR_CHART_TEXELS) -> Charts:
    """Charts of one mesh: parts that project as one planar chart (planar_layout) of at most
    PLANAR_PART_TRIANGLES triangles and `max_chart_texels` a side, and xatlas charts of the
    rest, cut into parts of at most `part_triangles` (default PART_TRIANGLES); the packing
    xatlas does here only gives each chart its orientation.
    (Bounding chart area further with xatlas' max_chart_area made more, smaller charts
    whose borders cost more texels than the fuller pages saved: 9 pages instead of 8 on a
    100 m terrain at 10 texels/m in 512-texel pages.)"""
    limit = PART_TRIANGLES if part_triangles is None else part_triangles
    parts, used_vertices, planar, arrays = [], [], [], []
    # Planar parts first, as large as PLANAR_PART_TRIANGLES and PLANAR_CHART_TEXELS allow: a
    # part that is not one planar chart is partitioned again at half its size (its groups
    # gathered again, a component too large cut in two by the same k-d split) until it is, or
    # until it is down to xatlas' `limit`. Fewer, larger charts have fewer seams and gutters
    # and pack faster (the 1M-triangle level's terrain: 137 charts instead of 512). The cone
    # test comes first, from every triangle's cross product computed once: most parts that
    # fail, fail it.
    corners = positions[indices]
    centroids = corners.mean(axis=1)
    corners = corners.astype(np.float64)
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    pending = _gathered(components(indices), max(limit, PLANAR_PART_TRIANGLES), centroids)[::-1]
    while pending:
        groups = pending.pop()
        members = groups[0] if len(groups) == 1 else np.sort(np.concatenate(groups))
        if len(members) > limit and not _within_cone(cross[members]):  # cut it down before any other work
            pending += _halves(groups, len(members), limit, centroids)[::-1]
            continue
        used, local = np.unique(indices[members], return_inverse=True)
        local = local.reshape(-1, 3)
        layout = planar_layout(positions[used], local)
        too_large = layout is not None and np.ptp(layout[2], axis=0).max() * texels_per_unit > max_chart_texels
        if (layout is None and len(members) > limit) or (too_large and len(members) > 1):
            # a planar chart too large for its page is cut below xatlas' part size too, so that
            # its pieces stay planar charts
            pending += _halves(groups, len(members), 1 if too_large else limit, centroids)[::-1]
            continue
        parts.append(members)
        used_vertices.append(used)
        planar.append(layout)
        if layout is None:
            arrays.append((positions[used].astype(np.float32), local.astype(np.uint32),
                           normals[used].astype(np.float32)))
    chart_count, charted = sum(layout is not None for layout in planar), iter(())
    if arrays:
        width, height, xatlas_charts, results = atlas_process.run(
            "prt.cook.unwrap:_chart_job", arrays=arrays, texels_per_unit=texels_per_unit, padding=padding)
        size = np.array([width, height], np.float64)
        chart_count += xatlas_charts
        charted = ((vertex_map.astype(np.int64), part_indices.astype(np.int64).reshape(-1, 3),
                    uvs.astype(np.float64) * size / texels_per_unit) for vertex_map, part_indices, uvs in results)
    vertex_maps, layouts = [], []
    new_indices = np.empty((len(indices), 3), np.int64)
    offset = 0
    # planar charts go side by side right of xatlas' atlas: charts must not overlap in the
    # layout, where the packing finds them by their UVs (two parts projected in place share
    # boundary positions, and one chart's triangles came out across the atlas)
    free = (width / texels_per_unit if arrays else 0.0) + 1.0
    for members, used, layout in zip(parts, used_vertices, planar):
        # a planar part keeps its vertices (pinches split); the others take xatlas' charts
        if layout is not None:
            vertex_map, part_indices, layout = layout
            layout = layout - layout.min(axis=0) + [free, 0.0]
            free = float(layout[:, 0].max()) + 1.0
        else:
            vertex_map, part_indices, layout = next(charted)
        vertex_maps.append(used[vertex_map])
        layouts.append(layout)
        new_indices[members] = part_indices + offset
        offset += len(vertex_map)
    return Charts(np.concatenate(vertex_maps), new_indices, np.concatenate(layouts), int(chart_count))


def _chart_job(arrays, texels_per_unit: float, padding: int):
    """In the xatlas child (atlas_process.py): chart every part as one xatlas mesh. Returns
    ((width, height, chart count, per part (vertex map, indices, uvs)), the atlas)."""
    import xatlas

    atlas = xatlas.Atlas()
    for part in arrays:
        atlas.add_mesh(*part)
    atlas.generate(xatlas.ChartOptions(), _pack_options(texels_per_unit, padding))
    charted = [atlas.get_mesh(number) for number in range(len(arrays))]
    return (int(atlas.width), int(atlas.height), int(atlas.chart_count), charted), atlas


def _pack_job(arrays, density: float, padding: int, tight: bool, page_size: int):
    """In the xatlas child: pack UV meshes. Returns ((width, height, page count, per mesh
    (vertex map, indices, uvs, page of each vertex), utilisation per page), the atlas).
    xatlas reads UV meshes during generate, not in add_uv_mesh: `arrays` outlives it."""
    import xatlas

    atlas = xatlas.Atlas()
    for layout, indices in arrays:
        atlas.add_uv_mesh(layout, indices)
    atlas.generate(xatlas.ChartOptions(), _pack_options(density, padding, tight=tight, page_size=page_size))
    meshes = [atlas.get_mesh(number) + (atlas.get_mesh_vertex_assignment(number)[0],)
              for number in range(len(arrays))]
    pages = int(atlas.atlas_count)
    utilisation = [float(atlas.get_utilization(page)) for page in range(pages)]
    return (int(atlas.width), int(atlas.height), pages, meshes, utilisation), atlas


def pack_charts(meshes: list[Charts], density: float, padding: int, *, tight: bool = True,
                max_page_size: int = 0) -> tuple[list, tuple[int, int, list]]:
    """Every mesh's charts packed at `density` texels per layout unit into pages of at
    most `max_page_size` per side (0: one page as large as needed). Returns, per mesh,
    (vertex map into its Charts vertices, indices, UVs in [0, 1] of the page, page of each
    vertex), and the pages' (width, height, utilisation of each page)."""
    return pack_charts_at(meshes, [density], padding, tight=tight, max_page_size=max_page_size)[0]


def pack_charts_at(meshes: list[Charts], densities: list[float], padding: int, *, tight: bool = True,
                   max_page_size: int = 0, workers: int = 1) -> list:
    """pack_charts at each of `densities`, up to `workers` packings at once (each in an
    xatlas child of its own: xatlas packs on one thread); the same results either way."""
    arrays = [(mesh.layout.astype(np.float32), mesh.indices.astype(np.uint32)) for mesh in meshes]
    calls = [("prt.cook.unwrap:_pack_job", dict(arrays=arrays, density=density, padding=padding, tight=tight,
                                                 page_size=max_page_size)) for density in densities]
    return [_cropped(packing, padding, max_page_size) for packing in atlas_process.run_all(calls, workers)]


def _cropped(packing, padding: int, max_page_size: int):
    # xatlas makes every page exactly page_size square. Its brute-force placement keeps the
    # charts of a page that is not full in its top-left corner (it minimises the atlas' extent),
    # so one page is cropped to what its charts use: the 100k-triangle level packs the same
    # rectangle into a 2048-texel page as with no page size. Packing into the page size is also
    # what decides whether one page suffices: a tight packing without a page size grows its atlas
    # as a tall strip (969 x 2289 texels for the 1M-triangle level's charts, so a second page for
    # the rest), and a fast probe overestimates (it asked for two pages where one holds them all).
    width, height, page_count, packed, page_utilisation = packing
    if max_page_size and page_count == 1:
        used = np.zeros(2)
        for _, _, uvs, _ in packed:
            if len(uvs):
                used = np.maximum(used, uvs.max(axis=0) * [width, height])
        crop = [min(int(math.ceil((extent + padding) / 4.0)) * 4, side) for extent, side in zip(used, (width, height))]
        crop = [max(side, 8) for side in crop]
    else:
        crop = [width, height]
    results = []
    for vertex_map, indices, uvs, pages in packed:
        results.append((vertex_map.astype(np.int64), indices.astype(np.int64).reshape(-1, 3),
                        uvs.astype(np.float64) * [width / crop[0], height / crop[1]], pages.astype(np.int64)))
    chart_fraction = width * height / (crop[0] * crop[1])
    utilisation = [value * chart_fraction for value in page_utilisation]
    return results, (crop[0], crop[1], utilisation)


BALANCE_FILL = 0.85   # the share of a page a balanced packing starts from
BALANCE_ATTEMPTS = 6  # page sides tried, 5% apart, before the packing into full-size pages is kept
BALANCE_TIGHT_ATTEMPTS = 2  # then brute-force packings tried


def _balanced_pages(meshes: list[Charts], density: float, padding: int, tight: bool, packing):
    """A packing into P > 1 pages made even: xatlas fills one page after another, so charts
    just over a page's worth leave the last page mostly empty (the 100k-triangle level at
    4 M texels: 4.09 M chart texels in two 2048² pages, 0.49 of them used), and every page of
    a texture array has the same size. The side is searched with xatlas' fast placement,
    from the charts' area at BALANCE_FILL of P pages up in steps of 5%, for the smallest that
    holds them in P pages, and that packing is kept: with the page count and side fixed, the
    brute force would only fill the first page tighter, for ten times the packing time
    (11 s against 0.8 s at 1684²). Charts that only the brute force packs densely enough
    (many small ones: it filled 0.97 of each page where the fast placement could not hold
    them in P pages of any smaller side) get BALANCE_TIGHT_ATTEMPTS brute-force packings
    from the full pages' own fill. Returns `packing` when no smaller side holds them in P
    pages."""
    _, (width, height, utilisation) = packing
    pages = len(utilisation)
    if pages < 2:
        return packing
    chart_texels = sum(utilisation) * width * height

    def smallest(fill: float, attempts: int, tightly: bool):
        side = math.sqrt(chart_texels / (pages * fill))
        for _ in range(attempts):
            candidate = int(math.ceil(side / 4.0)) * 4
            if candidate >= min(width, height):
                return None
            trial = pack_charts(meshes, density, padding, tight=tightly, max_page_size=candidate)
            if len(trial[1][2]) <= pages:
                return trial
            side *= 1.05
        return None

    found = smallest(BALANCE_FILL, BALANCE_ATTEMPTS, False)
    if found is None and tight:
        full_pages_fill = sum(utilisation[:-1]) / (pages - 1)
        found = smallest(0.97 * full_pages_fill, BALANCE_TIGHT_ATTEMPTS, True)
    return packing if found is None else found


FIT_ROUNDS = 8          # rounds of fast-placement packings before an atlas is scaled into a fixed page instead
FIT_CANDIDATES = 2      # densities packed in each round (at once, given the cores; the schedule never depends on them)
FIT_STEP = 1.1          # the first round's span about the guess, squared each round until the density is bracketed
FIT_PRECISION = 1.02    # the fast search stops when the bracket is this narrow
FIT_MAX_STEP = 2.0      # the largest step out from the guess in one round
FIT_SCALED = 0.98       # a packing whose charts cover less than this of their area at the density was scaled
GUTTER_TEXELS = 1.5     # a chart's gutter beyond its padding: the bilinear ring and half a texel of conservative raster
TIGHT_ROUNDS = 2        # rounds of brute-force packings after the fast search
TIGHT_MARGIN = 0.98     # of the density that would fill the page if the packing's area grew with its square
TIGHT_LEAST_GAIN = 1.02  # a smaller step up is not tried (a brute-force packing at 2048² takes 13-20 s)


def _padded_area_terms(meshes: list[Charts]) -> tuple[float, float, int]:
    """(Σ w h, Σ (w + h), n) over the charts' layout boxes (w x h layout units; charts are the
    connected pieces of each mesh's layout): at density d a chart grown by a gutter of g
    texels a side takes about (w d + 2g)(h d + 2g) texels, so all of them
    d² Σ w h + 2 g d Σ (w + h) + 4 g² n."""
    area = perimeter = 0.0
    count = 0
    for mesh in meshes:
        if not len(mesh.indices):
            continue
        pieces, piece = connected(np.concatenate([mesh.indices[:, :2], mesh.indices[:, 1:]]), len(mesh.layout))
        used = np.zeros(len(mesh.layout), bool)
        used[mesh.indices.reshape(-1)] = True
        low = np.full((pieces, 2), np.inf)
        high = np.full((pieces, 2), -np.inf)
        np.minimum.at(low, piece[used], mesh.layout[used])
        np.maximum.at(high, piece[used], mesh.layout[used])
        boxes = (high - low)[np.isfinite(low[:, 0])]
        area += float((boxes[:, 0] * boxes[:, 1]).sum())
        perimeter += float(boxes.sum())
        count += len(boxes)
    return area, perimeter, count


def _first_guess(meshes: list[Charts], density: float, padding: int, fit: tuple[int, int]) -> float:
    """The density at which the charts should fill a page of `fit`: the atlas xatlas packs
    without a page size at `density` gives the ratio of the charts' grown boxes
    (_padded_area_terms) to the texels a packing needs, and the guess is the density whose
    grown boxes need the page. Scaling by area alone overshoots where the gutters are most
    of a chart (the 110k-triangle 2CylinderEngine at 512² and padding 1: 0.169 texels a unit
    against the 0.133 that fits; this guess 0.135, and at 2048² 0.932 against 0.937). For 300 separate
    0.3 m squares at 128² and 256² it is 19% and 10% low (area alone: 20% high, 3% low):
    a guess, which the search corrects."""
    _, (width, height, _) = pack_charts(meshes, density, padding, tight=False)
    area_only = density * math.sqrt(fit[0] * fit[1] / (width * height))
    area, perimeter, count = _padded_area_terms(meshes)
    gutter = padding + GUTTER_TEXELS
    needed = area * density ** 2 + 2 * gutter * perimeter * density + 4 * gutter ** 2 * count
    target = needed / (width * height) * fit[0] * fit[1]  # the page, in grown-box texels
    b, c = 2 * gutter * perimeter, 4 * gutter ** 2 * count - target
    if area <= 0 or c >= 0:  # no boxes, or their gutters alone would fill the page
        return area_only
    return (-b + math.sqrt(b * b - 4 * area * c)) / (2 * area)


def _fit_density(meshes: list[Charts], density: float, padding: int, tight: bool, fit: tuple[int, int],
                 workers: int = 1):
    """The packing at the highest density (to within FIT_PRECISION) at which every chart,
    with its full padding, fits one page of `fit` texels; None when no density tried does.
    Padding is in texels, so the charts' share of the page changes with the density, and the
    search has to pack. From _first_guess, each round packs FIT_CANDIDATES densities with
    xatlas' fast placement (a page that does not fit costs the brute force seconds): about
    the guess, out from it until one fits and one does not, then splitting the bracket.
    The highest density that fitted is kept and the lowest failure above it bounds it: near
    a page's capacity, fitting is not monotone in the density. With `tight`, brute-force
    packings follow, from the bracket's failing end up (at the density the fast placement
    fitted, the brute force only places the same charts differently in the same page): at
    padding 1 the 110k-triangle 2CylinderEngine fits 0.134 texels a unit at 512² and 0.933 at 2048² with
    the fast placement, and the brute force fitted neither 0.136 nor 0.95 (a few small
    charts left over each time), so it then keeps the fast packing. A round's densities pack
    at once in `workers` xatlas children (xatlas packs on one thread). Returns (the packing,
    the brute force's seconds, the density it reached over the fast placement's best)."""
    if sum(mesh.charts for mesh in meshes) * (1 + padding) ** 2 > fit[0] * fit[1]:
        return None, 0.0, 1.0  # however low the density, every chart takes a texel and its padding

    layout_area = sum(uv_area(mesh.layout, mesh.indices) for mesh in meshes if len(mesh.indices))

    def fitting(densities: list[float], tightly: bool) -> list:
        packings = pack_charts_at(meshes, densities, padding, tight=tightly, max_page_size=max(fit),
                                  workers=workers)
        kept = []
        for density, (packed, (w, h, utilisation)) in zip(densities, packings):
            pages = max((int(page.max(initial=0)) for *_, page in packed), default=0) + 1
            # xatlas shrinks a chart larger than the page to fit it: not the density asked for
            texels = sum(uv_area(uvs, indices) for _, indices, uvs, _ in packed if len(indices)) * w * h
            scaled = texels < FIT_SCALED * layout_area * density * density
            kept.append((packed, (w, h, utilisation)) if pages == 1 and w <= fit[0] and h <= fit[1] and not scaled
                        else None)
        return kept

    guess = _first_guess(meshes, density, padding, fit)
    low = high = best = None
    failures = []
    step = FIT_STEP
    for _ in range(FIT_ROUNDS):
        if low is None and high is None:
            # about the guess: it is off by a few percent either way
            candidates = [guess * step ** (k / (FIT_CANDIDATES - 1) - 0.5) for k in range(FIT_CANDIDATES)]
        elif high is None:  # every density so far fits: further out
            candidates = [low * step ** (k + 1) for k in range(FIT_CANDIDATES)]
        elif low is None:   # none fits yet: further in
            candidates = [high / step ** (k + 1) for k in range(FIT_CANDIDATES)]
        elif high / low < FIT_PRECISION:
            break
        else:
            candidates = [low * (high / low) ** ((k + 1) / (FIT_CANDIDATES + 1)) for k in range(FIT_CANDIDATES)]
        for candidate, packing in zip(candidates, fitting(candidates, False)):
            if packing is not None and (low is None or candidate > low):
                low, best = candidate, packing
            elif packing is None:
                failures.append(candidate)
        above = [failure for failure in failures if low is None or failure > low]
        high = min(above) if above else None
        if low is None or high is None:
            step = min(step * step, FIT_MAX_STEP)
    if low is None or not tight:
        return best, 0.0, 1.0
    reached, started = low, time.perf_counter()  # the highest density that fitted, fast or brute force
    density = high if high is not None else low * FIT_STEP
    candidates = [density, density * math.sqrt(FIT_STEP)]
    for _ in range(TIGHT_ROUNDS):
        fitted = [(candidate, packing) for candidate, packing in zip(candidates, fitting(candidates, True))
                  if packing is not None]
        if not fitted:
            break
        density, best = fitted[-1]
        reached = density
        if fitted[-1][0] != candidates[-1]:
            break  # the higher one did not fit: the page is about full
        used_width, used_height, _ = best[1]
        step = math.sqrt(fit[0] * fit[1] / (used_width * used_height)) * TIGHT_MARGIN
        if step < TIGHT_LEAST_GAIN:
            break
        candidates = [density * math.sqrt(step), density * step]
    return best, time.perf_counter() - started, reached / low


def planar_chart_texels(max_page_size: int = 0, fit: tuple[int, int] | None = None) -> float:
    """The longest side a planar chart may have: PLANAR_CHART_TEXELS, and half the page (or
    of a fixed resolution, whose density is still to be searched), so that charts pack into
    pages with room to spare."""
    sides = [side for side in (max_page_size, *(fit or ())) if side]
    return min([float(PLANAR_CHART_TEXELS)] + [side / 2.0 for side in sides])


def xatlas_unwrap(positions, normals, indices, density: float, padding: int, *, entries=None, scales=None,
                  tight: bool = True, max_page_size: int = 0, part_triangles: int | None = None,
                  chart_cache=None, fit: tuple[int, int] | None = None, workers: int = 1) -> Unwrapped:
    """Charts per mesh (`entries`: (T,) mesh number of each triangle, default one mesh;
    `scales`: each mesh's texel-density factor), packed together. `chart_cache(vertices,
    indices, texels_per_unit, max_chart_texels, compute)` may return a mesh's cached Charts instead of computing
    them (the cooker's per-mesh cache). `fit`: a resolution the atlas must fit in: the same
    charts are packed at the highest density that fits it (_fit_density), so that the gutters
    keep their `padding` texels (scaling the atlas down would shrink them too), its
    packings `workers` at a time."""
    entries = np.zeros(len(indices), np.int64) if entries is None else np.asarray(entries)
    count = int(entries.max()) + 1 if len(entries) else 0
    scales = [1.0] * count if scales is None else list(scales)
    meshes, vertex_sets, triangle_sets = [], [], []
    chart_texels = planar_chart_texels(max_page_size, fit)
    for number, triangles in enumerate(triangles_by_entry(entries, count)):
        if not len(triangles):
            continue
        used, local = np.unique(indices[triangles], return_inverse=True)
        local = local.reshape(-1, 3)

        texels_per_unit = density * scales[number]

        def compute(used=used, local=local, texels_per_unit=texels_per_unit):
            return chart_mesh(positions[used], normals[used], local, texels_per_unit, padding, part_triangles,
                              chart_texels)

        charts = compute() if chart_cache is None else chart_cache(used, local, texels_per_unit, chart_texels,
                                                                   compute)
        # the pack places layouts at the scene's density: a mesh charted at scale s comes out s times denser
        meshes.append(Charts(charts.vertex_map, charts.indices, charts.layout * scales[number], charts.charts))
        vertex_sets.append(used)
        triangle_sets.append(triangles)
    shared_unpadded = 0
    for packing_padding in ([0, 1] if padding == 0 else [padding]):
        fitted, brute_force_seconds, brute_force_gain = (None, 0.0, 1.0) if fit is None else _fit_density(
            meshes, density, packing_padding, tight, fit, workers)
        if fitted is not None:
            packed, (width, height, utilisation) = fitted
        else:  # no fixed resolution, or none of the densities tried fits it: the atlas as large as it needs
            packing = pack_charts(meshes, density, packing_padding, tight=tight, max_page_size=max_page_size)
            packed, (width, height, utilisation) = _balanced_pages(meshes, density, packing_padding, tight, packing)
        vertex_map, new_indices, uv1, page = _assembled(meshes, vertex_sets, triangle_sets, packed, len(indices))
        if packing_padding == 0:
            shared_unpadded = shared_footprint_texels(uv1, new_indices, page, (width, height))
            if shared_unpadded:
                continue  # xatlas let footprints share texels: pack again with a gutter texel
        break
    return Unwrapped(vertex_map, new_indices, uv1, (width, height), "xatlas", sum(mesh.charts for mesh in meshes),
                     page if page.max(initial=0) > 0 else None, utilisation, brute_force_seconds=brute_force_seconds,
                     brute_force_gain=brute_force_gain, padding=packing_padding, shared_unpadded=shared_unpadded)


def _assembled(meshes: list[Charts], vertex_sets, triangle_sets, packed, triangle_count: int):
    """The scene's (vertex map, indices, UVs, page of each vertex) from each mesh's packing."""
    vertex_maps, uv_parts, page_parts = [], [], []
    new_indices = np.empty((triangle_count, 3), np.int64)
    offset = 0
    for mesh, used, triangles, (vertex_map, mesh_indices, uvs, pages) in zip(meshes, vertex_sets, triangle_sets,
                                                                              packed):
        vertex_maps.append(used[mesh.vertex_map[vertex_map]])
        uv_parts.append(uvs)
        page_parts.append(pages)
        new_indices[triangles] = mesh_indices + offset
        offset += len(vertex_map)
    return np.concatenate(vertex_maps), new_indices, np.concatenate(uv_parts), np.concatenate(page_parts)


def shared_footprint_texels(uv1, indices, page, resolution: tuple[int, int]) -> int:
    """Texels that lookups in two charts read at a weight above 0, over every page
    (prt.baker.footprint_stats, the bake's own test)."""
    from ..baker import footprint_stats

    uv = np.ascontiguousarray(uv1, np.float32)
    triangles = np.ascontiguousarray(indices, np.uint32)
    pages = int(page.max(initial=0)) + 1
    triangle_pages = np.ascontiguousarray(page[indices[:, 0]], np.uint32) if pages > 1 else None
    return sum(int(footprint_stats(uv, triangles, lightmap_size=resolution, triangle_pages=triangle_pages,
                                   page=number)["shared_footprint_texels"]) for number in range(pages))


def density_for_resolution(positions, indices, resolution: tuple[int, int], entries=None, scales=None) -> float:
    """Texels per metre that fill an explicit `resolution` at xatlas' usual utilisation (0.75)."""
    area = surface_area(positions, indices)
    if scales is not None and entries is not None:
        area = sum(surface_area(positions, indices[entries == number]) * scale * scale
                   for number, scale in enumerate(scales))
    return 0.75 * math.sqrt(resolution[0] * resolution[1] / max(area, 1e-12))


def achieved_density(positions, indices, uv, resolution: tuple[int, int], entries, scales) -> float:
    """The texels per metre an unwrap gave: sqrt(chart texels / Σ area · lightmap_scale²),
    whatever set it (an explicit resolution fitted afterwards, authored TEXCOORD_1)."""
    corners = positions[indices]
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    weighted = float((area * np.asarray(scales, np.float64)[entries] ** 2).sum())
    texels = uv_area(uv, indices) * resolution[0] * resolution[1]
    return math.sqrt(texels / max(weighted, 1e-12))


def lightmap_uvs(positions, normals, indices, uv1, *, uv_source: str, density: float | None,
                 resolution: tuple[int, int] | None, padding: int, where: str, entries=None, scales=None,
                 tight: bool = True, max_page_size: int = 0, chart_cache=None, workers: int = 1) -> Unwrapped:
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
        density = density_for_resolution(positions, indices, resolution, entries, scales)
        max_page_size = 0
    unwrapped = xatlas_unwrap(positions, normals, indices, density, padding, entries=entries, scales=scales,
                              tight=tight, max_page_size=max_page_size, chart_cache=chart_cache, fit=resolution,
                              workers=workers)
    if resolution is not None and unwrapped.resolution != resolution:
        # Keep the manifest's size: charts are placed in its top-left (scaled down only when
        # every density of the FIT_ROUNDS rounds overflowed it: then the gutters shrink too)
        w, h = unwrapped.resolution
        scale = min(resolution[0] / w, resolution[1] / h, 1.0)
        unwrapped.uv1 = unwrapped.uv1 * np.array([w * scale / resolution[0], h * scale / resolution[1]])
        unwrapped.utilisation = [u * w * h / (resolution[0] * resolution[1]) * scale * scale
                                 for u in unwrapped.utilisation]
        unwrapped.resolution = resolution
        unwrapped.gutter_scale = scale
        if scale < 1.0:
            warnings.warn(f"{where}: the charts did not fit {resolution[0]}x{resolution[1]} at any density tried; "
                          f"scaled down to fit, their gutters are {padding * scale:.1f} texels, not {padding}: raise "
                          "lightmap.resolution or use texels_per_metre", stacklevel=2)
    return unwrapped
