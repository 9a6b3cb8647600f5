"""The Python bundle writer and reader (docs/bundle-format.md) must round-trip every chunk
type and dtype exactly, write deterministically and atomically, refuse bad bundles with a
message that names the problem, and reject corrupt or newer files with BundleError only."""

import json
import zlib

import numpy as np
import pytest

import prt

from prt.bundle import (BundleError, build_mip_chain, encode_bundle, parse_bundle, parse_layout, read_bundle,
                        write_bundle)
from prt.bundle import format as fmt
from prt.bundle.native import bundle_from_reader
from prt.bundle.writer import to_layers
from bundle_samples import assert_same, rewrite_header, sample_bundle, sets_bundle


@pytest.mark.parametrize("order", [2, 3, 6, 8])
@pytest.mark.parametrize("dtype", [np.float16, np.float32])
@pytest.mark.parametrize("kind", ["raw", "pca", "both"])
def test_round_trip(tmp_path, order, dtype, kind):
    bundle = sample_bundle(order=order, visibility_dtype=dtype, raw=kind != "pca",
                           pca_components=0 if kind == "raw" else 5, textures=order != 8)
    path = tmp_path / "scene.prtb"
    write_bundle(path, bundle)
    back = read_bundle(path)
    assert_same(bundle, back)
    assert back.metadata["format_version"] == "1.0"
    assert back.metadata["settings"] == bundle.metadata["settings"]


@pytest.mark.parametrize("kind", ["raw", "pca", "both"])
def test_paged_lightmap_round_trips_as_format_1_1(tmp_path, kind):
    """A paged lightmap is written as 1.1 with the paged flag, LMAP's page count and VPAG; a
    one-page bundle stays 1.0 (flags 0, LMAP pages 0, no VPAG)."""
    bundle = sample_bundle(raw=kind != "pca", pca_components=0 if kind == "raw" else 5, pages=3)
    path = tmp_path / "paged.prtb"
    write_bundle(path, bundle)
    back = read_bundle(path)
    assert_same(bundle, back)
    assert back.pages == 3 and back.validity.shape == (3, 6, 8) and back.metadata["format_version"] == "1.1"
    layout = parse_layout(memoryview(path.read_bytes()))
    assert (layout.minor, layout.flags) == (1, fmt.FLAG_PAGED_LIGHTMAP) and b"VPAG" in layout.chunks
    single = parse_layout(memoryview(encode_bundle(sample_bundle())))
    assert (single.minor, single.flags) == (0, 0) and b"VPAG" not in single.chunks


@pytest.mark.parametrize("kind", ["raw", "pca", "both"])
def test_indirect_transfer_round_trips_as_format_1_3(tmp_path, kind):
    """An indirect-light transfer is written as 1.3 with chunk INDT (layered like VISR, no flag:
    an older reader skips it and draws without the bounced light); the writer refuses one with
    pages, with representation sets, or of the wrong shape or type."""
    bundle = sample_bundle(raw=kind != "pca", pca_components=0 if kind == "raw" else 5, indirect=True)
    path = tmp_path / "indirect.prtb"
    write_bundle(path, bundle)
    back = read_bundle(path)
    assert_same(bundle, back)
    assert back.indirect.shape == (6, 8, 3, 9) and back.metadata["format_version"] == "1.3"
    layout = parse_layout(memoryview(path.read_bytes()))
    assert (layout.minor, layout.flags) == (3, 0) and layout.chunks[b"INDT"].rows == 7 * 6 * 8
    paged = sample_bundle(pages=3)
    paged.indirect = bundle.indirect
    with pytest.raises(BundleError, match="needs an unpaged lightmap"):
        encode_bundle(paged)
    sets = sets_bundle()
    sets.indirect = bundle.indirect
    with pytest.raises(BundleError, match="not stored with representation sets"):
        encode_bundle(sets)
    for wrong in (bundle.indirect.astype(np.float32), bundle.indirect[:, :, :2]):
        bundle.indirect = wrong
        with pytest.raises(BundleError, match="indirect-light transfer"):
            encode_bundle(bundle)


def test_indirect_pca_round_trips_as_format_1_3(tmp_path):
    """The transfer PCA-compressed: INDM (mean), INDB (M x 27 basis), INDW (weights layered like
    PCAW); never beside INDT."""
    bundle = sample_bundle(indirect_components=5)
    path = tmp_path / "indirect-pca.prtb"
    write_bundle(path, bundle)
    back = read_bundle(path)
    assert_same(bundle, back)
    assert back.indirect is None and back.indirect_pca.components == 5 and back.metadata["format_version"] == "1.3"
    layout = parse_layout(memoryview(path.read_bytes()))
    assert layout.chunks[b"INDW"].rows == 2 * 6 * 8 and b"INDT" not in layout.chunks
    bundle.indirect = sample_bundle(indirect=True).indirect
    with pytest.raises(BundleError, match="not both"):
        encode_bundle(bundle)


@pytest.mark.parametrize("kinds", [("raw", "pca", "none"), ("none",), ("pca", "pca"), ("raw", "none", "raw")])
@pytest.mark.parametrize("dtype", [np.float16, np.float32])
def test_representation_sets_round_trip_as_format_1_2(tmp_path, kinds, dtype):
    """Each set keeps its own kind, order, size, pages and data; the file is 1.2 with the
    representation-sets flag, REPS and VPAG, LMAP zero but for the sets' largest order, and
    each submesh names its set."""
    bundle = sets_bundle(kinds=kinds, visibility_dtype=dtype)
    path = tmp_path / "sets.prtb"
    write_bundle(path, bundle)
    back = read_bundle(path)
    assert_same(bundle, back)
    assert [item.kind for item in back.representation_sets] == list(kinds)
    assert back.metadata["format_version"] == "1.2" and back.validity is None
    np.testing.assert_array_equal(back.submeshes["representation_set"], np.arange(len(kinds)))
    layout = parse_layout(memoryview(path.read_bytes()))
    assert (layout.minor, layout.flags) == (2, fmt.FLAG_REPRESENTATION_SETS)
    assert b"REPS" in layout.chunks and b"VPAG" in layout.chunks
    assert (b"VISR" in layout.chunks) == ("raw" in kinds) and (b"PCAW" in layout.chunks) == ("pca" in kinds)


@pytest.mark.parametrize("kinds", [("cpca",), ("raw", "cpca", "none", "pca"), ("cpca", "pca", "cpca")])
def test_cpca_sets_round_trip_as_format_1_4(tmp_path, kinds):
    """A CPCA set keeps its K means, K bases, weights and a cluster number a texel; its
    means and bases follow the PCA sets' in PCAM and PCAB in set order, its cluster numbers
    are chunk CLID, and the file is 1.4."""
    bundle = sets_bundle(kinds=kinds)
    path = tmp_path / "cpca.prtb"
    write_bundle(path, bundle)
    back = read_bundle(path)
    assert_same(bundle, back)
    assert back.metadata["format_version"] == "1.4"
    layout = parse_layout(memoryview(path.read_bytes()))
    assert layout.minor == 4 and b"CLID" in layout.chunks
    sets = [item for item in bundle.representation_sets if item.kind in ("pca", "cpca")]
    assert layout.chunks[b"PCAM"].rows == sum(max(item.clusters, 1) * item.visibility_order ** 2 for item in sets)
    assert layout.chunks[b"CLID"].rows == sum(item.pca.clusters.size for item in sets if item.kind == "cpca")
    cpca = next(item for item in back.representation_sets if item.kind == "cpca")
    texel = cpca.pca.clusters[1, 0, 2]
    np.testing.assert_allclose(cpca.pca.reconstruct()[1, 0, 2], cpca.pca.means[texel].astype(np.float64)
                               + cpca.pca.weights[1, 0, 2].astype(np.float64) @ cpca.pca.bases[texel])


@pytest.mark.parametrize("mutate,message", [
    (lambda s: setattr(s.pca, "clusters", np.full_like(s.pca.clusters, 3)), "names a CPCA cluster that does not exist"),
    (lambda s: setattr(s.pca, "clusters", s.pca.clusters.astype(np.int64)), "CPCA clusters"),
    (lambda s: setattr(s.pca, "bases", np.zeros((2, 2, 9), np.float32)), "CPCA bases"),
    (lambda s: setattr(s.pca, "means", np.zeros((257, 9), np.float32)), "clusters outside 1..256"),
    (lambda s: setattr(s.pca, "weights", np.zeros((2, 2, 3, 3), np.float16)), "CPCA weights"),
])
def test_writer_refuses_bad_cpca_sets(tmp_path, mutate, message):
    bundle = sets_bundle(kinds=("cpca", "none"))
    mutate(bundle.representation_sets[0])
    with pytest.raises(BundleError, match=message):
        write_bundle(tmp_path / "bad.prtb", bundle)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kinds", [("vertex",), ("vertex", "raw", "vertex", "none"), ("pca", "vertex", "cpca")])
@pytest.mark.parametrize("dtype", [np.float16, np.float32])
def test_vertex_sets_round_trip_as_format_1_5(tmp_path, kinds, dtype):
    """A vertex set keeps its first vertex and its (C, N²) coefficients a vertex; its
    coefficients are chunk VTXV in groups of four a vertex, vertex after vertex, set after
    set, and the file is 1.5. Both readers read the same."""
    bundle = sets_bundle(kinds=kinds, visibility_dtype=dtype)
    path = tmp_path / "vertex.prtb"
    write_bundle(path, bundle)
    back = read_bundle(path)
    assert_same(bundle, back)
    assert_same(bundle, bundle_from_reader(prt.BundleReader(str(path))))
    assert back.metadata["format_version"] == "1.5"
    layout = parse_layout(memoryview(path.read_bytes()))
    assert layout.minor == 5 and b"VTXV" in layout.chunks and (b"VMSK" in layout.chunks)
    vertex = [item for item in bundle.representation_sets if item.kind == "vertex"]
    assert layout.chunks[b"VTXV"].rows == sum(item.vertex_count * 3 for item in vertex)  # L(9) = 3 groups
    rows = np.frombuffer(path.read_bytes(), np.dtype(dtype).newbyteorder("<"), count=layout.chunks[b"VTXV"].rows * 4,
                         offset=layout.chunks[b"VTXV"].offset).reshape(-1, 12)
    np.testing.assert_array_equal(rows[:vertex[0].vertex_count, :9], vertex[0].visibility)
    assert not rows[:, 9:].any()  # the last group's padding


@pytest.mark.parametrize("mutate,message", [
    (lambda b, s: setattr(s, "visibility_order", 7), "visibility order 7 outside 2..6 for a vertex set"),
    (lambda b, s: setattr(s, "visibility", s.visibility[:, :4]), "visibility"),
    (lambda b, s: setattr(s, "first_vertex", s.first_vertex + 1), "uses a vertex outside the set's vertices"),
    (lambda b, s: setattr(s, "visibility", s.visibility[1:]), "uses a vertex outside the set's vertices"),
    (lambda b, s: setattr(s, "first_vertex", len(b.positions)), "are not among the bundle's"),
    (lambda b, s: setattr(s, "validity", np.ones((1, 2, 2), bool)), "no texels or PCA"),
])
def test_writer_refuses_bad_vertex_sets(tmp_path, mutate, message):
    bundle = sets_bundle(kinds=("vertex", "none"))
    mutate(bundle, bundle.representation_sets[0])
    with pytest.raises(BundleError, match=message):
        write_bundle(tmp_path / "bad.prtb", bundle)
    assert list(tmp_path.iterdir()) == []


def test_set_data_lies_in_set_order():
    """A set's slice of a shared chunk starts where the previous set of its kind ends: the
    second raw set's layers follow the first's."""
    bundle = sets_bundle(kinds=("raw", "none", "raw"))
    layout = parse_layout(memoryview(encode_bundle(bundle)))
    first, second = (item.visibility for item in bundle.representation_sets if item.kind == "raw")
    assert layout.chunks[b"VISR"].rows == len(to_layers(first)) + len(to_layers(second))
    data = encode_bundle(bundle)
    rows = np.frombuffer(data, "<f2", count=layout.chunks[b"VISR"].rows * 4,
                         offset=layout.chunks[b"VISR"].offset).reshape(-1, 4)
    np.testing.assert_array_equal(rows[len(to_layers(first)):], to_layers(second))


@pytest.mark.parametrize("mutate,message", [
    (lambda b: b.submeshes["representation_set"].__setitem__(0, 7), "names a representation set that does not exist"),
    (lambda b: setattr(b, "visibility_order", 8), "is not the sets' largest"),
    (lambda b: setattr(b.representation_sets[1].pca, "basis", np.zeros((65, 16), np.float32)),
     "PCA components outside 1..64"),
    (lambda b: setattr(b.representation_sets[0], "visibility_order", 9), "visibility order 9 outside 2..8"),
    (lambda b: setattr(b.representation_sets[2], "visibility_order", 3), "a set of kind none has no order"),
    (lambda b: setattr(b, "page", None), "lightmap pages must be a numpy array"),
    (lambda b: setattr(b, "representation_sets", []), "1..4096 representation sets"),
])
def test_writer_refuses_bad_sets(tmp_path, mutate, message):
    bundle = sets_bundle()
    mutate(bundle)
    with pytest.raises(BundleError, match=message):
        write_bundle(tmp_path / "bad.prtb", bundle)
    assert list(tmp_path.iterdir()) == []


def test_paged_layers_are_page_major():
    """Row ((page * L + layer) * H + y) * W + x holds coefficients 4 layer .. 4 layer + 3."""
    values = np.arange(2 * 2 * 3 * 5, dtype=np.float32).reshape(2, 2, 3, 5)  # P=2, H=2, W=3, 5 coefficients
    layers = to_layers(values)
    assert layers.shape == (2 * 2 * 2 * 3, 4)
    for page in range(2):
        for layer in range(2):
            for y in range(2):
                for x in range(3):
                    for c in range(4):
                        coefficient = 4 * layer + c
                        expected = values[page, y, x, coefficient] if coefficient < 5 else 0.0
                        assert layers[((page * 2 + layer) * 2 + y) * 3 + x, c] == expected


def test_writes_are_deterministic_and_aligned(tmp_path):
    data = encode_bundle(sample_bundle())
    assert data == encode_bundle(sample_bundle())
    layout = parse_layout(memoryview(data))
    assert len(layout.chunks) == 17 and not layout.unknown
    assert all(entry.offset % 64 == 0 for entry in layout.chunks.values())
    assert data[:8] == fmt.MAGIC


@pytest.mark.parametrize("make", [sample_bundle, lambda: sets_bundle(kinds=("raw", "cpca", "vertex"))])
def test_a_streamed_bundle_is_the_encoded_file(tmp_path, make):
    """The cooker writes and hashes a bundle piece by piece (EncodedBundle) instead of joining
    it into one buffer: the file written, its size and its sha256 are those of the encoded
    bytes, and it reads back."""
    import hashlib

    from prt.bundle import EncodedBundle, write_bundle

    data = encode_bundle(make())
    encoded = EncodedBundle(make())
    write_bundle(tmp_path / "a.prtb", make())
    assert (tmp_path / "a.prtb").read_bytes() == data
    assert encoded.size == len(data) and encoded.sha256() == hashlib.sha256(data).hexdigest()
    read_bundle(tmp_path / "a.prtb")


def test_layer_layout_matches_the_spec():
    values = np.arange(2 * 3 * 9, dtype=np.float32).reshape(2, 3, 9)  # H=2, W=3, 9 coefficients
    layers = to_layers(values)
    assert layers.shape == (3 * 2 * 3, 4)
    height, width = 2, 3
    for layer in range(3):
        for y in range(height):
            for x in range(width):
                for c in range(4):
                    coefficient = 4 * layer + c
                    expected = values[y, x, coefficient] if coefficient < 9 else 0.0
                    assert layers[(layer * height + y) * width + x, c] == expected


def test_atomic_write_leaves_nothing_on_error(tmp_path):
    path = tmp_path / "scene.prtb"
    write_bundle(path, sample_bundle())
    before = path.read_bytes()
    bad = sample_bundle()
    bad.indices[0, 0] = 10_000
    with pytest.raises(BundleError, match="scene.prtb: an index"):
        write_bundle(path, bad)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.prtb"]


@pytest.mark.parametrize("mutate,message", [
    (lambda b: setattr(b, "visibility_order", 9), "visibility order"),
    (lambda b: b.positions.__setitem__((0, 0), np.nan), "NaN"),
    (lambda b: setattr(b, "visibility", None) or setattr(b, "pca", None), "neither raw nor PCA"),
    (lambda b: b.materials.__setitem__(1, b.materials[1].copy()) or b.materials["albedo_texture"].__setitem__(1, 5),
     "does not exist"),
    (lambda b: b.materials["albedo_texture"].__setitem__(1, 1), "has format"),
    (lambda b: b.submeshes["triangle_count"].__setitem__(1, 10_000), "ends at triangle"),
    (lambda b: b.metadata["provenance"]["inputs"].update({"/home/me/x.gltf": "sha256:1"}), "absolute path"),
    (lambda b: setattr(b, "visibility", b.visibility[:, :, :4]), "raw visibility has shape"),
])
def test_writer_refuses_bad_bundles(tmp_path, mutate, message):
    bundle = sample_bundle()
    mutate(bundle)
    with pytest.raises(BundleError, match=message):
        write_bundle(tmp_path / "bad.prtb", bundle)
    assert list(tmp_path.iterdir()) == []


def test_newer_major_version_is_refused_with_a_clear_message(tmp_path):
    data = rewrite_header(bytearray(encode_bundle(sample_bundle())), major=2)
    path = tmp_path / "future.prtb"
    path.write_bytes(bytes(data))
    with pytest.raises(BundleError, match="future.prtb: format version 2.0 is newer than this reader"):
        read_bundle(path)


def test_newer_minor_with_unknown_chunk_is_read(tmp_path):
    """A 1.1 file with an extra chunk: the reader skips the chunk and reads the rest."""
    bundle = sample_bundle()
    data = bytearray(encode_bundle(bundle))
    header = np.frombuffer(bytes(data[:64]), dtype=fmt.HEADER)[0]
    count = int(header["chunk_count"])
    table = np.frombuffer(bytes(data[64:64 + 48 * count]), dtype=fmt.CHUNK_ENTRY).copy()
    # Rename the last chunk (PCAW's twin would break PCA; add a new one instead by renaming a copy):
    extra = np.zeros(1, dtype=fmt.CHUNK_ENTRY)
    payload = b"future data".ljust(64, b"\0")
    extra["fourcc"], extra["element_type"], extra["columns"], extra["rows"] = b"FUTR", 99, 1, len(payload)
    extra["offset"], extra["size"], extra["crc"] = len(data) + 64 - 48 * 0, len(payload), zlib.crc32(payload)
    # Rebuild: table grows by one entry, so shift every chunk by 64 bytes (one alignment step).
    body = bytes(data[fmt.align(64 + 48 * count):])
    table["offset"] += fmt.align(64 + 48 * (count + 1)) - fmt.align(64 + 48 * count)
    new_table_end = fmt.align(64 + 48 * (count + 1))
    extra["offset"] = new_table_end + len(body)
    full_table = np.concatenate([table, extra]).tobytes()
    new = bytearray(64) + full_table + bytes(new_table_end - 64 - len(full_table)) + body + payload
    new[:64] = data[:64]
    rewrite_header(new, minor=1, chunk_count=count + 1, file_size=len(new),
                   chunk_table_crc=zlib.crc32(full_table))
    back = parse_bundle(memoryview(bytes(new)))
    assert_same(bundle, back)


def test_truncated_and_corrupted_files_raise_bundle_error(tmp_path):
    """Truncation always fails; a byte flip fails unless it hit inter-chunk padding (not
    covered by any CRC), in which case the contents read back unchanged."""
    bundle = sample_bundle()
    data = encode_bundle(bundle)
    rng = np.random.default_rng(3)
    for length in sorted(set(rng.integers(0, len(data), size=60).tolist())) + [0, 63, 64, len(data) - 1]:
        with pytest.raises(BundleError):
            parse_bundle(memoryview(data[:length]))
    for _ in range(300):
        corrupted = bytearray(data)
        for position in rng.integers(0, len(data), size=int(rng.integers(1, 8))):
            corrupted[position] ^= int(rng.integers(1, 256))
        try:
            back = parse_bundle(memoryview(bytes(corrupted)))
        except BundleError:
            continue
        assert_same(bundle, back)


def test_missing_file_is_a_bundle_error(tmp_path):
    with pytest.raises(BundleError, match="missing.prtb: cannot read"):
        read_bundle(tmp_path / "missing.prtb")


def test_normal_mips_are_renormalised_averages():
    image = np.zeros((4, 4, 4), np.uint8)
    image[..., 3] = 255
    image[:, :2, :3] = np.round((np.array([0.6, 0.0, 0.8]) * 0.5 + 0.5) * 255)
    image[:, 2:, :3] = np.round((np.array([-0.6, 0.0, 0.8]) * 0.5 + 0.5) * 255)
    levels = build_mip_chain(image, "normal")
    assert [level.shape[:2] for level in levels] == [(4, 4), (2, 2), (1, 1)]
    top = levels[-1][0, 0, :3] / 255.0 * 2 - 1
    # average of (±0.6, 0, 0.8) is (0, 0, 0.8): renormalised to +Z, not shortened
    np.testing.assert_allclose(top, [0, 0, 1], atol=1 / 127)


def test_albedo_mips_average_in_linear_light():
    image = np.zeros((1, 2, 4), np.uint8)
    image[0, 0] = (255, 255, 255, 255)
    levels = build_mip_chain(image, "albedo")
    # linear mean 0.5 is sRGB 188, not 128
    assert levels[1].shape == (1, 1, 4) and abs(int(levels[1][0, 0, 0]) - 188) <= 1
    assert abs(int(levels[1][0, 0, 3]) - 128) <= 1


def test_odd_sizes_keep_every_texel():
    image = np.full((3, 5, 4), 255, np.uint8)
    for level in build_mip_chain(image, "albedo"):
        assert np.all(level == 255)  # a constant image stays constant through the box filter


def test_metadata_is_sorted_json_without_timestamps(tmp_path):
    data = encode_bundle(sample_bundle())
    meta = parse_layout(memoryview(data)).chunks[b"META"]
    text = data[meta.offset:meta.offset + meta.size].decode()
    assert "time" not in text and "date" not in text
    document = json.loads(text)
    assert list(document) == sorted(document)
