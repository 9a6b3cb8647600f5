"""Invalid-texel and seam figures of the baker on the analytic scenes the baker tests use
(prt.bench.analytic_scenes): covered, invalid, pushed and unfilled texels, seam edges and
constraints, and the seam mismatch before and after stitching (docs/baker.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..baker import bake_visibility
from .analytic_scenes import MeshBuilder, floor
from .common import write_json


def scenes():
    yield "box through a floor", floor(MeshBuilder(), 2.0).box((-1, -0.5, -1), (1, 0.5, 1)), (96, 96)
    yield "room (inward walls)", MeshBuilder().box((-2, 0, -2), (2, 2.5, 2), inward=True), (48, 48)
    room = floor(MeshBuilder(), 4.0)
    for low, high in [((-1.5, -0.05, -1.51), (1.5, 2.0, -1.5)), ((-1.5, -0.05, 1.5), (1.5, 2.0, 1.51)),
                      ((-1.51, -0.05, -1.5), (-1.5, 2.0, 1.5)), ((1.5, -0.05, -1.5), (1.51, 2.0, 1.5)),
                      ((-1.51, 2.0, -1.51), (1.51, 2.01, 1.51))]:
        room.box(low, high)
    yield "sealed thin-slab room on a floor", room, (96, 96)
    split = MeshBuilder()
    split.quad((-3, 0, -3), (0, 0, 6), (6, 0, 0), split_diagonal=True)
    split.quad((-0.5, 0, -0.5), (0, 1.5, 0), (1, 0, 0), split_diagonal=True)
    split.quad((-0.5, 0, -0.5), (0, 0, 1), (0, 1.5, 0), split_diagonal=True)
    split.quad((0.5, 0, -0.5), (0, 1.5, 0), (0, 0, 1), split_diagonal=True)
    split.quad((-0.5, 1.5, -0.5), (0, 0, 1), (1, 0, 0), split_diagonal=True)
    yield "block on ground, split charts", split, (96, 96)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench bake-scenes", description=__doc__)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    rows = []
    print(f"{'scene':34s} {'covered':>8s} {'invalid':>8s} {'pushed':>7s} {'unfilled':>8s} "
          f"{'seams':>6s} {'constr.':>7s} {'mismatch before':>16s} {'after':>10s}")
    for name, builder, lightmap in scenes():
        positions, normals, uvs, indices = builder.mesh(lightmap)
        stats = bake_visibility(positions, normals, uvs, indices, lightmap_size=lightmap, order=4,
                                rays_per_texel=256, seed=1)["stats"]
        print(f"{name:34s} {stats['covered_texels']:8d} {stats['invalid_texels']:8d} {stats['pushed_samples']:7d} "
              f"{stats['unfilled_texels']:8d} {stats['seam_edges']:6d} {stats['seam_constraints']:7d} "
              f"{stats['seam_mismatch_before']:16.5f} {stats['seam_mismatch_after']:10.6f}")
        rows.append({"scene": name, "lightmap": list(lightmap), **{key: stats[key] for key in (
            "covered_texels", "invalid_texels", "pushed_samples", "unfilled_texels", "seam_edges", "seam_constraints",
            "seam_mismatch_before", "seam_mismatch_after")}})
    if args.json:
        write_json(args.json, {"rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
