"""Constants and record layouts of the .prtb bundle format, version 1.5.

docs/bundle-format.md is the specification; this module and
runtime/bundle/include/prt/bundle_format.h are its two encodings and must agree (the round-trip
tests through both readers check that they do)."""

from __future__ import annotations

import numpy as np

# The limits shared with the C++ reader, the baker and the renderer (runtime/sh/include/prt/limits.h),
# re-exported as part of the format's constants.
from .._runtime import MAX_TEXTURE_SIZE as MAX_TEXTURE_SIZE
from .._runtime import MAX_VISIBILITY_ORDER as MAX_VISIBILITY_ORDER
from .._runtime import MIN_VISIBILITY_ORDER as MIN_VISIBILITY_ORDER

# Content rules shared with the C++ reader (runtime/bundle/include/prt/bundle_format.h).
from .._runtime import BUNDLE_MAX_METADATA_NESTING as MAX_METADATA_NESTING  # noqa: F401
from .._runtime import BUNDLE_UNIT_TOLERANCE as UNIT_TOLERANCE  # noqa: F401

MAGIC = b"PRTB\r\n\x1a\n"
VERSION_MAJOR = 1
VERSION_MINOR = 5
HEADER_SIZE = 64
CHUNK_ENTRY_SIZE = 48
ALIGNMENT = 64
MAX_CHUNKS = 4096
REQUIRED_FLAGS_MASK = 0x0000FFFF
FLAG_PAGED_LIGHTMAP = 1 << 0  # 1.1: LMAP pages > 1 and VPAG present
FLAG_REPRESENTATION_SETS = 1 << 1  # 1.2: REPS present, each submesh names its set
KNOWN_REQUIRED_FLAGS = FLAG_PAGED_LIGHTMAP | FLAG_REPRESENTATION_SETS
MAX_LIGHTMAP_PAGES = 2048
MAX_REPRESENTATION_SETS = 4096
MAX_SET_PCA_COMPONENTS = 64  # what the renderer draws (renderer.h kMaxPcaComponents)
MAX_CPCA_CLUSTERS = 256      # a cluster number is one byte (chunk CLID)
KIND_RAW, KIND_PCA, KIND_NONE, KIND_CPCA, KIND_VERTEX = 1, 2, 3, 4, 5
KIND_NAMES = {KIND_RAW: "raw", KIND_PCA: "pca", KIND_NONE: "none", KIND_CPCA: "cpca", KIND_VERTEX: "vertex"}
# A vertex set's coefficients reach the fragment shader as interpolated vertex outputs: order 6
# is 36 of the 64 components OpenGL 4.5 guarantees, beside the 16 the other attributes use.
MAX_VERTEX_VISIBILITY_ORDER = 6

HEADER = np.dtype([
    ("magic", "S8"), ("major", "<u2"), ("minor", "<u2"), ("flags", "<u4"), ("header_size", "<u4"),
    ("chunk_count", "<u4"), ("chunk_table_offset", "<u8"), ("file_size", "<u8"),
    ("chunk_table_crc", "<u4"), ("header_crc", "<u4"), ("reserved", "V16"),
])
CHUNK_ENTRY = np.dtype([
    ("fourcc", "S4"), ("element_type", "<u2"), ("reserved0", "<u2"), ("columns", "<u4"), ("crc", "<u4"),
    ("rows", "<u8"), ("offset", "<u8"), ("size", "<u8"), ("reserved1", "<u8"),
])
assert HEADER.itemsize == HEADER_SIZE and CHUNK_ENTRY.itemsize == CHUNK_ENTRY_SIZE

# Element types: code -> (name, numpy dtype of one element)
U8, U16, U32, I32, F16, F32, F64, TEXT, RECORD = range(1, 10)
ELEMENT_DTYPES = {
    U8: np.dtype("u1"), U16: np.dtype("<u2"), U32: np.dtype("<u4"), I32: np.dtype("<i4"),
    F16: np.dtype("<f2"), F32: np.dtype("<f4"), F64: np.dtype("<f8"), TEXT: np.dtype("u1"), RECORD: np.dtype("u1"),
}

LIGHTMAP_RECORD = np.dtype([("width", "<u4"), ("height", "<u4"), ("visibility_order", "<u4"), ("pages", "<u4")])
# the last field is reserved (zero) in 1.0/1.1 and the submesh's representation set in 1.2
SUBMESH_RECORD = np.dtype([("first_triangle", "<u4"), ("triangle_count", "<u4"), ("material", "<u4"),
                           ("representation_set", "<u4")])
REPRESENTATION_SET_RECORD = np.dtype([("kind", "<u4"), ("visibility_order", "<u4"), ("components", "<u4"),
                                      ("width", "<u4"), ("height", "<u4"), ("pages", "<u4"), ("clusters", "<u4"),
                                      ("reserved", "<u4")])
MATERIAL_RECORD = np.dtype([("albedo", "<f4", 4), ("uv_scale", "<f4", 2), ("uv_offset", "<f4", 2),
                            ("albedo_texture", "<i4"), ("normal_texture", "<i4"), ("normal_strength", "<f4"),
                            ("reserved", "<u4")])
TEXTURE_RECORD = np.dtype([("width", "<u4"), ("height", "<u4"), ("levels", "<u4"), ("format", "<u4"),
                           ("data_offset", "<u8"), ("data_size", "<u8")])
assert (LIGHTMAP_RECORD.itemsize, SUBMESH_RECORD.itemsize, MATERIAL_RECORD.itemsize, TEXTURE_RECORD.itemsize,
        REPRESENTATION_SET_RECORD.itemsize) == (16, 16, 48, 32, 32)

# The indirect-light transfer per texel: 3 colours x 9 order-3 SH coefficients, colour-major.
INDIRECT_COEFFICIENTS = 27

TEXTURE_FORMAT_ALBEDO_SRGB8 = 1
TEXTURE_FORMAT_NORMAL_RGBA8 = 2

# four-cc -> (allowed element types, columns or None when it depends on the bundle)
CHUNKS = {
    b"META": ((TEXT,), 1),
    b"LMAP": ((RECORD,), LIGHTMAP_RECORD.itemsize),
    b"VPOS": ((F32,), 3),
    b"VNRM": ((F32,), 3),
    b"VTAN": ((F32,), 4),
    b"VUV0": ((F32,), 2),
    b"VUV1": ((F32,), 2),
    b"INDX": ((U32,), 3),
    b"SUBM": ((RECORD,), SUBMESH_RECORD.itemsize),
    b"MATL": ((RECORD,), MATERIAL_RECORD.itemsize),
    b"TXTR": ((RECORD,), TEXTURE_RECORD.itemsize),
    b"TXDT": ((U8,), 1),
    b"VMSK": ((U8,), 1),
    b"VISR": ((F16, F32), 4),
    b"PCAM": ((F32,), None),
    b"PCAB": ((F32,), None),
    b"PCAW": ((F16,), 4),
    b"VPAG": ((U16,), 1),
    b"INDT": ((F16,), 4),
    b"INDM": ((F32,), 27),
    b"INDB": ((F32,), 27),
    b"INDW": ((F16,), 4),
    b"REPS": ((RECORD,), REPRESENTATION_SET_RECORD.itemsize),
    b"CLID": ((U8,), 1),
    b"VTXV": ((F16, F32), 4),
}
REQUIRED_CHUNKS = (b"META", b"LMAP", b"VPOS", b"VNRM", b"VTAN", b"VUV0", b"VUV1", b"INDX", b"SUBM", b"MATL",
                   b"VMSK")


def align(value: int, alignment: int = ALIGNMENT) -> int:
    return (value + alignment - 1) // alignment * alignment


def layer_count(coefficients: int) -> int:
    """Texture-array layers of four coefficients each."""
    return (coefficients + 3) // 4


def mip_level_count(width: int, height: int) -> int:
    return max(width, height).bit_length()


def mip_level_layout(width: int, height: int, levels: int) -> list[tuple[int, int, int, int]]:
    """(offset inside the texture's data, size in bytes, width, height) of each level."""
    layout, offset = [], 0
    for level in range(levels):
        w, h = max(1, width >> level), max(1, height >> level)
        layout.append((offset, w * h * 4, w, h))
        offset = align(offset + w * h * 4)
    return layout
