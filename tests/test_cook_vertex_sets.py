"""Meshes stored with visibility a vertex (`[[meshes]] visibility_at`, format 1.5):

- the cooked bundle has the lightmap of the other meshes and one vertex set whose rows are,
  vertex for vertex, what the baker's point bake gives at the bundle's own vertices of those
  meshes against the whole scene (within the float16 storage step); both readers read it,
  the renderer draws it per mesh;
- the vertex meshes occlude the lightmap's bake (a wall at vertices darkens the floor);
- they take no room in the lightmap (its charts hold only the other meshes);
- "auto" picks vertices for many sub-texel pieces and texels for a large surface;
- combinations the cooker cannot store yet are refused by name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import prt
from prt.baker import bake_point_visibility
from prt.bundle import read_bundle
from prt.bundle.native import bundle_from_reader
from prt.cook import CookError, cook, load_manifest
from prt.cook.vertex_sets import pieces_at_vertices

SCENE = """
[lightmap]
texels_per_metre = {density}
[visibility]
order = 4
rays_per_texel = 64
[[materials]]
name = "ground"
albedo = [0.5, 0.5, 0.5]
[[meshes]]
primitive = "plane"
size = [12.0, 12.0]
{wall}
"""
WALL = """
[[meshes]]
primitive = "box"
size = [0.2, 4.0, 8.0]
translation = [0.0, 2.0, 0.0]
visibility_at = "{at}"
"""


def write(directory: Path, at: str | None, density: float = 4.0) -> Path:
    manifest = directory / f"scene-{at}.toml"
    manifest.write_text(SCENE.format(density=density, wall=WALL.format(at=at) if at else ""))
    return manifest


def test_a_mesh_at_vertices_is_a_vertex_set_of_its_bake(tmp_path):
    summary = cook(write(tmp_path, "vertices"), tmp_path / "wall.prtb")
    bundle = read_bundle(tmp_path / "wall.prtb")
    assert bundle.metadata["format_version"] == "1.5"
    lightmap, vertices = bundle.representation_sets
    assert (lightmap.kind, vertices.kind, vertices.visibility_order) == ("raw", "vertex", 4)
    first, count = vertices.first_vertex, vertices.vertex_count
    assert first + count == len(bundle.positions)
    named = bundle.submeshes["representation_set"]
    for record in bundle.submeshes[named == 1]:  # the wall's triangles use the set's vertices only
        used = bundle.indices[record["first_triangle"]:record["first_triangle"] + record["triangle_count"]]
        assert used.min() >= first and used.max() < first + count
    # what the point bake gives at those vertices, against every triangle of the bundle
    expected = bake_point_visibility(bundle.positions, bundle.normals, bundle.indices,
                                     sample_positions=bundle.positions[first:], sample_normals=bundle.normals[first:],
                                     order=4, rays_per_point=64, seed=0)["coefficients"]
    stored = vertices.visibility.astype(np.float64)
    step = np.abs(expected) * 2.0 ** -11 + 2.0 ** -25  # float16 rounding, subnormals included
    assert np.all(np.abs(stored - expected) <= step)
    assert_same_sets(bundle, bundle_from_reader(prt.BundleReader(str(tmp_path / "wall.prtb"))))
    assert "raw order 4 a vertex: 1 mesh" in summary.line()
    renderer = prt.Renderer(width=96, height=64)
    renderer.load_bundle(str(tmp_path / "wall.prtb"))
    renderer.set_camera(eye=(4.0, 3.0, 4.0), target=(0.0, 1.0, 0.0))
    lighting = np.zeros((25, 3))
    lighting[0] = 1.0
    renderer.set_lighting(lighting)
    image = renderer.render_image(renderer.default_method)
    sets = renderer.render_image("material", alpha=True)
    drawn = sets[..., 3] > 0.5
    assert renderer.default_method == "per_mesh" and np.isfinite(image).all()
    assert (drawn & (np.round(sets[..., 1]) == 1)).sum() > 50 and image[drawn][:, :3].min() > 0


def assert_same_sets(a, b):
    for first, second in zip(a.representation_sets, b.representation_sets):
        assert (first.kind, first.visibility_order, first.first_vertex) == (
            second.kind, second.visibility_order, second.first_vertex)
        np.testing.assert_array_equal(first.visibility, second.visibility)


def test_the_vertex_mesh_occludes_the_lightmap_and_takes_none_of_it(tmp_path):
    cook(write(tmp_path, None), tmp_path / "open.prtb")
    cook(write(tmp_path, "vertices"), tmp_path / "vertices.prtb")
    cook(write(tmp_path, "texels"), tmp_path / "texels.prtb")
    open_floor, beside = read_bundle(tmp_path / "open.prtb"), read_bundle(tmp_path / "vertices.prtb")
    lightmap = beside.representation_sets[0]

    def mean_v0(visibility, validity):
        return float(visibility[..., 0][validity].astype(np.float64).mean())

    # a 4 m x 8 m wall across a 12 m floor: the floor's mean unoccluded share drops by about
    # a tenth (estimated from the wall's solid angle over the floor); an unoccluded bake would
    # keep it within the 64-ray noise of the open floor's (< 1%)
    assert mean_v0(lightmap.visibility, lightmap.validity) < 0.95 * mean_v0(open_floor.visibility, open_floor.validity)
    # the lightmap holds the floor alone: about the open floor's texels, fewer than with the wall's charts
    with_wall_charts = read_bundle(tmp_path / "texels.prtb")
    assert lightmap.validity.sum() <= 1.05 * open_floor.validity.sum() < with_wall_charts.validity.sum()


def blades(count: int, seed: int = 0):
    """`count` separate blades of 2 cm x 0.5 m (two triangles, four vertices each)."""
    rng = np.random.default_rng(seed)
    pieces = []
    for number in range(count):
        x, z = rng.uniform(-5, 5, 2)
        corners = np.array([[x, 0, z], [x + 0.02, 0, z], [x + 0.02, 0.5, z], [x, 0.5, z]])
        pieces.append((corners, np.array([[0, 1, 2], [0, 2, 3]]) + 4 * number))
    return np.concatenate([p for p, _ in pieces]), np.concatenate([f for _, f in pieces])


def test_auto_picks_vertices_piece_by_piece():
    """A blade of 0.01 m² is 0.16 texel² at 4 texels/m against its 4 vertices: vertices. A
    12 m plane of 4 vertices is 2,304 texels: texels. In one mesh each piece is judged on its
    own; at 40 texels/m a blade has 16 texels, and 4 vertices no longer outnumber them."""
    positions, indices = blades(200)
    plane = np.array([[-6, 0, -6], [6, 0, -6], [6, 0, 6], [-6, 0, 6]], float)
    mixed_positions = np.concatenate([positions, plane])
    mixed = np.concatenate([indices, np.array([[0, 2, 1], [0, 3, 2]]) + len(positions)])
    chosen = pieces_at_vertices(mixed_positions, mixed, 4.0)
    assert chosen[:len(indices)].all() and not chosen[len(indices):].any()
    assert not pieces_at_vertices(positions, indices, 40.0).any()


def test_auto_stores_a_large_wall_in_the_lightmap(tmp_path):
    cook(write(tmp_path, "auto"), tmp_path / "auto.prtb")
    assert read_bundle(tmp_path / "auto.prtb").representation_sets is None  # one lightmap: nothing sub-texel


def test_auto_splits_one_mesh_between_the_lightmap_and_its_vertices(tmp_path):
    """A glTF mesh of a 6 m plate and 200 blades, with visibility_at = "auto": the plate's
    triangles go to the lightmap, the blades' to the vertex set, and both sets name the mesh."""
    import trimesh

    positions, indices = blades(200)
    plate = np.array([[-3, 0.01, -3], [3, 0.01, -3], [3, 0.01, 3], [-3, 0.01, 3]], float)
    mesh = trimesh.Trimesh(np.concatenate([positions, plate]),
                           np.concatenate([indices, np.array([[0, 2, 1], [0, 3, 2]]) + len(positions)]), process=False)
    mesh.export(tmp_path / "mixed.glb")
    manifest = tmp_path / "mixed.toml"
    manifest.write_text(SCENE.format(density=4.0, wall='[[meshes]]\nfile = "mixed.glb"\nvisibility_at = "auto"\n'))
    cook(manifest, tmp_path / "mixed.prtb")
    bundle = read_bundle(tmp_path / "mixed.prtb")
    lightmap, vertices = bundle.representation_sets
    assert vertices.vertex_count == 800
    named = bundle.submeshes["representation_set"]
    assert bundle.submeshes["triangle_count"][named == 1].sum() == 400
    sets = bundle.metadata["representation_sets"]
    assert any("mixed" in label for label in sets[0]["meshes"]) and any("mixed" in label for label in sets[1]["meshes"])


@pytest.mark.parametrize("extra,message", [
    ('[visibility]\norder = "auto"\n', 'not with visibility.order, pca_components = "auto"'),
    ("[indirect]\nbounces = 1\n", r"does not combine with \[indirect\]"),
    ("[visibility]\norder = 4\npca_components = 4\nraw = true\n", "needs one representation for the lightmap"),
])
def test_combinations_not_stored_yet_are_refused(tmp_path, extra, message):
    text = write(tmp_path, "vertices").read_text()
    if extra.startswith("[visibility]"):
        text = text.replace("[visibility]\norder = 4\n", extra)
    else:
        text += extra
    manifest = tmp_path / "bad.toml"
    manifest.write_text(text)
    with pytest.raises(CookError, match=message):
        load_manifest(manifest)


def test_every_mesh_at_vertices_is_refused(tmp_path):
    manifest = tmp_path / "all.toml"
    manifest.write_text(write(tmp_path, "vertices").read_text().replace(
        'size = [12.0, 12.0]\n', 'size = [12.0, 12.0]\nvisibility_at = "vertices"\n'))
    with pytest.raises(CookError, match="leaves no mesh in the lightmap"):
        load_manifest(manifest)


def test_the_stored_judge_interpolates_a_vertex_set(tmp_path):
    """prt.bench.stored judges a bundle as drawn: at a point of a vertex-set triangle, the
    visibility is its corners' rows weighted by the point's barycentrics; lightmap points
    still read the lightmap."""
    from prt.bench import stored

    cook(write(tmp_path, "vertices"), tmp_path / "wall.prtb")
    bundle = read_bundle(tmp_path / "wall.prtb")
    keys = {triangle: key for key, triangle in stored._triangle_keys(bundle).items()}
    owner = stored._set_of_triangle(bundle)
    triangles = np.concatenate([np.flatnonzero(owner == 1)[:6], np.flatnonzero(owner == 0)[:4]])
    weights = np.random.default_rng(1).dirichlet(np.ones(3), len(triangles))
    _, _, visibility, unshadowed, valid = stored.bundle_samples(bundle, [keys[t] for t in triangles], weights)
    vertex_set = bundle.representation_sets[1]
    rows = bundle.indices[triangles[:6]].astype(int) - vertex_set.first_vertex
    corners = vertex_set.visibility.astype(np.float64)[rows]
    np.testing.assert_allclose(visibility[:6, :16], np.einsum("sk,skc->sc", weights[:6], corners))
    assert not unshadowed.any() and valid[:6].all() and np.abs(visibility[6:, :16]).sum() > 0


def test_moving_vertices_to_another_mesh_of_the_same_size_bakes_again(tmp_path):
    """The vertex bake's cache entry names the triangles it baked, not only how many: two
    walls of one size, first one then the other at vertices, with one cache, give the same
    vertex set as a cook without a cache."""
    text = SCENE.format(density=4.0, wall=WALL.format(at="{first}") + WALL.replace(
        "translation = [0.0, 2.0, 0.0]", "translation = [3.0, 2.0, 0.0]").format(at="{second}"))
    cache = tmp_path / "cache"
    for first, second in (("vertices", "texels"), ("texels", "vertices")):
        manifest = tmp_path / f"walls-{first}.toml"
        manifest.write_text(text.replace("{first}", first).replace("{second}", second))
        cook(manifest, tmp_path / f"walls-{first}.prtb", cache_dir=cache)
    cook(manifest, tmp_path / "fresh.prtb", cache_dir=tmp_path / "fresh-cache")
    cached, fresh = (read_bundle(tmp_path / name).representation_sets[1]
                     for name in ("walls-texels.prtb", "fresh.prtb"))
    np.testing.assert_array_equal(cached.visibility, fresh.visibility)


def test_the_background_vertex_bake_stops_with_the_cook(tmp_path, monkeypatch):
    """The vertex bake runs on its own thread beside the unwrap: a cook cancelled during the
    unwrap raises, writes nothing, and leaves no bake thread running."""
    import threading

    from prt.cook import cooker

    def cancelled_unwrap(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cooker, "_unwrap_stage", cancelled_unwrap)
    with pytest.raises(KeyboardInterrupt):
        cook(write(tmp_path, "vertices"), tmp_path / "wall.prtb")
    assert not (tmp_path / "wall.prtb").exists()
    assert not [thread for thread in threading.enumerate() if thread.name.startswith("vertex-bake")]


def test_a_failed_vertex_bake_fails_the_cook(tmp_path, monkeypatch):
    """An error in the background bake reaches the cook's caller, and no bundle is written."""
    from prt.cook import vertex_sets

    def failing(*args, **kwargs):
        raise vertex_sets.CookError("vertex bake failed")

    monkeypatch.setattr(vertex_sets, "bake_vertices", failing)
    with pytest.raises(CookError, match="vertex bake failed"):
        cook(write(tmp_path, "vertices"), tmp_path / "wall.prtb")
    assert not (tmp_path / "wall.prtb").exists()


def test_a_cook_with_a_vertex_set_is_the_same_bytes_every_time(tmp_path):
    """Cooked twice from nothing (no cache), on one thread and on all, a scene with a vertex
    set gives the same bundle bytes: nothing timed or scheduled reaches the file."""
    manifest = write(tmp_path, "vertices")
    cook(manifest, tmp_path / "a.prtb", cache_dir=tmp_path / "cache-a", jobs=1)
    cook(manifest, tmp_path / "b.prtb", cache_dir=tmp_path / "cache-b")
    assert (tmp_path / "a.prtb").read_bytes() == (tmp_path / "b.prtb").read_bytes()
