"""The error of what a bundle stores, against the Monte Carlo ground truth: the check that a
budget the selection met on its reference bake still holds for the bundle that was written
(its own packing, its own bake for representation sets, float16 storage, PCA fitted on its
texels) and under lightings the selection never saw.

The same world points are judged in every bundle of a scene: points drawn uniformly by area
(so by texel where the density is uniform) on the triangles of the first bundle, each found
in the others by its triangle's three vertex positions (every bundle of a scene holds the
imported triangles, split and reordered differently, with the positions copied exactly).
At each point the bundle's visibility is read as the renderer reads it - bilinear at the
point's lightmap UV on its page, of its representation set where the bundle has sets (raw
coefficients, mean + weights · basis for PCA, 1 for none) - and shaded exactly as the
selection shades a candidate (representation.py: lighting at order 15, the cosine at order
8, the point's normal and four tilted by 25°). Errors are the selection's: the relative RMSE
of the luminance with the truth's noise removed, per lighting, and the error added beyond a
floor bundle (raw order 8 of the same scene) on the same points, paired."""

from __future__ import annotations

import math

import numpy as np

from ..bundle import ClusteredPcaVisibility
from ..cook import representation as rep


def _triangle_keys(bundle) -> dict[bytes, int]:
    corners = bundle.positions[bundle.indices.astype(np.int64)]
    return {corner.tobytes(): number for number, corner in enumerate(np.ascontiguousarray(corners))}


def surface_points(bundle, count: int, seed: int = 0):
    """`count` points by area: (keys of their triangles, barycentric weights (count, 3))."""
    corners = bundle.positions[bundle.indices.astype(np.int64)].astype(np.float64)
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    triangles = rng.choice(len(area), size=count, p=area / area.sum())
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    weights = np.stack([1.0 - u - v, u, v], axis=1)
    keys = [np.ascontiguousarray(bundle.positions[bundle.indices[t].astype(np.int64)]).tobytes() for t in triangles]
    return keys, weights


def _set_of_triangle(bundle) -> np.ndarray:
    """Each triangle's representation set (zeros without sets)."""
    owner = np.zeros(len(bundle.indices), np.int64)
    for record in bundle.submeshes:
        first, count = int(record["first_triangle"]), int(record["triangle_count"])
        owner[first:first + count] = int(record["representation_set"])
    return owner


def _paged(values: np.ndarray) -> np.ndarray:
    """(P, H, W, ...) of a paged lightmap's array, or of a one-page (H, W, ...) one."""
    return values if values.ndim == 4 or (values.ndim == 3 and values.dtype == bool) else values[None]


def bundle_samples(bundle, keys: list[bytes], weights: np.ndarray, method: str = "auto"):
    """At each point: (world position, unit normal, visibility (S, 64), unshadowed mask,
    whether its texel was baked valid). `method`: "raw" or "pca" for a bundle with both
    (auto: raw when stored)."""
    lookup = _triangle_keys(bundle)
    try:
        triangles = np.array([lookup[key] for key in keys], np.int64)
    except KeyError:
        raise ValueError("a judged triangle is missing from a bundle: not the same scene") from None
    vertices = bundle.indices[triangles].astype(np.int64)
    position = np.einsum("sk,skc->sc", weights, bundle.positions[vertices].astype(np.float64))
    normal = np.einsum("sk,skc->sc", weights, bundle.normals[vertices].astype(np.float64))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    uv = np.einsum("sk,skc->sc", weights, bundle.uv1[vertices].astype(np.float64))
    page = (np.zeros(len(keys), np.int64) if bundle.page is None
            else bundle.page[vertices[:, 2]].astype(np.int64))  # the provoking vertex's, as drawn
    visibility = np.zeros((len(keys), rep.REFERENCE_ORDER ** 2))
    unshadowed = np.zeros(len(keys), bool)
    valid = np.ones(len(keys), bool)
    if bundle.representation_sets is None:
        parts = [(np.ones(len(keys), bool), bundle.visibility, bundle.pca, bundle.validity)]
        if method == "pca" or (method == "auto" and bundle.visibility is None):
            parts = [(parts[0][0], None, bundle.pca, bundle.validity)]
    else:
        owner = _set_of_triangle(bundle)[triangles]
        parts = []
        for number, item in enumerate(bundle.representation_sets):
            mask = owner == number
            if item.kind == "vertex":  # interpolated from the triangle's vertices, as drawn
                if mask.any():
                    corners = item.visibility.astype(np.float64)[vertices[mask] - item.first_vertex]
                    values = np.einsum("sk,skc->sc", weights[mask], corners)
                    visibility[mask, :values.shape[1]] = values
                continue
            parts.append((mask, item.visibility, item.pca, item.validity) if item.kind != "none"
                         else (mask, None, None, None))
    for mask, raw, pca, validity in parts:
        if not mask.any():
            continue
        if raw is None and pca is None:
            unshadowed[mask] = True
            continue
        if raw is not None:
            values = rep.bilinear(_paged(raw), uv[mask], page[mask])
        elif isinstance(pca, ClusteredPcaVisibility):  # filtered as drawn: each texel's own cluster, then blended
            values = rep.bilinear(pca.reconstruct(), uv[mask], page[mask])
        else:
            values = pca.mean.astype(np.float64) + (
                rep.bilinear(_paged(pca.weights), uv[mask], page[mask]) @ pca.basis.astype(np.float64))
        visibility[mask, :values.shape[1]] = values
        pages = validity if validity.ndim == 3 else validity[None]
        valid[mask] = rep.valid_at(pages, uv[mask], page[mask])
    return position, normal, visibility, unshadowed, valid


def stored_errors(bundles: dict, lightings_sh: list, truth_lightings: list, names: list[str], *, floor: str,
                  count: int = 1024, truth_samples: int = rep.TRUTH_SAMPLES, seed: int = 0,
                  methods: dict | None = None) -> dict:
    """Per bundle name: per lighting the error e (worst lighting's "worst"), and the error
    added beyond bundle `floor` on the same points, sqrt(max(e² - e_floor², 0)), with its
    standard error. `lightings_sh`: per lighting its SH at representation.LIGHTING_ORDER;
    `truth_lightings`: the same as prt.ground_truth.Lighting."""
    from .. import ground_truth as gt

    methods = methods or {}
    first = bundles[floor]
    keys, weights = surface_points(first, count, seed)
    samples = {name: bundle_samples(bundle, keys, weights, methods.get(name, "auto"))
               for name, bundle in bundles.items()}
    # points on faces the floor bundle baked invalid (inside or flush against other geometry)
    # are never seen: left out of every bundle's error, as the selection leaves them out
    seen = samples[floor][4]
    samples = {name: tuple(part[seen] for part in sample) for name, sample in samples.items()}
    position, normal = samples[floor][0], samples[floor][1]
    shading_normals = rep.tilted_normals(normal)
    tilts = shading_normals.shape[1]
    matrices = rep.shading_matrices(lightings_sh)
    scene_positions, scene_indices = first.positions.astype(np.float32), first.indices.astype(np.uint32)
    points = np.repeat(position, tilts, axis=0).astype(np.float32)
    geometric = np.repeat(normal, tilts, axis=0).astype(np.float32)
    terms = {name: [] for name in bundles}
    for matrix, lighting in zip(matrices, truth_lightings):
        mean, error = gt.shading(scene_positions, scene_indices, points, geometric,
                                 shading_normals.reshape(-1, 3).astype(np.float32), lighting, samples=truth_samples,
                                 seed=seed)
        truth = (mean.astype(np.float64) @ rep.LUMINANCE).reshape(-1, tilts)
        noise = (error.astype(np.float64) @ rep.LUMINANCE).reshape(-1, tilts)
        vectors = rep.shading_vectors(shading_normals, matrix)
        for name, (_, _, visibility, unshadowed, _) in samples.items():
            shaded = np.einsum("si,sti->st", visibility, vectors) / math.pi
            shaded[unshadowed] = vectors[unshadowed, :, 0] * (2.0 * math.sqrt(math.pi) / math.pi)
            terms[name].append(rep.point_terms(shaded, truth, noise))
    results = {"points": int(seen.sum()), "drawn": count}
    for name in bundles:
        errors = [math.sqrt(rep.ratio(a, b)) for a, b in terms[name]]
        worst = int(np.argmax(errors))
        a, b = terms[name][worst]
        floor_a, _ = terms[floor][worst]
        added = rep.added_error(errors[worst], math.sqrt(rep.ratio(*terms[floor][worst])))
        spread = rep.ratio_standard_error(a - floor_a, b)
        floors = [math.sqrt(rep.ratio(*floor_terms)) for floor_terms in terms[floor]]
        results[name] = {"errors": dict(zip(names, errors)), "worst": errors[worst], "worst_lighting": names[worst],
                         "added": added, "added_standard_error": rep.added_standard_error(added, spread),
                         "added_by_lighting": {n: rep.added_error(e, f) for n, e, f in zip(names, errors, floors)}}
    return results


def visibility_bytes(path) -> int:
    """Bytes of a bundle file's visibility chunks: raw and PCA (not the one-byte validity
    mask per texel, which every representation but none has)."""
    from pathlib import Path

    from ..bundle import parse_layout

    layout = parse_layout(memoryview(Path(path).read_bytes()))
    return sum(layout.chunks[f].size for f in (b"VISR", b"PCAM", b"PCAB", b"PCAW") if f in layout.chunks)
