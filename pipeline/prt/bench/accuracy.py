"""prt-bench accuracy: error against the Monte Carlo ground truth versus frame cost and memory.

The house (or --scene) is cooked at raw visibility orders 3, 4 and 6 and PCA 12 and 24
(order 6); each is drawn at --size from the scene's camera under the Preetham sky at
--hours (45N, midsummer, T = 3) and compared pixel for pixel with prt.ground_truth's
reference of the same pixels (exact visibility, normal-mapped cosine, the sky image and
the sun disc; --samples iterations per pixel). Settings: the default (cosine order 3,
Hann-windowed sun) for every variant; for raw order 4 also cosine order 5 and the sun
unwindowed and non-negatively windowed, and the baselines: unshadowed (order-3
irradiance), ambient occlusion x unshadowed and classic PRT (ours with the geometric
normal: no normal-map detail in the shading).
Errors over the drawn pixels: relative RMSE (√(Σ d²/Σ truth²)), the same with the
reference's variance removed (√((Σ d² − Σ σ²)/Σ truth²), since E[d²] adds σ²), PSNR against
the largest reference value, and the 99th percentile of |d| relative to the reference's
mean; the reference's own noise is reported beside them (its relative RMS standard error). Frame
cost: median draw + glFinish of --frames frames at --time-size, drawn alternately with the
unshadowed baseline on the same bundle, as the ratio of the two medians (CPU wall clock:
llvmpipe here). Memory: visibility
bytes per lightmap texel. --probe EXR adds a column lit by that probe (its exact SH projection
for the runtime, its image for the reference; sun windows do not apply; with the analytic or
shadow-mapped sun of --sweep sun, its dominant light, prt.lighting.extract_sun, is drawn that
way and the rest projected). Writes --json and
a chart of the sky columns (--chart, matplotlib). --sweep rays bakes raw order 4 with 16 to
1,024 rays per texel and --sweep pca compresses order 4 to M = 1..16 components, each charted
against its parameter (where the bake's noise and PCA's truncation start to show); --sweep
storage compares float16 with float32 visibility and --sweep normals scales every normal
map (0 to 4 times), pushing shading normals towards and past the geometric horizon; --sweep
density bakes the lightmap at 3 to 24 texels per metre (thin occluders and contact shadows
against memory); --sweep sun draws each method with the sun in the SH (Hann-windowed), with
the analytic sun (the dome alone in the SH, the sun per pixel: Renderer.set_sun) at cosine
orders 3, 5 and 7, and with the sun's shadow map (2048 texels a side) for its shadow, and
prints how far the cut cosine biases an unoccluded up-facing surface either way; --sweep lh
draws raw orders 4 and 6 with the LH table as a dual paraboloid (2R x R texels), an
octahedral map (R x R), a cube map (3R x 2R) and latitude-longitude (2R x R), with the
table's bytes and its update time. --bounces N gives the
reference N diffuse bounces over the bundle's own albedo (colour x texture); --indirect N
cooks every variant with N bounces of baked indirect light (format 1.3) and draws each
setting with it (", + indirect") and without."""

from __future__ import annotations

import argparse
import platform
import time
import tempfile
from pathlib import Path

import numpy as np

from .. import ground_truth as gt
from ..bundle import BundleReader
from ..lighting import (LUMINANCE, SUN_SOLID_ANGLE, extract_sun, read_probe, sky_lighting, sun_direction,
                        sun_radiance)
from ..render import EQUAL_TEXEL_RESOLUTION, Renderer, bundle_view, frame_ms
from ..sh import (clamped_cosine_zonal, latlong_directions, latlong_row_solid_angles, project_latlong,
                  zonal_rotate)
from .common import REPOSITORY, write_json
from ..cook.variants import variant_manifest
from ..cook import cook

# (label, visibility order, PCA components, variant_manifest options) per --sweep
VARIANTS = {
    "methods": [("raw order 3", 3, 0, {}), ("raw order 4", 4, 0, {}), ("raw order 6", 6, 0, {}),
                ("PCA 12", 6, 12, {}), ("PCA 24", 6, 24, {})],
    "rays": [(f"raw order 4, K = {k}", 4, 0, {"rays_per_texel": k}) for k in (16, 32, 64, 128, 256, 1024)],
    "pca": [(f"PCA {m} (order 4)", 4, m, {}) for m in (1, 2, 4, 8, 12, 16)],
    "storage": [(f"raw order {n}, {storage}", n, 0, {"storage": storage})
                for n in (4, 6) for storage in ("float16", "float32")],
    "normals": [(f"raw order 4, normal strength {s:g}", 4, 0, {"normal_strength": s}) for s in (0.0, 1.0, 2.0, 4.0)],
    "density": [(f"raw order 4, {d:g} texels/m", 4, 0, {"texels_per_metre": d}) for d in (3.0, 6.0, 12.0, 24.0)],
    "sun": [("raw order 3", 3, 0, {}), ("raw order 4", 4, 0, {}), ("raw order 6", 6, 0, {}),
            ("PCA 12", 6, 12, {}), ("PCA 24", 6, 24, {})],
    "lh": [("raw order 4", 4, 0, {}), ("raw order 6", 6, 0, {})],
}
SWEPT = {"rays": "rays_per_texel", "pca": "pca_components", "normals": "normal_strength",
         "density": "texels_per_metre"}


def settings_for(name: str, sweep: str) -> list[tuple[str, str, int, str]]:
    """(label, method, cosine order, sun window) drawn for a variant."""
    method = "pca" if name.startswith("PCA") else "raw"
    if sweep == "lh":  # the LH table's parameterisations, in the renderer (the window field names it), at
        # R = 32 and at equal texel counts (prt.render.EQUAL_TEXEL_RESOLUTION)
        tables = ("dual_paraboloid", "octahedral", "cube_map", "latitude_longitude")
        rows = [(f"{name}, {table}", method, 3, f"hann:{table}:32") for table in tables]
        return rows + [(f"{name}, {table}, R = {EQUAL_TEXEL_RESOLUTION[table]} (equal texels)", method, 3,
                        f"hann:{table}:{EQUAL_TEXEL_RESOLUTION[table]}")
                       for table in tables if EQUAL_TEXEL_RESOLUTION[table] != 32]
    if sweep == "sun":  # the sun in the SH (Hann-windowed) against the analytic sun, at each cosine order
        rows = [(f"{name}, sun in the SH", method, 3, "hann")]
        rows += [(f"{name}, analytic sun, N_H {n}", method, n, "analytic") for n in (3, 5, 7)]
        rows += [(f"{name}, shadow-mapped sun", method, 3, "shadow_map")]
        if name == "raw order 4":
            rows += [("unshadowed, analytic sun", "unshadowed", 3, "analytic"),
                     ("classic PRT (order 4), analytic sun", "classic_prt", 3, "analytic")]
        return rows
    rows = [(name, method, 3, "hann")]
    if name == "raw order 4" and sweep == "methods":
        rows += [(f"{name}, N_H 5", method, 5, "hann"), (f"{name}, sun unwindowed", method, 3, "none"),
                 (f"{name}, non-negative sun", method, 3, "nonnegative"), ("unshadowed", "unshadowed", 3, "hann"),
                 ("AO x unshadowed (order 4)", "ambient_occlusion", 3, "hann"),
                 ("classic PRT (order 4)", "classic_prt", 3, "hann")]
    return rows


def errors(image: np.ndarray, truth: np.ndarray, error: np.ndarray) -> dict:
    d = image - truth
    # E[d²] = (runtime - S)² + σ²: the reference's own variance, subtracted, leaves the runtime's error
    debiased = max(float((d ** 2).sum() - (error ** 2).sum()), 0.0)
    return {"relative_rmse": float(np.sqrt((d ** 2).sum() / (truth ** 2).sum())),
            "relative_rmse_noise_removed": float(np.sqrt(debiased / (truth ** 2).sum())),
            "psnr_db": float(10 * np.log10(truth.max() ** 2 / max((d ** 2).mean(), 1e-30))),
            "p99_relative": float(np.percentile(np.abs(d), 99) / truth.mean()),
            "reference_relative_noise": float(np.sqrt((error ** 2).sum() / (truth ** 2).sum()))}


def view(renderer, path: Path, width: int, height: int) -> None:
    renderer.set_camera(bundle_view(str(path), aspect=width / height).camera())


SHADOW_MAP = 2048  # texels per side of the sun's shadow map (window "shadow_map")


def set_sky(renderer, hour: float, cosine_order: int, window: str) -> None:
    """The Preetham sky at `hour`: its sun in the SH under `window`, or with window
    "analytic" the dome alone in the SH and the sun through Renderer.set_sun ("shadow_map":
    with the sun's shadow map, SHADOW_MAP texels a side)."""
    window, _, table = window.partition(":")
    table, _, resolution = table.partition(":")
    renderer.lh_parameterization = table or "dual_paraboloid"
    renderer.lh_resolution = int(resolution or 32)
    renderer.cosine_order = cosine_order
    renderer.sun_shadow_map = SHADOW_MAP if window == "shadow_map" else 0
    analytic = window in ("analytic", "shadow_map")
    renderer.set_lighting(sky_lighting(renderer.lighting_order, hour=hour, sun_window="none" if analytic else window,
                                       sun=not analytic).astype(np.float32))
    if analytic:
        renderer.set_sun(direction=tuple(sun_direction(hour=hour)),
                         irradiance=tuple(SUN_SOLID_ANGLE * sun_radiance(hour=hour)))
    else:
        renderer.clear_sun()


def cosine_bias(hours, cosine_orders=(3, 5, 7)) -> list[dict]:
    """Unoccluded up-facing shading as a fraction of exact, with the cosine cut at N_H: the
    whole sky (sun included) in the SH, against the dome alone in the SH plus the analytic
    sun (exact for the sun). Exact: ∫ L max(y, 0) dω over the sky image and the sun disc;
    SH: Σ_k L_k h_k(up) with L projected to order N_H (the product is then exact)."""
    rows = []
    for hour in hours:
        sky = gt.sky(hour=hour)
        height, width = sky.environment.shape[:2]
        up = latlong_directions(height, width)[..., 1]  # the y_up frame's
        weight = np.asarray(latlong_row_solid_angles(height, width))[:, None] * np.maximum(up, 0.0)
        dome = (sky.environment.astype(np.float64) * weight[..., None]).sum(axis=(0, 1))
        sun = sky.sun_irradiance * max(float(sky.sun_direction[1]), 0.0)
        exact = (dome + sun) @ LUMINANCE
        row = {"hour": hour}
        for n in cosine_orders:
            h = zonal_rotate(clamped_cosine_zonal(n), np.array([[0.0, 1.0, 0.0]]))[0]
            whole = sky_lighting(n, hour=hour, sun_window="none") @ LUMINANCE
            alone = project_latlong(sky.environment, n, frame="y_up") @ LUMINANCE
            row[f"whole in the SH, N_H {n}"] = float(h @ whole / exact)
            row[f"analytic sun, N_H {n}"] = float((h @ alone + sun @ LUMINANCE) / exact)
        rows.append(row)
    return rows


class ProbeSource:
    """A light probe as both the runtime's SH (its exact projection) and the reference's image."""

    def __init__(self, path: Path):
        self.name = f"probe {path.stem}"
        self.image = read_probe(path, warn=False).image
        self.lighting = gt.Lighting(self.image)
        self.sun = extract_sun(self.image)

    def set(self, renderer, cosine_order: int, window: str = "hann") -> None:
        """All of the probe in the SH; with window "analytic" or "shadow_map" its dominant
        light (extract_sun), when it has one, drawn by Renderer.set_sun and the rest in the SH."""
        renderer.cosine_order = cosine_order
        renderer.sun_shadow_map = SHADOW_MAP if window == "shadow_map" else 0
        analytic = window in ("analytic", "shadow_map") and self.sun is not None
        image = self.sun.image if analytic else self.image
        renderer.set_lighting(project_latlong(image, renderer.lighting_order, frame="y_up").astype(np.float32))
        if analytic:
            renderer.set_sun(direction=tuple(self.sun.direction), irradiance=tuple(self.sun.irradiance))
        else:
            renderer.clear_sun()


def sweep_chart(path: Path, rows: list[dict], sweep: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    key = SWEPT[sweep]
    figure, axis = plt.subplots(figsize=(6, 4))
    for name in rows[0]["lightings"]:
        axis.plot([row[key] for row in rows], [row["lightings"][name]["relative_rmse_noise_removed"] for row in rows],
                  marker="o", label=name)
    if sweep in ("rays", "pca", "density"):
        axis.set_xscale("log", base=2)
    values = [row[key] for row in rows]
    axis.set_xticks(values, [f"{v:g}" for v in values])
    axis.set_xlabel({"rays": "rays per texel (bake)", "pca": "PCA components M (visibility order 4)",
                     "normals": "normal-map strength (every material; 1 = as authored)",
                     "density": "lightmap texels per metre"}[sweep])
    axis.set_ylabel("relative RMSE vs Monte Carlo")
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    print(f"wrote {path}")


def chart(path: Path, rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (cost, memory) = plt.subplots(1, 2, figsize=(11, 4.2))
    for row in rows:
        error = row["mean_relative_rmse"]
        marker = {"pca": "s", "raw": "o"}.get(row["method"], "^")  # triangles: the baselines
        cost.scatter(row["frame_ratio"], error, marker=marker)
        cost.annotate(row["label"], (row["frame_ratio"], error), fontsize=7, xytext=(4, 2), textcoords="offset points")
        if row["method"] in ("raw", "pca") and row["cosine_order"] == 3 and row["sun_window"] == "hann":
            memory.scatter(row["bytes_per_texel"], error, marker=marker)
            memory.annotate(row["label"], (row["bytes_per_texel"], error), fontsize=7, xytext=(4, 2),
                            textcoords="offset points")
    cost.set_xlabel("frame time / unshadowed (llvmpipe)")
    memory.set_xlabel("visibility bytes per lightmap texel")
    for axis in (cost, memory):
        axis.set_ylabel("relative RMSE vs Monte Carlo (sky, mean over hours)")
        axis.grid(alpha=0.3)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    print(f"wrote {path}")


def sun_chart(path: Path, rows: list[dict], title: str) -> None:
    """--sweep sun: error against the stored bytes a texel (visibility, plus the bounced
    light's with --indirect) for each sun treatment, with and without baked bounces, the
    Pareto front drawn and its points labelled (cosine order 3 only)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    treatments = {"sun in the SH": "tab:red", "analytic sun": "tab:blue", "shadow-mapped sun": "tab:green"}
    points = []
    for row in rows:
        treatment = next((name for name in treatments if name in row["label"]), None)
        if treatment is None or row["cosine_order"] != 3:
            continue
        stored = row["bytes_per_texel"] + row.get("indirect_bytes_per_texel", 0.0)
        representation = row["label"].split(",")[0].replace("raw order", "raw")
        points.append((stored, row["mean_relative_rmse"], treatment, bool(row.get("indirect")), representation,
                       row["method"]))
    figure, axis = plt.subplots(figsize=(7.5, 4.6))
    for stored, error, treatment, bounced, _, method in points:
        colour = treatments[treatment]
        axis.scatter(stored, error, marker="s" if method == "pca" else "o", s=36, edgecolors=colour,
                     facecolors=colour if bounced else "none", linewidths=1.3)
    front, best = [], float("inf")
    for point in sorted(points, key=lambda p: (p[0], p[1])):
        if point[1] < best:
            front.append(point)
            best = point[1]
    axis.plot([p[0] for p in front], [p[1] for p in front], color="0.4", linewidth=1, linestyle="--", zorder=0,
              label="Pareto front")
    for number, (stored, error, _, bounced, representation, _) in enumerate(front):
        axis.annotate(representation + (" + bounces" if bounced else ""), (stored, error), fontsize=7,
                      xytext=(6, 6 + 9 * (number % 2)), textcoords="offset points")
    for treatment, colour in treatments.items():
        axis.scatter([], [], marker="o", edgecolors=colour, facecolors=colour, label=f"{treatment}, + bounces")
        axis.scatter([], [], marker="o", edgecolors=colour, facecolors="none", label=f"{treatment}")
    axis.scatter([], [], marker="o", edgecolors="0.3", facecolors="none", label="raw visibility (circles)")
    axis.scatter([], [], marker="s", edgecolors="0.3", facecolors="none", label="PCA (squares)")
    axis.set_xlim(-5, max(p[0] for p in points) * 1.18 + 5)
    axis.set_xlabel("stored bytes per lightmap texel (visibility + bounced light)")
    axis.set_ylabel("relative RMSE vs Monte Carlo with bounces\n(sky, mean over the hours)")
    axis.set_title(title, fontsize=9)
    axis.set_ylim(bottom=0)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=7, ncol=2, loc="upper right")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    print(f"wrote {path}")


def main(argv: list[str] | None = None) -> int:
    root = REPOSITORY
    parser = argparse.ArgumentParser(prog="prt-bench accuracy", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", type=Path, default=root / "assets" / "scenes" / "house.toml")
    parser.add_argument("--size", default="320x180", help="compared image size")
    parser.add_argument("--time-size", default="640x360", help="frame-time image size")
    parser.add_argument("--hours", type=float, nargs="+", default=[7.0, 12.0, 17.0])
    parser.add_argument("--probe", type=Path, action="append", default=[],
                        help="also light with this lat-long EXR probe (repeatable; sun windows do not apply)")
    parser.add_argument("--samples", type=int, default=512, help="ground-truth iterations per pixel (2 rays each)")
    parser.add_argument("--bounces", type=int, default=0,
                        help="diffuse bounces in the reference, over the bundle's own albedo (0: direct light only, "
                             "what every method models)")
    parser.add_argument("--indirect", type=int, default=0,
                        help="cook every variant with [indirect] bounces = N and draw each setting with and "
                             "without its bounced light (\", + indirect\" rows); pair with --bounces")
    parser.add_argument("--frames", type=int, default=9)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--chart", type=Path, default=None, help="PNG: error vs frame cost and vs memory")
    parser.add_argument("--sweep", default="methods", choices=sorted(VARIANTS),
                        help="methods (default): every method and baseline; rays: raw order 4 baked with 16..1024 "
                             "rays per texel; pca: PCA M = 1..16 at order 4; storage: float16 against float32 "
                             "visibility at orders 4 and 6; normals: normal maps at 0..4 times their strength; "
                             "density: the lightmap at 3..24 texels per metre; sun: the sun in the SH against "
                             "the analytic sun at N_H 3, 5, 7; lh: the LH table's dual paraboloid against the "
                             "octahedral, cube-map and latitude-longitude layouts")
    args = parser.parse_args(argv)
    if not 0 <= args.bounces <= 1024:
        parser.error("--bounces must be 0..1024")
    if not 0 <= args.indirect <= 64:
        parser.error("--indirect must be 0..64")
    if args.chart:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            parser.error("--chart needs matplotlib: pip install 'prt-normalmap[bench]'")
    width, height = (int(v) for v in args.size.split("x"))
    time_width, time_height = (int(v) for v in args.time_size.split("x"))
    renderer = Renderer(width=width, height=height)
    timer = Renderer(width=time_width, height=time_height)
    rows = []
    try:
        probes = [ProbeSource(path) for path in args.probe]
    except ValueError as error:
        parser.error(str(error))
    reference_cache: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as scratch:
        for name, order, components, options in VARIANTS[args.sweep]:
            manifest = variant_manifest(args.scene, Path(scratch), order, components, **options,
                                        indirect_bounces=args.indirect)
            bundle = manifest.with_suffix(".prtb")
            cook(manifest, bundle, quiet=True)
            reader = BundleReader(str(bundle))
            texels = reader.array("VMSK").size
            bytes_per_texel = reader.array("PCAW" if components else "VISR").nbytes / texels
            renderer.load_bundle(str(bundle))
            view(renderer, bundle, width, height)
            timer.load_bundle(str(bundle))
            view(timer, bundle, time_width, time_height)
            # one reference per distinct surface: variants that change only the visibility share it
            pixels = gt.surface(renderer, bundle)
            digest = pixels.digest()
            if digest not in reference_cache:
                lightings = {f"{hour:g}h": gt.sky(hour=hour) for hour in args.hours}
                lightings.update({probe.name: probe.lighting for probe in probes})
                albedo = gt.scene_albedo(bundle) if args.bounces else None
                reference_cache[digest] = {key: gt.render_surface(pixels, lighting, samples=args.samples,
                                                                  bounces=args.bounces, albedo=albedo)
                                           for key, lighting in lightings.items()}
            references = reference_cache[digest]
            drawn_settings = [(label + (", + indirect" if bounced else ""), method, cosine_order, window, bounced)
                              for label, method, cosine_order, window in settings_for(name, args.sweep)
                              for bounced in ((False, True) if args.indirect and method != "unshadowed" else (False,))]
            for label, method, cosine_order, window, bounced in drawn_settings:
                renderer.indirect = timer.indirect = bounced
                per_hour = {}
                for key, reference in references.items():
                    if key.startswith("probe "):
                        next(p for p in probes if p.name == key).set(renderer, cosine_order, window)
                    else:
                        set_sky(renderer, float(key[:-1]), cosine_order, window)
                    drawn = reference["drawn"]
                    per_hour[key] = errors(renderer.render_image(method)[drawn], reference["image"][drawn],
                                            reference["standard_error"][drawn])
                set_sky(timer, 12.0, cosine_order, window)
                medians = frame_ms(timer, [method, "unshadowed"], args.frames)
                ms, unshadowed_ms = medians[method], medians["unshadowed"]
                update_us = [timer.timings["lh_update_us"]]
                for _ in range(args.frames):  # the LH update alone, for the lh sweep's table costs
                    set_sky(timer, 12.0, cosine_order, window)
                    update_us.append(timer.timings["lh_update_us"])
                table = timer.lh_texture()
                row = {"label": label, "method": method, "visibility_order": order, "pca_components": components,
                       "rays_per_texel": options.get("rays_per_texel", 128),
                       "storage": options.get("storage", "float16"), "normal_strength": options.get("normal_strength"),
                       "texels_per_metre": options.get("texels_per_metre"), "lightmap_texels": texels,
                       "cosine_order": cosine_order, "sun_window": window,
                       "bytes_per_texel": 0.0 if method == "unshadowed" else bytes_per_texel,  # AO reads the visibility
                       "frame_ms": ms, "unshadowed_ms": unshadowed_ms, "frame_ratio": ms / unshadowed_ms,
                       "lh_parameterization": timer.lh_parameterization, "lh_resolution": timer.lh_resolution,
                       "lh_table_bytes": int(table.nbytes),
                       "lh_update_us": float(np.median(update_us)), "indirect": bounced,
                       "indirect_bytes_per_texel": reader.array("INDT").nbytes / texels if bounced else 0.0,
                       "lightings": per_hour,
                       "mean_relative_rmse": float(np.mean([e["relative_rmse"] for key, e in per_hour.items()
                                                            if not key.startswith("probe ")]))}
                rows.append(row)
                figures = "  ".join(f"{k} {e['relative_rmse']:.3f}/{e['psnr_db']:.1f}dB/{e['p99_relative']:.2f}"
                                    for k, e in per_hour.items())
                print(f"{label:32s} frame x{row['frame_ratio']:.2f}  {row['bytes_per_texel']:5.1f} B/texel  {figures}",
                      flush=True)
            renderer.cosine_order = 3
            timer.cosine_order = 3
    noise = max(e["reference_relative_noise"] for row in rows for e in row["lightings"].values())
    print(f"(columns per lighting: relative RMSE / PSNR / p99 of |error| over the mean; reference noise at most "
          f"{noise:.4f} relative RMS)")
    if args.sweep == "sun":
        bias = cosine_bias(args.hours)
        result_bias = {"cosine_bias": bias}
        for row in bias:
            print(f"{row['hour']:g} h: unoccluded up-facing shading / exact: " + ", ".join(
                f"{key} {value:.3f}" for key, value in row.items() if key != "hour"))
    else:
        result_bias = {}
    result = {**result_bias, "scene": str(args.scene), "size": [width, height], "time_size": [time_width, time_height],
              "sweep": args.sweep, "samples": args.samples, "bounces": args.bounces, "hours": args.hours,
              "probes": [str(p) for p in args.probe], "rows": rows, "reference_relative_noise_max": noise}
    if args.json:
        write_json(args.json, result)
    if args.chart:
        if args.sweep == "methods":
            chart(args.chart, rows)
        elif args.sweep in SWEPT:
            sweep_chart(args.chart, rows, args.sweep)
        elif args.sweep == "sun":
            sun_chart(args.chart, rows, f"{args.scene.stem}, {width}x{height}, {args.samples} iterations, reference "
                      f"with {args.bounces} bounces\n{platform.node() or 'this machine'}, {time.strftime('%Y-%m-%d')}")
        else:
            print(f"no chart for --sweep {args.sweep} (a table is the figure)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
