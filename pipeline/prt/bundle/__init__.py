"""The .prtb asset bundle (docs/bundle-format.md): data model, writer, the Python reader and
the C++ mmap reader (BundleReader, runtime/bundle)."""

from .._runtime import BundleReader
from .format import VERSION_MAJOR, VERSION_MINOR
from .mips import build_mip_chain
from .model import (Bundle, BundleError, ClusteredPcaVisibility, PagedArray, PcaVisibility, RepresentationSet,
                    Texture, material_record, submesh_records)
from .reader import parse_bundle, parse_layout, read_bundle
from .writer import EncodedBundle, encode_bundle, write_bundle

__all__ = [
    "BundleReader",
    "VERSION_MAJOR",
    "VERSION_MINOR",
    "Bundle",
    "BundleError",
    "ClusteredPcaVisibility",
    "EncodedBundle",
    "PagedArray",
    "PcaVisibility",
    "RepresentationSet",
    "Texture",
    "build_mip_chain",
    "encode_bundle",
    "material_record",
    "parse_bundle",
    "parse_layout",
    "read_bundle",
    "submesh_records",
    "write_bundle",
]
