"""Cook times (cold and cached) and bundle sizes per texel for the shipped corner scene at
raw orders 3/4/6 and PCA 12/16/24 (order 6), PCA variants storing no raw visibility."""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from ..cook.variants import variant_manifest
from ..bundle import parse_layout
from ..cook import cook

from .common import REPOSITORY, write_json

# (name, visibility order, PCA components); PCA variants store no raw visibility
VARIANTS = [("raw order 3", 3, 0), ("raw order 4", 4, 0), ("raw order 6", 6, 0),
            ("PCA 12 (order 6)", 6, 12), ("PCA 16 (order 6)", 6, 16), ("PCA 24 (order 6)", 6, 24)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench cook", description=__doc__)
    parser.add_argument("--scene", type=Path, default=REPOSITORY / "assets" / "scenes" / "corner.toml")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    rows = []
    print(f"{'variant':18s} {'cold s':>7s} {'cached s':>8s} {'bundle bytes':>13s} {'visibility B/texel':>19s}")
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        for name, order, components in VARIANTS:
            manifest = variant_manifest(args.scene, scratch, order, components)
            output = scratch / f"{manifest.stem}.prtb"
            start = time.perf_counter()
            summary = cook(manifest, output, cache_dir=scratch / f"cache-{manifest.stem}")  # cold: empty cache
            cold = time.perf_counter() - start
            start = time.perf_counter()
            cook(manifest, output, cache_dir=scratch / f"cache-{manifest.stem}")
            cached = time.perf_counter() - start
            layout = parse_layout(memoryview(output.read_bytes()))
            texels = summary.lightmap[0] * summary.lightmap[1]
            visibility = sum(layout.chunks[f].size for f in (b"VISR", b"PCAW") if f in layout.chunks)
            print(f"{name:18s} {cold:7.2f} {cached:8.2f} {summary.bundle_bytes:13,d} {visibility / texels:19.1f}")
            rows.append({"variant": name, "visibility_order": order, "pca_components": components,
                         "cold_seconds": cold, "cached_seconds": cached, "bundle_bytes": summary.bundle_bytes,
                         "visibility_bytes_per_texel": visibility / texels})
    sys.stdout.flush()
    if args.json:
        write_json(args.json, {"scene": str(args.scene), "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
