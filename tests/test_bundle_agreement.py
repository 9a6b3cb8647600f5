"""The C++ reader (prt.bundle.BundleReader) and the Python reader (prt.bundle.parse_bundle)
give the same verdict on every file, and read accepted files to identical Bundles:
- over many seeds of byte flips in every chunk (CRCs fixed half the time, so the content
  rules run), and of structural mutations of header, chunk-table and record fields with
  the CRCs recomputed;
- on each rule of docs/bundle-format.md that the two readers once disagreed on or both
  ignored (zero reserved fields and padding, no trailing bytes, finite materials, META a
  strict JSON object without a byte-order mark, unit normals and tangents, handedness +-1,
  lightmap UVs in [0, 1], the paged lightmap's flag, page count and vertex pages, and each
  rule of the representation sets of format 1.2 and of the indirect-light transfer of 1.3),
  with the same message;
- harmless changes (an unknown chunk, optional flag bits, a newer minor version, a finite
  vertex moved) are still accepted by both."""

from __future__ import annotations

import json
import zlib

import numpy as np
import pytest

import prt
from bundle_samples import assert_same, fix_chunk_crc, rewrite_header, sample_bundle, sets_bundle
from prt.bundle import BundleError, encode_bundle, parse_bundle, parse_layout
from prt.bundle import format as fmt
from prt.bundle.native import bundle_from_reader


def verdicts(data: bytes):
    """(Python bundle or error, C++ bundle or error)."""
    results = []
    for read in (lambda d: parse_bundle(memoryview(d)), lambda d: bundle_from_reader(prt.BundleReader.from_bytes(d))):
        try:
            results.append(read(bytes(data)))
        except BundleError as error:
            results.append(error)
    return results


def assert_agree(data: bytes, what: str = "") -> bool:
    """Both readers accept (identical Bundles) or both refuse; returns whether they accepted."""
    python, cpp = verdicts(data)
    python_refused, cpp_refused = isinstance(python, BundleError), isinstance(cpp, BundleError)
    assert python_refused == cpp_refused, (what, python, cpp)
    if not python_refused:
        assert_same(python, cpp)
        assert python.metadata == cpp.metadata
    return not python_refused


def assert_both_refuse(make, message: str) -> None:
    """The bytes `make()` gives are refused by both readers, each with `message`."""
    data = make()
    with pytest.raises(BundleError, match=message):
        parse_bundle(memoryview(data))
    with pytest.raises(BundleError, match=message):
        bundle_from_reader(prt.BundleReader.from_bytes(data))


def table_of(data: bytes) -> np.ndarray:
    header = np.frombuffer(bytes(data[:64]), dtype=fmt.HEADER)[0]
    return np.frombuffer(bytes(data[64:64 + 48 * int(header["chunk_count"])]), dtype=fmt.CHUNK_ENTRY).copy()


def write_table(data: bytearray, table: np.ndarray) -> None:
    data[64:64 + table.nbytes] = table.tobytes()
    rewrite_header(data, chunk_table_crc=zlib.crc32(table.tobytes()))


SAMPLES = {"raw16 + PCA": dict(), "raw32, order 6": dict(order=6, visibility_dtype=np.float32, pca_components=0),
           "PCA only": dict(raw=False, pca_components=3), "paged (1.1)": dict(pages=3),
           "representation sets (1.2)": None, "CPCA sets (1.4)": ("raw", "cpca", "none", "pca"),
           "vertex sets (1.5)": ("vertex", "raw", "vertex", "none"),
           "indirect light (1.3)": dict(indirect=True),
           "indirect light PCA (1.3)": dict(indirect_components=5)}


def sample_bytes(name: str) -> bytes:
    settings = SAMPLES[name]
    if settings is None or isinstance(settings, tuple):
        return encode_bundle(sets_bundle(kinds=settings or ("raw", "pca", "none")))
    return encode_bundle(sample_bundle(**settings))


@pytest.mark.parametrize("sample", SAMPLES)
@pytest.mark.parametrize("seed", range(12))
def test_byte_flips_get_the_same_verdict(sample, seed):
    data = sample_bytes(sample)
    layout = parse_layout(memoryview(data))
    entries = list(layout.chunks.values())
    rng = np.random.default_rng(seed)
    accepted = 0
    for case in range(60):
        corrupted = bytearray(data)
        entry = entries[int(rng.integers(len(entries)))]
        for _ in range(int(rng.integers(1, 4))):
            position = entry.offset + int(rng.integers(entry.size))
            corrupted[position] ^= int(rng.integers(1, 256))
        if case % 2:
            fix_chunk_crc(corrupted, entry.fourcc)
        accepted += assert_agree(corrupted, f"seed {seed} case {case} {entry.fourcc}")
    assert accepted < 60  # the flips do break things


HEADER_FIELDS = ["major", "minor", "flags", "header_size", "chunk_count", "chunk_table_offset", "file_size"]
ENTRY_FIELDS = ["element_type", "reserved0", "columns", "rows", "offset", "size", "reserved1"]


def interesting(rng, old: int, bits: int) -> int:
    choices = [0, 1, old + 1, old - 1, old * 2, old + 64, (1 << bits) - 1, 1 << (bits - 1),
               int(rng.integers(0, 1 << 31))]
    return int(choices[int(rng.integers(len(choices)))]) % (1 << bits)


@pytest.mark.parametrize("sample", ["raw16 + PCA", "representation sets (1.2)", "CPCA sets (1.4)",
                                    "vertex sets (1.5)"])
@pytest.mark.parametrize("seed", range(25))
def test_structural_mutations_get_the_same_verdict(sample, seed):
    """Header and chunk-table fields set to edge values with every CRC recomputed, so that the
    checks behind the CRCs run: the fuzzer's moves, here through both readers."""
    data = sample_bytes(sample)
    rng = np.random.default_rng(1000 + seed)
    for case in range(40):
        corrupted = bytearray(data)
        if rng.random() < 0.3:
            header = np.frombuffer(bytes(corrupted[:64]), dtype=fmt.HEADER).copy()
            field = HEADER_FIELDS[int(rng.integers(len(HEADER_FIELDS)))]
            bits = header.dtype[field].itemsize * 8
            rewrite_header(corrupted, **{field: interesting(rng, int(header[field][0]), bits)})
        else:
            table = table_of(corrupted)
            row = int(rng.integers(len(table)))
            field = ENTRY_FIELDS[int(rng.integers(len(ENTRY_FIELDS)))]
            bits = table.dtype[field].itemsize * 8
            table[row][field] = interesting(rng, int(table[row][field]), bits)
            write_table(corrupted, table)
        assert_agree(corrupted, f"seed {seed} case {case}")


def patched(fourcc: bytes, offset: int, value: bytes, **sample) -> bytes:
    """The encoded sample bundle (sample_bundle(**sample)) with `value` written at `offset`
    in chunk `fourcc`, CRCs fixed."""
    data = bytearray(encode_bundle(sample_bundle(**sample)))
    at = parse_layout(memoryview(bytes(data))).chunks[fourcc].offset + offset
    data[at:at + len(value)] = value
    fix_chunk_crc(data, fourcc)
    return bytes(data)


def float32(*values) -> bytes:
    return np.array(values, "<f4").tobytes()


def with_metadata(text: bytes) -> bytes:
    bundle = sample_bundle()
    data = bytearray(encode_bundle(bundle))
    layout = parse_layout(memoryview(bytes(data)))
    entry = layout.chunks[b"META"]
    # rebuild the file with a META chunk of the new size: encode an unknown-free bundle
    # through the table, moving nothing else (META is the first chunk)
    original = bytes(data[entry.offset:entry.offset + entry.size])
    padded = fmt.align(len(original))
    if len(text) > padded:
        raise ValueError("the test's metadata must fit the original chunk's padding")
    data[entry.offset:entry.offset + padded] = text + bytes(padded - len(text))
    table = table_of(data)
    for row in table:
        if bytes(row["fourcc"]) == b"META":
            row["rows"], row["size"], row["crc"] = len(text), len(text), zlib.crc32(text)
    write_table(data, table)
    return bytes(data)


RULES = {
    "header reserved": (lambda: bytes(rewrite_header(bytearray(encode_bundle(sample_bundle())), reserved=b"\1" * 16)),
                        "header reserved bytes are not zero"),
    "entry reserved": (lambda: _entry_reserved(), "chunk META reserved fields are not zero"),
    "gap not zero": (lambda: _gap(b"\1"), "bytes between chunks are not zero"),
    "trailing bytes": (lambda: _trailing(64), "file has 64 bytes after its last chunk"),
    "pages without the paged flag": (lambda: patched(b"LMAP", 12, b"\3\0\0\0"),
                                     "chunk LMAP has several pages but the paged-lightmap flag is clear"),
    "paged flag without pages": (lambda: bytes(rewrite_header(bytearray(encode_bundle(sample_bundle())), flags=1)),
                                 "paged-lightmap flag set but chunk LMAP has one page"),
    "too many pages": (lambda: patched(b"LMAP", 12, np.uint32(4096).tobytes(), pages=3),
                       "chunk LMAP has 4096 pages, more than 2048"),
    "page out of range": (lambda: patched(b"VPAG", 0, np.uint16(7).tobytes(), pages=3),
                          "chunk VPAG names page 7 of 3"),
    "SUBM reserved": (lambda: patched(b"SUBM", 12, b"\1\0\0\0"),
                      "submesh 0 reserved field is not zero"),
    "MATL reserved": (lambda: patched(b"MATL", 44, b"\1\0\0\0"),
                      "material 0 reserved field is not zero"),
    "MATL NaN": (lambda: patched(b"MATL", 0, float32(np.nan)),
                 "material 0 has non-finite values"),
    "MATL infinite strength": (lambda: patched(b"MATL", 40, float32(np.inf)),
                               "material 0 has non-finite values"),
    "zero normal": (lambda: patched(b"VNRM", 0, float32(0, 0, 0)),
                    "chunk VNRM has normals that are not unit length"),
    "long tangent": (lambda: patched(b"VTAN", 0, float32(2, 0, 0)),
                     "chunk VTAN has tangents that are not unit length"),
    "handedness 0.5": (lambda: patched(b"VTAN", 12, float32(0.5)),
                       "chunk VTAN has a handedness other than"),
    "lightmap UV 1.5": (lambda: patched(b"VUV1", 0, float32(1.5)),
                        r"chunk VUV1 has lightmap UVs outside \[0, 1\]"),
    "lightmap UV -0.01": (lambda: patched(b"VUV1", 4, float32(-0.01)),
                          r"chunk VUV1 has lightmap UVs outside \[0, 1\]"),
    "empty META": (lambda: with_metadata(b""), "metadata is not valid JSON"),
    "META not JSON": (lambda: with_metadata(b"{settings"), "metadata is not valid JSON"),
    "META with a byte-order mark": (lambda: with_metadata(b"\xef\xbb\xbf{}"), "metadata starts with a byte-order mark"),
    "META an array": (lambda: with_metadata(b"[1, 2]"), "metadata is not a JSON object"),
    "META NaN": (lambda: with_metadata(b'{"a": NaN}'), "metadata is not valid JSON"),
    "META overflowing number": (lambda: with_metadata(b'{"a": 1e400}'), "metadata is not valid JSON"),
    "META lone surrogate": (lambda: with_metadata(b'{"a": "\\ud800"}'), "metadata is not valid JSON"),
    "META nested 65 deep": (lambda: with_metadata(b'{"a": ' + b"[" * 64 + b"]" * 64 + b"}"),
                            "metadata nests deeper than 64 levels"),
}


CPCA_KINDS = ("cpca", "none")


def sets_patched(fourcc: bytes, offset: int, value: bytes, kinds=("raw", "pca", "none")) -> bytes:
    """The representation-sets sample with `value` written at `offset` in `fourcc`, CRCs fixed."""
    data = bytearray(encode_bundle(sets_bundle(kinds=kinds)))
    at = parse_layout(memoryview(bytes(data))).chunks[fourcc].offset + offset
    data[at:at + len(value)] = value
    fix_chunk_crc(data, fourcc)
    return bytes(data)


def renamed(data: bytes, fourcc: bytes, to: bytes = b"XTRA") -> bytes:
    """`fourcc` renamed to an unknown four-cc: as if the chunk were missing (unknown chunks are skipped)."""
    data = bytearray(data)
    table = table_of(data)
    for row in table:
        if bytes(row["fourcc"]) == fourcc:
            row["fourcc"] = to
    write_table(data, table)
    return bytes(data)


def u32(value: int) -> bytes:
    return np.uint32(value).tobytes()


# the sample's sets: 0 raw order 3 on one 4x4 page, 1 PCA order 4 with 2 components on two 2x3 pages, 2 none
SET_RULES = {
    "both flags": (lambda: bytes(rewrite_header(bytearray(encode_bundle(sets_bundle())), flags=3)),
                   "the paged-lightmap and representation-sets flags are exclusive"),
    "flag without REPS": (lambda: bytes(rewrite_header(bytearray(encode_bundle(sample_bundle())), flags=2)),
                          "the representation-sets flag needs chunk REPS"),
    "REPS without the flag": (lambda: bytes(rewrite_header(bytearray(encode_bundle(sets_bundle())), flags=0)),
                              "chunk REPS belongs to a bundle with representation sets only"),
    "unknown kind": (lambda: sets_patched(b"REPS", 0, u32(0)),
                     r"representation set 0: kind 0 is not 1 \(raw\), 2 \(PCA\), 3 \(none\), 4 \(CPCA\) "
                     r"or 5 \(vertex\)"),
    "set reserved": (lambda: sets_patched(b"REPS", 32 + 28, u32(1)),
                     "representation set 1: reserved fields are not zero"),
    "PCA with clusters": (lambda: sets_patched(b"REPS", 32 + 24, u32(1)),
                          "representation set 1: only a CPCA set has clusters"),
    "none with an order": (lambda: sets_patched(b"REPS", 64 + 4, u32(3)),
                           "representation set 2: a set of kind none has no order, components or texels"),
    "order 9": (lambda: sets_patched(b"REPS", 4, u32(9)), "representation set 0: visibility order 9 outside 2..8"),
    "raw with components": (lambda: sets_patched(b"REPS", 8, u32(1)),
                            "representation set 0: only a PCA or CPCA set has components"),
    "65 components": (lambda: sets_patched(b"REPS", 32 + 8, u32(65)),
                      "representation set 1: 65 PCA components outside 1..64"),
    "zero width": (lambda: sets_patched(b"REPS", 12, u32(0)),
                   "representation set 0: lightmap 0x4 x 1 pages is invalid"),
    "LMAP order": (lambda: sets_patched(b"LMAP", 8, u32(3)),
                   "chunk LMAP of a bundle with representation sets must have width, height and pages 0"),
    "LMAP width": (lambda: sets_patched(b"LMAP", 0, u32(4)),
                   "chunk LMAP of a bundle with representation sets must have width, height and pages 0"),
    "no VPAG": (lambda: renamed(encode_bundle(sets_bundle()), b"VPAG"),
                "a bundle with representation sets needs chunk VPAG"),
    "mask of another size": (lambda: sets_patched(b"REPS", 16, u32(3)), "chunk VMSK does not match the lightmap size"),
    "no VISR": (lambda: renamed(encode_bundle(sets_bundle()), b"VISR"), "a raw representation set needs chunk VISR"),
    "no PCA chunks": (lambda: renamed(renamed(renamed(encode_bundle(sets_bundle()), b"PCAM", b"XTRA"), b"PCAB",
                                              b"XTRB"), b"PCAW", b"XTRC"),
                      "a PCA representation set needs chunks PCAM, PCAB and PCAW"),
    "PCA chunks of other sizes": (lambda: sets_patched(b"REPS", 32 + 8, u32(1)),
                                  "chunk PCAB does not match the representation sets"),
    "submesh names a missing set": (lambda: sets_patched(b"SUBM", 12, u32(5)),
                                    "submesh 0 names representation set 5, but there are 3"),
    "page of a set out of range": (lambda: sets_patched(b"VPAG", 0, np.uint16(2).tobytes()),
                                   "chunk VPAG names page 2 of 2"),
    # CPCA (1.4), the sample's sets: 0 CPCA order 3, 3 clusters of 2 components on two 3x2 pages, 1 none
    "CPCA without clusters": (lambda: sets_patched(b"REPS", 24, u32(0), CPCA_KINDS),
                              r"representation set 0: 0 CPCA clusters outside 1..256"),
    "CPCA with 257 clusters": (lambda: sets_patched(b"REPS", 24, u32(257), CPCA_KINDS),
                               r"representation set 0: 257 CPCA clusters outside 1..256"),
    "CPCA with another cluster count": (lambda: sets_patched(b"REPS", 24, u32(2), CPCA_KINDS),
                                        "chunk PCAM does not match the representation sets"),
    "no CLID": (lambda: renamed(encode_bundle(sets_bundle(kinds=CPCA_KINDS)), b"CLID"),
                "a CPCA representation set needs chunk CLID"),
    "CLID without CPCA": (lambda: with_chunks(sets_bundle(), [(b"CLID", fmt.U8, 1, 4, bytes(4))]),
                          "chunk CLID without a CPCA representation set"),
    "a cluster that does not exist": (lambda: sets_patched(b"CLID", 5, bytes([3]), CPCA_KINDS),
                                      "chunk CLID names cluster 3 of a set with 3"),
    "CLID of another size": (lambda: cpca_with_clusters(bytes(11)),
                             "chunk CLID does not match the representation sets"),
    # vertex sets (1.5), the sample's sets: 0 and 2 vertex order 3 over the vertices their
    # triangles use (the record's width and height: first vertex, count), 1 raw, 3 none
    "vertex order 7": (lambda: sets_patched(b"REPS", 4, u32(7), VERTEX_KINDS),
                       "representation set 0: visibility order 7 outside 2..6 for a vertex set"),
    "vertex set with pages": (lambda: sets_patched(b"REPS", 20, u32(1), VERTEX_KINDS),
                              "representation set 0: a vertex set has no components or pages"),
    "vertex set of no vertices": (lambda: sets_patched(b"REPS", 16, u32(0), VERTEX_KINDS),
                                  "representation set 0: a vertex set has at least one vertex"),
    "vertices past the last": (lambda: vertex_range_patched(first=lambda bundle, item: len(bundle.positions) - 1),
                               r"representation set 0: vertices \d+\.\.\d+ are not among the bundle's \d+"),
    "no VTXV": (lambda: renamed(encode_bundle(sets_bundle(kinds=VERTEX_KINDS)), b"VTXV"),
                "a vertex representation set needs chunk VTXV"),
    "VTXV without a vertex set": (lambda: with_chunks(sets_bundle(), [(b"VTXV", fmt.F16, 4, 3, bytes(24))]),
                                  "chunk VTXV without a vertex representation set"),
    "VTXV of another size": (lambda: sets_patched(b"REPS", 4, u32(2), VERTEX_KINDS),
                             "chunk VTXV does not match the representation sets"),
    "a submesh outside its vertex set": (lambda: vertex_range_patched(first=lambda bundle, item: item.first_vertex + 1),
                                         r"submesh 0 uses a vertex outside the vertices \d+\.\.\d+ of its vertex set"),
}

VERTEX_KINDS = ("vertex", "raw", "vertex", "none")


def vertex_range_patched(first) -> bytes:
    """The vertex-sets sample with set 0's first vertex set to first(bundle, set) (its count kept)."""
    bundle = sets_bundle(kinds=VERTEX_KINDS)
    return sets_patched(b"REPS", 12, u32(first(bundle, bundle.representation_sets[0])), VERTEX_KINDS)


def with_chunks(bundle, extra: list, drop: tuple = ()) -> bytes:
    """`bundle` encoded with its chunks named in `drop` left out and the chunks `extra`
    added, past the writer's checks."""
    from prt.bundle import writer

    chunks = [c for c in writer.build_chunks(bundle) if c[0] not in drop] + extra
    original = writer.build_chunks, writer.validate
    writer.build_chunks, writer.validate = (lambda _: chunks), (lambda _: None)
    try:
        return encode_bundle(bundle)
    finally:
        writer.build_chunks, writer.validate = original


def cpca_with_clusters(numbers: bytes) -> bytes:
    """The CPCA sample with chunk CLID replaced by `numbers`."""
    return with_chunks(sets_bundle(kinds=CPCA_KINDS), [(b"CLID", fmt.U8, 1, len(numbers), numbers)], drop=(b"CLID",))


def with_indirect_chunk(bundle, height: int, width: int) -> bytes:
    """`bundle` encoded with an INDT chunk of height x width texels added."""
    from prt.bundle import writer

    layers = writer.to_layers(np.full((height, width, fmt.INDIRECT_COEFFICIENTS), 0.1, np.float16))
    return with_chunks(bundle, [(b"INDT", fmt.F16, 4, len(layers), layers.tobytes())])


def indirect_pca_chunks(components: int, height: int = 6, width: int = 8, rows_of_mean: int = 1) -> list:
    from prt.bundle import writer

    weights = writer.to_layers(np.full((height, width, components), 0.5, np.float16))
    return [(b"INDM", fmt.F32, 27, rows_of_mean, np.zeros((rows_of_mean, 27), "<f4").tobytes()),
            (b"INDB", fmt.F32, 27, components, np.ones((components, 27), "<f4").tobytes()),
            (b"INDW", fmt.F16, 4, len(weights), weights.tobytes())]


INDIRECT_RULES = {  # the sample's lightmap is 8 x 6
    "INDT with pages": (lambda: with_indirect_chunk(sample_bundle(pages=3), 6, 8),
                        r"indirect-light transfer needs one unpaged lightmap \(no pages, no representation sets\)"),
    "INDT with sets": (lambda: with_indirect_chunk(sets_bundle(), 6, 8),
                       r"indirect-light transfer needs one unpaged lightmap \(no pages, no representation sets\)"),
    "INDT of another size": (lambda: with_indirect_chunk(sample_bundle(), 4, 4),
                             "chunk INDT does not match the lightmap size"),
    "INDW of another size": (lambda: with_chunks(sample_bundle(), indirect_pca_chunks(3, 4, 4)),
                             "chunk INDW does not match the lightmap size and component count"),
    "INDB of 28 rows": (lambda: with_chunks(sample_bundle(), indirect_pca_chunks(28)),
                        "chunk INDB must have 1..27 rows of 27 values"),
    "INDM of two rows": (lambda: with_chunks(sample_bundle(), indirect_pca_chunks(3, rows_of_mean=2)),
                         "chunk INDM must be one row of 27 values"),
    "INDW without INDB": (lambda: with_chunks(sample_bundle(), indirect_pca_chunks(3)[::2]),
                          "PCA-compressed indirect light needs all of INDM, INDB and INDW"),
    "INDT and its PCA": (lambda: with_chunks(sample_bundle(indirect=True), indirect_pca_chunks(3)),
                         r"indirect-light transfer is stored raw \(INDT\) or PCA-compressed \(INDM, INDB, INDW\), "
                         "not both"),
    "PCA with pages": (lambda: with_chunks(sample_bundle(pages=3), indirect_pca_chunks(3)),
                       r"indirect-light transfer needs one unpaged lightmap"),
}


@pytest.mark.parametrize("rule", INDIRECT_RULES)
def test_both_readers_refuse_what_the_indirect_transfer_forbids(rule):
    assert_both_refuse(*INDIRECT_RULES[rule])


@pytest.mark.parametrize("rule", SET_RULES)
def test_both_readers_refuse_what_representation_sets_forbid(rule):
    assert_both_refuse(*SET_RULES[rule])


def _entry_reserved() -> bytes:
    data = bytearray(encode_bundle(sample_bundle()))
    table = table_of(data)
    table[0]["reserved1"] = 5
    write_table(data, table)
    return bytes(data)


def _gap(value: bytes) -> bytes:
    data = bytearray(encode_bundle(sample_bundle()))
    entry = parse_layout(memoryview(bytes(data))).chunks[b"META"]
    end = entry.offset + entry.size
    assert fmt.align(end) > end, "the sample's META needs padding after it"
    data[end:end + 1] = value
    return bytes(data)


def _trailing(count: int) -> bytes:
    data = bytearray(encode_bundle(sample_bundle())) + bytes(count)
    return bytes(rewrite_header(data, file_size=len(data)))


@pytest.mark.parametrize("rule", RULES)
def test_both_readers_refuse_what_the_format_forbids(rule):
    assert_both_refuse(*RULES[rule])


def _unknown_chunk() -> bytes:
    bundle = sample_bundle()
    data = bytearray(encode_bundle(bundle))
    table = table_of(data)
    extra = np.zeros(1, dtype=fmt.CHUNK_ENTRY)
    payload = b"future data"
    extra[0]["fourcc"], extra[0]["element_type"], extra[0]["columns"] = b"XTRA", fmt.U8, 1
    extra[0]["rows"], extra[0]["size"], extra[0]["crc"] = len(payload), len(payload), zlib.crc32(payload)
    # the table grows by one entry: rebuild the file with the chunks moved by 64 bytes
    old_start = int(table["offset"].min())
    body = bytes(data[old_start:])
    new_start = fmt.align(64 + 48 * (len(table) + 1))
    shift = new_start - old_start
    table["offset"] += shift
    extra[0]["offset"] = new_start + len(body)
    table = np.concatenate([table, extra])
    out = bytearray(bytes(new_start)) + body + payload + bytes(fmt.align(len(payload)) - len(payload))
    out[:64] = data[:64]
    out[64:64 + table.nbytes] = table.tobytes()
    rewrite_header(out, chunk_count=len(table), file_size=len(out), chunk_table_crc=zlib.crc32(table.tobytes()))
    return bytes(out)


HARMLESS = {
    "an unknown chunk": _unknown_chunk,
    "an optional flag bit": lambda: bytes(rewrite_header(bytearray(encode_bundle(sample_bundle())), flags=1 << 20)),
    "a newer minor version": lambda: bytes(rewrite_header(bytearray(encode_bundle(sample_bundle())), minor=7)),
    "a vertex moved": lambda: patched(b"VPOS", 0, float32(0.25, -3.0, 7.5)),
    "another finite albedo": lambda: patched(b"MATL", 0, float32(0.1, 0.2, 0.3)),
    "pretty-printed META": lambda: with_metadata(json.dumps({"settings": {"visibility_order": 3}}, indent=1).encode()),
}


@pytest.mark.parametrize("change", HARMLESS)
def test_harmless_changes_are_still_accepted(change):
    assert assert_agree(HARMLESS[change](), change)
