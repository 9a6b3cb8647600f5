"""LH-table update benchmark: for visibility orders 3/4/6/8 (cosine order 3) on the
dual-paraboloid table of 2 x 32 x 32 texels, the median time of one full update (M_L
built from the lighting included) for every path, its GFLOP/s (useful multiply-adds:
2 x texels x N_H² x 3N²) as a fraction of that path's roofline, and the speedup over
NumPy's matmul of the same product (float32, one BLAS thread, M_L build not included) in
the same run; M_L's build timed alone, and each path's fraction of its roofline without
it, and its fastest update's (against the fastest probe burst); and the best path's update
written straight in the texture's layers, float32 and half (LhTable.update_layers, what
the renderer uploads, its planes as far apart as in the upload buffer, and packed), beside
its rows; with --renderer, the renderer's whole update +
upload (Renderer.set_lighting) per order.

The roofline is min(peak, bandwidth x intensity): peak the single-thread throughput of the
path's own instruction mix (SSE: a multiply then an add into the accumulator; AVX2 and
AVX-512: FMA; each with enough independent accumulators for latency x ports,
lh_measure_fma_peak), best of --peak-runs probes before the timings and one on each side
of every timing (on a shared VM the clock rate wanders: a probe far from the timing it
judges read 14 GFLOP/s for SSE where the kernel reached 22), with their spread printed so
that a busy machine shows;
bandwidth the measured store bandwidth into a buffer of the table's size
(lh_measure_store_bandwidth); intensity the update's flops per byte it writes (the inputs,
9 cosine terms per texel and the 9 x 3N² matrix, stay in cache).
"""

from __future__ import annotations

import argparse
import os
import platform
import warnings
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from .. import _runtime
from .common import median_seconds, timed_seconds, write_json

PATHS = ("scalar", "sse", "avx2", "avx512")


def day_cycle_blend_us(repeats: int) -> dict:
    """Median time of DayCycle.lighting (the blend a frame of the day cycle pays before the LH
    update) per lighting order of visibility orders 3/4/6/8 at N_H = 3, over the real probes
    (assets/probes; {} when they are missing)."""
    from ..lighting import probe_day_cycle
    from .common import REPOSITORY

    folder = REPOSITORY / "assets" / "probes"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # the probes' repaired texels (docs/lighting.md)
            cycles = {order: probe_day_cycle(folder, order + 2) for order in (3, 4, 6, 8)}
    except (ValueError, OSError):
        return {}
    return {order: median_seconds(lambda c=cycle: c.lighting(11.3), repeats) * 1e6 for order, cycle in cycles.items()}


PLANE = """[lightmap]
texels_per_metre = 2
[visibility]
order = {order}
rays_per_texel = 16
[[materials]]
name = "m"
[[meshes]]
primitive = "plane"
size = [4.0, 4.0]
"""


def renderer_upload_us(orders, repeats: int) -> dict:
    """Renderer.set_lighting (the update written into the mapped buffer, then the texture
    filled from it) per order, float32 and half table, median of `repeats` per round, the
    better of two rounds; on a 64 x 36 renderer with a one-plane bundle of that order (the
    scene does not enter the update). {} where no GL context can be made."""
    import tempfile

    from ..cook import cook
    from ..render import Renderer

    try:
        renderer = Renderer(width=64, height=36)
    except RuntimeError:
        return {}
    results = {}
    rng = np.random.default_rng(1)
    with tempfile.TemporaryDirectory() as folder:
        for order in orders:
            manifest = Path(folder) / f"plane{order}.toml"
            manifest.write_text(PLANE.format(order=order))
            cook(manifest, Path(folder) / f"plane{order}.prtb", quiet=True)
            renderer.load_bundle(str(Path(folder) / f"plane{order}.prtb"))
            lighting = rng.normal(size=((order + 2) ** 2, 3)).astype(np.float32)
            lighting[0] += 3.0
            figures = {}
            for _ in range(2):
                for precision in ("float32", "float16"):
                    renderer.lh_precision = precision
                    renderer.set_lighting(lighting)
                    times = []
                    for _ in range(repeats):
                        renderer.set_lighting(lighting)
                        times.append(renderer.timings["lh_update_us"])
                    figures[precision] = min(figures.get(precision, np.inf), float(np.median(times)))
            results[order] = figures
    return results


def aligned_array(shape: tuple, dtype, alignment: int = 64) -> np.ndarray:
    """A zeroed array whose data starts on an `alignment`-byte boundary, as a mapped upload
    buffer's does (the AVX-512 layer stores stream whole cache lines there)."""
    size = int(np.prod(shape)) * np.dtype(dtype).itemsize
    raw = np.zeros(size + alignment, np.uint8)
    offset = (-raw.ctypes.data) % alignment
    return raw[offset:offset + size].view(dtype).reshape(shape)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench lh", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--resolution", type=int, default=32, help="texels per hemisphere tile side")
    parser.add_argument("--repeats", type=int, default=400, help="timed updates per figure (median reported)")
    parser.add_argument("--peak-runs", type=int, default=5,
                        help="probes of each path's peak before the timings (two more beside each timing; the best "
                             "of all is the peak)")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--renderer", action="store_true",
                        help="also time the renderer's update + upload (Renderer.set_lighting), float32 and half")
    args = parser.parse_args(argv)

    paths = [p for p in PATHS if _runtime.lh_path_available(p)]
    probes = {p: [_runtime.lh_measure_fma_peak(p) for _ in range(args.peak_runs)] for p in paths if p != "scalar"}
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
        written = out.nbytes
        bandwidth = max(_runtime.lh_measure_store_bandwidth(written) for _ in range(3))
        intensity = flops / written
        row = {"order": order, "texels": table.texel_count, "flops": flops, "bytes_written": written,
               "store_bandwidth_gbs": bandwidth, "intensity_flops_per_byte": intensity, "paths": {}}
        for path in paths:
            if path in probes:  # probes beside each timing too: on a shared VM the clock rate wanders
                probes[path].append(_runtime.lh_measure_fma_peak(path))
            samples = timed_seconds(lambda: table.update_into(lighting, out, path=path), args.repeats)
            if path in probes:
                probes[path].append(_runtime.lh_measure_fma_peak(path))
            row["paths"][path] = {"us": float(np.median(samples)) * 1e6, "fastest_us": min(samples) * 1e6,
                                  "peak_beside_gflops": max(probes[path][-2:]) if path in probes else None}
        # the best path on every core, a thread started per update (LhTable.update's threads)
        threads = os.cpu_count() or 1
        best = paths[-1]
        # what the renderer uploads: the same update written once in the texture's layers
        # (LhTable.update_layers), float32 and half, into 64-byte aligned planes as the
        # renderer's mapped buffer is, the planes as far apart as there (upload_plane_stride)
        # and packed, against the rows above in the same run
        row["layers"] = {"path": best}
        for name, dtype in (("float32", np.float32), ("float16", np.float16)):
            stride = table.upload_plane_stride(half=dtype == np.float16)
            row["layers"][name + "_plane_stride"] = stride
            for key, texels in ((name + "_us", stride), ("packed_" + name + "_us", table.texel_count)):
                planes = aligned_array((table.plane_count, texels, 4), dtype)
                row["layers"][key] = median_seconds(
                    lambda planes=planes: table.update_layers_into(lighting, planes, path=best), args.repeats) * 1e6
        # M_L's build alone (inside every update above, its flops not counted): the kernel's
        # own time is the update's less this (the binding's call and output array included,
        # so the kernel's share comes out slightly high)
        row["product_matrix_us"] = median_seconds(lambda: table.build_product_matrix(lighting), args.repeats) * 1e6
        row["threads"] = {"path": best, "threads": threads, "us": median_seconds(
            lambda: table.update_into(lighting, out, path=best, threads=threads), args.repeats) * 1e6}
        rows.append(row)
    peaks = {p: max(values) for p, values in probes.items()}
    spread = {p: {"min": min(values), "median": float(np.median(values)), "max": max(values), "probes": len(values)}
              for p, values in probes.items()}
    for row in rows:
        order, flops, bandwidth, intensity = (row[k] for k in ("order", "flops", "store_bandwidth_gbs",
                                                              "intensity_flops_per_byte"))
        for path in paths:
            seconds = row["paths"][path]["us"] / 1e6
            gflops = flops / seconds / 1e9
            roofline = min(peaks[path], bandwidth * intensity) if path in peaks else None
            kernel_seconds = seconds - row["product_matrix_us"] / 1e6
            kernel_gflops = flops / kernel_seconds / 1e9 if kernel_seconds > 0 else None
            fastest, beside = row["paths"][path]["fastest_us"], row["paths"][path]["peak_beside_gflops"]
            roofline_beside = min(beside, bandwidth * intensity) if beside else None
            row["paths"][path] = {"us": seconds * 1e6, "fastest_us": fastest, "gflops": gflops,
                                  # against the two probes taken just before and after this timing:
                                  # the machine in the same spell as the timing
                                  "peak_beside_gflops": beside,
                                  "fraction_of_roofline_beside": gflops / roofline_beside if roofline_beside else None,
                                  "roofline_gflops": roofline,
                                  # the fastest update against the fastest probe burst: both the
                                  # machine at its best, where the median of a shared VM's
                                  # updates holds its slow spells too
                                  "fastest_fraction_of_roofline": flops / (fastest / 1e6) / 1e9 / roofline
                                  if roofline else None,
                                  "bound": None if roofline is None else
                                  ("compute" if roofline == peaks[path] else "store bandwidth"),
                                  "fraction_of_roofline": gflops / roofline if roofline else None,
                                  "fraction_of_peak": (gflops / peaks[path]) if path in peaks else None,
                                  "kernel_fraction_of_roofline": kernel_gflops / roofline
                                  if roofline and kernel_gflops else None}
    for row in rows:
        order = row["order"]
        table = _runtime.LhTable(parameterization="dual_paraboloid", resolution=args.resolution,
                                 visibility_order=order, cosine_order=3)
        lighting = rng.normal(size=(table.lighting_order ** 2, 3)).astype(np.float32)
        flops = row["flops"]
        h = table.cosine_basis()
        matrix = table.product_matrix(lighting)[:, :3 * order * order].copy()
        with threadpool_limits(limits=1, user_api="blas"):
            numpy_seconds = median_seconds(lambda: h @ matrix, args.repeats)
        row["numpy_us"] = numpy_seconds * 1e6
        row["numpy_gflops"] = flops / numpy_seconds / 1e9
        for path in paths:
            row["paths"][path]["speedup_vs_numpy"] = numpy_seconds * 1e6 / row["paths"][path]["us"]

    blends = day_cycle_blend_us(args.repeats)
    upload = renderer_upload_us([row["order"] for row in rows], min(args.repeats, 60)) if args.renderer else {}
    print(f"LH update, dual paraboloid 2x{args.resolution}x{args.resolution}, N_H = 3, one thread, "
          f"median of {args.repeats}")
    if blends:
        print("  the lighting's own update, the probe day cycle's blend of its two neighbouring probes' SH (C++): "
              + ", ".join(f"order {order}: {us:.1f} us" for order, us in blends.items()))
    print("  measured peak of each path's instructions (GFLOP/s, one thread; best, and min..max of its probes): "
          + ", ".join(f"{p} {v:.1f} ({spread[p]['min']:.1f}..{spread[p]['max']:.1f}, {spread[p]['probes']})"
                      for p, v in peaks.items()))
    print("  store bandwidth at the table's size (GB/s) x intensity (flop/B): " + ", ".join(
        f"order {row['order']}: {row['store_bandwidth_gbs']:.0f} x {row['intensity_flops_per_byte']:.1f}"
        for row in rows))
    print(f"  NumPy BLAS: {'; '.join(blas) or 'unknown'}")
    header = "  order " + "".join(f"{p:>22s}" for p in paths) + f"{'numpy':>14s}"
    print(header)
    for row in rows:
        cells = []
        for p in paths:
            figure = row["paths"][p]
            share = f"{100 * figure['fraction_of_roofline']:.0f}%rf " if figure["fraction_of_roofline"] else ""
            cells.append(f"{figure['us']:7.1f}us {share}{figure['speedup_vs_numpy']:4.1f}x")
        print(f"  {row['order']:5d} " + "".join(f"{c:>22s}" for c in cells) + f"{row['numpy_us']:10.1f}us")
    for row in rows:  # the same useful flops against the same path's roofline
        best_path = row["layers"]["path"]
        roofline = row["paths"][best_path]["roofline_gflops"]
        for name in ("float32", "float16"):
            gflops = row["flops"] / (row["layers"][name + "_us"] / 1e6) / 1e9
            row["layers"][name + "_fraction_of_roofline"] = gflops / roofline if roofline else None
    print("  against the probes just before and after each timing (the machine in the same spell): " + "; ".join(
        f"order {row['order']}: " + ", ".join(
            f"{p} {100 * figure['fraction_of_roofline_beside']:.0f}%rf (peak {figure['peak_beside_gflops']:.1f})"
            for p, figure in row["paths"].items() if figure["fraction_of_roofline_beside"]) for row in rows))
    print("  the fastest of the updates against the fastest probe burst (both the machine at its best): " + "; ".join(
        f"order {row['order']}: " + ", ".join(
            f"{p} {row['paths'][p]['fastest_us']:.1f} us {100 * row['paths'][p]['fastest_fraction_of_roofline']:.0f}%rf"
            for p in paths if row["paths"][p]["fastest_fraction_of_roofline"]) for row in rows))
    print("  M_L's build alone, inside each update (its flops not counted), and the fraction of the roofline "
          "without it: " + "; ".join(
              f"order {row['order']}: {row['product_matrix_us']:.1f} us, " + ", ".join(
                  f"{p} {100 * row['paths'][p]['kernel_fraction_of_roofline']:.0f}%rf" for p in paths
                  if row["paths"][p]["kernel_fraction_of_roofline"]) for row in rows))
    print("  written once in the texture's layers (update_layers, the renderer's upload), best path: " + ", ".join(
        f"order {row['order']}: float32 {row['layers']['float32_us']:.1f} us "
        f"({100 * (row['layers']['float32_fraction_of_roofline'] or 0):.0f}%rf), "
        f"half {row['layers']['float16_us']:.1f} us "
        f"({100 * (row['layers']['float16_fraction_of_roofline'] or 0):.0f}%rf); planes packed "
        f"{row['layers']['packed_float32_us']:.1f} / {row['layers']['packed_float16_us']:.1f} us; rows "
        f"{row['paths'][row['layers']['path']]['us']:.1f} us" for row in rows))
    if upload:
        print("  the renderer's update + upload (Renderer.set_lighting, median): " + ", ".join(
            f"order {order}: float32 {f['float32']:.0f} us, half {f['float16']:.0f} us" for order, f in upload.items()))
    print("  the best path on every core (a thread started per update): " + ", ".join(
        f"order {row['order']}: {row['threads']['us']:.1f} us ({row['threads']['threads']} threads) against "
        f"{row['paths'][row['threads']['path']]['us']:.1f} us on one" for row in rows))
    if args.json:
        write_json(args.json, {"machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
                               "resolution": args.resolution, "peaks_gflops": peaks, "peak_spread_gflops": spread,
                               "blas": blas, "rows": rows, "day_cycle_blend_us": blends,
                               "renderer_upload_us": {str(order): f for order, f in upload.items()}})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
