"""Small but complete bundles for the tests (every chunk type, chosen dtypes), and helpers
that compare bundles and rewrite a bundle's header."""

from __future__ import annotations

import zlib

import numpy as np

from prt.bundle import (Bundle, ClusteredPcaVisibility, PcaVisibility, RepresentationSet, Texture, build_mip_chain,
                        material_record, submesh_records)
from prt.bundle import format as fmt


def grid_mesh(cells: int):
    """A flat (cells x cells) grid in the XZ plane, normal +Y, two triangles per cell."""
    ticks = np.linspace(0.0, 1.0, cells + 1, dtype=np.float32)
    u, v = np.meshgrid(ticks, ticks, indexing="xy")
    positions = np.stack([u.ravel(), np.zeros(u.size, np.float32), v.ravel()], axis=1)
    uv = np.stack([u.ravel(), v.ravel()], axis=1).astype(np.float32)
    quads = []
    for row in range(cells):
        for column in range(cells):
            a = row * (cells + 1) + column
            b, c, d = a + 1, a + cells + 1, a + cells + 2
            quads += [(a, c, b), (b, c, d)]
    indices = np.array(quads, dtype=np.uint32)
    normals = np.tile(np.array([0, 1, 0], np.float32), (len(positions), 1))
    tangents = np.tile(np.array([1, 0, 0, 1], np.float32), (len(positions), 1))
    return positions, normals, tangents, uv, indices


def sample_bundle(order=3, lightmap=(8, 6), visibility_dtype=np.float16, pca_components=4, raw=True,
                  textures=True, seed=0, pages=0, indirect=False, indirect_components=0) -> Bundle:
    """`pages` > 1: a paged lightmap (format 1.1), the grid's rows of triangles spread over the pages;
    `indirect`: with an indirect-light transfer (format 1.3), `indirect_components` > 0: PCA-compressed."""
    rng = np.random.default_rng(seed)
    positions, normals, tangents, uv, indices = grid_mesh(4)
    width, height = lightmap
    texture_list = []
    materials = [material_record(albedo=(0.8, 0.7, 0.6, 1.0))]
    if textures:
        albedo = rng.integers(0, 256, size=(12, 10, 4), dtype=np.uint8)
        normal = np.zeros((8, 16, 4), np.uint8)
        normal[...] = (128, 128, 255, 255)
        normal[:, ::3, 0] = 200
        texture_list = [Texture(fmt.TEXTURE_FORMAT_ALBEDO_SRGB8, build_mip_chain(albedo, "albedo")),
                        Texture(fmt.TEXTURE_FORMAT_NORMAL_RGBA8, build_mip_chain(normal, "normal"))]
        materials.append(material_record(albedo=(1, 1, 1, 1), uv_scale=(4, 4), albedo_texture=0, normal_texture=1,
                                         normal_strength=0.5))
    count = order * order
    lead = (pages, height, width) if pages else (height, width)
    visibility = rng.normal(size=(*lead, count)).astype(visibility_dtype) if raw else None
    pca = None
    if pca_components:
        pca = PcaVisibility(mean=rng.normal(size=count).astype(np.float32),
                            basis=rng.normal(size=(pca_components, count)).astype(np.float32),
                            weights=rng.normal(size=(*lead, pca_components)).astype(np.float16))
    validity = rng.random(lead) > 0.1
    page = None
    if pages:
        # vertex rows of the 5 x 5 grid, in page order (a triangle's last vertex names its page)
        page = np.minimum(np.arange(len(positions)) // 5 * pages // 5, pages - 1).astype(np.uint16)
    triangles = len(indices)
    submeshes = submesh_records([(0, triangles // 2, 0), (triangles // 2, triangles - triangles // 2,
                                                         len(materials) - 1)])
    return Bundle(
        metadata={"settings": {"visibility_order": order, "rays_per_texel": 256, "seed": 7},
                  "provenance": {"inputs": {"meshes/grid.gltf": "sha256:" + "0" * 64}, "tools": {"prt": "test"}}},
        positions=positions, normals=normals, tangents=tangents, uv0=uv * 4, uv1=uv, indices=indices,
        submeshes=submeshes, materials=np.array(materials, dtype=fmt.MATERIAL_RECORD), visibility_order=order,
        validity=validity, visibility=visibility, pca=pca, textures=texture_list, page=page,
        indirect=rng.uniform(0, 0.3, size=(height, width, 3, 9)).astype(np.float16) if indirect else None,
        indirect_pca=PcaVisibility(rng.uniform(0, 0.1, 27).astype(np.float32),
                                   rng.normal(size=(indirect_components, 27)).astype(np.float32),
                                   rng.normal(size=(height, width, indirect_components)).astype(np.float16))
        if indirect_components else None)


def sets_bundle(seed=0, visibility_dtype=np.float16, kinds=("raw", "pca", "none")) -> Bundle:
    """Format 1.2: the sample grid's triangles in thirds, one representation set each (by
    default raw order 3 on a 4x4 page, PCA order 4 with 2 components on two 2x3 pages, none;
    "cpca" (1.4): order 3, 3 clusters of 2 components on two 3x2 pages; "vertex" (1.5): order 3
    a vertex over the range of vertices its triangles use)."""
    rng = np.random.default_rng(seed)
    bundle = sample_bundle(order=3, seed=seed)
    sets = []
    for kind in kinds:
        if kind == "raw":
            sets.append(RepresentationSet("raw", 3, rng.random((1, 4, 4)) > 0.1,
                                          visibility=rng.normal(size=(1, 4, 4, 9)).astype(visibility_dtype)))
        elif kind == "pca":
            sets.append(RepresentationSet("pca", 4, rng.random((2, 3, 2)) > 0.1, pca=PcaVisibility(
                mean=rng.normal(size=16).astype(np.float32), basis=rng.normal(size=(2, 16)).astype(np.float32),
                weights=rng.normal(size=(2, 3, 2, 2)).astype(np.float16))))
        elif kind == "cpca":
            sets.append(RepresentationSet("cpca", 3, rng.random((2, 2, 3)) > 0.1, pca=ClusteredPcaVisibility(
                means=rng.normal(size=(3, 9)).astype(np.float32), bases=rng.normal(size=(3, 2, 9)).astype(np.float32),
                weights=rng.normal(size=(2, 2, 3, 2)).astype(np.float16),
                clusters=rng.integers(0, 3, size=(2, 2, 3)).astype(np.uint8))))
        elif kind == "vertex":
            sets.append(RepresentationSet("vertex", 3))  # its range and values once its triangles are known
        else:
            sets.append(RepresentationSet("none"))
    triangles = len(bundle.indices)
    cuts = np.linspace(0, triangles, len(sets) + 1).astype(int)
    bundle.submeshes = submesh_records([(int(cuts[n]), int(cuts[n + 1] - cuts[n]), n % len(bundle.materials), n)
                                        for n in range(len(sets))])
    for number, item in enumerate(sets):
        if item.kind == "vertex":
            used = bundle.indices[cuts[number]:cuts[number + 1]]
            item.first_vertex = int(used.min())
            item.visibility = rng.normal(size=(int(used.max()) - item.first_vertex + 1, 9)).astype(visibility_dtype)
    bundle.representation_sets = sets
    bundle.visibility = bundle.pca = bundle.validity = None
    bundle.visibility_order = max([item.visibility_order for item in sets], default=0)
    pages = max([item.pages for item in sets] + [1])
    bundle.page = (np.arange(len(bundle.positions)) // 5 % pages).astype(np.uint16)
    return bundle


def write_fuzz_seeds(directory) -> list:
    """Seed bundles for prt_bundle_fuzz: raw float16 (with a camera hint) and float32, PCA
    only, both, no textures, a paged lightmap (format 1.1), representation sets (1.2), an
    indirect-light transfer (1.3), CPCA sets (1.4), vertex sets (1.5)."""
    from pathlib import Path

    from prt.bundle import write_bundle

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    variants = {
        "raw16": dict(order=3, pca_components=0),
        "raw32_order6": dict(order=6, visibility_dtype=np.float32, pca_components=0),
        "pca_only": dict(order=4, raw=False, pca_components=6),
        "both_no_textures": dict(order=2, textures=False),
        "wide_lightmap": dict(order=3, lightmap=(17, 3)),
        "paged": dict(order=3, pages=3),
        "indirect": dict(order=3, indirect=True),
        "indirect_pca": dict(order=3, indirect_components=5),
        "sets": None,
        "sets_cpca": None,
        "sets_vertex": None,
    }
    paths = []
    for name, settings in variants.items():
        path = directory / f"{name}.prtb"
        if settings is None:
            kinds = {"sets_cpca": ("raw", "cpca", "none", "pca"),
                     "sets_vertex": ("vertex", "raw", "vertex", "none")}.get(name, ("raw", "pca", "none"))
            bundle = sets_bundle(kinds=kinds)
        else:
            bundle = sample_bundle(**settings)
        if name == "raw16":  # a camera hint for the viewers' JSON parsing (prt::bundle_view)
            bundle.metadata["camera"] = {"eye": [3.0, 2.0, 3.5], "target": [0.5, 0.0, 0.5], "fov": 45.0}
        write_bundle(path, bundle)
        paths.append(path)
    return paths


def assert_same(a, b):
    """Every array and record of two Bundles is equal (bit for bit)."""
    for name in ("positions", "normals", "tangents", "uv0", "uv1", "indices", "submeshes", "materials", "validity"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.visibility_order == b.visibility_order and a.pages == b.pages
    if a.page is None:
        assert b.page is None
    else:
        np.testing.assert_array_equal(a.page, b.page)
    _assert_same_visibility(a, b)
    assert (a.indirect is None) == (b.indirect is None)
    if a.indirect is not None:
        np.testing.assert_array_equal(a.indirect, b.indirect)
    assert (a.indirect_pca is None) == (b.indirect_pca is None)
    for name in ("mean", "basis", "weights") if a.indirect_pca is not None else ():
        np.testing.assert_array_equal(getattr(a.indirect_pca, name), getattr(b.indirect_pca, name), err_msg=name)
    assert (a.representation_sets is None) == (b.representation_sets is None)
    for set_a, set_b in zip(a.representation_sets or [], b.representation_sets or []):
        assert (set_a.kind, set_a.visibility_order, set_a.pages, set_a.first_vertex) == (
            set_b.kind, set_b.visibility_order, set_b.pages, set_b.first_vertex)
        if set_a.validity is not None:
            np.testing.assert_array_equal(set_a.validity, set_b.validity)
        _assert_same_visibility(set_a, set_b)
    assert len(a.textures) == len(b.textures)
    for ta, tb in zip(a.textures, b.textures):
        assert ta.format == tb.format and len(ta.levels) == len(tb.levels)
        for la, lb in zip(ta.levels, tb.levels):
            np.testing.assert_array_equal(la, lb)


def _assert_same_visibility(a, b):
    """Raw and PCA visibility of two bundles or two representation sets."""
    if a.visibility is None:
        assert b.visibility is None
    else:
        assert a.visibility.dtype == b.visibility.dtype
        np.testing.assert_array_equal(a.visibility, b.visibility)
    if a.pca is None:
        assert b.pca is None
    else:
        assert type(a.pca) is type(b.pca)
        names = ("means", "bases", "weights", "clusters") if isinstance(a.pca, ClusteredPcaVisibility) else (
            "mean", "basis", "weights")
        for name in names:
            np.testing.assert_array_equal(getattr(a.pca, name), getattr(b.pca, name), err_msg=name)


def rewrite_header(data: bytearray, **fields):
    """Set header fields of an encoded bundle in place and refresh the header CRC."""
    header = np.frombuffer(bytes(data[:64]), dtype=fmt.HEADER).copy()
    for key, value in fields.items():
        header[key] = value
    header["header_crc"] = 0
    header["header_crc"] = zlib.crc32(header.tobytes())
    data[:64] = header.tobytes()
    return data


def fix_chunk_crc(data: bytearray, fourcc: bytes) -> None:
    """Recompute the CRC of chunk `fourcc` in the table, then the table's and the header's."""
    header = np.frombuffer(bytes(data[:64]), dtype=fmt.HEADER)[0]
    count = int(header["chunk_count"])
    table = np.frombuffer(bytes(data[64:64 + 48 * count]), dtype=fmt.CHUNK_ENTRY).copy()
    for entry in table:
        if bytes(entry["fourcc"]) == fourcc:
            start, size = int(entry["offset"]), int(entry["size"])
            entry["crc"] = zlib.crc32(bytes(data[start:start + size]))
    data[64:64 + 48 * count] = table.tobytes()
    rewrite_header(data, chunk_table_crc=zlib.crc32(table.tobytes()))


if __name__ == "__main__":
    import sys

    for written in write_fuzz_seeds(sys.argv[1]):
        print(written)
