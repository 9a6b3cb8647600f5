"""Seam stitching at scale: a noisy sphere unwrapped by xatlas into many charts (thousands of
seam edges), baked once with the direct per-component LDL^T solve and once with the earlier
whole-system conjugate gradients, in the same run: filter-stage seconds, seam mismatch
before and after, and the largest difference between the two (docs/baker.md)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from ..baker import bake_visibility
from ..cook.unwrap import lightmap_uvs
from .common import write_json


def noisy_sphere(subdivisions: int, seed: int = 1):
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=5.0)
    rng = np.random.default_rng(seed)
    vertices = mesh.vertices * (1 + 0.05 * rng.standard_normal((len(mesh.vertices), 1)))
    mesh = trimesh.Trimesh(vertices, mesh.faces, process=False)
    return mesh.vertices, mesh.vertex_normals, mesh.faces


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench seams", description=__doc__)
    parser.add_argument("--subdivisions", type=int, default=5, help="icosphere subdivisions (5: 20,480 triangles)")
    parser.add_argument("--size", type=int, default=512, help="lightmap side")
    parser.add_argument("--order", type=int, default=6)
    parser.add_argument("--rays", type=int, default=128)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    positions, normals, faces = noisy_sphere(args.subdivisions)
    start = time.perf_counter()
    unwrapped = lightmap_uvs(positions, normals, faces, None, uv_source="auto", density=None,
                             resolution=(args.size, args.size), padding=2, where="noisy sphere")
    unwrap_seconds = time.perf_counter() - start
    p = positions[unwrapped.vertex_map].astype(np.float32)
    n = normals[unwrapped.vertex_map].astype(np.float32)
    rows, coefficients = {}, {}
    for solver in ("direct", "cg"):
        result = bake_visibility(p, n, unwrapped.uv1.astype(np.float32), unwrapped.indices.astype(np.uint32),
                                 lightmap_size=tuple(unwrapped.resolution), order=args.order,
                                 rays_per_texel=args.rays, seed=1, seam_solver=solver)
        stats = result["stats"]
        coefficients[solver] = result["coefficients"]
        rows[solver] = {"filter_seconds": stats["filter_seconds"], "total_seconds": stats["total_seconds"],
                        "seam_edges": stats["seam_edges"], "seam_constraints": stats["seam_constraints"],
                        "mismatch_before": stats["seam_mismatch_before"],
                        "mismatch_after": stats["seam_mismatch_after"]}
    difference = float(np.abs(coefficients["direct"] - coefficients["cg"]).max())
    scale = float(np.abs(coefficients["cg"]).max())
    print(f"noisy sphere: {len(faces):,} triangles, {args.size}x{args.size}, order {args.order}, K {args.rays}; "
          f"unwrap {unwrap_seconds:.1f} s; {rows['direct']['seam_edges']:,} seam edges, "
          f"{rows['direct']['seam_constraints']:,} constraints")
    for solver, row in rows.items():
        print(f"  {solver:6s} filters {row['filter_seconds']:7.2f} s  bake {row['total_seconds']:7.2f} s  "
              f"mismatch {row['mismatch_before']:.4g} -> {row['mismatch_after']:.4g}")
    print(f"  direct is {rows['cg']['filter_seconds'] / max(rows['direct']['filter_seconds'], 1e-9):.1f}x faster; "
          f"largest difference {difference:.3g} of {scale:.3g}")
    if args.json:
        write_json(args.json, {"triangles": int(len(faces)), "size": args.size, "order": args.order,
                               "rays_per_texel": args.rays, "unwrap_seconds": unwrap_seconds, "solvers": rows,
                               "max_difference": difference, "max_coefficient": scale})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
