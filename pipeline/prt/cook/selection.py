"""The cooker's representation-selection stage (manifest `order = "auto"` and/or
`pca_components = "auto"`): the candidates of representation.py judged on the reference
bake, per mesh and for the scene.

The bundle carries one representation for the whole lightmap, so the scene's choice is
the cheapest candidate whose scene error is within the budget: the root of the texel-
weighted mean of the meshes' squared errors, e_scene² = Σ_m share_m e_m² (share: the
mesh's fraction of the lightmap texels), so that a mesh counts by its texels, not by its
brightness (a dark room's large relative error does not decide the whole level, and the
worst mesh is reported beside it). Its PCA bases are fitted on the samples of all meshes,
weighted the same way. Each mesh's own cheapest candidate (with "none" and clustered PCA
among them, and PCA bases of its own) is reported beside it. Neither "none" nor CPCA can
be stored for the whole scene, so neither is a candidate for it. With `[visibility]
representation = "per_mesh"` each mesh stores its own cheapest candidate within the budget
instead, as a representation set of the bundle (mesh_sets.py, format 1.2; CPCA sets 1.4):
among raw and none always, PCA with `pca_components = "auto"`, and PCA and CPCA with
`pca_components = "cpca"`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from . import representation as rep
from .meshdata import triangles_by_entry

TOTAL_SAMPLES = 1 << 16  # points over the scene (x 5 normals): many meshes get fewer each
MIN_SAMPLES_PER_MESH = 32
FIT_SAMPLES_FACTOR = 4  # x the judged points: bilinear reads only (no ground truth), where PCA bases are fitted


@dataclass(frozen=True)
class Choice:
    order: int
    pca_components: int  # 0: raw
    report: dict         # JSON: the bundle's META "selection"


def selection_lightings(selection: dict) -> tuple[list, list, list[str]]:
    """Per validation lighting: its SH at LIGHTING_ORDER (the sun unwindowed), the ground
    truth's environment, its name."""
    from .. import ground_truth as gt
    from ..lighting import read_probe, sky_lighting
    from ..sh import project_latlong

    sh, truth, names = [], [], []
    for hour in selection["hours"]:
        sky = gt.sky(hour=hour, day_of_year=selection["day_of_year"], latitude=selection["latitude"],
                     turbidity=selection["turbidity"], height=128)
        if not selection["sun"]:
            sky = gt.Lighting(sky.environment)  # the sky dome alone (see the module's note on the sun)
            sh.append(project_latlong(sky.environment, rep.LIGHTING_ORDER, frame="y_up"))
        else:
            sh.append(sky_lighting(rep.LIGHTING_ORDER, sun_window="none", hour=hour,
                                   day_of_year=selection["day_of_year"], latitude=selection["latitude"],
                                   turbidity=selection["turbidity"]))
        truth.append(sky)
        names.append(f"sky {hour:g} h" + (" with sun" if selection["sun"] else ""))
    for probe in selection["probes"]:
        image = read_probe(probe, warn=False).image
        sh.append(project_latlong(image, rep.LIGHTING_ORDER, frame="y_up"))
        truth.append(gt.Lighting(image.astype(np.float32)))
        names.append(f"probe {probe.name}")
    return sh, truth, names


def check_probes(manifest) -> None:
    """Read every [selection] probe (and the frame-cost model, if one is named) before the
    cook's long stages: a bad file is a CookError naming it now, not after the bake."""
    from ..lighting import read_probe
    from .errors import CookError
    from .frame_cost import load_model

    if manifest.selection.get("frame_cost") is not None:
        try:
            load_model(manifest.selection["frame_cost"])
        except ValueError as error:
            raise CookError(f"{manifest.path}: selection.frame_cost: {error}") from None

    for probe in manifest.selection.get("probes", []):
        try:
            read_probe(probe, warn=False)
        except ValueError as error:
            raise CookError(f"{manifest.path}: selection.probes: {error}") from None


def mesh_label(entry, number: int) -> str:
    source = entry.file.name if entry.file is not None else entry.primitive
    return f"{number}: {source}"


def select(*, coefficients: np.ndarray, validity: np.ndarray, positions: np.ndarray, normals: np.ndarray,
           uv1: np.ndarray, page: np.ndarray, indices: np.ndarray, triangle_entry: np.ndarray, entries: list,
           texel_weights: list,
           order_auto: bool, pca_auto: bool, fixed_order: int, budget: float, storage_dtype, selection: dict,
           seed: int, cpca_auto: bool = False) -> Choice:
    """`coefficients` (P, H, W, C) and `validity` (P, H, W): the reference bake (order 8
    when the order is chosen, else `fixed_order`); `triangle_entry` (T,): manifest mesh of each triangle;
    `texel_weights`: each mesh's share of the lightmap (area x (density x scale)²)."""
    from .. import ground_truth as gt

    from .frame_cost import load_model

    frame_model = load_model(selection.get("frame_cost"))
    reference_count = coefficients.shape[-1]
    lightings, truth_lightings, lighting_names = selection_lightings(selection)
    with threadpool_limits(limits=1):  # the same sums, so the same choice, on every machine
        orders = list(rep.orders_from()) if order_auto else [fixed_order]
        matrices = rep.shading_matrices(lightings)
        scene_options = rep.candidates(orders, pca=pca_auto, raw=True)
        mesh_options = rep.candidates(orders, pca=True, raw=True, none=True, cpca=True)
        rng = np.random.default_rng(seed)
        present = [(number, triangles) for number, triangles in
                   enumerate(triangles_by_entry(triangle_entry, len(entries))) if len(triangles)]
        per_mesh = max(MIN_SAMPLES_PER_MESH, min(rep.SAMPLES_PER_MESH, TOTAL_SAMPLES // max(len(present), 1)))
        meshes = []
        for number, triangles in present:
            drawn = rep.surface_samples(positions, normals, uv1, page, indices, triangles,
                                        (1 + FIT_SAMPLES_FACTOR) * 2 * per_mesh, rng)
            if drawn is None:
                continue
            keep = rep.valid_at(validity, drawn[1], drawn[2])
            point, uv, sample_page, sample_normal = (a[keep] for a in drawn)
            if len(point) < 2 * MIN_SAMPLES_PER_MESH:
                continue  # (nearly) all hidden: nothing to judge
            judged = min(per_mesh, len(point) // (1 + FIT_SAMPLES_FACTOR))
            samples = np.zeros((len(point), rep.REFERENCE_ORDER ** 2))
            samples[:, :reference_count] = rep.bilinear(coefficients, uv, sample_page)
            # PCA bases are fitted on other points than those they are judged on (no overfitting)
            fit = samples[judged:judged * (1 + FIT_SAMPLES_FACTOR)]
            point, samples, sample_normal = point[:judged], samples[:judged], sample_normal[:judged]
            meshes.append({"number": number, "samples": samples, "fit": fit, "points": point,
                           "normals": sample_normal, "shading_normals": rep.tilted_normals(sample_normal)})
        if not meshes:
            raise ValueError("representation selection: no mesh has surface area")
    # the ground truth at every mesh's points and tilted normals, one call per lighting
    tilts = meshes[0]["shading_normals"].shape[1]
    points = np.repeat(np.concatenate([m["points"] for m in meshes]), tilts, axis=0).astype(np.float32)
    geometric = np.repeat(np.concatenate([m["normals"] for m in meshes]), tilts, axis=0).astype(np.float32)
    shading = np.concatenate([m["shading_normals"].reshape(-1, 3) for m in meshes]).astype(np.float32)
    truths = []
    scene_positions, scene_indices = positions.astype(np.float32), indices.astype(np.uint32)
    for lighting in truth_lightings:
        mean, error = gt.shading(scene_positions, scene_indices, points, geometric, shading, lighting,
                                 samples=rep.TRUTH_SAMPLES, seed=seed)
        # luminance; the channels come from the same rays, so their errors add (full correlation)
        truths.append((mean.astype(np.float64) @ rep.LUMINANCE, error.astype(np.float64) @ rep.LUMINANCE))
    start = 0
    for mesh in meshes:
        count = len(mesh["points"]) * tilts
        with threadpool_limits(limits=1):
            mesh["references"] = [(rep.shading_vectors(mesh["shading_normals"], m),
                                   t[start:start + count].reshape(-1, tilts), e[start:start + count].reshape(-1, tilts))
                                  for m, (t, e) in zip(matrices, truths)]
        start += count
    with threadpool_limits(limits=1):
        weights = np.concatenate([np.full(len(m["fit"]), texel_weights[m["number"]]) for m in meshes])
        pooled = np.concatenate([m["fit"] for m in meshes])
        scene_basis = {order: rep.sample_pca(pooled, order, weights)
                       for order in {c.order for c in scene_options if c.kind == "pca"}}
        value_bytes = np.dtype(storage_dtype).itemsize
        scene_squares = {c: 0.0 for c in scene_options}  # Σ share e², then its root
        worst = {c: 0.0 for c in scene_options}
        scene_spread = {c: 0.0 for c in scene_options}
        total_weight = sum(texel_weights[m["number"]] for m in meshes)
        rows = []
        for mesh in meshes:
            own_basis = {order: rep.sample_pca(mesh["fit"], order) for order in orders}
            own_basis |= {(c.order, c.clusters): rep.sample_cpca(mesh["fit"], c.order, c.clusters)
                          for c in mesh_options if c.kind == "cpca"}
            own = rep.evaluate(mesh["samples"], mesh["references"], mesh_options, storage_dtype, own_basis,
                               frame_model)
            chosen = rep.cheapest(own, budget)
            # what a bundle with representation sets stores for it (mesh_sets.py): PCA only where
            # the manifest lets the selection choose it, CPCA only with pca_components = "cpca"
            stored = rep.cheapest([e for e in own if (cpca_auto or e["candidate"].kind != "cpca")
                                   and (pca_auto or e["candidate"].kind != "pca")], budget)
            floor = min(e["total"] for e in own)
            share = texel_weights[mesh["number"]] / total_weight
            for entry in rep.evaluate(mesh["samples"], mesh["references"], scene_options, storage_dtype,
                                      scene_basis, frame_model):
                # the floor is the mesh's most accurate candidate of all, "none" and its own PCA included
                added = rep.added_error(entry["total"], floor)
                scene_squares[entry["candidate"]] += share * added ** 2
                # SE of Σ share e², the meshes' points independent
                scene_spread[entry["candidate"]] += (share * entry["squared_spread"]) ** 2
                worst[entry["candidate"]] = max(worst[entry["candidate"]], added)
            rows.append({"mesh": mesh_label(entries[mesh["number"]], mesh["number"]), "number": mesh["number"],
                         "texel_share": share,
                         "choice": chosen["label"], "choice_bytes_per_texel": chosen["bytes_per_texel"],
                         "choice_error": chosen["error"], "choice_standard_error": chosen["standard_error"],
                         "choice_total": chosen["total"], "floor": floor,
                         "stored": {"kind": stored["candidate"].kind, "order": stored["candidate"].order,
                                    "components": stored["candidate"].components
                                    if stored["candidate"].kind in ("pca", "cpca") else 0,
                                    "clusters": stored["candidate"].clusters if stored["candidate"].kind == "cpca"
                                    else 0, "label": stored["label"], "bytes_per_texel": stored["bytes_per_texel"],
                                    "error": stored["error"], "standard_error": stored["standard_error"]},
                         "candidates": [{"label": e["label"], "bytes_per_texel": e["bytes_per_texel"],
                                         "frame_ratio": e["frame_ratio"],
                                         "error": e["error"], "standard_error": e["standard_error"],
                                         "total": e["total"]} for e in own]})
    scene_errors = {c: math.sqrt(value) for c, value in scene_squares.items()}
    scene_errors_se = {c: rep.added_standard_error(scene_errors[c], math.sqrt(scene_spread[c])) for c in scene_options}
    ordered = sorted(scene_options, key=lambda c: c.cost(value_bytes, frame_model))
    within = [c for c in ordered if scene_errors[c] <= budget]
    scene_choice = within[0] if within else min(ordered, key=lambda c: scene_errors[c])
    raw_order_6 = rep.Candidate("raw", 6, 36).bytes_per_texel(value_bytes)
    per_mesh_bytes = sum(r["texel_share"] * r["choice_bytes_per_texel"] for r in rows)
    report = {
        "budget": budget, "met": bool(within), "samples_per_mesh": per_mesh, "truth_samples": rep.TRUTH_SAMPLES,
        "frame_cost_model": {key: frame_model[key] for key in ("renderer", "size", "raw", "pca") if key in frame_model},
        "normal_tilt_degrees": rep.NORMAL_TILT_DEGREES, "lightings": lighting_names,
        "scene": {"choice": scene_choice.label(), "bytes_per_texel": scene_choice.bytes_per_texel(value_bytes),
                  "error": scene_errors[scene_choice], "standard_error": scene_errors_se[scene_choice],
                  "worst_mesh_error": worst[scene_choice],
                  "candidates": [{"label": c.label(), "bytes_per_texel": c.bytes_per_texel(value_bytes),
                                  "frame_ratio": c.frame_ratio(frame_model),
                                  "error": scene_errors[c], "standard_error": scene_errors_se[c],
                                  "worst_mesh_error": worst[c]} for c in ordered]},
        "raw_order_6_bytes_per_texel": raw_order_6,
        "per_mesh_bytes_per_texel": per_mesh_bytes,
        "meshes": rows,
    }
    components = scene_choice.components if scene_choice.kind == "pca" else 0
    return Choice(order=scene_choice.order, pca_components=components, report=report)


def texel_weights(positions: np.ndarray, indices: np.ndarray, triangle_entry: np.ndarray, scales: list) -> list:
    """Each mesh's lightmap texels up to the common density²: its area x lightmap_scale²."""
    corners = positions[indices]
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    per_entry = np.bincount(triangle_entry, weights=area, minlength=len(scales))
    return [float(a) * s * s for a, s in zip(per_entry, scales)]
