"""Bundle reader: validates every field the format defines before using it, and raises
BundleError (naming the file) for anything wrong; it never returns a partial bundle."""

from __future__ import annotations

import json
import os
import stat
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import format as fmt
from .model import Bundle, BundleError, ClusteredPcaVisibility, PcaVisibility, RepresentationSet, Texture


@dataclass(frozen=True)
class ChunkEntry:
    fourcc: bytes
    element_type: int
    columns: int
    rows: int
    offset: int
    size: int
    crc: int

    @property
    def name(self) -> str:
        return self.fourcc.decode("ascii", "replace")


@dataclass(frozen=True)
class Layout:
    major: int
    minor: int
    flags: int
    file_size: int
    chunks: dict[bytes, ChunkEntry]   # known and unknown, by four-cc
    unknown: tuple[bytes, ...]


def _fail(message: str):
    raise BundleError(message)


def _check_zero(data, start: int, end: int, message: str) -> None:
    if end > start and np.frombuffer(data[start:end], dtype=np.uint8).any():
        _fail(message)


def metadata_nesting(text: str) -> int:
    """The deepest nesting of JSON arrays and objects in `text` (outside strings): both
    readers refuse more than fmt.MAX_METADATA_NESTING."""
    depth = deepest = 0
    in_string = escaped = False
    for character in text:
        if in_string:
            if escaped:
                escaped = False
            elif character == "\\":
                escaped = True
            elif character == '"':
                in_string = False
        elif character == '"':
            in_string = True
        elif character in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif character in "]}":
            depth -= 1
    return deepest


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def _finite_float(text: str) -> float:
    value = float(text)
    if not np.isfinite(value):
        raise ValueError(f"number {text} overflows")
    return value


def _finite_int(text: str) -> int:
    value = int(text)
    float(value)  # OverflowError beyond the double range, as the C++ parser refuses it
    return value


def parse_metadata(raw: bytes) -> dict:
    """META's contents: UTF-8 without a byte-order mark, strict JSON (no NaN or Infinity,
    no overflowing numbers, no lone surrogates), an object nested at most
    fmt.MAX_METADATA_NESTING deep: the rules the C++ reader applies."""
    if raw.startswith(b"\xef\xbb\xbf"):
        _fail("metadata starts with a byte-order mark")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        _fail("metadata is not valid UTF-8")
    if metadata_nesting(text) > fmt.MAX_METADATA_NESTING:
        _fail(f"metadata nests deeper than {fmt.MAX_METADATA_NESTING} levels")
    try:
        metadata = json.loads(text, parse_constant=_refuse_constant, parse_float=_finite_float,
                              parse_int=_finite_int)
        json.dumps(metadata, ensure_ascii=False).encode("utf-8")  # lone surrogates from \u escapes
    except (ValueError, OverflowError, UnicodeEncodeError) as error:
        _fail(f"metadata is not valid JSON ({error})")
    if not isinstance(metadata, dict):
        _fail("metadata is not a JSON object")
    return metadata


def parse_layout(data: bytes | memoryview) -> Layout:
    """Header and chunk table: every rule of docs/bundle-format.md except chunk contents."""
    if len(data) < fmt.HEADER_SIZE:
        _fail(f"file is {len(data)} bytes, too small for a bundle header ({fmt.HEADER_SIZE})")
    header = np.frombuffer(data, dtype=fmt.HEADER, count=1)[0]
    if bytes(header["magic"]) != fmt.MAGIC:
        _fail("not a PRT bundle (bad magic)")
    major, minor = int(header["major"]), int(header["minor"])
    if major > fmt.VERSION_MAJOR:
        _fail(f"format version {major}.{minor} is newer than this reader ({fmt.VERSION_MAJOR}.{fmt.VERSION_MINOR}); "
              "update the runtime or re-cook")
    if major < 1:
        _fail(f"format version {major}.{minor} is not supported")
    check = bytearray(data[:fmt.HEADER_SIZE])
    check[44:48] = bytes(4)
    if zlib.crc32(check) != int(header["header_crc"]):
        _fail("header CRC mismatch (corrupt header)")
    if bytes(header["reserved"]).strip(b"\0"):
        _fail("header reserved bytes are not zero")
    flags = int(header["flags"])
    if flags & fmt.REQUIRED_FLAGS_MASK & ~fmt.KNOWN_REQUIRED_FLAGS:
        _fail(f"header requires unknown features (flags 0x{flags:08x})")
    header_size = int(header["header_size"])
    if header_size < fmt.HEADER_SIZE:
        _fail(f"header size {header_size} is below {fmt.HEADER_SIZE}")
    file_size = int(header["file_size"])
    if file_size != len(data):
        _fail(f"file is {len(data)} bytes but its header says {file_size} (truncated or padded)")
    count, table_offset = int(header["chunk_count"]), int(header["chunk_table_offset"])
    if count > fmt.MAX_CHUNKS:
        _fail(f"chunk count {count} exceeds {fmt.MAX_CHUNKS}")
    if table_offset % fmt.ALIGNMENT or table_offset < header_size:
        _fail(f"chunk table offset {table_offset} is misaligned or inside the header")
    table_end = table_offset + count * fmt.CHUNK_ENTRY_SIZE
    if table_end > len(data):
        _fail("chunk table extends past the end of the file")
    table_bytes = data[table_offset:table_end]
    if zlib.crc32(table_bytes) != int(header["chunk_table_crc"]):
        _fail("chunk table CRC mismatch (corrupt table)")

    chunks: dict[bytes, ChunkEntry] = {}
    spans = [(0, table_end)]
    for raw in np.frombuffer(table_bytes, dtype=fmt.CHUNK_ENTRY, count=count):
        entry = ChunkEntry(bytes(raw["fourcc"]), int(raw["element_type"]), int(raw["columns"]), int(raw["rows"]),
                           int(raw["offset"]), int(raw["size"]), int(raw["crc"]))
        name = entry.name
        if int(raw["reserved0"]) or int(raw["reserved1"]):
            _fail(f"chunk {name} reserved fields are not zero")
        if entry.fourcc in chunks:
            _fail(f"chunk {name} appears twice")
        if entry.offset % fmt.ALIGNMENT:
            _fail(f"chunk {name} offset {entry.offset} is not a multiple of {fmt.ALIGNMENT}")
        if entry.offset + entry.size > len(data):
            _fail(f"chunk {name} extends past the end of the file")
        if entry.element_type in fmt.ELEMENT_DTYPES:
            expected = entry.rows * entry.columns * fmt.ELEMENT_DTYPES[entry.element_type].itemsize
            if expected != entry.size:
                _fail(f"chunk {name} size {entry.size} does not match {entry.rows} x {entry.columns} elements")
        elif entry.fourcc in fmt.CHUNKS:
            _fail(f"chunk {name} has unknown element type {entry.element_type}")
        chunks[entry.fourcc] = entry
        spans.append((entry.offset, entry.offset + entry.size))
    spans.sort()
    for (_start_a, end_a), (start_b, _end_b) in zip(spans, spans[1:]):
        if start_b < end_a:
            _fail("chunks overlap each other or the header")
    for (_start_a, end_a), (start_b, _end_b) in zip(spans, spans[1:]):
        _check_zero(data, end_a, start_b, "bytes between chunks are not zero")
    last_end = max(end for _, end in spans)
    if len(data) - last_end >= fmt.ALIGNMENT:
        _fail(f"file has {len(data) - last_end} bytes after its last chunk")
    _check_zero(data, last_end, len(data), "bytes between chunks are not zero")
    unknown = tuple(f for f in chunks if f not in fmt.CHUNKS)
    return Layout(major, minor, flags, file_size, chunks, unknown)


class _Contents:
    """Typed, CRC-checked access to the chunks of a parsed layout."""

    def __init__(self, data, layout: Layout):
        self.data, self.layout = data, layout

    def has(self, fourcc: bytes) -> bool:
        return fourcc in self.layout.chunks

    def array(self, fourcc: bytes, dtype=None) -> np.ndarray:
        entry = self.layout.chunks.get(fourcc)
        if entry is None:
            _fail(f"required chunk {fourcc.decode()} is missing")
        types, columns = fmt.CHUNKS[fourcc]
        if entry.element_type not in types:
            _fail(f"chunk {entry.name} has element type {entry.element_type}, expected one of {types}")
        if columns is not None and entry.columns != columns:
            _fail(f"chunk {entry.name} has {entry.columns} columns, expected {columns}")
        raw = self.data[entry.offset:entry.offset + entry.size]
        if zlib.crc32(raw) != entry.crc:
            _fail(f"chunk {entry.name} CRC mismatch (corrupt data)")
        element = dtype if dtype is not None else fmt.ELEMENT_DTYPES[entry.element_type]
        values = np.frombuffer(raw, dtype=element).copy()
        if dtype is None and values.dtype.kind == "f" and not np.isfinite(values).all():
            _fail(f"chunk {entry.name} has non-finite values")
        if dtype is None and entry.columns > 1:
            values = values.reshape(entry.rows, entry.columns)
        return values

    def entry(self, fourcc: bytes) -> ChunkEntry:
        return self.layout.chunks[fourcc]


def from_layers(layers: np.ndarray, height: int, width: int, count: int, name: str, pages: int = 0) -> np.ndarray:
    """Inverse of writer.to_layers: (P * L * H * W, 4) -> (H, W, count), or (P, H, W, count)
    when `pages` is given (a paged lightmap)."""
    layer_total = fmt.layer_count(count)
    expected = max(pages, 1) * layer_total * height * width
    if layers.shape != (expected, 4):
        _fail(f"chunk {name} has {layers.shape[0]} rows, expected {expected}")
    values = layers.reshape(max(pages, 1), layer_total, height, width, 4).transpose(0, 2, 3, 1, 4).reshape(
        max(pages, 1), height, width, -1)
    values = values if pages else values[0]
    return np.ascontiguousarray(values[..., :count])


def parse_bundle(data: bytes | memoryview) -> Bundle:
    layout = parse_layout(data)
    contents = _Contents(data, layout)
    for fourcc in fmt.REQUIRED_CHUNKS:
        if not contents.has(fourcc):
            _fail(f"required chunk {fourcc.decode()} is missing")

    metadata = parse_metadata(contents.array(b"META").tobytes())

    lightmap = contents.array(b"LMAP", fmt.LIGHTMAP_RECORD)
    if len(lightmap) != 1:
        _fail("chunk LMAP must hold exactly one record")
    width, height, order, page_field = (int(lightmap[0][k]) for k in ("width", "height", "visibility_order", "pages"))
    paged = bool(layout.flags & fmt.FLAG_PAGED_LIGHTMAP)
    with_sets = bool(layout.flags & fmt.FLAG_REPRESENTATION_SETS)
    if paged and with_sets:
        _fail("the paged-lightmap and representation-sets flags are exclusive")
    if contents.has(b"REPS") != with_sets:
        _fail("the representation-sets flag needs chunk REPS" if with_sets
              else "chunk REPS belongs to a bundle with representation sets only")
    set_records = _set_records(contents, (width, height, order, page_field)) if with_sets else None
    if not with_sets:
        if paged != (page_field > 1):
            _fail("paged-lightmap flag set but chunk LMAP has one page" if paged
                  else "chunk LMAP has several pages but the paged-lightmap flag is clear")
        if page_field > fmt.MAX_LIGHTMAP_PAGES:
            _fail(f"chunk LMAP has {page_field} pages, more than {fmt.MAX_LIGHTMAP_PAGES}")
        if not (fmt.MIN_VISIBILITY_ORDER <= order <= fmt.MAX_VISIBILITY_ORDER):
            _fail(f"visibility order {order} outside {fmt.MIN_VISIBILITY_ORDER}..{fmt.MAX_VISIBILITY_ORDER}")
        if width < 1 or height < 1 or width * height > 1 << 32:
            _fail(f"lightmap size {width}x{height} is invalid")
    pages = max(page_field, 1) if not with_sets else max([int(r["pages"]) for r in set_records] + [1])

    positions = contents.array(b"VPOS")
    vertices = len(positions)
    attributes = {fourcc: contents.array(fourcc) for fourcc in (b"VNRM", b"VTAN", b"VUV0", b"VUV1")}
    for fourcc, values in attributes.items():
        if len(values) != vertices:
            _fail(f"chunk {fourcc.decode()} has {len(values)} vertices, VPOS has {vertices}")
    _check_vertex_attributes(attributes)
    indices = contents.array(b"INDX")
    if len(indices) == 0 or vertices == 0:
        _fail("bundle has no triangles or no vertices")
    if int(indices.max()) >= vertices:
        _fail(f"an index ({int(indices.max())}) is out of range for {vertices} vertices")

    materials = contents.array(b"MATL", fmt.MATERIAL_RECORD)
    submeshes = contents.array(b"SUBM", fmt.SUBMESH_RECORD)
    if len(materials) == 0 or len(submeshes) == 0:
        _fail("bundle needs at least one material and one submesh")
    for number, material in enumerate(materials):
        values = np.concatenate([material["albedo"], material["uv_scale"], material["uv_offset"],
                                 [material["normal_strength"]]])
        if not np.isfinite(values).all():
            _fail(f"material {number} has non-finite values")
        if int(material["reserved"]):
            _fail(f"material {number} reserved field is not zero")
    for number, submesh in enumerate(submeshes):
        named = int(submesh["representation_set"])
        if not with_sets and named:
            _fail(f"submesh {number} reserved field is not zero")
        if with_sets and named >= len(set_records):
            _fail(f"submesh {number} names representation set {named}, but there are {len(set_records)}")
        if int(submesh["first_triangle"]) + int(submesh["triangle_count"]) > len(indices):
            _fail(f"submesh {number} runs past the last triangle")
        if int(submesh["material"]) >= len(materials):
            _fail(f"submesh {number} uses material {int(submesh['material'])}, which does not exist")

    textures = []
    if contents.has(b"TXTR") != contents.has(b"TXDT"):
        _fail("chunks TXTR and TXDT must come together")
    if contents.has(b"TXTR"):
        records = contents.array(b"TXTR", fmt.TEXTURE_RECORD)
        texel_data = contents.array(b"TXDT")
        for number, record in enumerate(records):
            textures.append(_read_texture(number, record, texel_data))
    for number, material in enumerate(materials):
        for slot, wanted in (("albedo_texture", fmt.TEXTURE_FORMAT_ALBEDO_SRGB8),
                             ("normal_texture", fmt.TEXTURE_FORMAT_NORMAL_RGBA8)):
            index = int(material[slot])
            if index != -1 and not 0 <= index < len(textures):
                _fail(f"material {number} refers to missing texture {index}")
            if index >= 0 and textures[index].format != wanted:
                _fail(f"material {number}: {slot} {index} has the wrong format")

    page = None
    if with_sets:
        if not contents.has(b"VPAG"):
            _fail("a bundle with representation sets needs chunk VPAG")
    elif contents.has(b"VPAG") != paged:
        _fail("a paged lightmap needs chunk VPAG" if paged else "chunk VPAG belongs to a paged lightmap only")
    if paged or with_sets:
        page = contents.array(b"VPAG").reshape(-1)
        if len(page) != vertices:
            _fail("chunk VPAG has a different vertex count than VPOS")
        if len(page) and int(page.max()) >= pages:
            _fail(f"chunk VPAG names page {int(page.max())} of {pages}")
    mask = contents.array(b"VMSK")
    if mask.size and int(mask.max()) > 1:
        _fail("chunk VMSK holds values other than 0 and 1")
    sets, validity, visibility, pca = None, None, None, None
    indirect, indirect_pca = _read_indirect(contents, with_sets or paged, height, width)
    if with_sets:
        sets = _read_sets(contents, set_records, mask, vertices)
        _check_vertex_set_indices(sets, submeshes, indices)
    else:
        shape = (pages, height, width) if paged else (height, width)
        if mask.size != pages * width * height:
            _fail(f"chunk VMSK has {mask.size} texels, the lightmap has {pages * width * height}")
        validity = mask.reshape(shape).astype(bool)
        if contents.has(b"VISR"):
            visibility = from_layers(contents.array(b"VISR"), height, width, order * order, "VISR",
                                     pages if paged else 0)
        pca_chunks = [contents.has(f) for f in (b"PCAM", b"PCAB", b"PCAW")]
        if any(pca_chunks) and not all(pca_chunks):
            _fail("PCA visibility needs all of PCAM, PCAB and PCAW")
        if all(pca_chunks):
            mean, basis = contents.array(b"PCAM"), contents.array(b"PCAB")
            if contents.entry(b"PCAM").columns != order * order or contents.entry(b"PCAM").rows != 1:
                _fail(f"chunk PCAM must be one row of {order * order} values")
            if contents.entry(b"PCAB").columns != order * order or contents.entry(b"PCAB").rows < 1:
                _fail(f"chunk PCAB must have rows of {order * order} values")
            basis = basis.reshape(-1, order * order)
            weights = from_layers(contents.array(b"PCAW"), height, width, len(basis), "PCAW", pages if paged else 0)
            pca = PcaVisibility(mean.reshape(-1), basis, weights)
        if visibility is None and pca is None:
            _fail("bundle has neither raw (VISR) nor PCA visibility")

    return Bundle(metadata=metadata, positions=positions, normals=attributes[b"VNRM"], tangents=attributes[b"VTAN"],
                  uv0=attributes[b"VUV0"], uv1=attributes[b"VUV1"], indices=indices, submeshes=submeshes,
                  materials=materials, visibility_order=order, validity=validity, visibility=visibility, pca=pca,
                  textures=textures, page=page, representation_sets=sets, indirect=indirect, indirect_pca=indirect_pca)


def _read_indirect(contents: _Contents, not_one_lightmap: bool, height: int, width: int):
    """INDT, or INDM + INDB + INDW (docs/bundle-format.md, format 1.3): (transfer, PCA)."""
    pca_chunks = [contents.has(f) for f in (b"INDM", b"INDB", b"INDW")]
    if not contents.has(b"INDT") and not any(pca_chunks):
        return None, None
    if not_one_lightmap:
        _fail("indirect-light transfer needs one unpaged lightmap (no pages, no representation sets)")
    if any(pca_chunks) and not all(pca_chunks):
        _fail("PCA-compressed indirect light needs all of INDM, INDB and INDW")
    if contents.has(b"INDT") and all(pca_chunks):
        _fail("indirect-light transfer is stored raw (INDT) or PCA-compressed (INDM, INDB, INDW), not both")
    count = fmt.INDIRECT_COEFFICIENTS
    if contents.has(b"INDT"):
        if contents.entry(b"INDT").rows != fmt.layer_count(count) * height * width:
            _fail("chunk INDT does not match the lightmap size")
        return from_layers(contents.array(b"INDT"), height, width, count, "INDT").reshape(height, width, 3, 9), None
    if contents.entry(b"INDM").rows != 1:
        _fail("chunk INDM must be one row of 27 values")
    components = contents.entry(b"INDB").rows
    if not 1 <= components <= count:
        _fail("chunk INDB must have 1..27 rows of 27 values")
    if contents.entry(b"INDW").rows != fmt.layer_count(components) * height * width:
        _fail("chunk INDW does not match the lightmap size and component count")
    return None, PcaVisibility(contents.array(b"INDM").reshape(-1), contents.array(b"INDB").reshape(-1, count),
                               from_layers(contents.array(b"INDW"), height, width, components, "INDW"))


def _set_records(contents: _Contents, lightmap: tuple[int, int, int, int]) -> np.ndarray:
    """The REPS records, each checked on its own, and LMAP against them (format 1.2)."""
    records = contents.array(b"REPS", fmt.REPRESENTATION_SET_RECORD)
    if not 1 <= len(records) <= fmt.MAX_REPRESENTATION_SETS:
        _fail(f"chunk REPS must hold 1..{fmt.MAX_REPRESENTATION_SETS} records")
    for number, record in enumerate(records):
        kind, order, components, width, height, pages = (int(record[k]) for k in (
            "kind", "visibility_order", "components", "width", "height", "pages"))
        where = f"representation set {number}"
        if kind not in fmt.KIND_NAMES:
            _fail(f"{where}: kind {kind} is not 1 (raw), 2 (PCA), 3 (none), 4 (CPCA) or 5 (vertex)")
        if int(record["reserved"]):
            _fail(f"{where}: reserved fields are not zero")
        clusters = int(record["clusters"])
        if kind == fmt.KIND_CPCA and not 1 <= clusters <= fmt.MAX_CPCA_CLUSTERS:
            _fail(f"{where}: {clusters} CPCA clusters outside 1..{fmt.MAX_CPCA_CLUSTERS}")
        if kind != fmt.KIND_CPCA and clusters:
            _fail(f"{where}: only a CPCA set has clusters")
        if kind == fmt.KIND_NONE:
            if order or components or width or height or pages:
                _fail(f"{where}: a set of kind none has no order, components or texels")
            continue
        if kind == fmt.KIND_VERTEX:  # width and height hold its first vertex and vertex count
            if not fmt.MIN_VISIBILITY_ORDER <= order <= fmt.MAX_VERTEX_VISIBILITY_ORDER:
                _fail(f"{where}: visibility order {order} outside 2..{fmt.MAX_VERTEX_VISIBILITY_ORDER} "
                      "for a vertex set")
            if components or pages:
                _fail(f"{where}: a vertex set has no components or pages")
            if height < 1:
                _fail(f"{where}: a vertex set has at least one vertex")
            continue
        if not fmt.MIN_VISIBILITY_ORDER <= order <= fmt.MAX_VISIBILITY_ORDER:
            _fail(f"{where}: visibility order {order} outside 2..8")
        if kind == fmt.KIND_RAW and components:
            _fail(f"{where}: only a PCA or CPCA set has components")
        if kind in (fmt.KIND_PCA, fmt.KIND_CPCA) and not 1 <= components <= fmt.MAX_SET_PCA_COMPONENTS:
            _fail(f"{where}: {components} PCA components outside 1..{fmt.MAX_SET_PCA_COMPONENTS}")
        if not (1 <= width <= fmt.MAX_TEXTURE_SIZE and 1 <= height <= fmt.MAX_TEXTURE_SIZE
                and 1 <= pages <= fmt.MAX_LIGHTMAP_PAGES):
            _fail(f"{where}: lightmap {width}x{height} x {pages} pages is invalid")
    largest = max([int(r["visibility_order"]) for r in records], default=0)
    if lightmap != (0, 0, largest, 0):
        _fail("chunk LMAP of a bundle with representation sets must have width, height and pages 0 and the sets' "
              "largest order")
    return records


def _read_vertex_sets(contents: _Contents, records: np.ndarray, kinds: list[str], vertices: int) -> dict:
    """Each vertex set's (C, N²) slice of VTXV by set number (format 1.5), its vertex range
    checked against the bundle's vertices."""
    wanted = [(number, r) for number, (r, kind) in enumerate(zip(records, kinds)) if kind == "vertex"]
    if bool(wanted) != contents.has(b"VTXV"):
        _fail("a vertex representation set needs chunk VTXV" if wanted
              else "chunk VTXV without a vertex representation set")
    if not wanted:
        return {}
    rows = sum(int(r["height"]) * fmt.layer_count(int(r["visibility_order"]) ** 2) for _, r in wanted)
    groups = contents.array(b"VTXV")
    if len(groups) != rows:
        _fail("chunk VTXV does not match the representation sets")
    values, at = {}, 0
    for number, record in wanted:
        first, count, order = (int(record[k]) for k in ("width", "height", "visibility_order"))
        if first + count > vertices:
            _fail(f"representation set {number}: vertices {first}..{first + count - 1} are not among the "
                  f"bundle's {vertices}")
        layers = fmt.layer_count(order * order)
        values[number] = np.ascontiguousarray(
            groups[at:at + count * layers].reshape(count, 4 * layers)[:, :order * order])
        at += count * layers
    return values


def _check_vertex_set_indices(sets: list[RepresentationSet], submeshes: np.ndarray, indices: np.ndarray) -> None:
    """A submesh of a vertex set uses only that set's vertices (its data is looked up by
    vertex number, so an index outside the range would read another set's)."""
    for number, submesh in enumerate(submeshes):
        item = sets[int(submesh["representation_set"])]
        if item.kind != "vertex" or not int(submesh["triangle_count"]):
            continue
        start = int(submesh["first_triangle"])
        used = indices[start:start + int(submesh["triangle_count"])]
        if int(used.min()) < item.first_vertex or int(used.max()) >= item.first_vertex + item.vertex_count:
            _fail(f"submesh {number} uses a vertex outside the vertices {item.first_vertex}.."
                  f"{item.first_vertex + item.vertex_count - 1} of its vertex set")


def _read_sets(contents: _Contents, records: np.ndarray, mask: np.ndarray, vertices: int) -> list[RepresentationSet]:
    """Each set's slice of VMSK, VISR, the PCA chunks and VTXV, in set order (docs/bundle-format.md)."""
    def shape(record):
        return tuple(int(record[k]) for k in ("pages", "height", "width"))

    kinds = [fmt.KIND_NAMES[int(r["kind"])] for r in records]
    per_vertex = _read_vertex_sets(contents, records, kinds, vertices)
    texels = sum(int(np.prod(shape(r))) for r, kind in zip(records, kinds) if kind not in ("none", "vertex"))
    if mask.size != texels:
        _fail("chunk VMSK does not match the lightmap size")
    raw_rows = sum(int(np.prod(shape(r))) * fmt.layer_count(int(r["visibility_order"]) ** 2)
                   for r, kind in zip(records, kinds) if kind == "raw")
    if ("raw" in kinds) != contents.has(b"VISR"):
        _fail("a raw representation set needs chunk VISR" if "raw" in kinds
              else "chunk VISR without a raw representation set")
    pca_chunks = [contents.has(f) for f in (b"PCAM", b"PCAB", b"PCAW")]
    if any(pca_chunks) and not all(pca_chunks):
        _fail("PCA visibility needs all of PCAM, PCAB and PCAW")
    compressed = "pca" in kinds or "cpca" in kinds
    if compressed != all(pca_chunks):
        _fail("a PCA representation set needs chunks PCAM, PCAB and PCAW" if compressed
              else "PCA chunks without a PCA representation set")
    if ("cpca" in kinds) != contents.has(b"CLID"):
        _fail("a CPCA representation set needs chunk CLID" if "cpca" in kinds
              else "chunk CLID without a CPCA representation set")
    raw = contents.array(b"VISR") if raw_rows else None
    if raw is not None and len(raw) != raw_rows:
        _fail("chunk VISR does not match the representation sets")
    mean = basis = weights = clusters = None
    if compressed:
        for fourcc in (b"PCAM", b"PCAB"):
            if contents.entry(fourcc).columns != 1:
                _fail(f"chunk {fourcc.decode()} must have one column in a bundle with representation sets")
        pca_records = [r for r, kind in zip(records, kinds) if kind in ("pca", "cpca")]
        # a PCA set counts as one cluster (its "clusters" field is 0)
        expected = {b"PCAM": sum(max(int(r["clusters"]), 1) * int(r["visibility_order"]) ** 2 for r in pca_records),
                    b"PCAB": sum(max(int(r["clusters"]), 1) * int(r["components"]) * int(r["visibility_order"]) ** 2
                                 for r in pca_records),
                    b"PCAW": sum(int(np.prod(shape(r))) * fmt.layer_count(int(r["components"])) for r in pca_records)}
        if "cpca" in kinds:
            expected[b"CLID"] = sum(int(np.prod(shape(r))) for r, kind in zip(records, kinds) if kind == "cpca")
        for fourcc, rows in expected.items():
            if contents.entry(fourcc).rows != rows:
                _fail(f"chunk {fourcc.decode()} does not match the representation sets")
        mean, basis, weights = (contents.array(f).reshape(-1) if f != b"PCAW" else contents.array(f)
                                for f in (b"PCAM", b"PCAB", b"PCAW"))
        if "cpca" in kinds:
            clusters = contents.array(b"CLID").reshape(-1)
    sets, at = [], {"mask": 0, "raw": 0, "mean": 0, "basis": 0, "weights": 0, "clusters": 0}

    def take(name: str, count: int, source: np.ndarray) -> np.ndarray:
        start = at[name]
        at[name] = start + count
        return source[start:start + count]

    for number, (record, kind) in enumerate(zip(records, kinds)):
        if kind == "none":
            sets.append(RepresentationSet("none"))
            continue
        if kind == "vertex":
            sets.append(RepresentationSet("vertex", int(record["visibility_order"]), visibility=per_vertex[number],
                                          first_vertex=int(record["width"])))
            continue
        pages, height, width = shape(record)
        order = int(record["visibility_order"])
        validity = take("mask", pages * height * width, mask).reshape(pages, height, width).astype(bool)
        if kind == "raw":
            layers = take("raw", pages * height * width * fmt.layer_count(order * order), raw)
            sets.append(RepresentationSet("raw", order, validity,
                                          visibility=from_layers(layers, height, width, order * order, "VISR", pages)))
        elif kind == "cpca":
            components, count = int(record["components"]), int(record["clusters"])
            set_means = take("mean", count * order * order, mean).reshape(count, order * order)
            set_bases = take("basis", count * components * order * order, basis).reshape(
                count, components, order * order)
            layers = take("weights", pages * height * width * fmt.layer_count(components), weights)
            numbers = take("clusters", pages * height * width, clusters)
            if len(numbers) and int(numbers.max()) >= count:
                _fail(f"chunk CLID names cluster {int(numbers.max())} of a set with {count}")
            sets.append(RepresentationSet("cpca", order, validity, pca=ClusteredPcaVisibility(
                set_means.copy(), set_bases.copy(), from_layers(layers, height, width, components, "PCAW", pages),
                numbers.reshape(pages, height, width).copy())))
        else:
            components = int(record["components"])
            set_mean = take("mean", order * order, mean)
            set_basis = take("basis", components * order * order, basis).reshape(components, order * order)
            layers = take("weights", pages * height * width * fmt.layer_count(components), weights)
            sets.append(RepresentationSet("pca", order, validity, pca=PcaVisibility(
                set_mean.copy(), set_basis.copy(), from_layers(layers, height, width, components, "PCAW", pages))))
    return sets


def _check_vertex_attributes(attributes: dict) -> None:
    """Unit normals and tangents (squared length within fmt.UNIT_TOLERANCE of 1), tangent
    handedness exactly +1 or -1, lightmap UVs inside [0, 1]."""
    normals, tangents = attributes[b"VNRM"].astype(np.float64), attributes[b"VTAN"].astype(np.float64)
    if len(normals) and np.abs((normals ** 2).sum(axis=1) - 1.0).max() > fmt.UNIT_TOLERANCE:
        _fail("chunk VNRM has normals that are not unit length")
    if len(tangents) and np.abs((tangents[:, :3] ** 2).sum(axis=1) - 1.0).max() > fmt.UNIT_TOLERANCE:
        _fail("chunk VTAN has tangents that are not unit length")
    if len(tangents) and not np.isin(tangents[:, 3], (-1.0, 1.0)).all():
        _fail("chunk VTAN has a handedness other than +1 or -1")
    uv1 = attributes[b"VUV1"]
    if len(uv1) and (uv1.min() < 0.0 or uv1.max() > 1.0):
        _fail("chunk VUV1 has lightmap UVs outside [0, 1]")


def _read_texture(number: int, record, texel_data: np.ndarray) -> Texture:
    width, height, levels, texture_format = (int(record[k]) for k in ("width", "height", "levels", "format"))
    offset, size = int(record["data_offset"]), int(record["data_size"])
    if texture_format not in (fmt.TEXTURE_FORMAT_ALBEDO_SRGB8, fmt.TEXTURE_FORMAT_NORMAL_RGBA8):
        _fail(f"texture {number} has unknown format {texture_format}")
    if not (1 <= width <= fmt.MAX_TEXTURE_SIZE and 1 <= height <= fmt.MAX_TEXTURE_SIZE):
        _fail(f"texture {number} size {width}x{height} is invalid")
    if not 1 <= levels <= fmt.mip_level_count(width, height):
        _fail(f"texture {number} has {levels} mip levels")
    layout = fmt.mip_level_layout(width, height, levels)
    expected = layout[-1][0] + layout[-1][1]
    if offset % fmt.ALIGNMENT or size != expected or offset + size > len(texel_data):
        _fail(f"texture {number} data range is invalid")
    images = [texel_data[offset + o:offset + o + s].reshape(h, w, 4) for o, s, w, h in layout]
    return Texture(texture_format, images)


def read_bundle_bytes(path: str | os.PathLike) -> bytes:
    """The bytes of the bundle file `path`; BundleError (naming it) for anything that is not a
    readable regular file: a FIFO or a device would block or never end."""
    path = Path(path)
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            raise BundleError(f"{path}: not a regular file")
        with open(path, "rb") as stream:
            return stream.read()
    except OSError as error:
        raise BundleError(f"{path}: cannot read ({error.strerror or error})") from None


def read_bundle(path: str | os.PathLike) -> Bundle:
    path = Path(path)
    data = read_bundle_bytes(path)
    try:
        return parse_bundle(memoryview(data))
    except BundleError as error:
        raise BundleError(f"{path}: {error}") from None
