"""Benchmark of the SH core: each figure next to its baseline and the machine's floor.

- evaluation: prt.sh_evaluate (C++, float32 and float64) against a NumPy/SciPy evaluation
  (sph_harm_y made real, the tests' reference) and against the floor of merely writing
  the output array (memory bandwidth);
- lat-long projection (exact texel integrals, C++) against the texel-centre rule in NumPy
  (one matrix product with BLAS);
- Gaunt tensor build (first use in a fresh process), rotation matrices, product matrices.

Medians of repeated runs; ratios are what to compare across machines.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

from .. import sh
from .common import median_seconds, write_json
from ..scipy_reference import real_sh_reference


def bench_evaluation(count: int, repeats: int) -> list[dict]:
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(count, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    directions32 = directions.astype(np.float32)
    baseline_count = max(1000, count // 20)
    rows = []
    for order in (3, 6, 8, 15):
        out = np.empty((count, order * order), dtype=np.float32)
        source = np.ones_like(out)
        t32 = median_seconds(lambda: sh.sh_evaluate(order, directions32), repeats)
        t64 = median_seconds(lambda: sh.sh_evaluate(order, directions), repeats)
        floor = median_seconds(lambda: np.copyto(out, source), repeats)
        t_scipy = median_seconds(lambda: real_sh_reference(order, directions[:baseline_count]), max(3, repeats // 3))
        rows.append({
            "order": order,
            "directions": count,
            "float32_Mdir_per_s": count / t32 / 1e6,
            "float64_Mdir_per_s": count / t64 / 1e6,
            "scipy_Mdir_per_s": baseline_count / t_scipy / 1e6,
            "floor_write_Mdir_per_s": count / floor / 1e6,
            "speedup_vs_scipy_float64": (baseline_count / t_scipy) ** -1 / (t64 / count),
            "fraction_of_write_floor_float32": floor / t32,
        })
    return rows


def bench_projection(height: int, repeats: int) -> list[dict]:
    width = 2 * height
    image = np.random.default_rng(1).random((height, width, 3)).astype(np.float32)
    directions = sh.latlong_directions(height, width, frame="y_up").reshape(-1, 3)
    solid = np.repeat(sh.latlong_row_solid_angles(height, width), width)
    rows = []
    for order in (3, 8, 15):
        ours = median_seconds(lambda: sh.project_latlong(image, order, frame="y_up"), repeats)
        basis = sh.sh_evaluate(order, directions)  # precomputed: the baseline's best case
        weighted = image.reshape(-1, 3).astype(np.float64) * solid[:, None]
        numpy_time = median_seconds(lambda: basis.T @ weighted, repeats)
        rows.append({"order": order, "image": f"{height}x{width}x3", "exact_texel_integrals_ms": ours * 1e3,
                     "numpy_texel_centre_matmul_ms_basis_precomputed": numpy_time * 1e3,
                     "ratio_numpy_over_ours": numpy_time / ours})
    return rows


def gaunt_first_use_ms() -> float:
    code = ("import time; from prt import _runtime as r; s=time.perf_counter(); "
            "r.gaunt_entry_count(15); print((time.perf_counter()-s)*1e3)")
    return float(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout)


def bench_matrices(repeats: int) -> dict:
    rotation = sh.rotation_about_axis(np.array([0.3, 0.5, 0.8]), 1.1)
    light = np.random.default_rng(2).normal(size=64)  # order 8 = visibility 6 + cosine 3 - 1
    return {
        "rotation_order8_us": median_seconds(lambda: sh.sh_rotation_matrix(rotation, 8), repeats) * 1e6,
        "rotation_order15_us": median_seconds(lambda: sh.sh_rotation_matrix(rotation, 15), repeats) * 1e6,
        "product_matrix_light8_out6_in3_us": median_seconds(lambda: sh.sh_product_matrix(light, 6, 3), repeats) * 1e6,
        "gaunt_tensor_build_ms": gaunt_first_use_ms(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench sh", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--directions", type=int, default=200_000, help="directions per evaluation run")
    parser.add_argument("--image-height", type=int, default=512, help="lat-long height (width is twice)")
    parser.add_argument("--repeats", type=int, default=9, help="timed runs per figure (median reported)")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)

    result = {
        "machine": {"platform": platform.platform(), "processor": platform.processor(), "cpus": os.cpu_count()},
        "evaluation": bench_evaluation(args.directions, args.repeats),
        "latlong_projection": bench_projection(args.image_height, args.repeats),
        "matrices": bench_matrices(args.repeats),
    }

    print("SH evaluation, million directions per second (median):")
    print("  order  float32  float64  scipy  write-floor  f64 vs scipy  f32 share of floor")
    for row in result["evaluation"]:
        print(f"  {row['order']:5d} {row['float32_Mdir_per_s']:8.2f} {row['float64_Mdir_per_s']:8.2f} "
              f"{row['scipy_Mdir_per_s']:6.3f} {row['floor_write_Mdir_per_s']:12.1f} "
              f"{row['speedup_vs_scipy_float64']:12.0f}x {100 * row['fraction_of_write_floor_float32']:14.1f}%")
    print("Lat-long projection (exact texel integrals) vs NumPy texel-centre matmul with the basis precomputed:")
    for row in result["latlong_projection"]:
        print(f"  order {row['order']:2d} {row['image']}: ours {row['exact_texel_integrals_ms']:7.2f} ms, "
              f"numpy {row['numpy_texel_centre_matmul_ms_basis_precomputed']:7.2f} ms "
              f"({row['ratio_numpy_over_ours']:.1f}x)")
    m = result["matrices"]
    print(f"Rotation matrix: order 8 {m['rotation_order8_us']:.1f} us, order 15 {m['rotation_order15_us']:.1f} us; "
          f"product matrix (light 8 -> 6 x 3) {m['product_matrix_light8_out6_in3_us']:.1f} us; "
          f"Gaunt tensor build {m['gaunt_tensor_build_ms']:.1f} ms")
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
