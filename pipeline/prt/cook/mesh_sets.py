"""A representation per mesh (`[visibility] representation = "per_mesh"`): each manifest
mesh stored as the selection chose it for itself, in a representation set of the bundle
(format 1.2, docs/bundle-format.md).

The selection (selection.py) judges every candidate on every mesh against the Monte Carlo
ground truth and names, per mesh, the cheapest storable one within the budget (raw order
N, PCA M of order N, CPCA K x M of order N, or none). Meshes are grouped into sets:

- every mesh stored as "none" in one set without texels (it draws unshadowed);
- raw meshes of the same order in one set (raw has no basis, so grouping them changes
  nothing but the packing);
- each PCA or CPCA mesh in a set of its own, so that it keeps a basis (CPCA: clusters and
  their bases) fitted to its own texels, as the selection judged it.

Each set with texels is then cooked as a lightmap of its own: its meshes' charts (cached by
the unwrap, so only the packing runs again) packed into pages cropped to what they use, at
the scene's texel density, and baked at the set's order with every triangle of the scene
occluding (the baker's paged bake: the set's pages rasterised, the other triangles on a page
that is never baked). That second bake costs rays the reference bake already traced; the
cook reports it (CookSummary.set_rays).

Seams: charts of one set are stitched by its bake like any lightmap's. Between sets there
is nothing to stitch: each manifest mesh lies in one set, so a set boundary is a boundary
between meshes, which are separate surfaces in the scene (the renderer draws the two sides
from different lightmaps; a visible step there is the difference of the two
representations, which the budget bounds on both sides). Inside a CPCA set, between its
clusters, there is no seam either: the renderer shades each texel from its own cluster and
filters the results (docs/runtime.md), which is the filtering of the reconstructed
visibility; the clusters are fitted after the bake's stitching and dilation, so stitched
seam texels are reconstructed by whichever cluster fits them best."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SetPlan:
    kind: str                  # "raw", "pca", "cpca", "none" or "vertex" (vertex_sets.py)
    order: int                 # N (0 for none)
    components: int            # M for PCA and CPCA, else 0
    entries: tuple[int, ...]   # manifest mesh numbers, ascending
    clusters: int = 0          # K for CPCA, else 0

    def label(self) -> str:
        if self.kind == "none":
            return "none"
        if self.kind == "vertex":
            return f"raw order {self.order} a vertex"
        if self.kind == "cpca":
            return f"CPCA {self.clusters} x {self.components} of order {self.order}"
        return f"raw order {self.order}" if self.kind == "raw" else f"PCA {self.components} of order {self.order}"


def plan_sets(report: dict, entry_count: int, present: set[int], overrides: dict | None = None) -> list[SetPlan]:
    """The sets for the selection `report` (selection.py). A mesh with an override (the
    manifest mesh's own `visibility`: (kind, order, components, clusters)) stores that; a mesh present
    in the scene but without a row (its samples were all hidden, so it was not judged)
    stores the scene's choice. Sets are ordered by their first mesh."""
    stored = {row["number"]: row["stored"] for row in report["meshes"]}
    overrides = overrides or {}
    fallback = _parse_label(report["scene"]["choice"])
    choice = {}
    for number in sorted(present):
        if number in overrides:
            choice[number] = tuple(overrides[number])
        elif number in stored:
            choice[number] = (stored[number]["kind"], stored[number]["order"], stored[number]["components"],
                              stored[number].get("clusters", 0))
        else:
            choice[number] = fallback
    groups: dict[tuple, list[int]] = {}
    for number, (kind, order, components, clusters) in choice.items():
        if kind == "none":
            key = ("none", 0, 0, 0, -1)
        elif kind == "raw":
            key = ("raw", order, 0, 0, -1)
        else:
            key = (kind, order, components, clusters, number)
        groups.setdefault(key, []).append(number)
    plans = [SetPlan(kind, order, components, tuple(numbers), clusters)
             for (kind, order, components, clusters, _), numbers in groups.items()]
    return sorted(plans, key=lambda plan: plan.entries[0])


def _parse_label(label: str) -> tuple[str, int, int, int]:
    """("raw", N, 0, 0) or ("pca", N, M, 0) from a candidate label (representation.Candidate.label)."""
    words = label.split()
    if words[0] == "raw":
        return "raw", int(words[-1]), 0, 0
    if words[0] == "PCA":
        return "pca", int(words[-1]), int(words[1]), 0
    raise ValueError(f"not a storable candidate: {label!r}")


@dataclass
class SetGeometry:
    """One set's vertices and triangles (material-sorted), numbered on their own."""

    positions: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    uv0: np.ndarray
    uv1: np.ndarray
    page: np.ndarray               # (V,) page inside the set's lightmap
    indices: np.ndarray            # (T, 3)
    triangle_material: np.ndarray  # (T,)


def unlit_geometry(imported, triangles: np.ndarray) -> SetGeometry:
    """A "none" set: the imported vertices its triangles use, without lightmap UVs."""
    order = triangles[np.argsort(imported.material[triangles], kind="stable")]
    used, local = np.unique(imported.indices[order], return_inverse=True)
    return SetGeometry(positions=imported.positions[used], normals=imported.normals[used],
                       tangents=imported.tangents[used], uv0=imported.uv0[used], uv1=np.zeros((len(used), 2)),
                       page=np.zeros(len(used), np.int64), indices=local.reshape(-1, 3),
                       triangle_material=imported.material[order])


def merged_geometry(pieces: list[SetGeometry]) -> tuple[SetGeometry, list[tuple[int, int, int, int]]]:
    """The sets' geometry in one vertex and triangle list, set after set, and the submeshes
    (first triangle, count, material, set): one per material of each set."""
    offsets = np.cumsum([0] + [len(piece.positions) for piece in pieces])
    merged = SetGeometry(**{name: np.concatenate([getattr(piece, name) for piece in pieces])
                            for name in ("positions", "normals", "tangents", "uv0", "uv1", "page",
                                         "triangle_material")},
                         indices=np.concatenate([piece.indices + offset for piece, offset in zip(pieces, offsets)]))
    submeshes, first = [], 0
    for number, piece in enumerate(pieces):
        materials = piece.triangle_material
        starts = np.flatnonzero(np.r_[True, materials[1:] != materials[:-1]]) if len(materials) else []
        ends = list(starts[1:]) + [len(materials)]
        for start, end in zip(starts, ends):
            submeshes.append((first + int(start), int(end - start), int(materials[start]), number))
        first += len(materials)
    return merged, submeshes


def set_summary(plan: SetPlan, representation, entries: list, labels, value_bytes: int = 2) -> dict:
    """The bundle's META record of one set (and `prt-cook info`'s)."""
    if plan.kind == "vertex":
        count = representation.vertex_count
        return {"representation": plan.label(), "kind": "vertex", "visibility_order": plan.order, "components": 0,
                "meshes": [labels(entries[n], n) for n in plan.entries], "vertices": count,
                "visibility_bytes": count * 4 * ((plan.order ** 2 + 3) // 4) * value_bytes}
    width, height = representation.lightmap_size
    covered = int(representation.validity.sum()) if representation.validity is not None else 0
    return {"representation": plan.label(), "kind": plan.kind, "visibility_order": plan.order,
            "components": plan.components, **({"clusters": representation.clusters} if plan.kind == "cpca" else {}),
            "meshes": [labels(entries[n], n) for n in plan.entries],
            "lightmap": [width, height], "pages": representation.pages, "valid_texels": covered,
            "bytes_per_texel": representation.bytes_per_texel(value_bytes), "visibility_bytes":
                representation.pages * width * height * representation.bytes_per_texel(value_bytes)}
