"""A Bundle read through the C++ runtime's reader (prt._runtime.BundleReader): the same
in-memory form as prt.bundle.read_bundle, so the two readers can be compared."""

from __future__ import annotations

import json
import os

import numpy as np

from .. import _runtime
from . import format as fmt
from .model import Bundle, ClusteredPcaVisibility, PcaVisibility, RepresentationSet, Texture
from .reader import from_layers


def read_bundle_native(path: str | os.PathLike) -> Bundle:
    return bundle_from_reader(_runtime.BundleReader(os.fspath(path)))


def bundle_from_reader(reader) -> Bundle:
    """The Bundle a prt.bundle.BundleReader holds, after validate_all (BundleError if any
    chunk is refused)."""
    reader.validate_all()
    lightmap = reader.lightmap
    width, height, order = lightmap["width"], lightmap["height"], lightmap["visibility_order"]
    paged = reader.has("VPAG")
    pages = lightmap["pages"] if paged else 0  # from_layers: 0 = one page, unpaged shapes

    def records(fourcc, dtype):
        return np.array(reader.array(fourcc)).reshape(-1).view(dtype)

    textures = []
    if reader.has("TXTR"):
        texel_data = np.array(reader.array("TXDT"))
        for record in records("TXTR", fmt.TEXTURE_RECORD):
            start = int(record["data_offset"])
            layout = fmt.mip_level_layout(int(record["width"]), int(record["height"]), int(record["levels"]))
            textures.append(Texture(int(record["format"]), [texel_data[start + o:start + o + s].reshape(h, w, 4)
                                                            for o, s, w, h in layout]))
    sets = _sets_from_reader(reader) if reader.representation_sets else None
    visibility = None
    if sets is None and reader.has("VISR"):
        visibility = from_layers(np.array(reader.array("VISR")), height, width, order * order, "VISR", pages)
    pca = None
    if reader.has("PCAM") and sets is None:
        basis = np.array(reader.array("PCAB")).reshape(-1, order * order)
        pca = PcaVisibility(np.array(reader.array("PCAM")).reshape(-1), basis,
                            from_layers(np.array(reader.array("PCAW")), height, width, len(basis), "PCAW", pages))
    indirect = indirect_pca = None
    if reader.has("INDT"):
        indirect = from_layers(np.array(reader.array("INDT")), height, width, fmt.INDIRECT_COEFFICIENTS,
                               "INDT").reshape(height, width, 3, 9)
    if reader.has("INDM"):
        basis = np.array(reader.array("INDB")).reshape(-1, fmt.INDIRECT_COEFFICIENTS)
        indirect_pca = PcaVisibility(np.array(reader.array("INDM")).reshape(-1), basis,
                                     from_layers(np.array(reader.array("INDW")), height, width, len(basis), "INDW"))
    return Bundle(
        metadata=json.loads(bytes(reader.array("META")).decode("utf-8")),
        positions=np.array(reader.array("VPOS")), normals=np.array(reader.array("VNRM")),
        tangents=np.array(reader.array("VTAN")), uv0=np.array(reader.array("VUV0")), uv1=np.array(reader.array("VUV1")),
        indices=np.array(reader.array("INDX")), submeshes=records("SUBM", fmt.SUBMESH_RECORD),
        materials=records("MATL", fmt.MATERIAL_RECORD), visibility_order=order,
        validity=None if sets is not None else np.array(reader.array("VMSK")).reshape(
            (pages, height, width) if pages else (height, width)).astype(bool),
        visibility=visibility, pca=pca, textures=textures,
        page=np.array(reader.array("VPAG")).reshape(-1) if paged else None, representation_sets=sets,
        indirect=indirect, indirect_pca=indirect_pca)


def _sets_from_reader(reader) -> list[RepresentationSet]:
    """Each set's slices, at the row offsets the C++ reader derived (not recomputed here, so
    that the comparison with the Python reader tests them)."""
    sets = []
    for item in reader.representation_sets:
        kind, order = item["kind"], item["visibility_order"]
        if kind == "none":
            sets.append(RepresentationSet("none"))
            continue
        if kind == "vertex":
            count, layers = item["vertex_count"], fmt.layer_count(order * order)
            groups = np.array(reader.array("VTXV"))[item["vertex_row"]:item["vertex_row"] + count * layers]
            sets.append(RepresentationSet("vertex", order, visibility=np.ascontiguousarray(
                groups.reshape(count, 4 * layers)[:, :order * order]), first_vertex=item["first_vertex"]))
            continue
        pages, height, width = item["pages"], item["height"], item["width"]
        texels = pages * height * width
        validity = np.array(reader.array("VMSK")).reshape(-1)[item["mask_row"]:item["mask_row"] + texels]
        validity = validity.reshape(pages, height, width).astype(bool)
        if kind == "raw":
            rows = texels * fmt.layer_count(order * order)
            layers = np.array(reader.array("VISR"))[item["visibility_row"]:item["visibility_row"] + rows]
            sets.append(RepresentationSet("raw", order, validity, visibility=from_layers(
                layers, height, width, order * order, "VISR", pages)))
            continue
        components, count, clusters = item["components"], order * order, max(item["clusters"], 1)
        mean = np.array(reader.array("PCAM")).reshape(-1)[item["pca_mean_row"]:item["pca_mean_row"] + clusters * count]
        basis = np.array(reader.array("PCAB")).reshape(-1)[
            item["pca_basis_row"]:item["pca_basis_row"] + clusters * components * count]
        rows = texels * fmt.layer_count(components)
        layers = np.array(reader.array("PCAW"))[item["pca_weights_row"]:item["pca_weights_row"] + rows]
        weights = from_layers(layers, height, width, components, "PCAW", pages)
        if kind == "cpca":
            numbers = np.array(reader.array("CLID")).reshape(-1)[item["cluster_row"]:item["cluster_row"] + texels]
            sets.append(RepresentationSet("cpca", order, validity, pca=ClusteredPcaVisibility(
                mean.reshape(clusters, count), basis.reshape(clusters, components, count), weights,
                numbers.reshape(pages, height, width))))
        else:
            sets.append(RepresentationSet("pca", order, validity, pca=PcaVisibility(
                mean, basis.reshape(components, count), weights)))
    return sets
