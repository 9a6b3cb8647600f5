"""LH-table update benchmark: for visibility orders 3/4/6/8 (cosine order 3) on the
dual-paraboloid table of 2 x 32 x 32 texels, the median time of one full update (M_L
built from the lighting included) for every path, its GFLOP/s (useful multiply-adds:
2 x texels x N_H² x 3N²) against the measured single-thread FMA peak of the same
instruction set (best of 5 probes), and the speedup over NumPy's matmul of the same
product (float32, one BLAS thread, M_L build not included) in the same run.

Targets (issue 6), order 6: AVX2 >= 50% of the AVX2 FMA peak; the best path faster than NumPy.
"""

from __future__ import annotations

import argparse
import os
import platform
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from .. import _runtime
from .common import median_seconds, write_json

PATHS = ("scalar", "sse", "avx2", "avx512")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench lh", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--resolution", type=int, default=32, help="texels per hemisphere tile side")
    parser.add_argument("--repeats", type=int, default=400, help="timed updates per figure (median reported)")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)

    paths = [p for p in PATHS if _runtime.lh_path_available(p)]
    peaks = {p: max(_runtime.lh_measure_fma_peak(p) for _ in range(5)) for p in paths if p != "scalar"}
    blas = [f"{i.get('internal_api')} {i.get('version')} ({i.get('architecture')})" for i in threadpool_info()
            if i.get("user_api") == "blas"]
    rows = []
    rng = np.random.default_rng(0)
    for order in (3, 4, 6, 8):
        table = _runtime.LhTable(parameterization="dual_paraboloid", resolution=args.resolution,
                                 visibility_order=order, cosine_order=3)
        lighting = rng.normal(size=(table.lighting_order ** 2, 3)).astype(np.float32)
        out = np.empty((table.texel_count, table.row_stride), np.float32)
        flops = 2.0 * table.texel_count * 9 * 3 * order * order
        row = {"order": order, "texels": table.texel_count, "flops": flops, "paths": {}}
        for path in paths:
            seconds = median_seconds(lambda: table.update_into(lighting, out, path=path), args.repeats)
            row["paths"][path] = {"us": seconds * 1e6, "gflops": flops / seconds / 1e9,
                                  "fraction_of_peak": (flops / seconds / 1e9 / peaks[path]) if path in peaks else None}
        h = table.cosine_basis()
        matrix = table.product_matrix(lighting)[:, :3 * order * order].copy()
        with threadpool_limits(limits=1, user_api="blas"):
            numpy_seconds = median_seconds(lambda: h @ matrix, args.repeats)
        row["numpy_us"] = numpy_seconds * 1e6
        row["numpy_gflops"] = flops / numpy_seconds / 1e9
        for path in paths:
            row["paths"][path]["speedup_vs_numpy"] = numpy_seconds * 1e6 / row["paths"][path]["us"]
        rows.append(row)

    print(f"LH update, dual paraboloid 2x{args.resolution}x{args.resolution}, N_H = 3, one thread, "
          f"median of {args.repeats}")
    print("  measured FMA peak (GFLOP/s, one thread): " + ", ".join(f"{p} {v:.1f}" for p, v in peaks.items()))
    print(f"  NumPy BLAS: {'; '.join(blas) or 'unknown'}")
    header = "  order " + "".join(f"{p:>22s}" for p in paths) + f"{'numpy':>14s}"
    print(header)
    for row in rows:
        cells = []
        for p in paths:
            figure = row["paths"][p]
            share = f"{100 * figure['fraction_of_peak']:.0f}%pk " if figure["fraction_of_peak"] else ""
            cells.append(f"{figure['us']:7.1f}us {share}{figure['speedup_vs_numpy']:4.1f}x")
        print(f"  {row['order']:5d} " + "".join(f"{c:>22s}" for c in cells) + f"{row['numpy_us']:10.1f}us")
    if args.json:
        write_json(args.json, {"machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
                               "resolution": args.resolution, "peaks_gflops": peaks, "blas": blas, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
