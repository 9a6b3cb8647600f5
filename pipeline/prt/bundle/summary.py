"""Human and JSON summaries of a bundle (`prt-cook info`)."""

from __future__ import annotations

import os
from pathlib import Path

from . import format as fmt
from .model import BundleError
from .reader import parse_bundle, parse_layout, read_bundle_bytes


def summarize(path: str | os.PathLike) -> dict:
    """Validate the whole bundle (every CRC and cross-reference) and describe it."""
    path = Path(path)
    data = memoryview(read_bundle_bytes(path))
    try:
        layout = parse_layout(data)
        bundle = parse_bundle(data)
    except BundleError as error:
        raise BundleError(f"{path}: {error}") from None
    width, height = bundle.lightmap_size
    sets = bundle.representation_sets
    texels = width * height * bundle.pages if sets is None else sum(
        item.lightmap_size[0] * item.lightmap_size[1] * item.pages for item in sets)
    visibility_bytes = sum(layout.chunks[f].size for f in (b"VISR", b"PCAM", b"PCAB", b"PCAW", b"VTXV")
                           if f in layout.chunks)
    per_texel = sum(layout.chunks[f].size for f in (b"VISR", b"PCAW", b"VMSK") if f in layout.chunks) / max(texels, 1)
    named = bundle.submeshes["representation_set"]
    valid = int(bundle.validity.sum()) if sets is None else sum(
        int(item.validity.sum()) for item in sets if item.validity is not None)
    return {
        "path": str(path),
        "format_version": f"{layout.major}.{layout.minor}",
        "file_size": layout.file_size,
        "vertices": int(len(bundle.positions)),
        "triangles": int(len(bundle.indices)),
        "submeshes": int(len(bundle.submeshes)),
        "materials": int(len(bundle.materials)),
        "textures": [{"width": t.width, "height": t.height, "levels": len(t.levels),
                      "format": {1: "albedo-srgb8", 2: "normal-rgba8"}[t.format]} for t in bundle.textures],
        "lightmap": {"width": width, "height": height, "pages": bundle.pages if sets is None else 0,
                     "valid_texels": valid, "invalid_fraction": float(1.0 - valid / max(texels, 1))},
        "representation_sets": None if sets is None else [
            {"kind": item.kind, "order": item.visibility_order, "components": item.components,
             "clusters": item.clusters, **({"vertices": item.vertex_count} if item.kind == "vertex" else {}),
             "width": item.lightmap_size[0], "height": item.lightmap_size[1], "pages": item.pages,
             "submeshes": int((named == number).sum()),
             "triangles": int(bundle.submeshes["triangle_count"][named == number].sum())}
            for number, item in enumerate(sets)],
        "visibility": {
            "order": bundle.visibility_order,
            "raw": None if bundle.visibility is None else str(bundle.visibility.dtype),
            "pca_components": None if bundle.pca is None else bundle.pca.components,
            "bytes": visibility_bytes,
            "bytes_per_texel": per_texel,
        },
        "chunks": [{"fourcc": e.name, "element_type": e.element_type, "rows": e.rows, "columns": e.columns,
                    "offset": e.offset, "size": e.size, "crc32": f"{e.crc:08x}",
                    "known": e.fourcc in fmt.CHUNKS} for e in layout.chunks.values()],
        "metadata": bundle.metadata,
    }


def format_summary(summary: dict) -> str:
    visibility = summary["visibility"]
    kinds = []
    if visibility["raw"]:
        kinds.append(f"raw {visibility['raw']}")
    if visibility["pca_components"]:
        kinds.append(f"PCA {visibility['pca_components']}")
    lines = [
        f"{summary['path']}: PRT bundle {summary['format_version']}, {summary['file_size']:,} bytes",
        f"  geometry   {summary['vertices']:,} vertices, {summary['triangles']:,} triangles, "
        f"{summary['submeshes']} submeshes, {summary['materials']} materials",
        f"  textures   {len(summary['textures'])}"
        + "".join(f"\n             {t['width']}x{t['height']} {t['format']}, {t['levels']} levels"
                  for t in summary["textures"]),
        _lightmap_line(summary),
        f"  visibility order {visibility['order']} ({visibility['order'] ** 2} coefficients)"
        + (f", {', '.join(kinds)}" if kinds else "") + f"; "
        f"{visibility['bytes']:,} bytes, {visibility['bytes_per_texel']:.1f} bytes per texel",
        "  chunks     " + " ".join(f"{c['fourcc']}({c['size']:,})" for c in summary["chunks"]),
    ]
    indirect = (summary.get("metadata") or {}).get("indirect")
    chunk_sizes = {c["fourcc"]: c["size"] for c in summary["chunks"]}
    if "INDT" in chunk_sizes or "INDW" in chunk_sizes:
        detail = (f"{indirect['bounces']} bounces, {indirect['rays_per_texel']} rays a texel, "
                  f"{indirect['unlit_hits']:,} of {indirect['hits']:,} hits unlit; "
                  if isinstance(indirect, dict) and {"bounces", "rays_per_texel", "hits", "unlit_hits"} <= set(indirect)
                  else "")
        stored = ("float16" if "INDT" in chunk_sizes else
                  f"PCA {next(c['rows'] for c in summary['chunks'] if c['fourcc'] == 'INDB')} components")
        size = sum(chunk_sizes.get(name, 0) for name in ("INDT", "INDM", "INDB", "INDW"))
        lines.append(f"  indirect   order-3 transfer per colour, {stored}; {detail}{size:,} bytes")
    selection = (summary.get("metadata") or {}).get("selection")
    if isinstance(selection, dict):
        try:
            lines.append(format_selection(selection))
        except (KeyError, TypeError, ValueError):
            lines.append("  selection  (metadata present but not in the form this reader knows)")
    return "\n".join(lines)


def _lightmap_line(summary: dict) -> str:
    lightmap, sets = summary["lightmap"], summary.get("representation_sets")
    share = (f"{lightmap['valid_texels']:,} valid texels ({100 * (1 - lightmap['invalid_fraction']):.1f}% of the "
             f"lightmap{'s' if sets else ''}; the rest is gutter or invalid)")
    if not sets:
        return (f"  lightmap   {lightmap['width']}x{lightmap['height']}"
                + (f" x {lightmap['pages']} pages" if lightmap["pages"] > 1 else "") + f", {share}")
    lines = [f"  lightmaps  {len(sets)} representation sets, {share}"]
    for number, item in enumerate(sets):
        kind = {"raw": f"raw order {item['order']}", "pca": f"PCA {item['components']} of order {item['order']}",
                "cpca": f"CPCA {item.get('clusters', 0)} x {item['components']} of order {item['order']}",
                "none": "none (unoccluded)",
                "vertex": f"raw order {item['order']} a vertex, {item.get('vertices', 0):,} vertices"}[item["kind"]]
        size = (f", {item['width']}x{item['height']}" + (f" x {item['pages']} pages" if item["pages"] > 1 else "")
                if item["pages"] else "")
        lines.append(f"             set {number}: {kind}{size}, {item['triangles']:,} triangles in "
                     f"{item['submeshes']} submeshes")
    return "\n".join(lines)


def format_selection(report: dict) -> str:
    """The cooker's representation choice (META "selection", pipeline/prt/cook/selection.py):
    the scene's choice and its candidates, then each mesh's own cheapest candidate within the
    budget with the candidates up to it."""
    scene = report["scene"]
    met = "" if report["met"] else " (budget NOT met: the most accurate candidate)"
    lines = [f"  selection  budget {100 * report['budget']:g}% relative RMSE that the representation adds to the "
             f"shading (against the ground truth, beyond each mesh's most accurate candidate), worst of "
             f"{len(report['lightings'])} lightings ({', '.join(report['lightings'])}), "
             f"{report['samples_per_mesh']} points per mesh",
             f"             scene: {scene['choice']}, {scene['bytes_per_texel']} bytes/texel, error "
             f"{100 * scene['error']:.2f}% ± {100 * scene.get('standard_error', 0.0):.2f} "
             f"(worst mesh {100 * scene['worst_mesh_error']:.2f}%){met}; "
             f"raw order 6: {report['raw_order_6_bytes_per_texel']} bytes/texel; "
             f"a choice per mesh: {report['per_mesh_bytes_per_texel']:.1f}",
             "             scene candidates: " + "; ".join(
                 f"{c['label']} {c['bytes_per_texel']} B {100 * c['error']:.2f}%" for c in scene["candidates"])]
    for row in report["meshes"]:
        tried = ", ".join(f"{c['label']} {100 * c['error']:.1f}%" for c in row["candidates"]
                          if c["bytes_per_texel"] <= row["choice_bytes_per_texel"])
        stored = row.get("stored")
        kept = (f"; stored: {stored['label']} +{100 * stored['error']:.2f}%"
                if isinstance(stored, dict) and stored.get("label") != row["choice"] else "")
        lines.append(f"             mesh {row['mesh']} ({100 * row['texel_share']:.1f}% of texels): "
                     f"{row['choice']} +{100 * row['choice_error']:.2f}% "
                     f"± {100 * row.get('choice_standard_error', 0.0):.2f} "
                     f"over a floor of {100 * row['floor']:.1f}% "
                     f"(tried {tried}){kept}")
    return "\n".join(lines)
