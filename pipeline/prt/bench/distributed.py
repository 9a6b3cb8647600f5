"""Bake throughput on a Dask LocalCluster of 1 and 2 workers against the local thread pool,
on the generated level (prt.bench.level) cut into lightmap pages; with what moves: the
scene's bytes (sent once to each worker) and each page's result bytes. The bundles must be
identical. Figures: docs/distributed.md."""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from ..bundle import read_bundle
from ..cook import cook
from .common import write_json
from .level import write_level


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench distributed", description=__doc__)
    parser.add_argument("--triangles", type=int, default=100_000)
    parser.add_argument("--texels", type=float, default=1_000_000)
    parser.add_argument("--max-page-size", type=int, default=512, help="small pages, so that there are many tasks")
    parser.add_argument("--rays", type=int, default=128)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        manifest = write_level(folder, args.triangles, args.texels, rays_per_texel=args.rays,
                               max_page_size=args.max_page_size)
        bundles = {}
        cook(manifest, folder / "warm.prtb", cache_dir=folder / "cache")  # import, charts, unwrap, textures
        for name, scheduler in (("local threads", None), ("Dask, 1 worker", "local:1"),
                                ("Dask, 2 workers", "local:2")):
            output = folder / f"{name.replace(' ', '-').replace(',', '')}.prtb"
            run_cache = folder / f"cache-{len(rows)}"
            shutil.copytree(folder / "cache", run_cache)
            for stage in ("bake", "bake_page", "pca"):  # what each run recomputes (every page baked again)
                shutil.rmtree(run_cache / stage, ignore_errors=True)
            start = time.perf_counter()
            summary = cook(manifest, output, cache_dir=run_cache, scheduler=scheduler)
            seconds = time.perf_counter() - start
            bake = summary.stage_seconds["bake"]
            bundles[name] = output.read_bytes()
            rows.append({"run": name, "scheduler": scheduler, "pages": summary.pages, "cook_seconds": seconds,
                         "bake_seconds": bake, "pages_per_second": summary.pages / bake,
                         "texels": summary.texels, "rays_traced": summary.rays_traced})
        bundle = read_bundle(output)
        order = bundle.visibility_order
        page_bytes = summary.lightmap[0] * summary.lightmap[1] * (4 * order * order + 1)  # float32 + validity
        # what bake_pages scatters: positions, normals, lightmap UVs (float32), indices and triangle pages (uint32)
        scene_bytes = len(bundle.positions) * 8 * 4 + len(bundle.indices) * 4 * 4
    identical = len(set(bundles.values())) == 1
    base = rows[0]["bake_seconds"]
    print(f"{args.triangles:,}-triangle level, {rows[0]['pages']} pages of {args.max_page_size}, K = {args.rays}")
    print(f"  {'run':18s} {'bake s':>8s} {'pages/s':>8s} {'vs local':>9s}")
    for row in rows:
        print(f"  {row['run']:18s} {row['bake_seconds']:8.2f} {row['pages_per_second']:8.2f} "
              f"{base / row['bake_seconds']:8.2f}x")
    print(f"  scene sent to each worker once: {scene_bytes / 2**20:.1f} MiB; "
          f"each page returns {page_bytes / 2**20:.1f} MiB; bundles identical: {identical}")
    if args.json:
        write_json(args.json, {"rows": rows, "scene_bytes": scene_bytes, "page_result_bytes": page_bytes,
                               "identical": identical})
    return 0 if identical else 1


if __name__ == "__main__":
    raise SystemExit(main())
