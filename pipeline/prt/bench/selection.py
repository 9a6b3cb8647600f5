"""prt-bench selection: the representation chosen against an error budget, and whether the
budget holds under lightings the selector did not see (docs/accuracy.md, "Representation
chosen against a budget").

Each --scenes manifest is cooked with `order = "auto"`, `pca_components = "auto"` and
--budget (its own lightmap, K = --rays), validated under the default selection lightings
(the sky dome at 7, 9.5, 12, 14.5 and 17 h, 45°N, midsummer). The same bake is then judged
again under held-out lightings: the sky dome at --held-out-hours at --held-out-latitude on
day --held-out-day, and the --held-out-probes (the cook's cache holds the bake, so only the
selection stage runs again). Reported per scene: the scene's choice and each mesh's own,
their bytes per lightmap texel against raw order 6 and against the manifest's own setting,
the error they add (see pipeline/prt/cook/representation.py) on the selection lightings and
on the held-out ones. Then the bundles as written are judged at the same --stored-points
points against the ground truth (prt.bench.stored): the per-mesh bundles (representation =
"per_mesh", format 1.2, and with pca_components = "cpca", clustered PCA among the choices,
format 1.4), the scene's choice, raw order 6, the manifest's own setting and raw order 8
(the floor), under both sets of lightings. Writes --json and a chart of error
against bytes per scene (the candidates, their Pareto front, the choices marked)."""

from __future__ import annotations

import argparse
import math
import tempfile
import tomllib
from pathlib import Path

import tomli_w

from ..atomic import atomic_write_text
from ..bundle import read_bundle
from ..cook import cook
from ..cook.variants import variant_data
from .common import REPOSITORY, write_json

SCENES = [REPOSITORY / "assets" / "scenes" / f"{name}.toml" for name in ("corner", "courtyard", "house")]
PROBES = [REPOSITORY / "assets" / "probes" / f"{name}.exr" for name in ("city", "forest")]


def auto_manifest(scene: Path, directory: Path, budget: float, rays: int, selection: dict | None) -> Path:
    data = variant_data(scene, 4, 0, rays_per_texel=rays)
    data["visibility"].update({"order": "auto", "pca_components": "auto", "error_budget": budget})
    del data["visibility"]["raw"]
    if selection:
        data["selection"] = selection
    path = directory / f"{scene.stem}_auto_{budget:g}.toml"
    atomic_write_text(path, tomli_w.dumps(data))
    return path


def manifest_bytes(scene: Path) -> int:
    """Bytes per texel of the manifest's own [visibility] (raw and PCA as it stores them)."""
    visibility = tomllib.loads(scene.read_text(encoding="utf-8")).get("visibility", {})
    order, components = visibility.get("order", 4), visibility.get("pca_components", 0)
    raw = visibility.get("raw", components == 0)
    return 8 * math.ceil(order * order / 4) * bool(raw) + 8 * math.ceil(components / 4)


def added_error(report: dict, label: str, per_mesh: list[str] | None = None) -> float:
    """The scene error of `label` (or of each mesh's own `per_mesh` label) in `report`:
    sqrt(Σ share e²) over its meshes."""
    if per_mesh is None:
        return next(c["error"] for c in report["scene"]["candidates"] if c["label"] == label)
    total = 0.0
    for row, chosen in zip(report["meshes"], per_mesh):
        total += row["texel_share"] * next(c["error"] for c in row["candidates"] if c["label"] == chosen) ** 2
    return math.sqrt(total)


def stored_validation(scene: Path, directory: Path, args, held_out: dict) -> dict:
    """What the bundles store, judged against the ground truth at the same points
    (prt.bench.stored): the per-mesh bundles (representation = "per_mesh", with
    pca_components = "auto" and with "cpca", which adds clustered PCA), the scene's
    choice, raw order 6, the manifest's own setting, and raw order 8 as the floor, under the
    selection's lightings and the held-out ones."""
    from ..cook.manifest import SELECTION_HOURS
    from ..cook.selection import selection_lightings
    from .stored import stored_errors, visibility_bytes

    variants = {"per mesh": {"order": "auto", "pca_components": "auto", "error_budget": args.budget,
                             "representation": "per_mesh"},
                "per mesh, CPCA": {"order": "auto", "pca_components": "cpca", "error_budget": args.budget,
                                   "representation": "per_mesh"},
                "scene's choice": {"order": "auto", "pca_components": "auto", "error_budget": args.budget},
                "raw order 6": {"order": 6, "pca_components": 0}, "raw order 8": {"order": 8, "pca_components": 0},
                "the manifest's": None}
    paths, bake_rays = {}, {}
    for name, visibility in variants.items():
        data = variant_data(scene, 4, 0, rays_per_texel=args.rays)
        if visibility is None:
            own = tomllib.loads(scene.read_text(encoding="utf-8")).get("visibility", {})
            data["visibility"] = {**own, "rays_per_texel": args.rays}
        else:
            data["visibility"].pop("raw", None)
            data["visibility"].update(visibility)
        manifest = directory / f"{scene.stem}_stored_{len(paths)}.toml"
        atomic_write_text(manifest, tomli_w.dumps(data))
        paths[name] = directory / f"{scene.stem}_stored_{len(paths)}.prtb"
        summary = cook(manifest, paths[name], cache_dir=directory / "cache")
        bake_rays[name] = summary.set_rays
    bundles = {name: read_bundle(path) for name, path in paths.items()}
    judged = {}
    for kind, selection in (("selection", {"hours": list(SELECTION_HOURS), "latitude": 45.0, "day_of_year": 172}),
                            ("held_out", held_out)):
        sh, truth, names = selection_lightings({"turbidity": 3.0, "sun": False, **selection,
                                                "probes": [Path(p) for p in selection.get("probes", [])]})
        judged[kind] = stored_errors(bundles, sh, truth, names, floor="raw order 8", count=args.stored_points)
    rows = []
    for name, path in paths.items():
        rows.append({"bundle": name, "visibility_bytes": visibility_bytes(path),
                     "set_bake_rays": bake_rays[name],
                     "error": judged["selection"][name]["worst"], "added": judged["selection"][name]["added"],
                     "added_standard_error": judged["selection"][name]["added_standard_error"],
                     "held_out_error": judged["held_out"][name]["worst"],
                     "held_out_added": judged["held_out"][name]["added"],
                     "held_out_added_standard_error": judged["held_out"][name]["added_standard_error"],
                     "held_out_worst_lighting": judged["held_out"][name]["worst_lighting"],
                     "errors_by_lighting": judged["selection"][name]["errors"]
                     | judged["held_out"][name]["errors"],
                     "added_by_lighting": judged["selection"][name]["added_by_lighting"]
                     | judged["held_out"][name]["added_by_lighting"]})
        print(f"  {scene.stem} stored, {name}: {rows[-1]['visibility_bytes']:,} bytes of visibility, adds "
              f"{100 * rows[-1]['added']:.2f}% ± {100 * rows[-1]['added_standard_error']:.2f} (held out "
              f"{100 * rows[-1]['held_out_added']:.2f}% ± {100 * rows[-1]['held_out_added_standard_error']:.2f}, "
              f"worst {rows[-1]['held_out_worst_lighting']})", flush=True)
    scene_lightmap = bundles["scene's choice"]
    texels = scene_lightmap.lightmap_size[0] * scene_lightmap.lightmap_size[1] * scene_lightmap.pages
    for row in rows:  # per texel of the scene's lightmap, to set beside the candidates' bytes per texel
        row["bytes_per_scene_texel"] = row["visibility_bytes"] / texels
    return {"points": judged["selection"]["points"], "bundles": rows, "scene_lightmap_texels": texels,
            "per_mesh_sets": bundles["per mesh"].metadata["representation_sets"],
            "per_mesh_cpca_sets": bundles["per mesh, CPCA"].metadata["representation_sets"]}


def run_scene(scene: Path, directory: Path, args) -> dict:
    path = auto_manifest(scene, directory, args.budget, args.rays, None)
    output = directory / f"{scene.stem}.prtb"
    summary = cook(path, output, cache_dir=directory / "cache")
    report = read_bundle(output).metadata["selection"]
    held_out = {"hours": args.held_out_hours, "latitude": args.held_out_latitude, "day_of_year": args.held_out_day,
                "probes": [str(p) for p in args.held_out_probes]}
    held_path = auto_manifest(scene, directory, args.budget, args.rays, held_out)
    cook(held_path, directory / f"{scene.stem}_held_out.prtb", cache_dir=directory / "cache")
    held = read_bundle(directory / f"{scene.stem}_held_out.prtb").metadata["selection"]
    choice = report["scene"]["choice"]
    mesh_choices = [row["choice"] for row in report["meshes"]]
    row = {
        "scene": scene.stem, "budget": args.budget, "choice": choice,
        "bytes_per_texel": report["scene"]["bytes_per_texel"],
        "per_mesh_bytes_per_texel": report["per_mesh_bytes_per_texel"],
        "raw_order_6_bytes_per_texel": report["raw_order_6_bytes_per_texel"],
        "manifest_bytes_per_texel": manifest_bytes(scene),
        "error": added_error(report, choice), "worst_mesh_error": report["scene"]["worst_mesh_error"],
        "per_mesh_error": added_error(report, "", mesh_choices),
        "held_out_error": added_error(held, choice), "held_out_per_mesh_error": added_error(held, "", mesh_choices),
        "held_out_lightings": held["lightings"], "lightings": report["lightings"],
        "selection_seconds": summary.stage_seconds.get("selection", 0.0),
        "bake_seconds": summary.stage_seconds.get("bake", 0.0),
        "mesh_choices": [{"mesh": r["mesh"], "choice": r["choice"], "texel_share": r["texel_share"],
                          "error": r["choice_error"], "floor": r["floor"]} for r in report["meshes"]],
        "candidates": report["scene"]["candidates"],
    }
    if args.stored_points:
        row["stored"] = stored_validation(scene, directory, args, held_out)
    print(f"{scene.stem}: {choice} ({row['bytes_per_texel']} B/texel; per mesh {row['per_mesh_bytes_per_texel']:.1f}; "
          f"raw order 6 {row['raw_order_6_bytes_per_texel']}; the manifest's {row['manifest_bytes_per_texel']}) "
          f"adds {100 * row['error']:.2f}% (held out {100 * row['held_out_error']:.2f}%), per mesh "
          f"{100 * row['per_mesh_error']:.2f}% (held out {100 * row['held_out_per_mesh_error']:.2f}%); "
          f"selection {row['selection_seconds']:.1f} s, bake {row['bake_seconds']:.1f} s", flush=True)
    return row


def chart(path: Path, rows: list[dict], caption: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    columns = min(len(rows), 2)
    lines = -(-len(rows) // columns)
    figure, axes = plt.subplots(lines, columns, figsize=(6.4 * columns, 4.6 * lines), squeeze=False)
    for axis in axes.flat[len(rows):]:
        axis.set_visible(False)
    for axis, row in zip(axes.flat, rows):
        points = sorted((c["bytes_per_texel"], 100 * c["error"], c["label"]) for c in row["candidates"])
        raw = [p for p in points if p[2].startswith("raw")]
        pca = [p for p in points if p[2].startswith("PCA")]
        axis.scatter([p[0] for p in pca], [p[1] for p in pca], s=12, color="tab:blue", alpha=0.5,
                     label="PCA M of order N")
        axis.scatter([p[0] for p in raw], [p[1] for p in raw], s=22, color="tab:orange", marker="s",
                     label="raw order N")
        front, best = [], math.inf
        for point in points:
            if point[1] < best:
                front.append(point)
                best = point[1]
        axis.step([p[0] for p in front], [p[1] for p in front], where="post", color="black", lw=1, label="Pareto front")
        axis.axhline(100 * row["budget"], color="tab:red", ls="--", lw=1, label=f"budget {100 * row['budget']:g}%")
        axis.scatter([row["bytes_per_texel"]], [100 * row["error"]], s=120, facecolors="none", edgecolors="tab:red",
                     lw=2, label=f"scene's choice: {row['choice']}")
        axis.scatter([row["per_mesh_bytes_per_texel"]], [100 * row["per_mesh_error"]], s=120, marker="*",
                     color="tab:green", label="a choice per mesh (mean bytes)")
        written = {entry["bundle"]: entry for entry in row.get("stored", {}).get("bundles", [])}
        for name, colour, marker in (("per mesh", "tab:green", "D"), ("per mesh, CPCA", "tab:purple", "P"),
                                     ("scene's choice", "tab:red", "D")):
            if name in written and written[name]["added"] > 0:
                entry = written[name]
                axis.errorbar([entry["bytes_per_scene_texel"]], [100 * entry["added"]],
                              yerr=[[min(100 * entry["added_standard_error"], 0.9 * 100 * entry["added"])],
                                    [100 * entry["added_standard_error"]]], fmt=marker, mfc="none", color=colour,
                              ms=8, capsize=3, label=f"{name} as written (over raw order 8 as written)")
        axis.set_xscale("log", base=2)
        axis.set_yscale("log")
        axis.xaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
        axis.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
        axis.yaxis.set_minor_formatter(FuncFormatter(lambda value, _: f"{value:g}" if str(f"{value:g}")[0] in "2357"
                                                     else ""))
        axis.set_xlabel("visibility bytes per lightmap texel")
        axis.set_ylabel("error added to the shading (% relative RMSE)")
        axis.set_title(row["scene"])
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=7, loc="best")
    figure.text(0.5, 0.005, caption, ha="center", fontsize=8)
    figure.tight_layout(rect=(0, 0.03, 1, 1))
    figure.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench selection", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", type=Path, nargs="+", default=SCENES)
    parser.add_argument("--budget", type=float, default=0.05)
    parser.add_argument("--rays", type=int, default=128, help="rays per texel of the bake")
    parser.add_argument("--held-out-hours", type=float, nargs="+", default=[8.0, 10.5, 13.5, 16.0])
    parser.add_argument("--held-out-latitude", type=float, default=30.0)
    parser.add_argument("--held-out-day", type=float, default=80.0)
    parser.add_argument("--held-out-probes", type=Path, nargs="*", default=PROBES)
    parser.add_argument("--stored-points", type=int, default=1024,
                        help="points at which the written bundles are judged against the ground truth (0: skip)")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--chart", type=Path)
    parser.add_argument("--caption", default="", help="machine and date for the chart's caption")
    parser.add_argument("--replot", type=Path, metavar="JSON", help="draw --chart from an earlier run's --json")
    args = parser.parse_args(argv)
    if args.replot:
        import json

        chart(args.chart, json.loads(args.replot.read_text())["rows"], args.caption)
        return 0
    with tempfile.TemporaryDirectory() as folder:
        rows = [run_scene(scene, Path(folder), args) for scene in args.scenes]
    if args.json:
        write_json(args.json, {"rows": rows})
    if args.chart:
        chart(args.chart, rows, args.caption)
    return 0
