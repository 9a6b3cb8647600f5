"""prt-bench layouts: the LH table's parameterisations compared as tables: for the dual
paraboloid, octahedral map, cube map and latitude-longitude layouts, each at the
resolutions --resolutions gives per tile side, the table's texels and bytes (RGBA32F
layers, 3 ceil(N²/4) of them), the lookup error and the update time.

Lookup error: the shader's filtering (bilinear at the layout's continuous texel
coordinates, clamped inside a tile) of the updated table at --samples uniformly random
unit normals, against the exact M_L h(n) there (float64, prt.sh_product_matrix and the
zonal clamped cosine rotated to n), relative to the largest |LH|: max and RMS, for a
positive lighting with structure (random SH of order N + 2 plus 4 on the constant term).
Update: median of --repeats full updates on the fastest SIMD path, one thread. The lookup
cost in the shader is measured by `prt-bench accuracy --sweep lh` (frame time on the
renderer), not here."""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from ..lh import LhTable
from ..sh import clamped_cosine_zonal, sh_product_matrix, zonal_rotate
from .common import write_json

LAYOUTS = ("dual_paraboloid", "octahedral", "cube_map", "latitude_longitude")


def shader_lookup(table, values: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Bilinear filtering of `values` (height, width, ...) at each direction's texel coordinates."""
    coordinates = table.lookup_coordinates(directions.astype(np.float32)).astype(np.float64)
    column, row = coordinates[:, 0], coordinates[:, 1]
    left = np.minimum(np.floor(column).astype(int), table.width - 2)
    top = np.minimum(np.floor(row).astype(int), table.height - 2)
    across = (column - left).reshape(-1, *([1] * (values.ndim - 2)))
    down = (row - top).reshape(-1, *([1] * (values.ndim - 2)))
    upper = values[top, left] * (1 - across) + values[top, left + 1] * across
    lower = values[top + 1, left] * (1 - across) + values[top + 1, left + 1] * across
    return upper * (1 - down) + lower * down


def measure(layout: str, resolution: int, order: int, samples: int, repeats: int, seed: int = 0) -> dict:
    table = LhTable(parameterization=layout, resolution=resolution, visibility_order=order, cosine_order=3)
    rng = np.random.default_rng(seed)
    lighting = rng.normal(size=(table.lighting_order ** 2, 3)).astype(np.float32)
    lighting[0] += 4.0
    values = table.update(lighting).reshape(table.height, table.width, order * order, 3).astype(np.float64)
    normals = rng.normal(size=(samples, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    cosine = zonal_rotate(clamped_cosine_zonal(3), normals)
    matrices = np.stack([sh_product_matrix(lighting[:, c].astype(np.float64), order, 3) for c in range(3)])
    exact = np.einsum("tk,cik->tic", cosine, matrices)
    error = shader_lookup(table, values, normals) - exact
    scale = np.abs(exact).max()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        table.update(lighting)
        times.append(time.perf_counter() - start)
    layers = 3 * -(-order * order // 4)
    return {"layout": layout, "resolution": resolution, "visibility_order": order, "width": table.width,
            "height": table.height, "texels": table.texel_count, "table_bytes": table.texel_count * layers * 16,
            "max_relative_error": float(np.abs(error).max() / scale),
            "rms_relative_error": float(np.sqrt(np.mean(error ** 2)) / scale),
            "update_us": float(np.median(times) * 1e6)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench layouts", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--resolutions", default="dual_paraboloid:16,32 octahedral:23,45 cube_map:10,18 "
                                                  "latitude_longitude:16,32",
                        help="LAYOUT:R,R,... per layout, space-separated (default: about 512 and 2,048 texels each)")
    parser.add_argument("--orders", type=int, nargs="+", default=[4, 6])
    parser.add_argument("--samples", type=int, default=50_000, help="random normals per lookup-error figure")
    parser.add_argument("--repeats", type=int, default=200, help="timed updates per figure (median reported)")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    plan = []
    for item in args.resolutions.split():
        layout, _, values = item.partition(":")
        if layout not in LAYOUTS or not values:
            parser.error(f"--resolutions: '{item}' is not LAYOUT:R,R,... with LAYOUT one of {', '.join(LAYOUTS)}")
        try:
            plan += [(layout, int(r)) for r in values.split(",")]
        except ValueError:
            parser.error(f"--resolutions: '{item}' has a resolution that is not an integer")
    rows = []
    print(f"{'layout':20s} {'R':>4s} {'texels':>7s} {'order':>5s} {'KiB':>6s} {'max err':>9s} {'RMS err':>9s} "
          f"{'update us':>9s}")
    for order in args.orders:
        for layout, resolution in plan:
            try:
                row = measure(layout, resolution, order, args.samples, args.repeats)
            except ValueError as error:
                parser.error(str(error))
            rows.append(row)
            print(f"{layout:20s} {resolution:4d} {row['texels']:7d} {order:5d} {row['table_bytes'] / 1024:6.0f} "
                  f"{row['max_relative_error']:9.2e} {row['rms_relative_error']:9.2e} {row['update_us']:9.1f}",
                  flush=True)
    if args.json:
        write_json(args.json, {"machine": platform.processor() or platform.machine(), "rows": rows,
                               "samples": args.samples, "repeats": args.repeats})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
