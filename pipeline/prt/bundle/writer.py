"""Bundle writer: validates a Bundle, lays out the chunks and writes the file atomically."""

from __future__ import annotations

import hashlib
import json
import os
import re
import zlib
from pathlib import Path

import numpy as np

from ..atomic import atomic_write_stream
from . import format as fmt
from .model import Bundle, BundleError, ClusteredPcaVisibility, PagedArray, PcaVisibility

_ABSOLUTE_PATH = re.compile(r"^(/|\\\\|[A-Za-z]:[\\/])")


def to_layers(values: np.ndarray) -> np.ndarray:
    """(H, W, C) or pages (P, H, W, C) -> (P * L(C) * H * W, 4): coefficient groups of four,
    page-major then layer-major, zero padded."""
    paged = values if values.ndim == 4 else values[None]
    pages, height, width, count = paged.shape
    layers = fmt.layer_count(count)
    padded = paged
    if count != layers * 4:  # (a multiple of four, as order 4, 6 and 8 give, needs no padded copy)
        padded = np.zeros((pages, height, width, layers * 4), dtype=values.dtype)
        padded[..., :count] = paged
    return np.ascontiguousarray(padded.reshape(pages, height, width, layers, 4).transpose(0, 3, 1, 2, 4).reshape(-1, 4))


def vertex_groups(values: np.ndarray) -> np.ndarray:
    """(C, N²) -> (C * L(N²), 4): each vertex's coefficients in groups of four, zero padded,
    vertex after vertex (chunk VTXV)."""
    count = values.shape[1]
    padded = np.zeros((len(values), 4 * fmt.layer_count(count)), values.dtype)
    padded[:, :count] = values
    return padded.reshape(-1, 4)


def _little_endian_bytes(array: np.ndarray) -> np.ndarray:
    """The array's bytes, little-endian, as a flat uint8 view (no copy on this machine):
    what a chunk stores, without the copies tobytes() would make of a large array."""
    return np.ascontiguousarray(array, array.dtype.newbyteorder("<")).reshape(-1).view(np.uint8)


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise BundleError(message)


def _check_array(name: str, array, dtype, shape: tuple) -> None:
    _require(isinstance(array, np.ndarray), f"{name} must be a numpy array")
    _require(array.dtype == np.dtype(dtype), f"{name} must be {np.dtype(dtype).name}, not {array.dtype.name}")
    _require(array.ndim == len(shape) and all(s is None or a == s for a, s in zip(array.shape, shape)),
             f"{name} has shape {array.shape}, expected {tuple('?' if s is None else s for s in shape)}")
    if array.dtype.kind == "f":
        _require(bool(np.isfinite(array).all()), f"{name} contains NaN or infinite values")


def _check_paths(value, where: str) -> None:
    """No absolute paths anywhere in the metadata: bundles must not depend on the cook machine."""
    if isinstance(value, dict):
        for key, item in value.items():
            _require(not _ABSOLUTE_PATH.match(str(key)), f"metadata {where}: absolute path {key!r}")
            _check_paths(item, f"{where}.{key}")
    elif isinstance(value, (list, tuple)):
        for item in value:
            _check_paths(item, where)
    elif isinstance(value, str):
        _require(not _ABSOLUTE_PATH.match(value), f"metadata {where}: absolute path {value!r}")


def _validate_lightmap(bundle: Bundle) -> None:
    order = bundle.visibility_order
    _require(isinstance(order, (int, np.integer)) and fmt.MIN_VISIBILITY_ORDER <= order <= fmt.MAX_VISIBILITY_ORDER,
             f"visibility order {order} outside {fmt.MIN_VISIBILITY_ORDER}..{fmt.MAX_VISIBILITY_ORDER}")
    paged = bundle.page is not None
    _require(isinstance(bundle.validity, np.ndarray) and bundle.validity.dtype == np.bool_
             and bundle.validity.ndim == (3 if paged else 2) and min(bundle.validity.shape) >= 1,
             "validity must be a non-empty (P, H, W) bool array for a paged lightmap, (H, W) otherwise")
    width, height = bundle.lightmap_size
    pages = bundle.pages
    lead = (pages,) if paged else ()
    if paged:
        _require(2 <= pages <= fmt.MAX_LIGHTMAP_PAGES, f"a paged lightmap has 2..{fmt.MAX_LIGHTMAP_PAGES} pages, "
                 f"not {pages} (one page: page = None)")
        _check_array("lightmap pages", bundle.page, np.uint16, (len(bundle.positions),))
        _require(int(bundle.page.max(initial=0)) < pages, "a vertex names a lightmap page that does not exist")
    _require(bundle.visibility is not None or bundle.pca is not None, "bundle has neither raw nor PCA visibility")
    if isinstance(bundle.visibility, PagedArray):  # its values are checked as it is streamed (_StreamedChunk)
        _require(paged and bundle.visibility.dtype in (np.float16, np.float32)
                 and bundle.visibility.shape == (pages, height, width, order * order),
                 f"raw visibility pages are {bundle.visibility.dtype.name} {bundle.visibility.shape}, expected "
                 f"float16 or float32 {(pages, height, width, order * order)}")
    elif bundle.visibility is not None:
        _require(isinstance(bundle.visibility, np.ndarray) and bundle.visibility.dtype in (np.float16, np.float32),
                 "raw visibility must be float16 or float32")
        _check_array("raw visibility", bundle.visibility, bundle.visibility.dtype,
                     (*lead, height, width, order * order))
    if bundle.pca is not None:
        _check_array("PCA mean", bundle.pca.mean, np.float32, (order * order,))
        _check_array("PCA basis", bundle.pca.basis, np.float32, (None, order * order))
        _require(bundle.pca.components >= 1, "PCA needs at least one component")
        _check_array("PCA weights", bundle.pca.weights, np.float16, (*lead, height, width, bundle.pca.components))
    if bundle.indirect is not None or bundle.indirect_pca is not None:
        _require(not paged, "indirect-light transfer needs an unpaged lightmap")
        _require(bundle.indirect is None or bundle.indirect_pca is None,
                 "indirect-light transfer is stored raw (INDT) or PCA-compressed (INDM, INDB, INDW), not both")
    if bundle.indirect is not None:
        _check_array("indirect-light transfer", bundle.indirect, np.float16, (height, width, 3, 9))
    if bundle.indirect_pca is not None:
        pca = bundle.indirect_pca
        _check_array("indirect-light PCA mean", pca.mean, np.float32, (fmt.INDIRECT_COEFFICIENTS,))
        _check_array("indirect-light PCA basis", pca.basis, np.float32, (None, fmt.INDIRECT_COEFFICIENTS))
        _require(1 <= pca.components <= fmt.INDIRECT_COEFFICIENTS,
                 f"indirect-light PCA has 1..{fmt.INDIRECT_COEFFICIENTS} components, not {pca.components}")
        _check_array("indirect-light PCA weights", pca.weights, np.float16, (height, width, pca.components))



def _validate_cpca(where: str, item, order: int, texels: tuple[int, int, int]) -> None:
    """A CPCA set (format 1.4): K means and bases of M rows, M weights and a cluster a texel."""
    cpca = item.pca
    _require(item.visibility is None and isinstance(cpca, ClusteredPcaVisibility),
             f"{where}: a CPCA set has clustered PCA and no raw")
    _check_array(f"{where} CPCA means", cpca.means, np.float32, (None, order * order))
    _require(1 <= cpca.cluster_count <= fmt.MAX_CPCA_CLUSTERS,
             f"{where}: {cpca.cluster_count} CPCA clusters outside 1..{fmt.MAX_CPCA_CLUSTERS}")
    _check_array(f"{where} CPCA bases", cpca.bases, np.float32, (cpca.cluster_count, None, order * order))
    _require(1 <= cpca.components <= fmt.MAX_SET_PCA_COMPONENTS,
             f"{where}: {cpca.components} CPCA components outside 1..{fmt.MAX_SET_PCA_COMPONENTS}")
    _check_array(f"{where} CPCA weights", cpca.weights, np.float16, texels + (cpca.components,))
    _check_array(f"{where} CPCA clusters", cpca.clusters, np.uint8, texels)
    _require(int(cpca.clusters.max(initial=0)) < cpca.cluster_count,
             f"{where}: a texel names a CPCA cluster that does not exist")


def _validate_vertex_set(where: str, item, bundle: Bundle, number: int) -> None:
    """A vertex set (format 1.5): (C, N²) coefficients for the vertices first_vertex..
    first_vertex + C - 1, which are the only vertices its submeshes' triangles use."""
    order = item.visibility_order
    _require(isinstance(order, (int, np.integer)) and fmt.MIN_VISIBILITY_ORDER <= order
             <= fmt.MAX_VERTEX_VISIBILITY_ORDER,
             f"{where}: visibility order {order} outside 2..{fmt.MAX_VERTEX_VISIBILITY_ORDER} for a vertex set")
    _require(item.validity is None and item.pca is None and isinstance(item.visibility, np.ndarray)
             and item.visibility.dtype in (np.float16, np.float32),
             f"{where}: a vertex set has float16 or float32 visibility a vertex and no texels or PCA")
    _check_array(f"{where} visibility", item.visibility, item.visibility.dtype, (None, order * order))
    first, count = int(item.first_vertex), item.vertex_count
    _require(count >= 1 and first >= 0 and first + count <= len(bundle.positions),
             f"{where}: vertices {first}..{first + count - 1} are not among the bundle's {len(bundle.positions)}")
    for submesh in bundle.submeshes[bundle.submeshes["representation_set"] == number]:
        start = int(submesh["first_triangle"])
        used = bundle.indices[start:start + int(submesh["triangle_count"])]
        _require(not used.size or (int(used.min()) >= first and int(used.max()) < first + count),
                 f"{where}: a submesh uses a vertex outside the set's vertices {first}..{first + count - 1}")


def _validate_sets(bundle: Bundle) -> None:
    """Format 1.2: every submesh names one of the sets; each set is a lightmap of its own."""
    sets = bundle.representation_sets
    _require(1 <= len(sets) <= fmt.MAX_REPRESENTATION_SETS,
             f"a bundle has 1..{fmt.MAX_REPRESENTATION_SETS} representation sets, not {len(sets)}")
    _require(bundle.visibility is None and bundle.pca is None and bundle.validity is None,
             "with representation sets, visibility, PCA and validity belong to the sets")
    _require(int(bundle.submeshes["representation_set"].max()) < len(sets),
             "a submesh names a representation set that does not exist")
    _check_array("lightmap pages", bundle.page, np.uint16, (len(bundle.positions),))
    _require(int(bundle.page.max(initial=0)) < bundle.pages, "a vertex names a lightmap page that does not exist")
    for kind, chunk in (("raw", "VISR"), ("vertex", "VTXV")):
        types = {s.visibility.dtype for s in sets
                 if s.kind == kind and isinstance(s.visibility, (np.ndarray, PagedArray))}
        _require(len(types) <= 1, f"every {kind} set stores the same precision (one {chunk} chunk)")
    for number, item in enumerate(sets):
        where = f"representation set {number}"
        _require(item.kind in ("raw", "pca", "cpca", "none", "vertex"),
                 f"{where}: kind {item.kind!r} is not raw, pca, cpca, none or vertex")
        if item.kind == "none":
            _require(item.validity is None and item.visibility is None and item.pca is None
                     and item.visibility_order == 0, f"{where}: a set of kind none has no order, components or texels")
            continue
        if item.kind == "vertex":
            _validate_vertex_set(where, item, bundle, number)
            continue
        order = item.visibility_order
        _require(isinstance(order, (int, np.integer)) and fmt.MIN_VISIBILITY_ORDER <= order
                 <= fmt.MAX_VISIBILITY_ORDER, f"{where}: visibility order {order} outside 2..8")
        _require(isinstance(item.validity, np.ndarray) and item.validity.dtype == np.bool_
                 and item.validity.ndim == 3 and min(item.validity.shape) >= 1,
                 f"{where}: validity must be a non-empty (P, H, W) bool array")
        pages, height, width = item.validity.shape
        _require(pages <= fmt.MAX_LIGHTMAP_PAGES and max(width, height) <= fmt.MAX_TEXTURE_SIZE,
                 f"{where}: lightmap {width}x{height} x {pages} pages is invalid")
        if item.kind == "raw":
            _require(item.pca is None and isinstance(item.visibility, (np.ndarray, PagedArray))
                     and item.visibility.dtype in (np.float16, np.float32),
                     f"{where}: a raw set has float16 or float32 visibility and no PCA")
            if isinstance(item.visibility, PagedArray):  # its values are checked as it is streamed
                _require(item.visibility.shape == (pages, height, width, order * order),
                         f"{where} visibility pages are {item.visibility.shape}, expected "
                         f"{(pages, height, width, order * order)}")
            else:
                _check_array(f"{where} visibility", item.visibility, item.visibility.dtype,
                             (pages, height, width, order * order))
        elif item.kind == "cpca":
            _validate_cpca(where, item, order, (pages, height, width))
        else:
            _require(item.visibility is None and isinstance(item.pca, PcaVisibility),
                     f"{where}: a PCA set has PCA and no raw")
            _check_array(f"{where} PCA mean", item.pca.mean, np.float32, (order * order,))
            _check_array(f"{where} PCA basis", item.pca.basis, np.float32, (None, order * order))
            _require(1 <= item.pca.components <= fmt.MAX_SET_PCA_COMPONENTS,
                     f"{where}: {item.pca.components} PCA components outside 1..{fmt.MAX_SET_PCA_COMPONENTS}")
            _check_array(f"{where} PCA weights", item.pca.weights, np.float16,
                         (pages, height, width, item.pca.components))
    orders = [s.visibility_order for s in sets if s.kind != "none"]
    _require(bundle.visibility_order == max(orders, default=0),
             f"visibility order {bundle.visibility_order} is not the sets' largest ({max(orders, default=0)})")

def validate(bundle: Bundle) -> None:
    vertices = len(bundle.positions)
    _require(vertices >= 1, "bundle has no vertices")
    _check_array("positions", bundle.positions, np.float32, (None, 3))
    _check_array("normals", bundle.normals, np.float32, (vertices, 3))
    _check_array("tangents", bundle.tangents, np.float32, (vertices, 4))
    _check_array("uv0", bundle.uv0, np.float32, (vertices, 2))
    _check_array("uv1", bundle.uv1, np.float32, (vertices, 2))
    _check_array("indices", bundle.indices, np.uint32, (None, 3))
    triangles = len(bundle.indices)
    _require(triangles >= 1, "bundle has no triangles")
    _require(int(bundle.indices.max()) < vertices, f"an index is >= the vertex count {vertices}")

    _require(isinstance(bundle.materials, np.ndarray) and bundle.materials.dtype == fmt.MATERIAL_RECORD
             and bundle.materials.ndim == 1 and len(bundle.materials) >= 1,
             "materials must be a non-empty array of format.MATERIAL_RECORD")
    _require(isinstance(bundle.submeshes, np.ndarray) and bundle.submeshes.dtype == fmt.SUBMESH_RECORD
             and bundle.submeshes.ndim == 1 and len(bundle.submeshes) >= 1,
             "submeshes must be a non-empty array of format.SUBMESH_RECORD")
    for number, submesh in enumerate(bundle.submeshes):
        end = int(submesh["first_triangle"]) + int(submesh["triangle_count"])
        _require(end <= triangles, f"submesh {number} ends at triangle {end} of {triangles}")
        _require(int(submesh["material"]) < len(bundle.materials),
                 f"submesh {number}: no material {submesh['material']}")

    for number, texture in enumerate(bundle.textures):
        _require(texture.format in (fmt.TEXTURE_FORMAT_ALBEDO_SRGB8, fmt.TEXTURE_FORMAT_NORMAL_RGBA8),
                 f"texture {number}: unknown format {texture.format}")
        _require(len(texture.levels) >= 1, f"texture {number} has no levels")
        width, height = texture.width, texture.height
        _require(1 <= width <= fmt.MAX_TEXTURE_SIZE and 1 <= height <= fmt.MAX_TEXTURE_SIZE,
                 f"texture {number}: size {width}x{height} outside 1..{fmt.MAX_TEXTURE_SIZE}")
        _require(len(texture.levels) <= fmt.mip_level_count(width, height), f"texture {number}: too many mip levels")
        for level, image in enumerate(texture.levels):
            _check_array(f"texture {number} level {level}", image, np.uint8,
                         (max(1, height >> level), max(1, width >> level), 4))
    for number, material in enumerate(bundle.materials):
        _require(bool(np.isfinite(material["albedo"]).all() and np.isfinite(material["uv_scale"]).all()
                      and np.isfinite(material["uv_offset"]).all() and np.isfinite(material["normal_strength"])),
                 f"material {number} has non-finite values")
        for slot, wanted in (("albedo_texture", fmt.TEXTURE_FORMAT_ALBEDO_SRGB8),
                             ("normal_texture", fmt.TEXTURE_FORMAT_NORMAL_RGBA8)):
            index = int(material[slot])
            _require(index == -1 or 0 <= index < len(bundle.textures),
                     f"material {number}: {slot} {index} does not exist")
            if index >= 0:
                _require(bundle.textures[index].format == wanted,
                         f"material {number}: {slot} {index} has format {bundle.textures[index].format}, "
                         f"needs {wanted}")

    if bundle.representation_sets is not None:
        _require(bundle.indirect is None and bundle.indirect_pca is None,
                 "indirect-light transfer is not stored with representation sets")
        _validate_sets(bundle)
    else:
        _require(not bundle.submeshes["representation_set"].any(),
                 "a submesh names a representation set, but the bundle has none")
        _validate_lightmap(bundle)

    _require(isinstance(bundle.metadata, dict), "metadata must be a dict")
    _check_paths(bundle.metadata, "root")


def format_minor(bundle: Bundle) -> int:
    """The lowest minor that holds the bundle: 1.5 for a vertex representation set, 1.4 for a
    CPCA one, 1.3 for
    indirect-light transfer, 1.2 for representation sets, 1.1 for a paged lightmap, else 1.0,
    so every older 1.x reader reads what it can draw (an older reader skips INDT and draws
    without the bounced light; one before 1.4 refuses the CPCA kind by name)."""
    kinds = {s.kind for s in bundle.representation_sets or []}
    if "vertex" in kinds:
        return 5
    if "cpca" in kinds:
        return 4
    if bundle.indirect is not None or bundle.indirect_pca is not None:
        return 3
    if bundle.representation_sets is not None:
        return 2
    return 1 if bundle.page is not None else 0


def format_flags(bundle: Bundle) -> int:
    if bundle.representation_sets is not None:
        return fmt.FLAG_REPRESENTATION_SETS
    return fmt.FLAG_PAGED_LIGHTMAP if bundle.page is not None else 0


def encode_metadata(metadata: dict, minor: int = 0) -> bytes:
    document = dict(metadata)
    document["format"] = "prtb"
    document["format_version"] = f"{fmt.VERSION_MAJOR}.{minor}"
    try:
        return json.dumps(document, sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                          allow_nan=False).encode("utf-8")
    except (TypeError, ValueError) as error:
        raise BundleError(f"metadata is not JSON-serialisable: {error}") from None


def build_chunks(bundle: Bundle) -> list[tuple[bytes, int, int, int, bytes]]:
    """[(fourcc, element type, columns, rows, data)] in file order."""
    width, height = bundle.lightmap_size
    order = bundle.visibility_order
    lightmap = np.zeros(1, dtype=fmt.LIGHTMAP_RECORD)
    lightmap["width"], lightmap["height"], lightmap["visibility_order"] = width, height, order
    lightmap["pages"] = bundle.pages if bundle.page is not None and bundle.representation_sets is None else 0
    metadata = encode_metadata(bundle.metadata, format_minor(bundle))
    chunks = [
        (b"META", fmt.TEXT, 1, len(metadata), metadata),
        (b"LMAP", fmt.RECORD, fmt.LIGHTMAP_RECORD.itemsize, 1, lightmap.tobytes()),
    ]
    for fourcc, array in ((b"VPOS", bundle.positions), (b"VNRM", bundle.normals), (b"VTAN", bundle.tangents),
                          (b"VUV0", bundle.uv0), (b"VUV1", bundle.uv1)):
        chunks.append((fourcc, fmt.F32, array.shape[1], array.shape[0], np.ascontiguousarray(array, "<f4").tobytes()))
    chunks.append((b"INDX", fmt.U32, 3, len(bundle.indices), np.ascontiguousarray(bundle.indices, "<u4").tobytes()))
    chunks.append((b"SUBM", fmt.RECORD, fmt.SUBMESH_RECORD.itemsize, len(bundle.submeshes), bundle.submeshes.tobytes()))
    chunks.append((b"MATL", fmt.RECORD, fmt.MATERIAL_RECORD.itemsize, len(bundle.materials),
                   bundle.materials.tobytes()))
    if bundle.textures:
        records = np.zeros(len(bundle.textures), dtype=fmt.TEXTURE_RECORD)
        data = bytearray()
        for record, texture in zip(records, bundle.textures):
            start = fmt.align(len(data))
            data.extend(bytes(start - len(data)))
            layout = fmt.mip_level_layout(texture.width, texture.height, len(texture.levels))
            for (offset, _size, _w, _h), level in zip(layout, texture.levels):
                data.extend(bytes(start + offset - len(data)))
                data.extend(np.ascontiguousarray(level).tobytes())
            record["width"], record["height"], record["levels"] = texture.width, texture.height, len(texture.levels)
            record["format"], record["data_offset"], record["data_size"] = texture.format, start, len(data) - start
        chunks.append((b"TXTR", fmt.RECORD, fmt.TEXTURE_RECORD.itemsize, len(records), records.tobytes()))
        chunks.append((b"TXDT", fmt.U8, 1, len(data), bytes(data)))
    if bundle.page is not None:
        chunks.append((b"VPAG", fmt.U16, 1, len(bundle.page), np.ascontiguousarray(bundle.page, "<u2").tobytes()))
    if bundle.representation_sets is not None:
        return chunks + _set_chunks(bundle.representation_sets)
    chunks.append((b"VMSK", fmt.U8, 1, bundle.pages * width * height,
                   _little_endian_bytes(bundle.validity.astype(np.uint8))))
    if bundle.visibility is not None:
        chunks.append(_raw_chunk([bundle.visibility]))
    if bundle.pca is not None:
        chunks.append((b"PCAM", fmt.F32, order * order, 1, np.ascontiguousarray(bundle.pca.mean, "<f4").tobytes()))
        chunks.append((b"PCAB", fmt.F32, order * order, bundle.pca.components,
                       np.ascontiguousarray(bundle.pca.basis, "<f4").tobytes()))
        chunks.append(_weights_chunk([bundle.pca.weights]))
    if bundle.indirect is not None:
        layers = to_layers(np.asarray(bundle.indirect, np.float16).reshape(height, width, fmt.INDIRECT_COEFFICIENTS))
        chunks.append((b"INDT", fmt.F16, 4, len(layers), _little_endian_bytes(layers)))
    if bundle.indirect_pca is not None:
        pca = bundle.indirect_pca
        chunks.append((b"INDM", fmt.F32, fmt.INDIRECT_COEFFICIENTS, 1, np.ascontiguousarray(pca.mean, "<f4").tobytes()))
        chunks.append((b"INDB", fmt.F32, fmt.INDIRECT_COEFFICIENTS, pca.components,
                       np.ascontiguousarray(pca.basis, "<f4").tobytes()))
        layers = to_layers(np.asarray(pca.weights, np.float16))
        chunks.append((b"INDW", fmt.F16, 4, len(layers), _little_endian_bytes(layers)))
    return chunks


class _StreamedChunk:
    """A chunk's data made as it is read, from parts that are arrays or PagedArrays (a paged
    lightmap's visibility), in order, a page at a time and within a page a layer of four
    coefficients at a time: its length is known up front, and its CRC is taken by a pass of
    its own (crc) or on the way as EncodedBundle.write puts the pieces in a file; either pass
    refuses NaN and infinite values. A PagedArray converted with astype is read as its
    unconverted pages, each layer converted as it is written, so one page as baked and one
    layer as stored are what a page costs in memory (not the page again converted, and again
    in layers)."""

    def __init__(self, name: str, parts: list, dtype):
        self.name, self.parts, self.dtype = name, parts, np.dtype(dtype)
        self.rows = sum(fmt.layer_count(part.shape[-1]) * int(np.prod(part.shape[:-1])) for part in parts)
        self.nbytes = self.rows * 4 * self.dtype.itemsize

    def __len__(self) -> int:
        return self.nbytes

    def _pages(self):
        """(where, one page's values (H, W, C)), in the chunk's order (to_layers': page-major)."""
        for part in self.parts:
            if isinstance(part, PagedArray):
                source = part if part.converted_from is None else part.converted_from
                for number in range(part.pages):
                    yield f"page {number}", source.page(number)
            elif part.ndim == 4:
                for number, values in enumerate(part):
                    yield f"page {number}", values
            else:
                yield "", part

    def pieces(self, checked: bool = False):
        """The data, a layer of a page at a time (H x W x 4 values in the chunk's precision, the
        last layer zero padded); `checked`: refusing NaN and infinite values (after conversion:
        a float32 value beyond float16's range is infinite in the chunk)."""
        for where, values in self._pages():
            for layer in range(fmt.layer_count(values.shape[-1])):
                group = values[..., 4 * layer:4 * layer + 4]
                piece = np.zeros((*values.shape[:-1], 4), self.dtype)
                with np.errstate(over="ignore"):  # beyond the chunk's range: infinite, refused below
                    piece[..., :group.shape[-1]] = group
                if checked:
                    _require(bool(np.isfinite(piece).all()), f"{self.name} {where} contains NaN or infinite values")
                yield _little_endian_bytes(piece)

    def crc(self) -> int:
        crc = 0
        for piece in self.pieces(checked=True):
            crc = zlib.crc32(piece, crc)
        return crc


def _raw_chunk(visibilities: list) -> tuple:
    element = fmt.F16 if visibilities[0].dtype == np.float16 else fmt.F32
    if any(isinstance(values, PagedArray) for values in visibilities):
        streamed = _StreamedChunk("raw visibility", visibilities, visibilities[0].dtype)
        return b"VISR", element, 4, streamed.rows, streamed
    layers = np.concatenate([to_layers(values) for values in visibilities])
    return b"VISR", element, 4, len(layers), _little_endian_bytes(layers)


def _weights_chunk(weights: list[np.ndarray]) -> tuple:
    if any(values.ndim == 4 and len(values) > 1 for values in weights):
        # a paged lightmap's weights, streamed a page's layers at a time like its raw visibility
        # (the layers are page-major, so a page's layers are a run of the chunk)
        parts = [PagedArray(len(values), values.shape[1:], values.dtype, values.__getitem__) if values.ndim == 4
                 else values for values in weights]
        streamed = _StreamedChunk("PCA weights", parts, np.float16)
        return b"PCAW", fmt.F16, 4, streamed.rows, streamed
    layers = to_layers(weights[0]) if len(weights) == 1 else np.concatenate([to_layers(values) for values in weights])
    return b"PCAW", fmt.F16, 4, len(layers), _little_endian_bytes(layers.astype(np.float16, copy=False))


def _set_chunks(sets: list) -> list[tuple]:
    """REPS and, in set order, each set's mask, raw layers and PCA (docs/bundle-format.md)."""
    records = np.zeros(len(sets), dtype=fmt.REPRESENTATION_SET_RECORD)
    for record, item in zip(records, sets):
        record["kind"] = {name: code for code, name in fmt.KIND_NAMES.items()}[item.kind]
        record["visibility_order"], record["components"] = item.visibility_order, item.components
        # a vertex set's record names its vertex range where the others have their lightmap size
        record["width"], record["height"] = ((item.first_vertex, item.vertex_count) if item.kind == "vertex"
                                             else item.lightmap_size)
        record["pages"], record["clusters"] = item.pages, item.clusters
    chunks = [(b"REPS", fmt.RECORD, fmt.REPRESENTATION_SET_RECORD.itemsize, len(records), records.tobytes())]
    textured = [item for item in sets if item.validity is not None]
    mask = np.concatenate([item.validity.reshape(-1) for item in textured] or [np.zeros(0, bool)]).astype(np.uint8)
    chunks.append((b"VMSK", fmt.U8, 1, len(mask), _little_endian_bytes(mask)))
    raw = [item.visibility for item in sets if item.kind == "raw"]
    if raw:
        chunks.append(_raw_chunk(raw))
    # PCA and CPCA sets share the three PCA chunks: a CPCA set's K means, then its K bases
    compressed = [item for item in sets if item.kind in ("pca", "cpca")]
    if compressed:
        mean = np.concatenate([(item.pca.means if item.kind == "cpca" else item.pca.mean).reshape(-1)
                               for item in compressed]).astype("<f4")
        basis = np.concatenate([(item.pca.bases if item.kind == "cpca" else item.pca.basis).reshape(-1)
                                for item in compressed]).astype("<f4")
        chunks += [(b"PCAM", fmt.F32, 1, len(mean), mean.tobytes()), (b"PCAB", fmt.F32, 1, len(basis), basis.tobytes()),
                   _weights_chunk([item.pca.weights for item in compressed])]
    clusters = [item.pca.clusters.reshape(-1) for item in sets if item.kind == "cpca"]
    if clusters:
        numbers = np.concatenate(clusters).astype(np.uint8)
        chunks.append((b"CLID", fmt.U8, 1, len(numbers), numbers.tobytes()))
    vertex = [item.visibility for item in sets if item.kind == "vertex"]
    if vertex:  # each vertex's coefficients in groups of four, vertex after vertex
        groups = np.concatenate([vertex_groups(values) for values in vertex])
        element = fmt.F16 if groups.dtype == np.float16 else fmt.F32
        chunks.append((b"VTXV", element, 4, len(groups), _little_endian_bytes(groups)))
    return chunks


class EncodedBundle:
    """A validated bundle laid out as its file: the header and chunk table, then each chunk's
    data at its aligned offset, zeros between. The pieces are the chunks' own arrays, not
    copies gathered into one buffer: writing or hashing the file goes through them in
    order (a bundle of 200 MB of layers was held three times while being encoded into one
    bytes object: chunks, buffer, bytes). A chunk streamed from pages (_StreamedChunk) has
    its CRC taken as it is written to a seekable file, whose header and table are then
    written again with it: one pass over the pages. Hashing or writing to a stream that
    cannot seek takes a pass of its own first, for the CRCs."""

    def __init__(self, bundle: Bundle):
        validate(bundle)
        self._chunks = build_chunks(bundle)
        self._table = np.zeros(len(self._chunks), dtype=fmt.CHUNK_ENTRY)
        offset = fmt.align(fmt.HEADER_SIZE + fmt.CHUNK_ENTRY_SIZE * len(self._chunks))
        self._offsets = []
        self._pending = []  # the entries of streamed chunks, whose CRC is not known yet
        for entry, (fourcc, element, columns, rows, data) in zip(self._table, self._chunks):
            assert len(data) == rows * columns * fmt.ELEMENT_DTYPES[element].itemsize, fourcc
            entry["fourcc"], entry["element_type"], entry["columns"], entry["rows"] = fourcc, element, columns, rows
            entry["offset"], entry["size"] = offset, len(data)
            if isinstance(data, _StreamedChunk):
                self._pending.append(len(self._offsets))
            else:
                entry["crc"] = zlib.crc32(data)
            self._offsets.append(offset)
            offset += fmt.align(len(data))
        self.size = offset
        self._head_size = fmt.HEADER_SIZE + fmt.CHUNK_ENTRY_SIZE * len(self._chunks)
        self._header = np.zeros(1, dtype=fmt.HEADER)
        header = self._header
        header["magic"], header["major"], header["minor"] = fmt.MAGIC, fmt.VERSION_MAJOR, format_minor(bundle)
        header["flags"] = format_flags(bundle)
        header["header_size"], header["chunk_count"], header["chunk_table_offset"] = (
            fmt.HEADER_SIZE, len(self._chunks), fmt.HEADER_SIZE)
        header["file_size"] = self.size

    @property
    def streamed(self) -> bool:
        """Whether a chunk is still to be made from pages (its CRC not yet known)."""
        return bool(self._pending)

    def _head(self) -> bytes:
        """The header and chunk table, their CRCs over the table as it stands."""
        table_bytes = self._table.tobytes()
        self._header["chunk_table_crc"] = zlib.crc32(table_bytes)
        self._header["header_crc"] = 0
        self._header["header_crc"] = zlib.crc32(self._header.tobytes())
        return self._header.tobytes() + table_bytes

    def _settle(self) -> None:
        """Every streamed chunk's CRC, by a pass over its pages (which checks their values)."""
        for number in self._pending:
            self._table[number]["crc"] = self._chunks[number][4].crc()
        self._pending = []

    def _pieces(self, crcs: dict | None = None):
        """The chunks' data and the zeros between, after the head; with `crcs`, each streamed
        chunk's CRC is taken as its pieces go by (and its values checked)."""
        at = self._head_size
        for number, (offset, (_, _, _, _, data)) in enumerate(zip(self._offsets, self._chunks)):
            yield bytes(offset - at)
            if isinstance(data, _StreamedChunk):
                crc = 0
                for piece in data.pieces(checked=crcs is not None):
                    if crcs is not None:
                        crc = zlib.crc32(piece, crc)
                    yield piece
                if crcs is not None:
                    crcs[number] = crc
            else:
                yield memoryview(data)
            at = offset + len(data)
        yield bytes(self.size - at)

    def pieces(self):
        """The file's bytes in order, as buffers (the chunks' data and the zeros between)."""
        self._settle()
        yield self._head()
        yield from self._pieces()

    def write(self, stream) -> None:
        if not self._pending or not (hasattr(stream, "seekable") and stream.seekable()):
            for piece in self.pieces():
                stream.write(piece)
            return
        start = stream.tell()
        stream.write(bytes(self._head_size))  # written again below, with the CRCs
        crcs: dict = {}
        for piece in self._pieces(crcs):
            stream.write(piece)
        end = stream.tell()
        for number, crc in crcs.items():
            self._table[number]["crc"] = crc
        self._pending = []
        stream.seek(start)
        stream.write(self._head())
        stream.seek(end)

    def sha256(self) -> str:
        digest = hashlib.sha256()
        for piece in self.pieces():
            digest.update(piece)
        return digest.hexdigest()

    def tobytes(self) -> bytes:
        return b"".join(self.pieces())


def encode_bundle(bundle: Bundle) -> bytes:
    """The complete file contents of a validated bundle."""
    return EncodedBundle(bundle).tobytes()


def write_bundle(path: str | os.PathLike, bundle: Bundle) -> None:
    """Validate and write atomically: a temporary file beside the target, fsync, rename.
    On any error nothing is left behind (an existing file at `path` is kept)."""
    path = Path(path)
    try:
        encoded = EncodedBundle(bundle)
    except BundleError as error:
        raise BundleError(f"{path}: {error}") from None
    atomic_write_stream(path, encoded.write)
