"""Cook time per stage against level size: triangles (at a fixed texel count) and texels
(at a fixed triangle count), on the generated level of prt.bench.level. Each cook runs in a
fresh process, so its peak resident memory (ru_maxrss, as /usr/bin/time reports it) is
its own. The whole-cook efficiency is rays traced / cook wall time as a fraction of raw
Embree on the same cooked scene (the baker's occlusion rays in a minimal loop,
prt.baker.raw_occlusion_throughput), measured in the same run. Figures: docs/baker.md."""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .common import write_json
from .level import write_level

STAGES = ("import", "unwrap", "bake", "vertices", "pca", "textures", "bundle")


def cook_one(manifest: str, output: str) -> int:
    """In the child: cook, and print the summary's figures as one JSON line."""
    from ..cook import cook

    summary = cook(manifest, output, cache_dir=Path(output).parent / "cache", force=True)
    print(json.dumps({"seconds": summary.seconds, "stage_seconds": summary.stage_seconds,
                      "stage_peak_rss": summary.stage_peak_rss, "xatlas_peak_rss": summary.xatlas_peak_rss,
                      "rays_traced": summary.rays_traced, "texels": summary.texels,
                      "lightmap": list(summary.lightmap), "pages": summary.pages,
                      "utilisation": summary.utilisation, "page_utilisation": summary.page_utilisation,
                      "bake_rays_per_second": summary.rays_per_second}))
    return 0


def measure(folder: Path, triangles: int, texels: float, rays: int, max_page_size: int,
            foliage_at: str = "vertices") -> dict:
    manifest = write_level(folder, triangles, texels, rays_per_texel=rays, max_page_size=max_page_size,
                           foliage_at=foliage_at)
    figures = measure_manifest(manifest, folder, rays)
    figures["triangles"] = triangles
    figures["requested_texels"] = texels
    return figures


def measure_manifest(manifest: Path, folder: Path, rays: int) -> dict:
    """One cook of `manifest` in a fresh process (its stage cache in `folder`, every stage
    computed) and its raw-Embree reference at `rays` rays a texel."""
    folder.mkdir(parents=True, exist_ok=True)
    output = folder / "level.prtb"
    start = time.perf_counter()
    with open(folder / "stdout", "w") as stdout, open(folder / "stderr", "w") as stderr:
        child = subprocess.Popen([sys.executable, "-m", "prt.bench.scaling", "--one", str(manifest), str(output)],
                                 stdout=stdout, stderr=stderr)
        _, status, usage = os.wait4(child.pid, 0)  # the child's own rusage: its peak resident memory
        child.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait for it again
    if child.returncode != 0:
        raise SystemExit(f"prt-bench scaling: the cook of {manifest} failed:\n{(folder / 'stderr').read_text()}")
    figures = json.loads((folder / "stdout").read_text().strip().splitlines()[-1])
    figures["wall_seconds"] = time.perf_counter() - start
    figures["peak_rss_bytes"] = int(usage.ru_maxrss) * 1024  # Linux reports KiB
    figures["triangles"] = _triangles(output)
    # in a process of its own too: this one stays small, because a child's ru_maxrss starts from
    # the resident size of the process it was forked from
    raw = subprocess.run([sys.executable, "-m", "prt.bench.scaling", "--raw", str(output), str(rays)],
                         capture_output=True, text=True, check=True)
    figures["raw_embree_rays_per_second"] = float(raw.stdout.strip().splitlines()[-1])
    figures["efficiency"] = (figures["rays_traced"] / figures["seconds"]) / figures["raw_embree_rays_per_second"]
    return figures


def _triangles(bundle_path: Path) -> int:
    """The bundle's triangle count, from its chunk table alone (mapped, not read: this process
    stays small, see measure_manifest)."""
    import mmap

    from ..bundle import parse_layout

    with open(bundle_path, "rb") as stream, mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as mapped:
        return int(parse_layout(memoryview(mapped)).chunks[b"INDX"].rows)


def median_run(repeats: list[dict]) -> dict:
    """The run of median efficiency (the lower one of an even count), with every run's
    efficiency, cook time and raw-Embree rate beside its own."""
    chosen = sorted(repeats, key=lambda figures: figures["efficiency"])[(len(repeats) - 1) // 2]
    if len(repeats) > 1:
        chosen = dict(chosen, runs=[{name: figures[name] for name in
                                     ("efficiency", "seconds", "raw_embree_rays_per_second")} for figures in repeats])
    return chosen


def _raw_embree(bundle_path: Path, rays: int) -> float:
    from ..baker import raw_occlusion_throughput
    from ..bundle import format as fmt
    from ..bundle import read_bundle

    bundle = read_bundle(bundle_path)
    paging, size = {}, bundle.lightmap_size
    if bundle.page is not None:  # the first page's texels, every triangle occluding, as its bake traced
        pages = bundle.page[bundle.indices[:, 0]].astype(np.uint32)
        if bundle.representation_sets is not None:  # the lightmap set's; a vertex set's triangles only occlude
            size = bundle.representation_sets[0].lightmap_size
            in_lightmap = np.zeros(len(bundle.indices), bool)
            for record in bundle.submeshes[bundle.submeshes["representation_set"] == 0]:
                in_lightmap[record["first_triangle"]:record["first_triangle"] + record["triangle_count"]] = True
            pages = np.where(in_lightmap, pages, np.uint32(fmt.MAX_LIGHTMAP_PAGES))
        paging = {"triangle_pages": pages, "page": 0}
    result = raw_occlusion_throughput(bundle.positions, bundle.normals, bundle.uv1, bundle.indices,
                                      lightmap_size=size, rays_per_texel=rays, **paging)
    return float(result["rays_per_second"])


def _table(rows: list[dict], title: str) -> None:
    print(title)
    print(f"  {'triangles':>10s} {'texels':>10s} {'pages':>5s} {'util':>5s} " +
          " ".join(f"{s:>8s}" for s in STAGES) + f" {'total s':>8s} {'peak MiB':>9s} {'eff':>5s}")
    for row in rows:
        stages = " ".join(f"{row['stage_seconds'].get(s, 0.0):8.2f}" for s in STAGES)
        rss = row["peak_rss_bytes"] / 2**20
        print(f"  {row['triangles']:10,d} {row['texels']:10,d} {row['pages']:5d} {row['utilisation']:5.2f} {stages} "
              f"{row['seconds']:8.2f} {rss:9.0f} {100 * row['efficiency']:4.0f}%")


def _slopes(rows: list[dict], x: str) -> dict:
    """Least-squares slope of log(time) against log(x) per stage (1 = linear growth)."""
    xs = np.log([row[x] for row in rows])
    result = {}
    for stage in (*STAGES, "total"):
        ys = [row["seconds"] if stage == "total" else row["stage_seconds"].get(stage, 0.0) for row in rows]
        if len(rows) > 1 and min(ys) > 0:
            result[stage] = float(np.polyfit(xs, np.log(ys), 1)[0])
    return result


def _chart(path: Path, by_triangles: list[dict], by_texels: list[dict], caption: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for axis, rows, key, label in ((axes[0], by_triangles, "triangles", "triangles"),
                                   (axes[1], by_texels, "texels", "covered lightmap texels")):
        xs = [row[key] for row in rows]
        for stage in ("unwrap", "bake", "import", "total"):
            ys = [row["seconds"] if stage == "total" else row["stage_seconds"].get(stage, 0.0) for row in rows]
            axis.plot(xs, ys, marker="o", label=stage, linewidth=2.2 if stage == "total" else 1.4)
        totals = [row["seconds"] for row in rows]
        axis.plot(xs, [totals[0] * x / xs[0] for x in xs], color="grey", linestyle=":", label="linear from the first")
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # minor labels collide
        axis.set_xlabel(label)
        axis.set_ylabel("wall time (s)")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=8, loc="upper left")
    axes[0].set_title("against triangles (texels fixed)")
    axes[1].set_title("against texels (triangles fixed)")
    figure.text(0.5, 0.01, caption, ha="center", fontsize=8)
    figure.tight_layout(rect=(0, 0.05, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    print(f"wrote {path}")


def _one_manifest(args, machine: str) -> int:
    """--manifest: the scene cooked --repeat times, the median-efficiency row and every run."""
    from ..cook.manifest import load_manifest
    from ..cook.errors import CookError

    try:
        rays = load_manifest(args.manifest).rays_per_texel
    except CookError as error:
        raise SystemExit(f"prt-bench scaling: {error}") from None
    with tempfile.TemporaryDirectory() as scratch:
        print(f"cooking {args.manifest} {args.repeat} time(s) ...", flush=True)
        repeats = [measure_manifest(args.manifest.resolve(), Path(scratch) / f"run-{number}", rays)
                   for number in range(args.repeat)]
    row = median_run(repeats)
    _table([row], f"{args.manifest} (efficiency of each cook: " +
           ", ".join(f"{figures['efficiency']:.0%}" for figures in repeats) + "; the median's row):")
    if args.json:
        write_json(args.json, {"machine": machine, "manifest": str(args.manifest), "rays_per_texel": rays,
                               "median": row, "runs": repeats})
    return 0


def _numbers(text: str) -> list[int]:
    return [int(float(value)) for value in text.split(",") if value]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench scaling", description=__doc__)
    parser.add_argument("--triangles", type=_numbers, default=[10_000, 100_000, 1_000_000],
                        help="triangle counts of the first sweep (comma-separated)")
    parser.add_argument("--texels", type=_numbers, default=[100_000, 1_000_000, 4_000_000],
                        help="texel counts of the second sweep")
    parser.add_argument("--fixed-texels", type=int, default=1_000_000, help="texels of the triangle sweep")
    parser.add_argument("--fixed-triangles", type=int, default=100_000, help="triangles of the texel sweep")
    parser.add_argument("--rays", type=int, default=128, help="rays per texel")
    parser.add_argument("--max-page-size", type=int, default=2048, help="lightmap.max_page_size of the level")
    parser.add_argument("--foliage-at", choices=("vertices", "texels"), default="vertices",
                        help="where the level's vegetation stores its visibility (default: vertices)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="cooks of each level (each with its own raw-Embree run): the table shows the one of "
                             "median efficiency, the JSON every run's (this VM's speed moves between runs)")
    parser.add_argument("--manifest", type=Path, default=None,
                        help="cook this scene manifest instead of the generated levels (--repeat times; a model's "
                             "cook time per stage, utilisation, peak memory and efficiency)")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--chart", type=Path, default=None, help="write the log-log chart (PNG; needs matplotlib)")
    parser.add_argument("--replot", type=Path, default=None, metavar="JSON",
                        help="draw --chart from an earlier run's --json instead of cooking")
    parser.add_argument("--one", nargs=2, metavar=("MANIFEST", "OUTPUT"), help=argparse.SUPPRESS)
    parser.add_argument("--raw", nargs=2, metavar=("BUNDLE", "RAYS"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        return cook_one(*args.one)
    if args.raw:
        print(_raw_embree(Path(args.raw[0]), int(args.raw[1])))
        return 0
    if args.replot:
        earlier = json.loads(args.replot.read_text())
        _chart(args.chart or args.replot.with_suffix(".png"), earlier["by_triangles"], earlier["by_texels"],
               f"prt-bench scaling: generated level (terrain, buildings, vegetation), order 4, "
               f"K = {earlier['rays_per_texel']}; {earlier['machine']}")
        return 0
    machine = f"{platform.node() or 'machine'}, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}"
    if args.manifest:
        return _one_manifest(args, machine)
    runs: dict[tuple[int, int], dict] = {}
    with tempfile.TemporaryDirectory() as scratch:
        def run(triangles, texels):
            if (triangles, texels) not in runs:
                folder = Path(scratch) / f"level-{triangles}-{texels}"
                print(f"cooking a {triangles:,}-triangle level at {texels:,} texels ...", flush=True)
                repeats = [measure(folder, triangles, texels, args.rays, args.max_page_size, args.foliage_at)
                           for _ in range(args.repeat)]
                runs[(triangles, texels)] = median_run(repeats)
                _table([runs[(triangles, texels)]], "  done:" if args.repeat == 1 else
                       "  done (efficiency of each cook: " +
                       ", ".join(f"{figures['efficiency']:.0%}" for figures in repeats) + "; the median's row):")
            return runs[(triangles, texels)]

        by_triangles = [run(t, args.fixed_texels) for t in args.triangles]
        by_texels = [run(args.fixed_triangles, t) for t in args.texels]
    _table(by_triangles, f"against triangles, {args.fixed_texels:,} texels requested:")
    _table(by_texels, f"against texels, {args.fixed_triangles:,} triangles:")
    slopes = {"triangles": _slopes(by_triangles, "triangles"), "texels": _slopes(by_texels, "texels")}
    for sweep, values in slopes.items():
        print(f"log-log slope against {sweep} (1 = linear): " +
              ", ".join(f"{stage} {value:.2f}" for stage, value in values.items()))
    if args.chart:
        _chart(args.chart, by_triangles, by_texels,
               f"prt-bench scaling: generated level (terrain, buildings, vegetation), order 4, K = {args.rays}; "
               f"{machine}")
    if args.json:
        write_json(args.json, {"machine": machine, "rays_per_texel": args.rays, "foliage_at": args.foliage_at,
                               "by_triangles": by_triangles,
                               "by_texels": by_texels, "slopes": slopes})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
