"""glTF 2.0 import (docs/cooker.md, "glTF import"): a reader of the JSON (.gltf) or the GLB
container written for the cooker. It reads the file's JSON itself rather than through
pygltflib because it must see everything the file says and refuse what it says wrongly:
extensions (required and used), sparse accessors, quantised and Draco-compressed attributes,
any TEXCOORD_n, texture transforms, and schema violations that pygltflib coerces or drops.

- extensionsRequired: anything outside IMPLEMENTED_EXTENSIONS is refused when the file is
  opened, before anything else is read; extensions only "used" that the cooker does not
  implement are ignored and listed (ignored_extensions).
- Accessors: every component type and accessor type glTF allows for each attribute, plus
  what KHR_mesh_quantization adds when the file declares it; normalised integers are
  dequantised with the spec's formulas; accessors without a bufferView are zeros; sparse
  substitution; KHR_draco_mesh_compression decoded with DracoPy.
- Scene: the default scene (`scene`, else the first; without scenes, every node without a
  parent), nodes visited once each (a node reached twice or a cycle is an error, so shared
  subtrees cannot expand exponentially), at most MAX_NODES nodes, MAX_NODE_DEPTH deep and
  MAX_TRIANGLES triangles after instancing; each mesh is decoded once and instanced with
  every node's world matrix; the first perspective camera is kept.
- Materials: base colour factor and texture, normal texture and its scale, the UV set
  they use, KHR_texture_transform, samplers' wrap modes; images from data URIs, GLB (or any)
  buffer views, or external files (percent-decoded URIs)."""

from __future__ import annotations

import base64
import binascii
import json
import math
import re
import struct
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import CookError
from .files import absolute, problem, read_regular
from .manifest import Material, TextureSource
from .meshdata import MeshData

DRACO = "KHR_draco_mesh_compression"
QUANTIZATION = "KHR_mesh_quantization"
TEXTURE_TRANSFORM = "KHR_texture_transform"
MESHOPT = "EXT_meshopt_compression"
IMPLEMENTED_EXTENSIONS = (DRACO, QUANTIZATION, TEXTURE_TRANSFORM)

MAX_TRIANGLES = 10_000_000  # after instancing, all glTF files of a cook together
MAX_NODES = 1_000_000       # nodes visited in one file's scene
MAX_NODE_DEPTH = 256        # root to deepest node
DEFAULT_ALBEDO = (0.8, 0.8, 0.8, 1.0)  # a primitive without a material (the manifest's default grey)

_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_TYPE_NAMES = {5120: "BYTE", 5121: "UNSIGNED_BYTE", 5122: "SHORT", 5123: "UNSIGNED_SHORT", 5125: "UNSIGNED_INT",
               5126: "FLOAT"}
_FLOAT = {(5126, False)}
# attribute family: (accessor type, {(component type, normalized)} core glTF allows)
_CORE = {"POSITION": ("VEC3", _FLOAT), "NORMAL": ("VEC3", _FLOAT), "TANGENT": ("VEC4", _FLOAT),
         "TEXCOORD": ("VEC2", _FLOAT | {(5121, True), (5123, True)}),
         "indices": ("SCALAR", {(5121, False), (5123, False), (5125, False)})}
# ... and what KHR_mesh_quantization adds
_QUANTIZED = {"POSITION": {(t, n) for t in (5120, 5121, 5122, 5123) for n in (False, True)},
              "NORMAL": {(5120, True), (5122, True)}, "TANGENT": {(5120, True), (5122, True)},
              "TEXCOORD": {(5120, False), (5120, True), (5121, False), (5122, False), (5122, True), (5123, False)}}
_WRAP = {10497: "REPEAT", 33071: "CLAMP_TO_EDGE", 33648: "MIRRORED_REPEAT"}
_GLB_JSON, _GLB_BIN = 0x4E4F534A, 0x004E4942


def _is_index(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _show(value) -> str:
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."


# ---- the container ----------------------------------------------------------------

def _read_container(path: Path) -> tuple[dict, bytes | None]:
    """(the JSON document, the GLB binary chunk or None)."""
    try:
        data = read_regular(path, str(path))
    except OSError as error:
        raise CookError(f"{path}: cannot read ({error.strerror or error})") from None
    binary = None
    try:
        if data[:4] == b"glTF":
            if len(data) < 20:
                raise ValueError("truncated GLB header")
            version, total = struct.unpack_from("<II", data, 4)
            if version != 2:
                raise CookError(f"{path}: unsupported glTF version {version} (a GLB version {version} container; "
                                "need 2.x)")
            if total > len(data):
                raise ValueError(f"the GLB header declares {total} bytes, the file has {len(data)}")
            length, kind = struct.unpack_from("<II", data, 12)
            if kind != _GLB_JSON:
                raise ValueError("first GLB chunk is not JSON")
            if 20 + length > total:
                raise ValueError("the JSON chunk runs past the end of the GLB")
            document = json.loads(data[20:20 + length].decode("utf-8"))
            offset = 20 + length + (-length % 4)
            if offset + 8 <= total:
                length, kind = struct.unpack_from("<II", data, offset)
                if kind == _GLB_BIN:
                    if offset + 8 + length > total:
                        raise ValueError("the BIN chunk runs past the end of the GLB")
                    binary = data[offset + 8:offset + 8 + length]
        else:
            document = json.loads(data.decode("utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError, struct.error) as error:
        raise CookError(f"{path}: not a readable glTF file ({type(error).__name__}: {error})") from None
    if not isinstance(document, dict):
        raise CookError(f"{path}: not a readable glTF file (the JSON is not an object)")
    return document, binary


def gltf_document(path: Path) -> dict:
    """The glTF's JSON (of a .gltf, or a .glb's JSON chunk), as a dict."""
    return _read_container(path)[0]


def _declared_version(document: dict) -> str:
    asset = document.get("asset", {})
    return str(asset.get("version", "")) if isinstance(asset, dict) else ""


def _declared_gltf_version(path: Path) -> str:
    """asset.version as the file states it."""
    return _declared_version(gltf_document(path))


_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]+:")


def _uri_file(path: Path, uri: str) -> tuple[Path, Path]:
    """(resolved, as given) path of an external URI (percent-decoded, UTF-8), relative to
    the glTF's folder."""
    given = absolute(path.parent / urllib.parse.unquote(uri))
    try:
        return Path(given).resolve(), given
    except (OSError, RuntimeError):
        return given, given  # a symlink loop: problem() reports it


_buffer_file = _uri_file  # the name of earlier releases


def _check_uri(path: Path, uri, what: str) -> None:
    if not isinstance(uri, str) or "\0" in uri or not uri:
        raise CookError(f"{path}: {what} has a malformed uri")
    if not uri.startswith("data:") and _SCHEME.match(uri):
        raise CookError(f"{path}: {what} has the uri {_show(uri)}, which is not a relative file path "
                        "(the cooker reads local files only)")


def _external(path: Path, uri: str, what: str) -> tuple[Path, Path]:
    """(resolved, as given) of an external file, checked to be a regular file."""
    file, given = _uri_file(path, uri)
    found = problem(given)
    if found == "file not found":
        raise CookError(f"{path}: {what} file not found: {uri}")
    if found is not None:
        raise CookError(f"{path}: {what} file {uri}: {found}")
    return file, given


def _data_uri(path: Path, uri: str, what: str) -> bytes:
    header, comma, payload = uri.partition(",")
    if not comma:
        raise CookError(f"{path}: {what} has a malformed data URI (no comma)")
    try:
        if header.endswith(";base64"):
            return base64.b64decode(payload, validate=False)
        return urllib.parse.unquote_to_bytes(payload)
    except (binascii.Error, ValueError) as error:
        raise CookError(f"{path}: {what} has a malformed data URI ({error})") from None


def gltf_external_files(path: Path) -> list[tuple[Path, Path]]:
    """(resolved, as given) path of every external buffer a glTF reads (a URI that is not a
    data: URI), in buffer order, each checked to be a regular file. External images are
    inputs too, through the materials that use them (materials.py)."""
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
        _check_uri(path, uri, f"buffer {index}")
        if uri.startswith("data:"):
            continue
        files.append(_external(path, uri, "buffer"))
    return files


# ---- records handed to the cooker ---------------------------------------------------

@dataclass(frozen=True)
class GltfMaterial:
    """One glTF material as the cooker uses it."""

    material: Material                 # albedo, textures, strength, uv scale/offset for the bundle
    texcoord: int                      # the TEXCOORD_n its textures use (the bundle's uv0)
    uv_matrix: tuple | None            # 2x3 affine baked into uv0 (a rotated KHR_texture_transform)
    ignored: tuple[str, ...] = ()      # inputs the bundle has no place for: occlusionTexture, emissive
    wrap: tuple[str, ...] = ()         # samplers that do not repeat: "sampler 0 (wrapS CLAMP_TO_EDGE)"


@dataclass(frozen=True)
class GltfCamera:
    eye: tuple[float, float, float]
    forward: tuple[float, float, float]
    fov: float  # vertical, degrees
    node: int


@dataclass
class GltfScene:
    instances: list          # [(node, mesh, 4x4 world)] in depth-first order
    triangles: int           # after instancing
    materials: list          # material indices (None: no material) in order of first use
    camera: GltfCamera | None


class GltfReader:
    """A glTF 2.0 file: its JSON, its buffers (read on demand), its default scene."""

    def __init__(self, path: Path):
        self.path = path
        self.document, self.binary = _read_container(path)
        version = _declared_version(self.document)
        if not version.startswith("2."):
            raise CookError(f"{path}: unsupported glTF version {version or '(none)'} (need 2.x)")
        self.used = self._names("extensionsUsed")
        self.required = self._names("extensionsRequired")
        missing = [name for name in self.required if name not in IMPLEMENTED_EXTENSIONS]
        if missing:
            hint = ""
            if MESHOPT in missing:
                hint = (f"; {MESHOPT} has no maintained Python decoder: export the file without meshopt "
                        "compression, or with an uncompressed fallback (gltfpack -cf)")
            raise CookError(f"{path}: requires glTF extension{'s' if len(missing) > 1 else ''} {', '.join(missing)}, "
                            f"which the cooker does not implement (it implements {', '.join(IMPLEMENTED_EXTENSIONS)})"
                            + hint)
        self.quantized = QUANTIZATION in self.used or QUANTIZATION in self.required
        self.buffers: dict[int, bytes] = {}
        self._scene: GltfScene | None = None
        self._primitives: dict = {}

    # ---- schema helpers ----

    def fail(self, message: str):
        raise CookError(f"{self.path}: {message}")

    def _names(self, key: str) -> list[str]:
        value = self.document.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            self.fail(f"{key} must be an array of extension names")
        return list(dict.fromkeys(value))

    @property
    def ignored_extensions(self) -> list[str]:
        """Extensions the file uses (not requires) that the cooker does not implement."""
        return sorted(set(self.used) - set(IMPLEMENTED_EXTENSIONS))

    def _array(self, key: str) -> list:
        value = self.document.get(key, [])
        if not isinstance(value, list):
            self.fail(f"{key} is not an array")
        return value

    def _item(self, key: str, index, what: str) -> dict:
        items = self._array(key)
        if not _is_index(index) or index >= len(items):
            self.fail(f"{what} {_show(index)} does not exist")
        item = items[index]
        if not isinstance(item, dict):
            self.fail(f"{what} {index} is not a JSON object")
        self._check_common(item, f"{what} {index}")
        return item

    def _check_common(self, item: dict, where: str) -> None:
        """`name` a string, `extensions` an object of objects (glTF's schema for every object)."""
        if "name" in item and not isinstance(item["name"], str):
            self.fail(f"{where}: name must be a string, not {_show(item['name'])}")
        extensions = item.get("extensions", {})
        if not isinstance(extensions, dict) or not all(isinstance(v, dict) for v in extensions.values()):
            self.fail(f"{where}: extensions must be an object of extension objects, not {_show(extensions)}")

    def _index(self, item: dict, key: str, where: str, default=None):
        value = item.get(key, default)
        if value is not None and not _is_index(value):
            self.fail(f"{where}: {key} must be a non-negative integer, not {_show(value)}")
        return value

    def _numbers(self, item: dict, key: str, length: int, default, where: str) -> tuple[float, ...]:
        value = item.get(key, default)
        if (not isinstance(value, list) or len(value) != length) or not all(_is_number(v) for v in value):
            self.fail(f"{where}: {key} must be {length} finite numbers, not {_show(value)}")
        return tuple(float(v) for v in value)

    def _number(self, item: dict, key: str, default: float, where: str) -> float:
        value = item.get(key, default)
        if not _is_number(value):
            self.fail(f"{where}: {key} must be a finite number, not {_show(value)}")
        return float(value)

    # ---- buffers and accessors ----

    def buffer(self, index: int) -> bytes:
        if index not in self.buffers:
            buffer = self._item("buffers", index, "buffer")
            length = buffer.get("byteLength")
            if not _is_index(length):
                self.fail(f"buffer {index} has no valid byteLength")
            uri = buffer.get("uri")
            if uri is None:
                fallback = buffer.get("extensions", {}).get(MESHOPT, {}).get("fallback") is True
                if fallback:
                    self.fail(f"buffer {index} is the {MESHOPT} fallback and holds no data; the file needs {MESHOPT}, "
                              "which the cooker does not implement")
                if index != 0 or self.binary is None:
                    self.fail(f"buffer {index} has no uri (only buffer 0 of a GLB may use its binary chunk)")
                data = self.binary
            else:
                _check_uri(self.path, uri, f"buffer {index}")
                if uri.startswith("data:"):
                    data = _data_uri(self.path, uri, f"buffer {index}")
                else:
                    file, _ = _external(self.path, uri, "buffer")
                    try:
                        data = read_regular(file, f"{self.path}: buffer file {uri}")
                    except OSError as error:
                        raise CookError(f"{self.path}: cannot read buffer file {uri} "
                                        f"({error.strerror or error})") from None
            if len(data) < length:
                self.fail(f"buffer {index} is shorter than its byteLength")
            self.buffers[index] = data
        return self.buffers[index]

    def _view(self, index, where: str) -> tuple[dict, bytes, int, int]:
        """(view, its buffer's bytes, start, length), bounds checked."""
        view = self._item("bufferViews", index, f"{where}bufferView")
        offset, length = view.get("byteOffset", 0), view.get("byteLength")
        if not _is_index(offset) or not _is_index(length) or not _is_index(view.get("buffer")):
            self.fail(f"{where}bufferView {index} has a negative or missing buffer, byteOffset or byteLength")
        stride = view.get("byteStride")
        if stride is not None and (not _is_index(stride) or not 4 <= stride <= 252):
            self.fail(f"{where}bufferView {index} has an invalid byteStride {_show(stride)}")
        data = self.buffer(view["buffer"])
        if offset + length > len(data):
            self.fail(f"{where}bufferView {index} runs past the end of buffer {view['buffer']}")
        return view, data, offset, length

    def view_bytes(self, index, where: str = "") -> bytes:
        _, data, offset, length = self._view(index, where)
        return bytes(data[offset:offset + length])

    def _accessor_object(self, index, where: str = "") -> dict:
        accessor = self._item("accessors", index, f"{where}accessor")
        count = accessor.get("count")
        if not _is_index(count):
            self.fail(f"{where}accessor {index} has a negative or missing count, offset or length")
        return accessor

    def _check_semantic(self, index, semantic, kind, component, normalized, where):
        family = "TEXCOORD" if semantic.startswith("TEXCOORD_") else semantic
        expected, allowed = _CORE[family]
        quantized = _QUANTIZED.get(family, set())
        if self.quantized:
            allowed = allowed | quantized
        if kind != expected or (component, normalized) not in allowed:
            hint = (f" without {QUANTIZATION}" if not self.quantized and kind == expected
                    and (component, normalized) in quantized else "")
            self.fail(f"{where}accessor {index} ({semantic}) has type {kind} with component type {component} "
                      f"({_TYPE_NAMES.get(component, 'unknown')}){' normalized' if normalized else ''}, which glTF "
                      f"does not allow for {semantic}{hint}")

    def _read(self, view_index, byte_offset, dtype, count, components, where, name) -> np.ndarray:
        """(count, components) elements from a buffer view, strided as the view says."""
        view, data, start, length = self._view(view_index, where)
        if not _is_index(byte_offset):
            self.fail(f"{name} has a negative or missing count, offset or length")
        element = dtype.itemsize * components
        stride = view.get("byteStride") or element
        if stride < element:
            self.fail(f"{name} has a byteStride smaller than its element")
        end = byte_offset + stride * (count - 1) + element if count else byte_offset
        if end > length:
            self.fail(f"{name} reads past its buffer view")
        if count == 0:
            return np.zeros((0, components), dtype)
        return np.ndarray((count, components), dtype=dtype, buffer=data, offset=start + byte_offset,
                          strides=(stride, dtype.itemsize)).copy()

    def accessor_metadata(self, index, semantic: str | None = None, where: str = ""):
        """(accessor, dtype, components), the types checked against the semantic."""
        accessor = self._accessor_object(index, where)
        component, kind, normalized = accessor.get("componentType"), accessor.get("type"), accessor.get(
            "normalized", False)
        if component not in _DTYPES or not isinstance(kind, str) or kind not in _COMPONENTS:
            self.fail(f"{where}accessor {index} has an unsupported type ({_show(kind)} of component type "
                      f"{_show(component)})")
        if not isinstance(normalized, bool) or (normalized and component in (5125, 5126)):
            self.fail(f"{where}accessor {index}: normalized must be false for {_TYPE_NAMES[component]} "
                      f"(and true or false otherwise), not {_show(normalized)}")
        if semantic is not None:
            self._check_semantic(index, semantic, kind, component, normalized, where)
        return accessor, np.dtype(_DTYPES[component]).newbyteorder("<"), _COMPONENTS[kind]

    def accessor(self, index, semantic: str | None = None, where: str = "") -> np.ndarray:
        """The accessor's elements, (count, components): float64, dequantised when normalized;
        int64 for indices (and, without a semantic, for other integers)."""
        accessor, dtype, components = self.accessor_metadata(index, semantic, where)
        name = f"{where}accessor {index}"
        count = accessor["count"]
        if accessor.get("bufferView") is not None:
            values = self._read(accessor["bufferView"], accessor.get("byteOffset", 0), dtype, count, components,
                                where, name)
        else:
            if "byteOffset" in accessor and accessor["byteOffset"] != 0:
                self.fail(f"{name} has a byteOffset but no bufferView")
            values = np.zeros((count, components), dtype)  # spec: zeros, then the sparse values
        sparse = accessor.get("sparse")
        if sparse is not None:
            self._substitute(sparse, values, dtype, components, count, where, name)
        return self._convert(values, accessor["componentType"], accessor.get("normalized", False), semantic)

    def _substitute(self, sparse, values, dtype, components, count, where, name):
        if not isinstance(sparse, dict) or not isinstance(sparse.get("indices"), dict) or not isinstance(
                sparse.get("values"), dict):
            self.fail(f"{name}: sparse must be an object with indices and values")
        number = sparse.get("count")
        if not _is_index(number) or number < 1 or number > count:
            self.fail(f"{name}: sparse count must be 1..{count}, not {_show(number)}")
        indices, replacement = sparse["indices"], sparse["values"]
        kind = indices.get("componentType")
        if kind not in (5121, 5123, 5125):
            self.fail(f"{name}: sparse indices have component type {_show(kind)} (need UNSIGNED_BYTE, "
                      "UNSIGNED_SHORT or UNSIGNED_INT)")
        for part, label in ((indices, "indices"), (replacement, "values")):
            if not _is_index(part.get("bufferView")):
                self.fail(f"{name}: sparse {label} need a bufferView")
        index_type = np.dtype(_DTYPES[kind]).newbyteorder("<")
        positions = self._packed(indices, index_type, number, 1, where, f"{name} sparse indices")[:, 0]
        positions = positions.astype(np.int64)
        if positions.max() >= count or (len(positions) > 1 and (np.diff(positions) <= 0).any()):
            self.fail(f"{name}: sparse indices must be strictly increasing and below the count {count}")
        values[positions] = self._packed(replacement, dtype, number, components, where, f"{name} sparse values")

    def _packed(self, part, dtype, count, components, where, name) -> np.ndarray:
        view, data, start, length = self._view(part["bufferView"], where)
        offset = part.get("byteOffset", 0)
        if not _is_index(offset) or offset + count * components * dtype.itemsize > length:
            self.fail(f"{name} read past their buffer view")
        return np.frombuffer(data, dtype, count * components, start + offset).reshape(count, components).copy()

    @staticmethod
    def _convert(values, component, normalized, semantic):
        if component == 5126:
            return values.astype(np.float64)
        if normalized:  # glTF 2.0 §3.11, "Animations" / KHR_mesh_quantization: c / max, at least -1
            scale = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}[component]
            return np.maximum(values.astype(np.float64) / scale, -1.0)
        if semantic is None or semantic == "indices":
            return values.astype(np.int64)
        return values.astype(np.float64)  # KHR_mesh_quantization: integer positions and UVs as they are

    # ---- the scene ----

    def _local(self, node: dict, index: int) -> np.ndarray:
        where = f"node {index}"
        if "matrix" in node:
            return np.array(self._numbers(node, "matrix", 16, None, where)).reshape(4, 4).T  # column-major
        t = self._numbers(node, "translation", 3, [0, 0, 0], where)
        x, y, z, w = self._numbers(node, "rotation", 4, [0, 0, 0, 1], where)
        s = self._numbers(node, "scale", 3, [1, 1, 1], where)
        rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                             [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                             [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        m = np.eye(4)
        m[:3, :3] = rotation * np.array(s)
        m[:3, 3] = t
        return m

    def _index_list(self, item: dict, key: str, where: str) -> list[int]:
        value = item.get(key, [])
        if not isinstance(value, list) or not all(_is_index(v) for v in value):
            self.fail(f"{where}: {key} must be an array of node indices, not {_show(value)}")
        return value

    def _primitives_of(self, mesh_index: int) -> list[dict]:
        mesh = self._item("meshes", mesh_index, "mesh")
        primitives = mesh.get("primitives")
        if not isinstance(primitives, list) or not primitives or not all(isinstance(p, dict) for p in primitives):
            self.fail(f"mesh {mesh_index}: primitives must be a non-empty array of objects")
        return primitives

    def _triangles(self, mesh_index: int, number: int, primitive: dict) -> int:
        where = f"mesh {mesh_index} primitive {number}: "
        self._check_common(primitive, f"mesh {mesh_index} primitive {number}")
        attributes = primitive.get("attributes")
        if not isinstance(attributes, dict) or not all(_is_index(v) for v in attributes.values()):
            self.fail(f"{where}attributes must be an object of accessor indices")
        if "POSITION" not in attributes:
            self.fail(f"mesh {mesh_index} has a primitive without POSITION")
        mode = primitive.get("mode", 4)
        if not _is_index(mode) or mode > 6:
            self.fail(f"{where}mode must be 0..6, not {_show(mode)}")
        source = primitive.get("indices", attributes["POSITION"])
        if not _is_index(source):
            self.fail(f"{where}indices must be an accessor index, not {_show(source)}")
        count = self._accessor_object(source, where)["count"]
        return count // 3 if mode == 4 else max(count - 2, 0) if mode in (5, 6) else 0

    def scene(self) -> GltfScene:
        """The default scene's mesh instances, triangle count, materials and first camera."""
        if self._scene is not None:
            return self._scene
        nodes, scenes = self._array("nodes"), self._array("scenes")
        chosen = self.document.get("scene")
        if chosen is not None and not _is_index(chosen):
            self.fail(f"scene must be a scene index, not {_show(chosen)}")
        if scenes:
            scene_index = 0 if chosen is None else chosen
            roots = self._index_list(self._item("scenes", scene_index, "scene"), "nodes", f"scene {scene_index}")
        elif chosen is not None:
            self.fail(f"scene {chosen} does not exist")
        else:  # no scenes: every node that is nobody's child
            children = set()
            for index in range(len(nodes)):
                children.update(self._index_list(self._item("nodes", index, "node"), "children", f"node {index}"))
            roots = [index for index in range(len(nodes)) if index not in children]
        parent: dict[int, int | None] = {}
        instances, camera, triangles, used = [], None, 0, {}
        stack = [(root, None, np.eye(4), 0) for root in reversed(roots)]
        while stack:
            index, above, world, depth = stack.pop()
            node = self._item("nodes", index, "node")
            if index in parent:
                chain, step = [], above
                while step is not None and step != index:
                    chain.append(step)
                    step = parent[step]
                if step == index:
                    cycle = " -> ".join(str(n) for n in [index, *reversed(chain), index])
                    self.fail(f"node {index} is its own ancestor (a cycle in the node hierarchy: {cycle})")
                first = "a root of the scene" if parent[index] is None else f"a child of node {parent[index]}"
                again = "again a root" if above is None else f"a child of node {above}"
                self.fail(f"node {index} is reached twice ({first} and {again}); glTF nodes form a tree, and "
                          "expanding shared subtrees could multiply the scene exponentially")
            parent[index] = above
            if len(parent) > MAX_NODES:
                self.fail(f"the scene has more than {MAX_NODES:,} nodes")
            if depth >= MAX_NODE_DEPTH:
                self.fail(f"node hierarchy deeper than {MAX_NODE_DEPTH} (at node {index})")
            world = world @ self._local(node, index)
            mesh = self._index(node, "mesh", f"node {index}")
            if mesh is not None:
                if mesh >= len(self._array("meshes")):
                    self.fail(f"node {index} refers to mesh {mesh}, which does not exist")
                instances.append((index, mesh, world))
                for number, primitive in enumerate(self._primitives_of(mesh)):
                    triangles += self._triangles(mesh, number, primitive)
                    material = self._index(primitive, "material", f"mesh {mesh} primitive {number}")
                    if material is not None and material >= len(self._array("materials")):
                        self.fail(f"mesh {mesh} primitive {number} refers to material {material}, which does not "
                                  "exist")
                    used.setdefault(material, None)
                if triangles > MAX_TRIANGLES:
                    self.fail(f"the scene has more than {MAX_TRIANGLES:,} triangles after instancing "
                              f"({len(instances):,} mesh instances so far); the cooker accepts at most "
                              f"{MAX_TRIANGLES:,}")
            lens = self._index(node, "camera", f"node {index}")
            if lens is not None and camera is None:
                camera = self._camera(lens, index, world)
            for child in reversed(self._index_list(node, "children", f"node {index}")):
                stack.append((child, index, world, depth + 1))
        self._scene = GltfScene(instances, triangles, list(used), camera)
        return self._scene

    def _camera(self, index: int, node: int, world: np.ndarray) -> GltfCamera | None:
        camera = self._item("cameras", index, "camera")
        kind = camera.get("type")
        if kind not in ("perspective", "orthographic"):
            self.fail(f"camera {index}: type must be perspective or orthographic, not {_show(kind)}")
        if kind != "perspective":
            return None  # the bundle's camera hint is a perspective one
        lens = camera.get("perspective")
        if not isinstance(lens, dict):
            self.fail(f"camera {index}: a perspective camera needs a perspective object")
        yfov = self._number(lens, "yfov", None, f"camera {index}")
        if not 0 < yfov < math.pi:
            self.fail(f"camera {index}: yfov must be in (0, pi) radians, not {yfov}")
        forward = world[:3, :3] @ np.array([0.0, 0.0, -1.0])  # glTF cameras look down their local -Z
        length = float(np.linalg.norm(forward))
        if not length > 1e-12:
            return None
        return GltfCamera(eye=tuple(float(v) for v in world[:3, 3]),
                          forward=tuple(float(v) for v in forward / length), fov=math.degrees(yfov), node=node)

    def node_transforms(self) -> list[tuple[int, np.ndarray]]:
        """(mesh index, 4x4 world matrix) for every mesh node of the default scene."""
        return [(mesh, world) for _, mesh, world in self.scene().instances]

    # ---- meshes ----

    def _draco(self, extension: dict, where: str):
        """(faces (T, 3), {Draco attribute id: (V, K) values}) of a Draco-compressed primitive."""
        view, ids = extension.get("bufferView"), extension.get("attributes")
        if not _is_index(view) or not isinstance(ids, dict) or not all(_is_index(v) for v in ids.values()):
            self.fail(f"{where}{DRACO} needs a bufferView and an object of attribute ids")
        data = self.view_bytes(view, where)
        try:
            import DracoPy
        except ImportError:
            self.fail(f"{where}{DRACO} needs the DracoPy package (pip install DracoPy)")
        try:
            decoded = DracoPy.decode(data)
        except Exception as error:  # DracoPy raises its own and RuntimeErrors on corrupt data
            self.fail(f"{where}cannot decode its {DRACO} data ({type(error).__name__}: {error})")
        faces = getattr(decoded, "faces", None)
        if faces is None or len(faces) == 0:
            self.fail(f"{where}its {DRACO} data is a point cloud (no faces)")
        values = {}
        for semantic, unique in ids.items():
            attribute = decoded.get_attribute_by_unique_id(unique)
            if attribute is None:
                self.fail(f"{where}{DRACO} names attribute id {unique} for {semantic}, which the Draco data does "
                          "not have")
            data = np.asarray(attribute["data"])
            values[semantic] = data.reshape(len(data), -1)
        return np.asarray(faces, np.int64).reshape(-1, 3), values

    def primitive(self, mesh_index: int, number: int, uv_set: int = 0) -> MeshData:
        """One primitive, decoded (once per UV set: instances share it), in its mesh's space."""
        key = (mesh_index, number, uv_set)
        if key in self._primitives:
            return self._primitives[key]
        primitive = self._primitives_of(mesh_index)[number]
        self._triangles(mesh_index, number, primitive)  # validates attributes and mode
        where = f"mesh {mesh_index} primitive {number}: "
        mode = primitive.get("mode", 4)
        if mode in (0, 1, 2, 3):
            self.fail(f"mesh {mesh_index} has a primitive of mode {mode} (points or lines); only triangles can be "
                      "baked")
        attributes = primitive["attributes"]
        extension = primitive.get("extensions", {}).get(DRACO)
        faces, draco = (self._draco(extension, where) if extension is not None and DRACO in self.used + self.required
                        else (None, {}))
        position_accessor = attributes["POSITION"]

        def get(semantic):
            if semantic not in attributes:
                return None
            index = attributes[semantic]
            accessor, dtype, components = self.accessor_metadata(index, semantic, where)
            if semantic in draco:
                values = draco[semantic]
                if values.shape[1] != components:
                    self.fail(f"{where}accessor {index} ({semantic}) is {accessor['type']}, but its Draco attribute "
                              f"has {values.shape[1]} components")
                if accessor["count"] != len(values):
                    self.fail(f"{where}accessor {index} ({semantic}) has count {accessor['count']}, but its Draco "
                              f"attribute decodes {len(values)} values")
                if values.dtype.kind in "iu":
                    values = self._convert(values, accessor["componentType"], accessor.get("normalized", False),
                                           semantic)
                return values.astype(np.float64)
            return self.accessor(index, semantic, where)

        positions = get("POSITION")
        for semantic, index in attributes.items():  # every attribute, read or not, has one value per vertex
            count = self._accessor_object(index, where)["count"]
            if count != len(positions):
                self.fail(f"{where}accessor {index} ({semantic}) has {count} values for the {len(positions)} vertices "
                          f"of POSITION (accessor {position_accessor})")
        if faces is not None:
            indices = faces.reshape(-1)
        elif primitive.get("indices") is not None:
            indices = self.accessor(primitive["indices"], "indices", where).reshape(-1)
        else:
            indices = np.arange(len(positions))
        if mode == 4:
            if len(indices) % 3:
                self.fail(f"mesh {mesh_index} index count is not a multiple of 3")
            triangles = indices.reshape(-1, 3)
        else:
            if len(indices) < 3:
                self.fail(f"{where}a triangle {'strip' if mode == 5 else 'fan'} needs at least 3 indices")
            k = np.arange(len(indices) - 2)
            if mode == 5:  # strip: every other triangle reversed to keep the winding
                odd = k % 2 == 1
                triangles = np.stack([np.where(odd, indices[k + 1], indices[k]),
                                      np.where(odd, indices[k], indices[k + 1]), indices[k + 2]], axis=1)
            else:  # fan
                triangles = np.stack([np.full(len(k), indices[0]), indices[k + 1], indices[k + 2]], axis=1)
        material = primitive.get("material")
        data = MeshData(positions=positions, normals=get("NORMAL"), indices=np.asarray(triangles, np.int64),
                        uv0=get(f"TEXCOORD_{uv_set}"), uv1=get("TEXCOORD_1"), tangents=get("TANGENT"),
                        material=material)
        self._primitives[key] = data
        return data

    def meshes(self, uv_set=None) -> list[tuple[MeshData, np.ndarray]]:
        """(primitive, world matrix) for every primitive of every mesh instance of the default
        scene; `uv_set(material index or None)` picks the TEXCOORD_n of uv0 (default 0)."""
        result = []
        for _, mesh_index, world in self.scene().instances:
            for number, primitive in enumerate(self._primitives_of(mesh_index)):
                chosen = 0 if uv_set is None else uv_set(primitive.get("material"))
                result.append((self.primitive(mesh_index, number, chosen), world))
        if not result:
            self.fail("the scene has no meshes")
        return result

    # ---- materials ----

    def material_name(self, index: int) -> str | None:
        return self._item("materials", index, "material").get("name")

    def _texture_info(self, info, where: str):
        """(texture index, TEXCOORD set, (offset, rotation, scale)) of a textureInfo."""
        if not isinstance(info, dict):
            self.fail(f"{where} must be an object, not {_show(info)}")
        self._check_common(info, where)
        texture = info.get("index")
        if not _is_index(texture) or texture >= len(self._array("textures")):
            self.fail(f"{where}: index must be a texture index, not {_show(texture)}")
        texcoord = self._index(info, "texCoord", where, 0)
        transform = info.get("extensions", {}).get(TEXTURE_TRANSFORM)
        offset, rotation, scale = (0.0, 0.0), 0.0, (1.0, 1.0)
        if transform is not None:
            label = f"{where} {TEXTURE_TRANSFORM}"
            offset = self._numbers(transform, "offset", 2, [0, 0], label)
            rotation = self._number(transform, "rotation", 0.0, label)
            scale = self._numbers(transform, "scale", 2, [1, 1], label)
            texcoord = self._index(transform, "texCoord", label, texcoord)
        return texture, texcoord, (offset, rotation, scale)

    def _texture_source(self, texture_index: int, where: str, load: bool):
        """(TextureSource or None when not loading, wrap notes) of a texture."""
        texture = self._item("textures", texture_index, "texture")
        wrap = []
        sampler = self._index(texture, "sampler", f"texture {texture_index}")
        if sampler is not None:
            settings = self._item("samplers", sampler, "sampler")
            for key in ("wrapS", "wrapT"):
                mode = settings.get(key, 10497)
                if mode not in _WRAP or isinstance(mode, bool):
                    self.fail(f"sampler {sampler}: {key} must be 10497, 33071 or 33648, not {_show(mode)}")
                if mode != 10497:
                    wrap.append(f"sampler {sampler} ({key} {_WRAP[mode]})")
        image_index = self._index(texture, "source", f"texture {texture_index}")
        if image_index is None:
            self.fail(f"texture {texture_index} (used by {where}) has no source image the cooker can read")
        image = self._item("images", image_index, "image")
        uri, view = image.get("uri"), image.get("bufferView")
        if (uri is None) == (view is None):
            self.fail(f"image {image_index} needs exactly one of uri and bufferView")
        if not load:
            return None, wrap
        if view is not None:
            data = self.view_bytes(view, f"image {image_index}: ")
            return TextureSource(data=data, label=f"{self.path}: image {image_index} (bufferView {view})"), wrap
        _check_uri(self.path, uri, f"image {image_index}")
        if uri.startswith("data:"):
            data = _data_uri(self.path, uri, f"image {image_index}")
            return TextureSource(data=data, label=f"{self.path}: image {image_index} (data URI)"), wrap
        file, given = _external(self.path, uri, f"image {image_index}")
        return TextureSource(path=file, link=given), wrap

    def material(self, index: int, load: bool = True) -> GltfMaterial:
        """The material as the bundle stores it; `load` False only checks it (no image read)."""
        where = f"material {index}"
        material = self._item("materials", index, "material")
        name = material.get("name")
        label = f"{where}{f' ({name})' if name else ''}"
        pbr = material.get("pbrMetallicRoughness", {})
        if not isinstance(pbr, dict):
            self.fail(f"{label}: pbrMetallicRoughness must be an object")
        self._check_common(pbr, f"{label} pbrMetallicRoughness")
        factor = self._numbers(pbr, "baseColorFactor", 4, [1, 1, 1, 1], f"{label} pbrMetallicRoughness")
        slots = {}
        for slot, info, key in (("base colour", pbr.get("baseColorTexture"), "baseColorTexture"),
                                ("normal", material.get("normalTexture"), "normalTexture")):
            if info is not None:
                slots[slot] = (info, *self._texture_info(info, f"{label} {key}"))
        strength = 1.0
        if "normal" in slots:
            strength = self._number(slots["normal"][0], "scale", 1.0, f"{label} normalTexture")
        for key in ("occlusionTexture", "emissiveTexture", "metallicRoughnessTexture"):
            holder = pbr if key == "metallicRoughnessTexture" else material
            if holder.get(key) is not None:
                self._texture_info(holder[key], f"{label} {key}")  # checked, not used
        emissive = self._numbers(material, "emissiveFactor", 3, [0, 0, 0], label)
        ignored = (("occlusionTexture",) if material.get("occlusionTexture") is not None else ()) + (
            ("emissive",) if any(emissive) or material.get("emissiveTexture") is not None else ())
        texcoords = {slot: value[2] for slot, value in slots.items()}
        transforms = {slot: value[3] for slot, value in slots.items()}
        if len(set(texcoords.values())) > 1:
            self.fail(f"{label}: its base colour texture uses TEXCOORD_{texcoords['base colour']} and its normal "
                      f"texture TEXCOORD_{texcoords['normal']}; the bundle has one material UV set, so both must use "
                      "the same")
        if len(set(transforms.values())) > 1:
            self.fail(f"{label}: its base colour and normal textures have different {TEXTURE_TRANSFORM} transforms "
                      f"({transforms['base colour']} and {transforms['normal']}); the bundle has one UV transform per "
                      "material")
        texcoord = next(iter(texcoords.values()), 0)
        offset, rotation, scale = next(iter(transforms.values()), ((0.0, 0.0), 0.0, (1.0, 1.0)))
        uv_matrix = None
        if rotation != 0.0:  # baked into the UVs: uv' = T R S uv (KHR_texture_transform)
            c, s = math.cos(rotation), math.sin(rotation)
            uv_matrix = ((scale[0] * c, scale[1] * s, offset[0]), (-scale[0] * s, scale[1] * c, offset[1]))
            offset, scale = (0.0, 0.0), (1.0, 1.0)
        sources, wrap = {}, []
        for slot, value in slots.items():
            sources[slot], notes = self._texture_source(value[1], label, load)
            wrap += [note for note in notes if note not in wrap]
        return GltfMaterial(
            material=Material(name=f"{self.path.name} {label}", albedo=factor,
                              albedo_texture=sources.get("base colour"), normal_texture=sources.get("normal"),
                              normal_strength=strength, uv_scale=scale, uv_offset=offset),
            texcoord=texcoord, uv_matrix=uv_matrix, ignored=ignored, wrap=tuple(wrap))

    def check_materials(self) -> None:
        """Every material of the file is well formed (also those the manifest replaces)."""
        for index in range(len(self._array("materials"))):
            self.material(index, load=False)
