"""Mesh import: primitives, glTF (pygltflib accessor reader), OBJ and PLY (trimesh),
transforms, validation, tangents.

UV convention (docs/bundle-format.md): glTF's, (0, 0) at the first stored texel, v down
the image. trimesh presents every format with v up (it flips glTF's), so its UVs are
flipped back once here; glTF files are read directly and need no flip.

glTF is read entirely through pygltflib rather than trimesh: trimesh drops TEXCOORD_1 and
TANGENT, and reading those separately would need trimesh's vertex order to match the
file's, which it does not promise. Node transforms (matrix or TRS) are applied."""

from __future__ import annotations

import base64
import math
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import CookError
from .files import absolute, problem, read_regular
from .manifest import FLOAT32_MAX, MeshEntry

# The unwrap (xatlas) works in float32 and squares areas: a longer edge e overflows e^4 and
# it loops forever (about 5e9 m); the whole scene must fit in this, in metres.
MAX_SCENE_EXTENT = 1e9


def check_extent(positions: np.ndarray, where: str) -> None:
    extent = float(np.ptp(positions, axis=0).max()) if len(positions) else 0.0
    if not extent <= MAX_SCENE_EXTENT:
        raise CookError(f"{where}: the scene spans {extent:.3g} m, more than the {MAX_SCENE_EXTENT:.0e} m "
                        "the float32 unwrap and bake can handle; check the transforms and the units")


@dataclass
class MeshData:
    positions: np.ndarray            # (V, 3) float64, world space
    normals: np.ndarray              # (V, 3) float64, unit
    indices: np.ndarray              # (T, 3) int64
    uv0: np.ndarray | None = None    # (V, 2)
    uv1: np.ndarray | None = None    # (V, 2)
    tangents: np.ndarray | None = None  # (V, 4)
    degenerate_triangles: int = 0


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


# ---- glTF -----------------------------------------------------------------------

_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}


def gltf_document(path: Path) -> dict:
    """The glTF's JSON (of a .gltf, or a .glb's JSON chunk), as a dict."""
    import json
    import struct

    try:
        data = read_regular(path, str(path))
        if data[:4] == b"glTF":
            if len(data) < 20:
                raise ValueError("truncated GLB header")
            length, kind = struct.unpack_from("<II", data, 12)
            if kind != 0x4E4F534A:  # "JSON"
                raise ValueError("first GLB chunk is not JSON")
            document = json.loads(data[20:20 + length].decode("utf-8"))
        else:
            document = json.loads(data.decode("utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError) as error:
        raise CookError(f"{path}: not a readable glTF file ({type(error).__name__}: {error})") from None
    except OSError as error:
        raise CookError(f"{path}: cannot read ({error.strerror or error})") from None
    if not isinstance(document, dict):
        raise CookError(f"{path}: not a readable glTF file (the JSON is not an object)")
    return document


def _declared_gltf_version(path: Path) -> str:
    """asset.version as the file states it (pygltflib reports "2.0" whatever the file says)."""
    asset = gltf_document(path).get("asset", {})
    return str(asset.get("version", "")) if isinstance(asset, dict) else ""


def _buffer_file(path: Path, uri: str) -> tuple[Path, Path]:
    """(resolved, as given) path of an external buffer URI, relative to the glTF's folder."""
    given = absolute(path.parent / urllib.parse.unquote(uri))
    try:
        return Path(given).resolve(), given
    except (OSError, RuntimeError):
        return given, given  # a symlink loop: problem() reports it


def gltf_external_files(path: Path) -> list[tuple[Path, Path]]:
    """(resolved, as given) path of every external file a glTF reads: its buffers with a
    URI that is not a data: URI, in buffer order. Each is checked to be a regular file.
    (Images are not read: materials come from the manifest.)"""
    if path.suffix.lower() not in (".gltf", ".glb"):
        return []
    buffers = gltf_document(path).get("buffers", [])
    if not isinstance(buffers, list):
        raise CookError(f"{path}: not a readable glTF file (buffers is not a list)")
    files = []
    for index, buffer in enumerate(buffers):
        uri = buffer.get("uri") if isinstance(buffer, dict) else None
        if uri is None:
            continue
        if not isinstance(uri, str) or "\0" in uri:
            raise CookError(f"{path}: buffer {index} has a malformed uri")
        if uri.startswith("data:"):
            continue
        file, given = _buffer_file(path, uri)
        found = problem(given)
        if found == "file not found":
            raise CookError(f"{path}: buffer file not found: {uri}")
        if found is not None:
            raise CookError(f"{path}: buffer file {uri}: {found}")
        files.append((file, given))
    return files


class _GltfReader:
    def __init__(self, path: Path):
        import pygltflib

        self.path = path
        version = _declared_gltf_version(path)
        if not version.startswith("2."):
            raise CookError(f"{path}: unsupported glTF version {version or '(none)'} (need 2.x)")
        try:
            self.gltf = pygltflib.GLTF2().load(str(path))
        except Exception as error:  # pygltflib raises many types on malformed files
            raise CookError(f"{path}: not a readable glTF file ({type(error).__name__}: {error})") from None
        if self.gltf is None:
            raise CookError(f"{path}: not a readable glTF file")
        self.buffers = {}

    def buffer(self, index: int) -> bytes:
        if index not in self.buffers:
            buffers = self.gltf.buffers or []
            if not isinstance(index, int) or not 0 <= index < len(buffers):
                raise CookError(f"{self.path}: buffer {index} does not exist")
            buffer = buffers[index]
            if buffer.uri is None:
                data = self.gltf.binary_blob()
            elif buffer.uri.startswith("data:"):
                try:
                    data = base64.b64decode(buffer.uri.split(",", 1)[1], validate=False)
                except (IndexError, ValueError) as error:
                    raise CookError(f"{self.path}: buffer {index} has a malformed data URI ({error})") from None
            else:
                file, _ = _buffer_file(self.path, buffer.uri)
                found = problem(file)
                if found == "file not found":
                    raise CookError(f"{self.path}: buffer file not found: {buffer.uri}")
                if found is not None:
                    raise CookError(f"{self.path}: buffer file {buffer.uri}: {found}")
                try:
                    data = read_regular(file, f"{self.path}: buffer file {buffer.uri}")
                except OSError as error:
                    raise CookError(f"{self.path}: cannot read buffer file {buffer.uri} "
                                    f"({error.strerror or error})") from None
            if not isinstance(buffer.byteLength, int) or buffer.byteLength < 0:
                raise CookError(f"{self.path}: buffer {index} has no valid byteLength")
            if data is None or len(data) < (buffer.byteLength or 0):
                raise CookError(f"{self.path}: buffer {index} is shorter than its byteLength")
            self.buffers[index] = data
        return self.buffers[index]

    def accessor(self, index: int, semantic: str | None = None) -> np.ndarray:
        accessors = self.gltf.accessors or []
        if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(accessors):
            raise CookError(f"{self.path}: accessor {index} does not exist")
        accessor = accessors[index]
        if accessor.sparse is not None:
            raise CookError(f"{self.path}: sparse accessors are not supported (accessor {index})")
        if accessor.componentType not in _DTYPES or accessor.type not in _COMPONENTS:
            raise CookError(f"{self.path}: accessor {index} has an unsupported type")
        dtype = np.dtype(_DTYPES[accessor.componentType]).newbyteorder("<")
        components = _COMPONENTS[accessor.type]
        if semantic is not None:
            self._check_semantic(index, accessor, semantic, dtype, components)
        views = self.gltf.bufferViews or []
        if not isinstance(accessor.bufferView, int) or not 0 <= accessor.bufferView < len(views):
            raise CookError(f"{self.path}: accessor {index} has no valid bufferView ({accessor.bufferView})")
        view = views[accessor.bufferView]
        count = accessor.count
        numbers = (count, view.byteLength, view.byteOffset or 0, accessor.byteOffset or 0, view.byteStride or 0)
        if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in numbers):
            raise CookError(f"{self.path}: accessor {index} has a negative or missing count, offset or length")
        data = self.buffer(view.buffer)
        stride = view.byteStride or dtype.itemsize * components
        if stride < dtype.itemsize * components:
            raise CookError(f"{self.path}: accessor {index} has a byteStride smaller than its element")
        offset = (view.byteOffset or 0) + (accessor.byteOffset or 0)
        end = offset + stride * (count - 1) + dtype.itemsize * components if count else offset
        if end > len(data) or end > (view.byteOffset or 0) + view.byteLength:
            raise CookError(f"{self.path}: accessor {index} reads past its buffer view")
        array = np.ndarray((count, components), dtype=dtype, buffer=data, offset=offset,
                           strides=(stride, dtype.itemsize)).astype(np.float64 if dtype.kind == "f" or
                                                                    accessor.normalized else np.int64)
        if accessor.normalized and dtype.kind in "iu":
            array = array / float(np.iinfo(dtype).max)
        return array

    _SEMANTICS = {  # attribute: (types, float, normalized integer types allowed)
        "POSITION": ({"VEC3"}, True, ()), "NORMAL": ({"VEC3"}, True, ()), "TANGENT": ({"VEC4"}, True, ()),
        "TEXCOORD_0": ({"VEC2"}, True, (5121, 5123)), "TEXCOORD_1": ({"VEC2"}, True, (5121, 5123)),
        "indices": ({"SCALAR"}, False, ()),
    }

    def _check_semantic(self, index, accessor, semantic, dtype, components):
        types, float_ok, normalized = self._SEMANTICS[semantic]
        kind = accessor.componentType
        if semantic == "indices":
            good = kind in (5121, 5123, 5125) and not accessor.normalized
        else:
            good = (float_ok and kind == 5126) or (kind in normalized and accessor.normalized)
        if accessor.type not in types or not good:
            raise CookError(f"{self.path}: accessor {index} ({semantic}) has type {accessor.type} with component "
                            f"type {kind}{' normalized' if accessor.normalized else ''}, which glTF does not allow "
                            f"for {semantic}")

    def node_transforms(self):
        """(mesh index, 4x4 world matrix) for every mesh node of the default scene."""
        gltf = self.gltf
        scene_index = gltf.scene or 0
        nodes = gltf.nodes or []
        if not gltf.scenes:
            roots = list(range(len(nodes)))
        else:
            if not isinstance(scene_index, int) or not 0 <= scene_index < len(gltf.scenes):
                raise CookError(f"{self.path}: scene {scene_index} does not exist")
            roots = gltf.scenes[scene_index].nodes or []
        out = []

        def numbers(value, length, name, index):
            try:
                array = np.array(value, float).reshape(-1)
            except (TypeError, ValueError):
                array = np.zeros(0)
            if array.shape != (length,) or not np.isfinite(array).all():
                raise CookError(f"{self.path}: node {index} has a malformed {name} (need {length} finite numbers)")
            return array

        def local(node, index):
            if node.matrix:
                return numbers(node.matrix, 16, "matrix", index).reshape(4, 4).T  # column-major in glTF
            t = numbers(node.translation or [0, 0, 0], 3, "translation", index)
            x, y, z, w = numbers(node.rotation or [0, 0, 0, 1], 4, "rotation", index)
            s = numbers(node.scale or [1, 1, 1], 3, "scale", index)
            rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
            m = np.eye(4)
            m[:3, :3] = rotation * s
            m[:3, 3] = t
            return m

        def visit(index, parent, depth):
            if depth > 64:
                raise CookError(f"{self.path}: node hierarchy deeper than 64 (a cycle?)")
            if not isinstance(index, int) or not 0 <= index < len(nodes):
                raise CookError(f"{self.path}: node {index} does not exist")
            node = nodes[index]
            world = parent @ local(node, index)
            if node.mesh is not None:
                if not isinstance(node.mesh, int) or not 0 <= node.mesh < len(gltf.meshes or []):
                    raise CookError(f"{self.path}: node {index} refers to mesh {node.mesh}, which does not exist")
                out.append((node.mesh, world))
            for child in node.children or []:
                visit(child, world, depth + 1)

        for root in roots:
            visit(root, np.eye(4), 0)
        return out

    def meshes(self) -> list[tuple[MeshData, np.ndarray]]:
        result = []
        for mesh_index, world in self.node_transforms():
            for primitive in self.gltf.meshes[mesh_index].primitives or []:
                mode = 4 if primitive.mode is None else primitive.mode
                if mode != 4:
                    raise CookError(f"{self.path}: mesh {mesh_index} has a primitive of mode {mode} "
                                    "(points or lines); only triangles can be baked")
                attributes = primitive.attributes
                if attributes.POSITION is None:
                    raise CookError(f"{self.path}: mesh {mesh_index} has a primitive without POSITION")
                positions = self.accessor(attributes.POSITION, "POSITION")
                indices = (self.accessor(primitive.indices, "indices").reshape(-1) if primitive.indices is not None
                           else np.arange(len(positions)))
                if len(indices) % 3:
                    raise CookError(f"{self.path}: mesh {mesh_index} index count is not a multiple of 3")

                def get(semantic):
                    index = getattr(attributes, semantic)
                    if index is None:
                        return None
                    values = self.accessor(index, semantic)
                    if len(values) != len(positions):
                        raise CookError(f"{self.path}: mesh {mesh_index}: {semantic} has {len(values)} values for "
                                        f"{len(positions)} vertices")
                    return values

                data = MeshData(positions=positions, normals=get("NORMAL"), indices=indices.reshape(-1, 3),
                                uv0=get("TEXCOORD_0"), uv1=get("TEXCOORD_1"), tangents=get("TANGENT"))
                result.append((data, world))
        if not result:
            raise CookError(f"{self.path}: the scene has no meshes")
        return result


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
    pairs = int(degree.sum())
    first = np.repeat(np.arange(len(order)), degree)
    within = np.arange(pairs) - np.repeat(np.cumsum(degree) - degree, degree)
    second = np.repeat(starts[corners[order]], degree) + within
    face_a, face_b = corner_face[order[first]], corner_face[order[second]]
    similar = np.einsum("pd,pd->p", unit[face_a], unit[face_b]) >= math.cos(math.radians(crease_degrees))
    corner_normals = np.zeros((len(corners), 3))
    for axis in range(3):  # Σ over the similar faces around the vertex, area-weighted
        corner_normals[order, axis] = np.bincount(first[similar], weights=weighted[face_b[similar], axis],
                                                  minlength=len(order))
    length = np.linalg.norm(corner_normals, axis=1, keepdims=True)
    corner_normals = np.where(length > 0, corner_normals / np.maximum(length, 1e-300), unit[corner_face])
    # one vertex per (original vertex, normal): corners that agree share it
    key = np.concatenate([corners[:, None].astype(float), np.round(corner_normals, 6)], axis=1)
    unique, first, new_index = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return corner_normals[first], new_index.reshape(-1, 3), corners[first]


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
    determinant = np.linalg.det(linear)
    if not np.isfinite(matrix).all() or abs(determinant) < 1e-12:
        raise CookError(f"{where}: transform is singular or not finite")
    positions = mesh.positions @ linear.T + matrix[:3, 3]
    if not np.isfinite(positions).all() or np.abs(positions).max(initial=0.0) > FLOAT32_MAX:
        raise CookError(f"{where}: vertex positions after the transform are outside the float32 range "
                        f"(|p| <= {FLOAT32_MAX:.4g})")
    indices = mesh.indices if determinant > 0 else mesh.indices[:, ::-1]  # mirrors keep faces front
    uv0, uv1, source_tangents = mesh.uv0, mesh.uv1, mesh.tangents
    if mesh.normals is None:
        normals, indices, source = crease_normals(positions, indices)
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
    return MeshData(positions, normals, indices[keep], uv0, uv1, tangents, int((~keep).sum()))


_MALFORMED = (IndexError, KeyError, TypeError, ValueError, AttributeError, OverflowError, RecursionError,
              ZeroDivisionError)


def load_entry(entry: MeshEntry, where: str | None = None) -> list[MeshData]:
    """The entry's meshes in world space, validated. `where` names a primitive's entry in
    errors (default: "box primitive")."""
    if entry.primitive:
        return [transformed(primitive_mesh(entry.primitive, entry.size), entry_matrix(entry),
                            where or f"{entry.primitive} primitive")]
    path = entry.file
    suffix = path.suffix.lower()
    if suffix in (".gltf", ".glb"):
        try:
            parts = _GltfReader(path).meshes()
        except _MALFORMED as error:  # a malformed document pygltflib accepted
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
    tangent = np.zeros_like(positions)
    bitangent = np.zeros_like(positions)
    for corner in range(3):
        np.add.at(tangent, indices[:, corner], sdir)
        np.add.at(bitangent, indices[:, corner], tdir)
    t = tangent - normals * np.sum(normals * tangent, axis=1, keepdims=True)
    length = np.linalg.norm(t, axis=1, keepdims=True)
    # No UV gradient (or none at all): any unit vector orthogonal to the normal.
    helper = np.where(np.abs(normals[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    fallback = np.cross(normals, helper)
    fallback /= np.linalg.norm(fallback, axis=1, keepdims=True)
    t = np.where(length > 1e-12, t / np.maximum(length, 1e-300), fallback)
    w = np.where(np.sum(np.cross(normals, t) * bitangent, axis=1) < 0.0, -1.0, 1.0)
    return np.concatenate([t, w[:, None]], axis=1)
