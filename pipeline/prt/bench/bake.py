"""Baker benchmark: one command, one run, one scene (a hilly terrain of >= 100k triangles),
order 6, K = 256 rays per texel, 2 threads. Figures, next to their baselines:

- raw Embree: the occlusion pass's own rays (same samples, directions, origin offsets and
  tiles) traced by a minimal rtcOccluded1 loop that only counts hits;
- the baker's occlusion pass (rays plus SH projection and bookkeeping, and the
  classification riding on it: the blocked ones among a texel's first rays traced again for
  their nearest hit) and sample placement, timed separately;
- trimesh's intersects_any with its embreex backend (what a Python user gets): the same
  origins and the same number of rays per texel over each texel's hemisphere (uniform
  random directions: the Sobol scramble is internal to the baker), on a subset of texels.

Targets (issue 4): occlusion pass >= 80% of raw Embree, >= 5x trimesh.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

from ..baker import bake_visibility, raw_occlusion_throughput
from .common import write_json


def terrain(quads_per_side: int, size: float = 20.0):
    """Heightfield of sinusoidal hills: 2 quads_per_side^2 triangles, UV = planar XZ."""
    ticks = np.linspace(-size / 2, size / 2, quads_per_side + 1)
    x, z = np.meshgrid(ticks, ticks, indexing="xy")
    height = 1.5 * np.sin(0.6 * x) * np.cos(0.45 * z) + 0.8 * np.sin(1.7 * x + 0.3 * z) ** 2
    positions = np.stack([x, height, z], axis=-1).reshape(-1, 3).astype(np.float32)
    uvs = np.stack([(x + size / 2) / size, (z + size / 2) / size], axis=-1).reshape(-1, 2).astype(np.float32)
    n = quads_per_side + 1
    rows, columns = np.meshgrid(np.arange(quads_per_side), np.arange(quads_per_side), indexing="ij")
    a = (rows * n + columns).ravel()
    b, c, d = a + 1, a + n, a + n + 1
    indices = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)]).astype(np.uint32)
    # Vertex normals from the face normals (area-weighted), for the seam search.
    p = positions.astype(np.float64)
    faces = np.cross(p[indices[:, 1]] - p[indices[:, 0]], p[indices[:, 2]] - p[indices[:, 0]])
    normals = np.zeros_like(p)
    for corner in range(3):
        np.add.at(normals, indices[:, corner], faces)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return positions, normals.astype(np.float32), uvs, indices


def trimesh_throughput(positions, indices, result, texels: int, rays_per_texel: int, seed: int) -> dict:
    import trimesh

    mesh = trimesh.Trimesh(positions, indices, process=False)
    intersector = trimesh.ray.ray_pyembree.RayMeshIntersector(mesh)
    rng = np.random.default_rng(seed)
    candidates = np.argwhere(result["coverage"])
    chosen = candidates[rng.choice(len(candidates), size=min(texels, len(candidates)), replace=False)]
    origins = result["sample_positions"][chosen[:, 0], chosen[:, 1]].astype(np.float64)
    normals = result["sample_normals"][chosen[:, 0], chosen[:, 1]].astype(np.float64)
    helper = np.where(np.abs(normals[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    tangents = np.cross(normals, helper)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    bitangents = np.cross(normals, tangents)
    u = rng.random((len(chosen), rays_per_texel, 2))
    z, phi = u[..., 0:1], 2 * np.pi * u[..., 1:2]
    r = np.sqrt(1 - z ** 2)
    directions = (r * np.cos(phi) * tangents[:, None] + r * np.sin(phi) * bitangents[:, None]
                  + z * normals[:, None]).reshape(-1, 3)
    starts = np.repeat(origins + 1e-4 * normals, rays_per_texel, axis=0)
    intersector.intersects_any(starts[:1000], directions[:1000])  # warm-up (BVH build)
    start = time.perf_counter()
    intersector.intersects_any(starts, directions)
    seconds = time.perf_counter() - start
    return {"rays": len(directions), "seconds": seconds, "rays_per_second": len(directions) / seconds}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench bake", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quads", type=int, default=230, help="terrain quads per side (230: 105,800 triangles)")
    parser.add_argument("--lightmap", type=int, default=256, help="lightmap side in texels")
    parser.add_argument("--rays", type=int, default=256, help="rays per texel (K)")
    parser.add_argument("--order", type=int, default=6)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--trimesh-texels", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3, help="raw and baker runs, interleaved (medians reported)")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)

    positions, normals, uvs, indices = terrain(args.quads)
    size = (args.lightmap, args.lightmap)
    raw_rates, bake_runs = [], []
    for _ in range(args.repeats):  # interleaved, so drifting machine load hits both alike
        raw = raw_occlusion_throughput(positions, normals, uvs, indices, lightmap_size=size,
                                       rays_per_texel=args.rays, seed=1, threads=args.threads)
        raw_rates.append(raw["rays_per_second"])
        bake_runs.append(bake_visibility(positions, normals, uvs, indices, lightmap_size=size, order=args.order,
                                         rays_per_texel=args.rays, seed=1, threads=args.threads))
    median_run = sorted(bake_runs, key=lambda r: r["stats"]["occlusion_rays_per_second"])[len(bake_runs) // 2]
    result, stats = median_run, median_run["stats"]
    raw = {"rays": raw["rays"], "rays_per_second": float(np.median(raw_rates))}
    python = trimesh_throughput(positions, indices, result, args.trimesh_texels, args.rays, seed=2)
    baker_rate = stats["occlusion_rays_per_second"]
    # every ray the pass traced: the occlusion rays and the classification's closest-hit retraces
    pass_rate = (stats["occlusion_rays"] + stats["classification_rays"]) / stats["occlusion_seconds"]
    figures = {
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "scene": {"triangles": int(len(indices)), "lightmap": list(size), "texels": int(stats["covered_texels"]),
                  "order": args.order, "rays_per_texel": args.rays, "threads": args.threads},
        "repeats": args.repeats,
        "raw_embree_rays_per_second": raw["rays_per_second"],
        "raw_embree_rays_per_second_runs": raw_rates,
        "baker_occlusion_rays_per_second_runs": [r["stats"]["occlusion_rays_per_second"] for r in bake_runs],
        "baker_occlusion_rays_per_second": baker_rate,
        "baker_occlusion_seconds": stats["occlusion_seconds"],
        "occlusion_pass_all_rays_per_second": pass_rate,
        "classification_retraced_rays": int(stats["classification_rays"]),
        "placement_seconds": stats["placement_seconds"],
        "raster_seconds": stats["raster_seconds"],
        "filter_seconds": stats["filter_seconds"],
        "total_seconds": stats["total_seconds"],
        "trimesh_embreex_rays_per_second": python["rays_per_second"],
        "baker_over_raw": baker_rate / raw["rays_per_second"],
        "baker_over_trimesh": baker_rate / python["rays_per_second"],
        "invalid_texels": int(stats["invalid_texels"]),
    }
    print(f"scene: terrain, {len(indices):,} triangles, lightmap {size[0]}x{size[1]} "
          f"({stats['covered_texels']:,} texels), order {args.order}, K = {args.rays}, {args.threads} threads; "
          f"medians of {args.repeats} interleaved runs")
    print(f"  raw Embree occlusion loop      {raw['rays_per_second'] / 1e6:7.2f} M rays/s  ({raw['rays']:,} rays)")
    print(f"  baker occlusion pass           {baker_rate / 1e6:7.2f} M rays/s  ({stats['occlusion_seconds']:.2f} s; "
          f"{100 * figures['baker_over_raw']:.0f}% of raw, target >= 80%)")
    print(f"  counting its classification    {pass_rate / 1e6:7.2f} M rays/s  "
          f"({stats['classification_rays']:,} blocked rays traced again for their nearest hit)")
    print(f"  sample placement               {stats['placement_seconds']:7.2f} s; "
          f"raster {stats['raster_seconds']:.2f} s; "
          f"filters {stats['filter_seconds']:.2f} s; bake total {stats['total_seconds']:.2f} s")
    print(f"  trimesh intersects_any (embreex) {python['rays_per_second'] / 1e6:5.2f} M rays/s  "
          f"({python['rays']:,} rays; "
          f"baker is {figures['baker_over_trimesh']:.1f}x, target >= 5x)")
    if args.json:
        write_json(args.json, figures)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
