"""Lightmap unwrapping (prt.cook.unwrap). xatlas runs once per cook, so its determinism is a
test: the same mesh unwraps to the same vertex map, indices, UVs, resolution and chart count
in repeated runs, in this process and in a fresh one (no state carried between atlases).
Charts are made per mesh in bounded parts and packed together: each mesh keeps its own
texel density, pages stay within their size, and editing one mesh re-charts only it."""

import subprocess
import sys

# The mesh (a noisy sphere: many charts) and the digest of its unwrap, run here and in a
# fresh interpreter.
SCRIPT = """
import hashlib, json
import numpy as np, trimesh
from prt.cook.unwrap import xatlas_unwrap
mesh = trimesh.creation.icosphere(subdivisions=3, radius=2.0)
rng = np.random.default_rng(7)
positions = mesh.vertices * (1 + 0.05 * rng.standard_normal((len(mesh.vertices), 1)))
normals = trimesh.Trimesh(positions, mesh.faces, process=False).vertex_normals

def unwrap_digest():
    unwrapped = xatlas_unwrap(positions, normals, mesh.faces, density=20.0, padding=2)
    h = hashlib.sha256()
    for array in (unwrapped.vertex_map, unwrapped.indices, unwrapped.uv1):
        h.update(np.ascontiguousarray(array).tobytes())
    h.update(json.dumps([list(unwrapped.resolution), unwrapped.charts]).encode())
    return h.hexdigest(), unwrapped.charts
"""


def test_xatlas_unwrap_is_deterministic():
    scope: dict = {}
    exec(SCRIPT, scope)
    (first, charts), (second, _) = scope["unwrap_digest"](), scope["unwrap_digest"]()
    assert charts > 10 and first == second
    completed = subprocess.run([sys.executable, "-c", SCRIPT + "\nprint(unwrap_digest()[0])"], capture_output=True,
                               text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == first


# ---- charts per mesh, packed together (prt.cook.unwrap) -----------------------------------

import warnings  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import trimesh  # noqa: E402

from prt.baker import bake_visibility  # noqa: E402
from prt.cook import unwrap  # noqa: E402
from prt.cook.unwrap import (connected, overlapping_fraction, partition, surface_area, uv_area,  # noqa: E402
                             xatlas_unwrap)


def heightfield(cells: int, size: float = 20.0, lift: float = 0.0):
    xs = np.linspace(0.0, size, cells + 1)
    x, z = np.meshgrid(xs, xs)
    positions = np.stack([x, np.sin(x / 3.0) * np.cos(z / 4.0) + lift, z], axis=-1).reshape(-1, 3)
    cell = np.arange(cells * cells)
    a = (cell // cells) * (cells + 1) + cell % cells
    faces = np.concatenate([np.stack([a, a + cells + 1, a + 1], 1), np.stack([a + 1, a + cells + 1, a + cells + 2], 1)])
    normals = np.tile([0.0, 1.0, 0.0], (len(positions), 1))
    return positions, normals, faces


def two_meshes():
    """A heightfield (mesh 0) and a box-like second heightfield far above it (mesh 1)."""
    p0, n0, f0 = heightfield(24)
    p1, n1, f1 = heightfield(10, size=6.0, lift=30.0)
    return (np.concatenate([p0, p1]), np.concatenate([n0, n1]), np.concatenate([f0, f1 + len(p0)]),
            np.concatenate([np.zeros(len(f0), int), np.ones(len(f1), int)]))


def test_partition_covers_every_triangle_once_in_bounded_parts():
    positions, _, faces = heightfield(40)
    parts = partition(positions, faces, 300)
    assert all(len(part) <= 300 for part in parts) and len(parts) >= len(faces) // 300
    assert np.array_equal(np.sort(np.concatenate(parts)), np.arange(len(faces)))
    assert all(np.all(np.diff(part) > 0) for part in parts)  # mesh order inside a part
    again = partition(positions, faces, 300)
    assert all(np.array_equal(a, b) for a, b in zip(parts, again))


def test_partition_keeps_connected_components_whole_where_they_fit():
    """Components no larger than the limit are never cut (a cut is a seam to stitch): two
    separate heightfields of 200 and 800 triangles in parts of 900 are two whole parts, and
    a 1,152-triangle one beside them is cut into parts of at most 900."""
    meshes = [heightfield(10), heightfield(20, lift=5.0), heightfield(24, lift=10.0)]
    positions = np.concatenate([p for p, _, _ in meshes])
    offsets = np.cumsum([0] + [len(p) for p, _, _ in meshes])
    faces = np.concatenate([f + o for (_, _, f), o in zip(meshes, offsets)])
    owner = np.concatenate([np.full(len(f), k) for k, (_, _, f) in enumerate(meshes)])
    parts = partition(positions, faces, 900)
    assert np.array_equal(np.sort(np.concatenate(parts)), np.arange(len(faces)))
    assert all(len(part) <= 900 for part in parts)
    for mesh in (0, 1):
        assert sum(np.any(owner[part] == mesh) for part in parts) == 1  # in one part, whole
    assert sum(np.any(owner[part] == 2) for part in parts) >= 2


@pytest.mark.parametrize("scale", [1.0, 2.0, 0.5])
def test_each_mesh_gets_its_texel_density(scale, monkeypatch):
    """Per mesh, lightmap texel area / surface area = (density x lightmap_scale)^2, within
    the packing's per-chart rounding (charts gain up to a texel at each border: 15% here);
    the geometry is the input's, triangle for triangle; no two triangles share a texel.
    (Planar parts no larger than the xatlas parts, so that the big mesh is charted in parts.)"""
    monkeypatch.setattr(unwrap, "PLANAR_PART_TRIANGLES", 0)
    positions, normals, faces, entries = two_meshes()
    density = 4.0
    result = xatlas_unwrap(positions, normals, faces, density, 2, entries=entries, scales=[1.0, scale],
                           part_triangles=200)
    np.testing.assert_array_equal(positions[result.vertex_map][result.indices], positions[faces])
    assert result.uv1.min() >= 0.0 and result.uv1.max() <= 1.0 and result.pages == 1
    texels = result.uv1 * np.array(result.resolution)
    for mesh, factor in ((0, 1.0), (1, scale)):
        chosen = entries == mesh
        ratio = uv_area(texels, result.indices[chosen]) / surface_area(positions, faces[chosen])
        assert ratio == pytest.approx((density * factor) ** 2, rel=0.15)
    assert overlapping_fraction(result.uv1, result.indices, result.resolution) == 0.0
    assert result.charts >= len(faces[entries == 0]) // 200  # the big mesh was charted in parts


def scattered_quads(count: int, seed: int = 0):
    """`count` separate 0.3 m quads far apart: one chart each, so the padding dominates."""
    rng = np.random.default_rng(seed)
    corners = np.array([[0, 0, 0], [0.3, 0, 0], [0.3, 0, 0.3], [0, 0, 0.3]])
    positions = np.concatenate([corners + [x, 0, z] for x, z in rng.uniform(-50, 50, (count, 2))])
    faces = np.concatenate([np.array([[0, 2, 1], [0, 3, 2]]) + 4 * k for k in range(count)])
    return positions, np.tile([0.0, 1.0, 0.0], (len(positions), 1)), faces


def test_an_explicit_resolution_keeps_the_gutters():
    """Many small charts at an explicit resolution: the first density (the surface at 0.75
    fill) overflows it, because every chart's 2-texel padding does not shrink with it. The
    same charts are packed again at lower densities until they fit, so the atlas is not
    scaled down (which would shrink the gutters below the padding): no two charts' texel
    footprints (their covered texels, grown by the bilinear filter's one texel) touch."""
    positions, normals, faces = scattered_quads(300)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = unwrap.lightmap_uvs(positions, normals, faces, None, uv_source="unwrap", density=None,
                                     resolution=(128, 128), padding=2, where="test")
    assert result.resolution == (128, 128) and result.gutter_scale == 1.0
    texels = result.uv1[result.indices] * 128  # (T, 3, 2)
    low = np.floor(texels.min(axis=1) - 0.5).astype(int) - 1  # bilinear footprint, grown by a texel
    high = np.ceil(texels.max(axis=1) - 0.5).astype(int) + 1
    owner = np.full((130, 130), -1)
    for quad in range(300):
        x0, y0 = low[2 * quad:2 * quad + 2].min(axis=0) + 1
        x1, y1 = high[2 * quad:2 * quad + 2].max(axis=0) + 1
        region = owner[y0:y1 + 1, x0:x1 + 1]
        assert np.all(region == -1), f"quad {quad} touches quad {region.max()}"
        region[:] = quad


@pytest.mark.parametrize("tight", [False, True])
def test_the_density_search_does_not_depend_on_the_cores(tight):
    """The fixed-resolution search packs its rounds' densities at once in as many xatlas
    children as it is given; its schedule does not depend on them, so the UVs are the same
    bytes with one child as with two, and the charts still fit the page with their gutters."""
    positions, normals, faces = scattered_quads(300)
    results = [unwrap.lightmap_uvs(positions, normals, faces, None, uv_source="unwrap", density=None,
                                   resolution=(128, 128), padding=1, where="test", tight=tight, workers=workers)
               for workers in (1, 2)]
    assert results[0].gutter_scale == 1.0 and results[0].resolution == (128, 128)
    for name in ("uv1", "indices", "vertex_map"):
        assert getattr(results[0], name).tobytes() == getattr(results[1], name).tobytes()
    assert results[0].uv1.max() <= 1.0 and results[0].utilisation == results[1].utilisation


def test_the_search_says_what_the_brute_force_gained():
    """After the fast search, the brute-force packings report their time and the density
    they reached over the fast placement's best: more for 300 scattered quads at 128² (they
    fit 6% denser), nothing for one quad at 64² (the fast placement already fills what the
    page allows), and no brute force at all with packing = "fast"."""
    def searched(mesh, side, tight=True):
        positions, normals, faces = mesh
        return unwrap.lightmap_uvs(positions, normals, faces, None, uv_source="unwrap", density=None,
                                   resolution=(side, side), padding=1, where="test", tight=tight)

    scattered, single = scattered_quads(300), scattered_quads(1)
    gained = searched(scattered, 128)
    assert gained.brute_force_seconds > 0 and gained.brute_force_gain > 1.02
    nothing = searched(single, 64)
    assert nothing.brute_force_seconds > 0 and nothing.brute_force_gain == 1.0
    fast = searched(scattered, 128, tight=False)
    assert (fast.brute_force_seconds, fast.brute_force_gain) == (0.0, 1.0)


def test_a_cook_says_when_the_brute_force_fitted_nothing_more(tmp_path):
    """The cook summary names the brute-force packing's time when it fitted nothing more than
    the fast placement (packing = "fast" would give the same lightmap), only in the cook that
    unwrapped, and not with packing = "fast" or where the brute force gained."""
    from prt.bundle import read_bundle
    from prt.cook import cook

    scene = ('[lightmap]\nresolution = [64, 64]\n{packing}[visibility]\norder = 2\nrays_per_texel = 8\n'
             '[[materials]]\nname = "m"\n[[meshes]]\nprimitive = "plane"\nsize = [2.0, 2.0]\n')
    hint = 'lightmap.packing = "fast" gives this lightmap without it'
    manifest = tmp_path / "plane.toml"
    manifest.write_text(scene.format(packing=""))
    first = cook(manifest, tmp_path / "plane.prtb", cache_dir=tmp_path / "cache")
    assert first.brute_force_unused_seconds > 0 and hint in first.line()
    again = cook(manifest, tmp_path / "again.prtb", cache_dir=tmp_path / "cache")  # the unwrap from the cache
    assert again.brute_force_unused_seconds == 0 and hint not in again.line()
    manifest.write_text(scene.format(packing='packing = "fast"\n'))
    fast = cook(manifest, tmp_path / "fast.prtb", cache_dir=tmp_path / "cache")
    assert hint not in fast.line()
    # and its lightmap is the tight cook's
    assert read_bundle(tmp_path / "fast.prtb").uv1.tobytes() == read_bundle(tmp_path / "plane.prtb").uv1.tobytes()


def test_a_chart_that_xatlas_shrinks_does_not_fit():
    """xatlas scales a chart larger than the page down until it fits, so a packing into the
    page can look like a fit at any density: the search takes it for one only where the
    charts keep their area at the density asked, and one large triangle ends in [0, 1] at
    the density that fills the page (not run off to ever larger ones)."""
    positions = np.array([[0.0, 0.0, 0.0], [200.0, 0.0, 0.0], [0.0, 200.0, 0.0]])
    normals = np.tile([0.0, 0.0, 1.0], (3, 1))
    result = unwrap.lightmap_uvs(positions, normals, np.array([[0, 1, 2]]), None, uv_source="unwrap",
                                 density=None, resolution=(64, 64), padding=1, where="test")
    assert result.resolution == (64, 64) and result.gutter_scale == 1.0
    assert 0.0 <= result.uv1.min() and result.uv1.max() <= 1.0
    side = np.ptp(result.uv1, axis=0).max() * 64  # the legs' length in texels
    assert 0.8 * 64 < side < 64


def crowded_charts(seed: int = 3):
    """A noisy sphere (curved: many xatlas charts), 120 scattered quads and 120 small
    triangles at random orientations: many charts of a few texels each at 128²."""
    rng = np.random.default_rng(seed)
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=2.0)
    sphere_positions = sphere.vertices * (1 + 0.05 * rng.standard_normal((len(sphere.vertices), 1)))
    quad_positions, _, quad_faces = scattered_quads(120, seed)
    corners = rng.normal(size=(120, 3, 3)) * 0.25 + rng.uniform(-50, 50, (120, 1, 3))
    positions = np.concatenate([sphere_positions, quad_positions, corners.reshape(-1, 3)])
    faces = np.concatenate([sphere.faces, quad_faces + len(sphere_positions),
                            np.arange(360).reshape(-1, 3) + len(sphere_positions) + len(quad_positions)])
    normals = trimesh.Trimesh(positions, faces, process=False).vertex_normals
    return positions, normals, faces


def foreign_lookups(padding: int) -> tuple[int, int]:
    """The crowded charts unwrapped at 128² with `padding` and baked (dilation included):
    how many of the triangles' bilinear lookups read a texel of another chart or an empty
    one at a weight above 0, and how many charts read more than one chart id or share one; and the texels the
    baker counts in two charts' footprints. Each triangle is looked up at its corners, edge
    midpoints and 24 random interior points, each lookup reading four texels (clamped at
    the edges, as the renderer's sampler is)."""
    positions, normals, faces = crowded_charts()
    result = unwrap.lightmap_uvs(positions, normals, faces, None, uv_source="unwrap", density=None,
                                 resolution=(128, 128), padding=padding, where="test")
    assert result.gutter_scale == 1.0 and result.charts > 200
    baked = bake_visibility(positions[result.vertex_map].astype(np.float32),
                            normals[result.vertex_map].astype(np.float32), result.uv1.astype(np.float32),
                            result.indices.astype(np.uint32), lightmap_size=result.resolution, order=2,
                            rays_per_texel=1, classification_rays=0, stitch_seams=False)
    charts, coverage = baked["charts"], baked["coverage"]
    width, height = result.resolution
    rng = np.random.default_rng(0)
    weights = np.concatenate([np.eye(3), [[0.5, 0.5, 0], [0, 0.5, 0.5], [0.5, 0, 0.5]],
                              rng.dirichlet(np.ones(3), 24)])
    points = np.einsum("pk,tkd->tpd", weights, result.uv1[result.indices]) * [width, height] - 0.5
    low = np.floor(points).astype(int)
    fraction = points - low
    read = [(np.clip(low[..., 1] + dy, 0, height - 1), np.clip(low[..., 0] + dx, 0, width - 1))
            for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1))]
    # a texel read at a weight below the baker's footprint margin (1/1024: a lookup on the
    # border of the texel's 2 x 2 square, to within rounding) does not count
    along_x, along_y = fraction[..., 0], fraction[..., 1]
    weight = np.stack([(along_x if dx else 1 - along_x) * (along_y if dy else 1 - along_y)
                       for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1))], axis=-1)  # (T, points, 4)
    assert not np.all([coverage[y, x] for y, x in read]), "no lookup reads the gutter ring"
    # every lookup of a triangle reads the id its first interior point reads most; the charts
    # (triangles joined by shared unwrap vertices) each read one id, and no two charts read the same
    ids = np.stack([charts[y, x] for y, x in read], axis=-1)  # (T, points, 4)
    first_interior = 6
    own = ids[np.arange(len(ids)), first_interior, np.argmax(weight[:, first_interior], axis=1)]
    ids = np.where(weight > 1 / 1024, ids, own[:, None, None])
    _, component = connected(np.concatenate([result.indices[:, [0, 1]], result.indices[:, [1, 2]]]),
                             len(result.uv1))
    pairs = np.unique(np.stack([component[result.indices[:, 0]], own], axis=1), axis=0)
    charts_with_two_ids = len(pairs) - len(np.unique(pairs[:, 0]))
    ids_of_two_charts = len(pairs) - len(np.unique(pairs[:, 1]))
    foreign = int((ids != own[:, None, None]).sum() + (own < 0).sum()) + charts_with_two_ids + ids_of_two_charts
    return foreign, int(baked["stats"]["shared_footprint_texels"])


@pytest.mark.parametrize("padding", [0, 1, 2])
def test_bilinear_lookups_read_only_their_own_chart(padding):
    """The lightmap has no mips and is read bilinearly: every lookup inside a triangle reads
    four texels, and after the bake's dilation every one it reads at a weight above 0 must
    hold the triangle's own chart. xatlas keeps the charts' bilinear footprints apart, at
    padding 0 edge to edge, and the dilation fills a footprint's uncovered ring from its own
    chart (a neighbouring chart's covered texels may border it at padding 0:
    tests/test_baker.py). Some lookups read that ring, so the test is about the gutter and not
    only about covered texels. The baker finds no texel in two charts' footprints either."""
    assert foreign_lookups(padding) == (0, 0)


def test_a_packing_whose_footprints_share_texels_gets_a_gutter_texel():
    """At padding 0 xatlas packs the charts' footprints edge to edge by its own estimate of
    them, which can miss a texel: the two triangles of a 2 m plane at 64², packed as two
    charts apex to edge, would share 4 texels (the bake's own count, from the UVs). The unwrap
    checks every padding-0 packing and then packs with a padding of 1 instead; the crowded
    charts keep padding 0."""
    positions = np.array([[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]], np.float64)
    normals = np.tile([0.0, 1.0, 0.0], (4, 1))
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    plane = unwrap.lightmap_uvs(positions, normals, faces, None, uv_source="unwrap", density=None,
                                resolution=(64, 64), padding=0, where="test")
    assert plane.padding == 1 and plane.shared_unpadded == 4
    page = np.zeros(len(plane.uv1), np.int64)
    assert unwrap.shared_footprint_texels(plane.uv1, plane.indices, page, plane.resolution) == 0
    positions, normals, faces = crowded_charts()
    crowded = unwrap.lightmap_uvs(positions, normals, faces, None, uv_source="unwrap", density=None,
                                  resolution=(128, 128), padding=0, where="test")
    assert crowded.padding == 0 and crowded.shared_unpadded == 0


def test_charts_beyond_the_page_size_go_to_more_pages():
    """Every page has the same size, at most max_page_size; a triangle's three vertices are on
    one page; no two triangles overlap on any page."""
    positions, normals, faces = heightfield(40, size=40.0)
    result = xatlas_unwrap(positions, normals, faces, 8.0, 2, max_page_size=128, part_triangles=200)
    assert result.pages > 1 and result.resolution[0] == result.resolution[1] <= 128
    assert len(result.utilisation) == result.pages
    triangle_pages = result.page[result.indices]
    assert np.all(triangle_pages == triangle_pages[:, :1])
    for page in range(result.pages):
        on_page = triangle_pages[:, 0] == page
        assert on_page.any()
        assert overlapping_fraction(result.uv1, result.indices[on_page], result.resolution) == 0.0


@pytest.mark.parametrize("quads", [80, 260])
def test_pages_are_balanced(quads, monkeypatch):
    """Charts a little over one page's worth (80 quads of 6 x 6 texels and their padding at
    page 96), or some four pages' worth: packed into as many pages as full-size pages take,
    of the smallest side that still holds them, so that the last page is not left mostly
    empty and the texture array is smaller; every triangle on one page, no overlaps."""
    positions, normals, faces = scattered_quads(quads)
    monkeypatch.setattr(unwrap, "BALANCE_ATTEMPTS", 0)  # the pages xatlas fills one after another
    monkeypatch.setattr(unwrap, "BALANCE_TIGHT_ATTEMPTS", 0)
    full = xatlas_unwrap(positions, normals, faces, 20.0, 2, max_page_size=96)
    monkeypatch.undo()
    result = xatlas_unwrap(positions, normals, faces, 20.0, 2, max_page_size=96)
    assert full.resolution == (96, 96) and full.pages > 1
    assert result.pages == full.pages and result.resolution[0] == result.resolution[1] < 96
    assert min(result.utilisation) > min(full.utilisation)
    assert result.pages * result.resolution[0] ** 2 < full.pages * 96 ** 2
    triangle_pages = result.page[result.indices]
    assert np.all(triangle_pages == triangle_pages[:, :1])
    for page in range(result.pages):
        on_page = triangle_pages[:, 0] == page
        assert overlapping_fraction(result.uv1, result.indices[on_page], result.resolution) == 0.0


def test_editing_one_mesh_recharts_only_that_mesh(tmp_path):
    """The per-mesh chart stage is keyed by the mesh's own content: changing one mesh of
    two misses its charts and hits the other's."""
    from prt.cook import cook

    def manifest(height):
        path = tmp_path / "scene.toml"
        path.write_text('[lightmap]\ntexels_per_metre = 4\n[visibility]\norder = 2\nrays_per_texel = 8\n'
                        '[[materials]]\nname = "m"\n'
                        '[[meshes]]\nprimitive = "box"\nsize = [2.0, 1.0, 2.0]\n'
                        f'[[meshes]]\nprimitive = "box"\nsize = [1.0, {height}, 1.0]\ntranslation = [4.0, 0.0, 0.0]\n')
        return path

    first = cook(manifest(1.0), tmp_path / "a.prtb", cache_dir=tmp_path / "cache")
    assert first.cache_misses.count("charts") == 2
    second = cook(manifest(3.0), tmp_path / "b.prtb", cache_dir=tmp_path / "cache")
    assert second.cache_hits.count("charts") == 1 and second.cache_misses.count("charts") == 1


def test_a_heightfield_part_is_one_planar_chart():
    """A gently sloped heightfield projects onto the plane across its mean normal: one chart
    of its own vertices, every triangle keeping its orientation, its area within cos 25°."""
    positions, _, faces = heightfield(12, size=6.0)
    chart = unwrap.planar_layout(positions, faces)
    assert chart is not None
    vertex_map, indices, layout = chart
    np.testing.assert_array_equal(vertex_map, np.arange(len(positions)))  # no pinch: its own vertices
    np.testing.assert_array_equal(indices, faces)
    q = layout[faces]
    signed = 0.5 * ((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
                    - (q[:, 2, 0] - q[:, 0, 0]) * (q[:, 1, 1] - q[:, 0, 1]))
    assert np.all(np.sign(signed) == np.sign(signed[0]))  # one orientation: no fold
    area = surface_area(positions, faces)
    assert np.abs(signed).sum() == pytest.approx(area, rel=1 - unwrap.PLANAR_COSINE)


def test_a_terrain_cut_into_parts_is_one_chart_a_part(monkeypatch):
    """A heightfield cut by the k-d split: every part is taken as a planar chart (the cut
    leaves parts whose triangles touch at a corner only: those pinches are allowed, and the
    pinch vertex is given once to each fan, else the packing, which cuts charts at such a
    vertex, moved one fan and stretched the other's triangles across the atlas), the packed
    atlas has no overlaps, and xatlas charts nothing. (Planar parts held to the xatlas part
    size, so that the cut makes the pinches this is about.)"""
    from prt.bench.level import terrain

    monkeypatch.setattr(unwrap, "PLANAR_PART_TRIANGLES", 0)
    positions, faces = terrain(20_000)  # the generated level's: its diagonals make the k-d cut pinch
    positions = positions * [1.0, 0.3, 1.0]  # its 2 m cells at a third of the relief: slopes within 25°
    normals = np.tile([0.0, 1.0, 0.0], (len(positions), 1))
    parts = partition(positions, faces, 300)
    pinched = 0
    for members in parts:
        used, local = np.unique(faces[members], return_inverse=True)
        local = local.reshape(-1, 3)
        chart = unwrap.planar_layout(positions[used], local)
        assert chart is not None
        vertex_map, indices, _ = chart
        np.testing.assert_array_equal(vertex_map[indices], local)  # the same triangles
        pinched += len(vertex_map) > len(used)
    assert pinched > 0  # the case the pinch rule is for does occur
    result = xatlas_unwrap(positions, normals, faces, 1.0, 2, part_triangles=300)
    assert result.charts == len(parts)
    assert overlapping_fraction(result.uv1, result.indices, result.resolution) == 0.0


def folded_sheet():
    """A strip folded back over itself (a 'Z' seen from the side): all normals near +Y, but
    its projection overlaps."""
    xs = np.array([0.0, 1.0, 2.0])
    rows = []
    for x, y in ((0.0, 0.0), (2.0, 0.05), (0.2, 0.1)):  # there, back, and over again
        rows.append(np.stack([np.full(3, x), np.full(3, y), xs], axis=1))
    positions = np.concatenate(rows)
    faces = []
    for row in range(2):
        for k in range(2):
            a, b = 3 * row + k, 3 * (row + 1) + k
            faces += [[a, b, a + 1], [a + 1, b, b + 1]]
    faces = np.array(faces)
    # orient every triangle towards +Y (the fold's return strip is upside down, as a folded sheet's is)
    corners = positions[faces]
    up = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])[:, 1] > 0
    faces[~up] = faces[~up][:, ::-1]
    return positions, faces


@pytest.mark.parametrize("shape", ["fold", "cylinder", "steep"])
def test_parts_that_do_not_project_go_to_xatlas(shape):
    """A fold overlaps itself in projection, a cylinder's normals span 360°, a steep
    heightfield leans past 25°: none is taken as a planar chart."""
    if shape == "fold":
        positions, faces = folded_sheet()
    elif shape == "cylinder":
        angles = np.linspace(0, 2 * np.pi, 17)[:-1]
        ring = np.stack([np.cos(angles), np.zeros(16), np.sin(angles)], 1)
        positions = np.concatenate([ring, ring + [0, 1, 0]])
        faces = np.array([[k, (k + 1) % 16, 16 + k] for k in range(16)]
                         + [[(k + 1) % 16, 16 + (k + 1) % 16, 16 + k] for k in range(16)])
    else:
        positions, _, faces = heightfield(12, size=6.0)
        positions = positions * [1.0, 3.0, 1.0]  # slopes up to atan(3 / 3 x ...) past 25°
    assert unwrap.planar_layout(positions, faces) is None


def test_part_size_bounds_the_unwrap_of_a_connected_mesh(monkeypatch):
    """A connected 20,000-triangle heightfield is charted in parts of PART_TRIANGLES, so it has
    at least that many charts (one xatlas part would make it a single chart)."""
    monkeypatch.setattr(unwrap, "PLANAR_PART_TRIANGLES", 0)
    positions, normals, faces = heightfield(100, size=100.0)
    result = xatlas_unwrap(positions, normals, faces, 2.0, 2)
    assert result.charts >= len(faces) // unwrap.PART_TRIANGLES


@pytest.mark.parametrize("max_page_size", [0, 256])
def test_planar_parts_grow_to_their_bounds(max_page_size):
    """A gentle terrain is charted by projection in parts larger than xatlas' (fewer
    charts, so fewer seams and gutters): each planar chart has at most PLANAR_PART_TRIANGLES
    triangles and at most planar_chart_texels(page) texels a side, a steep one falls back to
    parts of PART_TRIANGLES; the geometry is the input's and no two triangles share a texel."""
    from prt.bench.level import terrain

    positions, faces = terrain(40_000)
    positions = positions * [1.0, 0.3, 1.0]  # slopes within 25°
    normals = np.tile([0.0, 1.0, 0.0], (len(positions), 1))
    density = 4.0
    charts = unwrap.chart_mesh(positions, normals, faces, density, 2, 1000,
                               unwrap.planar_chart_texels(max_page_size))
    if not max_page_size:
        assert charts.charts < len(faces) // 1000 // 4  # far fewer charts than xatlas parts
    components, component = unwrap.connected(np.concatenate([charts.indices[:, :2], charts.indices[:, 1:]]),
                                              len(charts.vertex_map))
    sizes = np.bincount(component[charts.indices[:, 0]], minlength=components)
    assert sizes.max() <= unwrap.PLANAR_PART_TRIANGLES
    for chart in range(components):
        layout = charts.layout[np.unique(charts.indices[component[charts.indices[:, 0]] == chart])]
        assert np.ptp(layout, axis=0).max() * density <= unwrap.planar_chart_texels(max_page_size) + 1e-9
    result = xatlas_unwrap(positions, normals, faces, density, 2, part_triangles=1000, max_page_size=max_page_size)
    np.testing.assert_array_equal(positions[result.vertex_map][result.indices], positions[faces])
    triangle_pages = np.zeros(len(faces)) if result.page is None else result.page[result.indices[:, 0]]
    for page in range(result.pages):
        on_page = triangle_pages == page
        assert overlapping_fraction(result.uv1, result.indices[on_page], result.resolution) == 0.0


def test_a_scene_beyond_the_page_size_cooks_into_pages(tmp_path):
    """Charts that need more than max_page_size go to several pages: the bundle is a paged
    lightmap (format 1.1) that both readers read alike, every page holds baked texels, the
    summary gives each page's utilisation (from the bake or its cache), the centroid of each
    triangle lands on a covered texel of its own page, and the cook is bit-identical on one
    thread and on all."""
    from prt.bundle import read_bundle
    from prt.bundle.native import read_bundle_native
    from prt.cook import cook

    manifest = tmp_path / "scene.toml"
    manifest.write_text('[lightmap]\ntexels_per_metre = 8\nmax_page_size = 64\n'
                        '[visibility]\norder = 3\npca_components = 4\nraw = true\nrays_per_texel = 16\n'
                        '[[materials]]\nname = "m"\n[[meshes]]\nprimitive = "plane"\nsize = [12.0, 12.0]\n'
                        '[[meshes]]\nprimitive = "box"\nsize = [3.0, 3.0, 3.0]\ntranslation = [0.0, 1.5, 0.0]\n')
    summary = cook(manifest, tmp_path / "paged.prtb", cache_dir=tmp_path / "cache")
    bundle = read_bundle(tmp_path / "paged.prtb")
    assert summary.pages == bundle.pages > 1 and bundle.lightmap_size[0] == bundle.lightmap_size[1] <= 64
    # utilisation page by page: each page's covered texels over its texels, in the summary line
    assert len(summary.page_texels) == summary.pages and sum(summary.page_texels) == summary.texels
    assert all(0.0 < share <= 1.0 for share in summary.page_utilisation)
    assert "; pages " + ", ".join(f"{100 * share:.0f}%" for share in summary.page_utilisation) in summary.line()
    again = cook(manifest, tmp_path / "again.prtb", cache_dir=tmp_path / "cache")  # from the cached bake
    assert "bake" in again.cache_hits and again.page_texels == summary.page_texels
    native = read_bundle_native(tmp_path / "paged.prtb")
    np.testing.assert_array_equal(bundle.visibility, native.visibility)
    np.testing.assert_array_equal(bundle.page, native.page)
    assert all(bundle.validity[page].any() for page in range(bundle.pages))
    pages = bundle.page[bundle.indices]
    assert np.all(pages == pages[:, :1])
    centre = bundle.uv1[bundle.indices].mean(axis=1) * 64
    texel = np.minimum(centre.astype(int), 63)
    stored = np.abs(bundle.visibility[pages[:, 0], texel[:, 1], texel[:, 0]]).sum(axis=1)
    assert np.all(stored > 0)
    cook(manifest, tmp_path / "one-thread.prtb", cache_dir=tmp_path / "cache-1", jobs=1)
    assert (tmp_path / "one-thread.prtb").read_bytes() == (tmp_path / "paged.prtb").read_bytes()
