"""Mesh import: primitives, glTF (gltf.py, its own accessor reader), OBJ and PLY (trimesh),
transforms, validation, tangents.

UV convention (docs/bundle-format.md): glTF's, (0, 0) at the first stored texel, v down
the image. trimesh presents every format with v up (it flips glTF's), so its UVs are
flipped back once here; glTF files are read directly and need no flip.

glTF is read by gltf.py rather than trimesh: trimesh drops TEXCOORD_1 and TANGENT, and
reading those separately would need trimesh's vertex order to match the file's, which it
does not promise. Node transforms (matrix or TRS) are applied."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .errors import CookError
from .gltf import GltfReader, _buffer_file, _declared_gltf_version, gltf_document, gltf_external_files
from .manifest import FLOAT32_MAX, MeshEntry
from .meshdata import MeshData

_GltfReader = GltfReader  # the names of earlier releases
__all__ = ["MAX_SCENE_EXTENT", "CREASE_DEGREES", "MeshData", "GltfReader", "check_extent", "compute_tangents",
           "crease_normals", "entry_matrix", "gltf_document", "gltf_external_files", "load_entry", "primitive_mesh",
           "transformed", "_buffer_file", "_declared_gltf_version"]

# The unwrap (xatlas) works in float32 and squares areas: a longer edge e overflows e^4 and
# it loops forever (about 5e9 m); the whole scene must fit in this, in metres.
MAX_SCENE_EXTENT = 1e9


def check_extent(positions: np.ndarray, where: str) -> None:
    extent = float(np.ptp(positions, axis=0).max()) if len(positions) else 0.0
    if not extent <= MAX_SCENE_EXTENT:
        raise CookError(f"{where}: the scene spans {extent:.3g} m, more than the {MAX_SCENE_EXTENT:.0e} m "
                        "the float32 unwrap and bake can handle; check the transforms and the units")


# ---- primitives -----------------------------------------------------------------

def _quad_faces(corners, normal, uv_size):
    """One quad: 4 vertices (counter-clockwise seen from the normal), 2 triangles."""
    positions = np.asarray(corners, float)
    uvs = np.array([[0, uv_size[1]], [uv_size[0], uv_size[1]], [uv_size[0], 0], [0, 0]], float)
    return positions, np.tile(normal, (4, 1)), uvs, np.array([[0, 1, 2], [0, 2, 3]])


def primitive_mesh(kind: str, size) -> MeshData:
    """Axis-aligned box (size x, y, z) or plane (size x, z) centred at the origin, normals
    outward (plane: +Y), material UVs in metres (so uv_scale is tiles per metre)."""
    if kind == "plane":
        sx, sz = size[0] / 2, size[1] / 2
        faces = [_quad_faces([(-sx, 0, sz), (sx, 0, sz), (sx, 0, -sz), (-sx, 0, -sz)], (0, 1, 0), (size[0], size[1]))]
    else:
        x, y, z = (s / 2 for s in size)
        corners = {
            (0, 1, 0): [(-x, y, z), (x, y, z), (x, y, -z), (-x, y, -z)],
            (0, -1, 0): [(-x, -y, -z), (x, -y, -z), (x, -y, z), (-x, -y, z)],
            (0, 0, 1): [(-x, -y, z), (x, -y, z), (x, y, z), (-x, y, z)],
            (0, 0, -1): [(x, -y, -z), (-x, -y, -z), (-x, y, -z), (x, y, -z)],
            (1, 0, 0): [(x, -y, z), (x, -y, -z), (x, y, -z), (x, y, z)],
            (-1, 0, 0): [(-x, -y, -z), (-x, -y, z), (-x, y, z), (-x, y, -z)],
        }
        faces = []
        for normal, quad in corners.items():
            a, b, d = (np.asarray(p, float) for p in (quad[0], quad[1], quad[3]))
            faces.append(_quad_faces(quad, normal, (np.linalg.norm(b - a), np.linalg.norm(d - a))))
    positions, normals, uvs, indices = [], [], [], []
    for p, n, uv, tri in faces:
        indices.append(tri + sum(len(q) for q in positions))
        positions.append(p)
        normals.append(n)
        uvs.append(uv)
    return MeshData(np.concatenate(positions), np.concatenate(normals).astype(float), np.concatenate(indices),
                    uv0=np.concatenate(uvs))


# ---- OBJ / PLY through trimesh --------------------------------------------------------

def _authored_normals(path: Path) -> dict[str, np.ndarray]:
    """Vertex normals as the file gives them, per geometry name, in trimesh's vertex order
    (trimesh.load builds its meshes from these same loader results with process=False, but
    its meshes report recomputed normals)."""
    from trimesh.exchange.obj import load_obj
    from trimesh.exchange.ply import load_ply

    try:
        with open(path, "rb") as file:
            if path.suffix.lower() == ".obj":
                geometry = load_obj(file).get("geometry", {})
            else:
                geometry = {path.name: load_ply(file)}
    except Exception:  # the main load reports unreadable files
        return {}
    return {name: np.asarray(kwargs["vertex_normals"], float) for name, kwargs in geometry.items()
            if isinstance(kwargs, dict) and kwargs.get("vertex_normals") is not None
            and len(kwargs["vertex_normals"]) > 0}


def _trimesh_meshes(path: Path) -> list[tuple[MeshData, np.ndarray]]:
    import trimesh

    try:
        loaded = trimesh.load(str(path), process=False, force=None)
    except Exception as error:
        raise CookError(f"{path}: cannot read ({type(error).__name__}: {error})") from None
    geometries = []
    authored = _authored_normals(path)
    if isinstance(loaded, trimesh.Scene):
        for node in loaded.graph.nodes_geometry:
            transform, name = loaded.graph[node]
            geometries.append((loaded.geometry[name], np.asarray(transform, float), authored.get(name)))
    else:
        geometries.append((loaded, np.eye(4), next(iter(authored.values())) if len(authored) == 1 else None))
    if not geometries:
        raise CookError(f"{path}: no mesh in the file (empty, or no faces)")
    result = []
    for geometry, transform, file_normals in geometries:
        if isinstance(geometry, trimesh.PointCloud) or not hasattr(geometry, "faces"):
            raise CookError(f"{path}: is a point cloud (no faces); only triangle meshes can be baked")
        if len(geometry.faces) == 0:
            raise CookError(f"{path}: mesh has no faces")
        uv = getattr(geometry.visual, "uv", None)
        uv0 = None
        if uv is not None and len(uv) == len(geometry.vertices):
            uv0 = np.asarray(uv, float).copy()
            uv0[:, 1] = 1.0 - uv0[:, 1]  # trimesh's v up -> the project's v down
        # the file's own normals, or none: trimesh would average across shared vertices,
        # smoothing hard edges; transformed() then splits them at a crease angle instead
        normals = None
        if file_normals is not None and len(file_normals) == len(geometry.vertices):
            normals = np.asarray(file_normals, float)
        result.append((MeshData(np.asarray(geometry.vertices, float), normals,
                                np.asarray(geometry.faces, np.int64), uv0=uv0), transform))
    return result


# ---- assembly -------------------------------------------------------------------

def entry_matrix(entry: MeshEntry) -> np.ndarray:
    """Scale, then rotate about X, Y, Z (degrees), then translate."""
    ax, ay, az = (math.radians(a) for a in entry.rotation)
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    rz = np.array([[math.cos(az), -math.sin(az), 0], [math.sin(az), math.cos(az), 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = rz @ ry @ rx @ np.diag(entry.scale)
    m[:3, 3] = entry.translation
    return m


CREASE_DEGREES = 40.0  # faces meeting at a sharper angle keep their own normals
ZERO_NORMAL = 1e-8  # an authored normal shorter than this is recomputed (transformed())
PAIRS_PER_BLOCK = 1 << 20  # corner pairs crease_normals holds at once


def crease_normals(positions: np.ndarray, indices: np.ndarray, crease_degrees: float = CREASE_DEGREES):
    """Normals for a mesh that has none: at each corner, the area-weighted mean of the
    normals of the faces around its vertex that lie within `crease_degrees` of the corner's
    own face, so smooth surfaces stay smooth and hard edges stay hard; vertices are split
    where their corners disagree. Returns (normals (V', 3), indices (T, 3), source (V',)),
    source giving each new vertex's original index for its other attributes."""
    weighted = np.cross(positions[indices[:, 1]] - positions[indices[:, 0]],
                        positions[indices[:, 2]] - positions[indices[:, 0]])
    unit = weighted / np.maximum(np.linalg.norm(weighted, axis=1, keepdims=True), 1e-300)
    corners = indices.reshape(-1)
    corner_face = np.repeat(np.arange(len(indices)), 3)
    # every (corner, corner) pair at the same vertex, from the corners sorted by vertex
    order = np.argsort(corners, kind="stable")
    starts = np.searchsorted(corners[order], np.arange(len(positions) + 1))
    degree = np.diff(starts)[corners[order]]  # corners sharing each sorted corner's vertex
    threshold = math.cos(math.radians(crease_degrees))
    corner_normals = np.zeros((len(corners), 3))
    # A smooth vertex first: when every face around it lies within (crease / 2) of one
    # direction (their mean unit normal), every pair of them lies within the crease angle
    # (triangle inequality on the sphere), so each of its corners sums all of its faces, the
    # vertex's own sum. A margin of 1e-9 rad keeps the pair test's rounding out of it. The
    # sums add the same faces in the same order (corners sorted by vertex) as the pair loop
    # below would, so the result is the same bits; the loop is left the creases (a terrain:
    # almost no vertex; a box: its corners).
    vertex_sorted = corners[order]
    face_sorted = corner_face[order]
    centre = np.stack([np.bincount(vertex_sorted, weights=unit[face_sorted, axis], minlength=len(positions))
                       for axis in range(3)], axis=1)
    centre /= np.maximum(np.linalg.norm(centre, axis=1, keepdims=True), 1e-300)
    near_centre = np.einsum("cd,cd->c", unit[face_sorted], centre[vertex_sorted]) >= math.cos(
        math.radians(crease_degrees) / 2 - 1e-9)
    smooth = (np.bincount(vertex_sorted[~near_centre], minlength=len(positions)) == 0)[vertex_sorted]
    vertex_sums = np.stack([np.bincount(vertex_sorted, weights=weighted[face_sorted, axis],
                                        minlength=len(positions)) for axis in range(3)], axis=1)
    corner_normals[order[smooth]] = vertex_sums[vertex_sorted[smooth]]
    # The other corners by pairs, Σ degree² (36 per vertex of a regular grid), in blocks of
    # whole corners, so a large mesh never holds them all (a 500,000-triangle cylinder: 9 M
    # pairs, 0.9 GB at once); each corner's sum is made within one block, in the same order as
    # in one pass.
    rough = np.flatnonzero(~smooth)  # positions among the sorted corners
    rough_degree = degree[rough]
    pair_end = np.cumsum(rough_degree)
    begin = 0
    while begin < len(rough):
        end = max(int(np.searchsorted(pair_end, pair_end[begin] - rough_degree[begin] + PAIRS_PER_BLOCK,
                                      "right")), begin + 1)
        block, at = rough_degree[begin:end], order[rough[begin:end]]
        pairs = int(block.sum())
        first = np.repeat(np.arange(end - begin), block)
        within = np.arange(pairs) - np.repeat(np.cumsum(block) - block, block)
        second = np.repeat(starts[corners[at]], block) + within
        face_a, face_b = corner_face[at][first], corner_face[order[second]]
        similar = np.einsum("pd,pd->p", unit[face_a], unit[face_b]) >= threshold
        for axis in range(3):  # Σ over the similar faces around the vertex, area-weighted
            corner_normals[at, axis] = np.bincount(first[similar], weights=weighted[face_b[similar], axis],
                                                   minlength=end - begin)
        begin = end
    length = np.linalg.norm(corner_normals, axis=1, keepdims=True)
    corner_normals = np.where(length > 0, corner_normals / np.maximum(length, 1e-300), unit[corner_face])
    # one vertex per (original vertex, normal): corners that agree share it
    first, new_index = unique_vertex_normals(corners, corner_normals)
    return corner_normals[first], new_index.reshape(-1, 3), corners[first]


def unique_vertex_normals(vertex: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct (vertex, unit normal to 6 decimals) pairs, as np.unique(axis=0,
    return_index=True, return_inverse=True) gives them for the rows [vertex, round(normal, 6)]
    (same order, same first rows), from two integer keys instead of sorting float rows
    (5x faster on 3 M corners). A component rounded to 6 decimals is k / 10^6 with an integer
    |k| <= 10^6, and k orders as the float does (-0 and +0 both 0), so the three k + 10^6 packed
    21 bits apiece into one int64 sort as the row's last three columns do."""
    if len(vertex) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    steps = np.rint(np.round(normals, 6) * 1e6).astype(np.int64) + 1_000_000
    if steps.min() < 0 or steps.max() >= 1 << 21:
        raise ValueError("unique_vertex_normals needs unit normals")
    packed = (steps[:, 0] << 42) | (steps[:, 1] << 21) | steps[:, 2]
    vertex = np.asarray(vertex, np.int64)
    order = np.lexsort((packed, vertex))  # stable: each group's first row is its lowest index
    sorted_vertex, sorted_packed = vertex[order], packed[order]
    starts = np.ones(len(order), bool)
    starts[1:] = (sorted_vertex[1:] != sorted_vertex[:-1]) | (sorted_packed[1:] != sorted_packed[:-1])
    inverse = np.empty(len(order), np.int64)
    inverse[order] = np.cumsum(starts) - 1
    return order[starts], inverse


def transformed(mesh: MeshData, matrix: np.ndarray, where: str) -> MeshData:
    """Apply a 4x4 transform, validate, and drop degenerate triangles (counted)."""
    for name in ("positions", "normals", "uv0", "uv1", "tangents"):
        values = getattr(mesh, name)
        if values is not None and not np.isfinite(values).all():
            raise CookError(f"{where}: {name} contain NaN or infinite values")
    count = len(mesh.positions)
    if len(mesh.indices) == 0:
        raise CookError(f"{where}: mesh has no faces")
    if mesh.indices.min() < 0 or mesh.indices.max() >= count:
        raise CookError(f"{where}: an index ({int(mesh.indices.max())}) is out of range for {count} vertices")
    linear = matrix[:3, :3]
    if not np.isfinite(matrix).all():
        raise CookError(f"{where}: transform is singular or not finite")
    # singular relative to its own scale: a quantised glTF's node scale (KHR_mesh_quantization,
    # 1/16383 per axis) has a tiny determinant but is a fine transform
    stretch = np.linalg.svd(linear, compute_uv=False)
    determinant = np.linalg.det(linear)
    if not stretch[-1] > 1e-9 * stretch[0] or determinant == 0:
        raise CookError(f"{where}: transform is singular or not finite")
    positions = mesh.positions @ linear.T + matrix[:3, 3]
    if not np.isfinite(positions).all() or np.abs(positions).max(initial=0.0) > FLOAT32_MAX:
        raise CookError(f"{where}: vertex positions after the transform are outside the float32 range "
                        f"(|p| <= {FLOAT32_MAX:.4g})")
    indices = mesh.indices if determinant > 0 else mesh.indices[:, ::-1]  # mirrors keep faces front
    uv0, uv1, source_tangents = mesh.uv0, mesh.uv1, mesh.tangents
    repaired = 0
    zero = None if mesh.normals is None else np.linalg.norm(mesh.normals, axis=1) < ZERO_NORMAL
    if mesh.normals is None or zero[indices].any():
        normals, indices, source = crease_normals(positions, indices)
        if mesh.normals is not None:
            # zero-length normals only: those get the crease-angle normals, the others stay as authored
            repaired = int(zero[np.unique(source)].sum())
            authored = mesh.normals[source] @ np.linalg.inv(linear)
            authored /= np.maximum(np.linalg.norm(authored, axis=1, keepdims=True), 1e-300)
            normals = np.where(zero[source][:, None], normals, authored)
            first, inverse = unique_vertex_normals(source, normals)
            normals, indices, source = normals[first], inverse[indices], source[first]
        positions = positions[source]
        uv0 = None if uv0 is None else uv0[source]
        uv1 = None if uv1 is None else uv1[source]
        source_tangents = None if source_tangents is None else source_tangents[source]
    else:
        normals = mesh.normals @ np.linalg.inv(linear)
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    tangents = None
    if source_tangents is not None:
        if source_tangents.shape[1] != 4:
            raise CookError(f"{where}: TANGENT must have 4 components (handedness in w)")
        xyz = source_tangents[:, :3] @ linear.T
        xyz /= np.maximum(np.linalg.norm(xyz, axis=1, keepdims=True), 1e-300)
        tangents = np.concatenate([xyz, np.sign(determinant) * np.sign(source_tangents[:, 3:4])], axis=1)
    p = positions
    area = np.linalg.norm(np.cross(p[indices[:, 1]] - p[indices[:, 0]], p[indices[:, 2]] - p[indices[:, 0]]), axis=1)
    scale = max(float(np.ptp(p, axis=0).max()), 1e-30)
    keep = area > 1e-12 * scale * scale
    if not keep.any():
        raise CookError(f"{where}: every triangle is degenerate (zero area)")
    q = p[indices[keep]].astype(np.float32).astype(np.float64)  # what the unwrap and the bake will see
    if not np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]).any():
        raise CookError(f"{where}: every triangle has zero area in float32 (the coordinates are too large for "
                        "the mesh's size; move it nearer the origin)")
    return MeshData(positions, normals, indices[keep], uv0, uv1, tangents, int((~keep).sum()), mesh.material, repaired)


_MALFORMED = (IndexError, KeyError, TypeError, ValueError, AttributeError, OverflowError, RecursionError,
              ZeroDivisionError)


def load_entry(entry: MeshEntry, where: str | None = None, gltf=None) -> list[MeshData]:
    """The entry's meshes in world space, validated. `where` names a primitive's entry in
    errors (default: "box primitive"). `gltf` (materials.GltfEntry) gives a glTF file's
    opened reader, the TEXCOORD set each material's textures use and the texture transforms
    baked into the UVs; without it uv0 is TEXCOORD_0. A glTF mesh's `material` is its
    primitive's material index."""
    if entry.primitive:
        return [transformed(primitive_mesh(entry.primitive, entry.size), entry_matrix(entry),
                            where or f"{entry.primitive} primitive")]
    path = entry.file
    suffix = path.suffix.lower()
    if suffix in (".gltf", ".glb"):
        try:
            reader = gltf.reader if gltf is not None else GltfReader(path)
            parts = reader.meshes(None if gltf is None else gltf.uv_set)
            if gltf is not None:
                parts = [(gltf.bake_uvs(mesh), node) for mesh, node in parts]
        except _MALFORMED as error:  # a value of a type no check foresaw
            raise CookError(f"{path}: malformed glTF ({type(error).__name__}: {error})") from None
    elif suffix in (".obj", ".ply"):
        parts = _trimesh_meshes(path)
    else:
        raise CookError(f"{path}: unsupported mesh format '{suffix}' (use .gltf, .glb, .obj or .ply)")
    matrix = entry_matrix(entry)
    return [transformed(mesh, matrix @ node, str(path)) for mesh, node in parts]


def compute_tangents(positions, normals, uv0, indices) -> np.ndarray:
    """Per-vertex tangents for tangent-space normal maps with +Y green (glTF, "OpenGL
    style"): xyz along +u, handedness w such that bitangent = w (normal x tangent) points
    towards the top of the image (decreasing v in the project's v-down convention).
    Accumulated per triangle (Lengyel 2001), then Gram-Schmidt against the normal."""
    p0, p1, p2 = (positions[indices[:, k]] for k in range(3))
    w0, w1, w2 = (uv0[indices[:, k]] for k in range(3))
    e1, e2 = p1 - p0, p2 - p0
    du1, dv1 = w1[:, 0] - w0[:, 0], -(w1[:, 1] - w0[:, 1])  # v' = 1 - v: up in the image
    du2, dv2 = w2[:, 0] - w0[:, 0], -(w2[:, 1] - w0[:, 1])
    det = du1 * dv2 - du2 * dv1
    r = np.where(np.abs(det) > 1e-20, 1.0 / np.where(det == 0, 1, det), 0.0)[:, None]
    sdir = (e1 * dv2[:, None] - e2 * dv1[:, None]) * r
    tdir = (e2 * du1[:, None] - e1 * du2[:, None]) * r
    # Σ over each vertex's corners, corner 0 of every triangle, then 1, then 2 (np.add.at's
    # order, by bincount: 10x faster)
    corners = indices.T.reshape(-1)
    tangent, bitangent = (np.stack([np.bincount(corners, weights=np.tile(direction[:, axis], 3),
                                                minlength=len(positions)) for axis in range(3)], axis=1)
                          for direction in (sdir, tdir))
    t = tangent - normals * np.sum(normals * tangent, axis=1, keepdims=True)
    length = np.linalg.norm(t, axis=1, keepdims=True)
    # No UV gradient (or none at all): any unit vector orthogonal to the normal.
    helper = np.where(np.abs(normals[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    fallback = np.cross(normals, helper)
    fallback /= np.linalg.norm(fallback, axis=1, keepdims=True)
    t = np.where(length > 1e-12, t / np.maximum(length, 1e-300), fallback)
    w = np.where(np.sum(np.cross(normals, t) * bitangent, axis=1) < 0.0, -1.0, 1.0)
    return np.concatenate([t, w[:, None]], axis=1)
