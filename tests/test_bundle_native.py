"""The C++ bundle reader (through prt._runtime.BundleReader) must read what the Python
writer writes, chunk for chunk and dtype for dtype, expose zero-copy read-only views,
and refuse corrupt, truncated and wrong-version files with prt.bundle.BundleError naming
the file and the reason — the same verdict as the Python reader. NaN or infinite values in
any float chunk (vertex attributes, visibility, PCA) are refused by both, by chunk name."""


import numpy as np
import pytest

import prt
from prt.bundle import BundleError, encode_bundle, parse_bundle, write_bundle
from prt.bundle import format as fmt
from prt.bundle.native import read_bundle_native
from bundle_samples import assert_same, fix_chunk_crc, rewrite_header, sample_bundle


@pytest.mark.parametrize("order", [2, 3, 6, 8])
@pytest.mark.parametrize("dtype", [np.float16, np.float32])
@pytest.mark.parametrize("kind", ["raw", "pca", "both"])
def test_python_writer_to_cpp_reader(tmp_path, order, dtype, kind):
    bundle = sample_bundle(order=order, visibility_dtype=dtype, raw=kind != "pca",
                           pca_components=0 if kind == "raw" else 7, textures=order != 2)
    path = tmp_path / "scene.prtb"
    write_bundle(path, bundle)
    back = read_bundle_native(path)
    assert_same(bundle, back)
    assert back.metadata["provenance"] == bundle.metadata["provenance"]


def test_views_are_zero_copy_and_read_only(tmp_path):
    path = tmp_path / "scene.prtb"
    write_bundle(path, sample_bundle())
    reader = prt.BundleReader(str(path))
    positions = reader.array("VPOS")
    assert positions.dtype == np.float32 and positions.shape[1] == 3
    assert not positions.flags.writeable and not positions.flags.owndata
    with pytest.raises(ValueError):
        positions[0, 0] = 1.0
    del reader  # the view keeps the mapping alive
    assert np.isfinite(positions).all()


def test_layout_is_checked_at_open_and_contents_on_access():
    bundle = sample_bundle()
    data = bytearray(encode_bundle(bundle))
    layout = prt.bundle.parse_layout(memoryview(bytes(data)))
    indices = layout.chunks[b"INDX"]
    data[indices.offset] ^= 0xFF  # corrupt the index data only
    reader = prt.BundleReader.from_bytes(bytes(data), "lazy.prtb")  # layout is fine
    reader.array("VPOS")
    with pytest.raises(BundleError, match="lazy.prtb: chunk INDX CRC mismatch"):
        reader.array("INDX")
    with pytest.raises(BundleError, match="CRC mismatch"):
        reader.validate_all()


def test_newer_major_version_is_refused_by_name(tmp_path):
    data = rewrite_header(bytearray(encode_bundle(sample_bundle())), major=3, minor=2)
    path = tmp_path / "future.prtb"
    path.write_bytes(bytes(data))
    with pytest.raises(BundleError, match="future.prtb: format version 3.2 is newer than this reader"):
        prt.BundleReader(str(path))


@pytest.mark.parametrize("length", [0, 10, 63, 64, 200, -1])
def test_truncated_files(tmp_path, length):
    data = encode_bundle(sample_bundle())
    path = tmp_path / "cut.prtb"
    path.write_bytes(data[:length] if length >= 0 else data[:-1])
    with pytest.raises(BundleError, match="cut.prtb: "):
        prt.BundleReader(str(path))


def test_missing_file(tmp_path):
    with pytest.raises(BundleError, match="cannot open"):
        prt.BundleReader(str(tmp_path / "nope.prtb"))


@pytest.mark.parametrize("fourcc", [b"VPOS", b"VNRM", b"VTAN", b"VUV0", b"VUV1", b"VISR", b"PCAM", b"PCAB", b"PCAW"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_floats_are_refused_by_both_readers(fourcc, value):
    data = bytearray(encode_bundle(sample_bundle()))
    entry = prt.bundle.parse_layout(memoryview(bytes(data))).chunks[fourcc]
    element = fmt.ELEMENT_DTYPES[entry.element_type]
    # the last element of the chunk's first row
    at = entry.offset + (entry.columns - 1) * element.itemsize
    data[at:at + element.itemsize] = np.array([value], dtype=element).tobytes()
    fix_chunk_crc(data, fourcc)
    message = f"chunk {fourcc.decode()} has non-finite values"
    with pytest.raises(BundleError, match=message):
        parse_bundle(memoryview(bytes(data)))
    with pytest.raises(BundleError, match=message):
        prt.BundleReader.from_bytes(bytes(data)).validate_all()
