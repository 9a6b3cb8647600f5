"""Bundle load benchmark: a 256 MiB bundle (raw float32 order-8 visibility on a 1024x1024
lightmap) opened by the C++ reader over mmap, next to its baselines.

- open: layout validation only (header, table, shapes); median of repeated opens;
- first access of the 256 MiB visibility chunk: its CRC-32 pass (reads every page of the
  mapping, from the page cache here since the file was just written);
- baselines: reading the file into memory (a copy), the Python reader (copy + checks),
  and zlib's CRC-32 over the same bytes in memory (the floor of any verified access);
- copies: anonymous resident memory (RssAnon) before and after, which a zero-copy
  mapping must leave unchanged (file pages are shared page cache, RssFile).
"""

from __future__ import annotations

import argparse
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np

from .. import _runtime
from .common import median_seconds, write_json
from ..bundle import Bundle, material_record, read_bundle, submesh_records, write_bundle
from ..bundle import format as fmt


def resident_kib(field: str) -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return -1


def large_bundle(side: int, order: int) -> Bundle:
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1]], np.float32)
    uv = np.array([[0, 0], [1, 0], [0, 1]], np.float32)
    rng = np.random.default_rng(0)
    visibility = rng.standard_normal((side, side, order * order), dtype=np.float32)
    return Bundle(metadata={"settings": {"benchmark": True}}, positions=positions,
                  normals=np.tile(np.float32([0, 1, 0]), (3, 1)), tangents=np.tile(np.float32([1, 0, 0, 1]), (3, 1)),
                  uv0=uv, uv1=uv, indices=np.array([[0, 2, 1]], np.uint32), submeshes=submesh_records([(0, 1, 0)]),
                  materials=np.array([material_record()], dtype=fmt.MATERIAL_RECORD), visibility_order=order,
                  validity=np.ones((side, side), bool), visibility=visibility)


def crc_floor_seconds(data: bytes, repeats: int) -> float:
    return median_seconds(lambda: zlib.crc32(data), repeats)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench bundle", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--side", type=int, default=1024, help="lightmap side in texels (default 1024: 256 MiB)")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", type=Path, default=None, help="also write the figures to this JSON file")
    parser.add_argument("--dir", type=Path, default=None, help="where to write the temporary bundle")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(dir=args.dir) as directory:
        path = Path(directory) / "large.prtb"
        bundle = large_bundle(args.side, 8)
        start = time.perf_counter()
        write_bundle(path, bundle)
        write_seconds = time.perf_counter() - start
        del bundle
        size = path.stat().st_size

        open_seconds = median_seconds(lambda: _runtime.BundleReader(str(path)), args.repeats)
        anon_before = resident_kib("RssAnon")
        reader = _runtime.BundleReader(str(path))
        anon_after_open = resident_kib("RssAnon")
        start = time.perf_counter()
        visibility = reader.array("VISR")
        first_access_seconds = time.perf_counter() - start
        checksum = float(visibility[::4096].sum())  # touch the view
        anon_after_access = resident_kib("RssAnon")
        zero_copy = not visibility.flags.owndata and not visibility.flags.writeable
        del visibility, reader

        read_seconds = median_seconds(lambda: path.read_bytes(), max(3, args.repeats // 2))
        crc_seconds = crc_floor_seconds(path.read_bytes(), max(3, args.repeats // 2))
        python_seconds = median_seconds(lambda: read_bundle(path), 3)

    result = {
        "bundle_bytes": size,
        "write_s": write_seconds,
        "cpp_open_median_us": open_seconds * 1e6,
        "cpp_first_access_visibility_ms": first_access_seconds * 1e3,
        "cpp_first_access_GBps": size / first_access_seconds / 1e9,
        "anonymous_rss_growth_kib": {"open": anon_after_open - anon_before,
                                     "first_access": anon_after_access - anon_before},
        "zero_copy_view": zero_copy,
        "baseline_read_file_ms": read_seconds * 1e3,
        "baseline_zlib_crc32_in_memory_ms": crc_seconds * 1e3,
        "baseline_zlib_crc32_GBps": size / crc_seconds / 1e9,
        "python_reader_ms": python_seconds * 1e3,
        "checksum": checksum,
    }
    print(f"bundle: {size / 2**20:.0f} MiB (raw float32 order-8 visibility, {args.side}x{args.side} lightmap), "
          f"written in {write_seconds:.2f} s")
    print(f"  C++ open (mmap + layout validation)   {result['cpp_open_median_us']:10.1f} us  "
          f"(median of {args.repeats})")
    print(f"  C++ first access of VISR (CRC+finite) {result['cpp_first_access_visibility_ms']:10.1f} ms  "
          f"({result['cpp_first_access_GBps']:.2f} GB/s)")
    print(f"  floor: zlib CRC-32 of the bytes        {result['baseline_zlib_crc32_in_memory_ms']:10.1f} ms  "
          f"({result['baseline_zlib_crc32_GBps']:.2f} GB/s)")
    print(f"  baseline: read the file into memory   {result['baseline_read_file_ms']:10.1f} ms")
    print(f"  baseline: Python reader (copies)      {result['python_reader_ms']:10.1f} ms")
    print(f"  anonymous memory growth: {result['anonymous_rss_growth_kib']['open']} KiB after open, "
          f"{result['anonymous_rss_growth_kib']['first_access']} KiB after the visibility access "
          f"(zero-copy view: {zero_copy})")
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
