"""A prebuilt Embree scene (prt.baker.PrebuiltScene), built once for several bakes of the
same geometry: what must hold is that the bakes it serves give the bits of bakes that build
their own scene (both pages of a paged lightmap, and a point bake), that it refuses a bake of
other positions, indices or Embree configuration, that a paged cook builds it once for all
its pages and writes the bytes a cook building a scene a page writes, and that a cluster
worker builds one scene for all of its tasks of a cook."""

from __future__ import annotations

import numpy as np
import pytest

from prt.baker import PrebuiltScene, bake_point_visibility, bake_visibility
from prt.cook import cook


def two_pages():
    """A floor (page 0) under a roof (page 1) sharing lightmap UVs (tests/test_baker.py)."""
    floor_quad = [[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]]
    roof_quad = [[-1, 1, -1], [1, 1, -1], [1, 1, 1], [-1, 1, 1]]
    uv = [[0.05, 0.05], [0.95, 0.05], [0.95, 0.95], [0.05, 0.95]]
    quad_faces = np.array([[0, 2, 1], [0, 3, 2]])
    positions = np.array(floor_quad + roof_quad, np.float32)
    normals = np.tile(np.array([0, 1, 0], np.float32), (8, 1))
    faces = np.concatenate([quad_faces, quad_faces + 4]).astype(np.uint32)
    return positions, normals, np.array(uv + uv, np.float32), faces, np.array([0, 0, 1, 1], np.uint32)


def test_bakes_on_a_prebuilt_scene_are_the_bits_of_their_own():
    positions, normals, uvs, faces, pages = two_pages()
    scene = PrebuiltScene(positions, faces)
    assert (scene.vertex_count, scene.triangle_count) == (8, 4)
    settings = dict(lightmap_size=(16, 16), order=4, rays_per_texel=128, triangle_pages=pages, seed=3)
    for page in (0, 1):
        own = bake_visibility(positions, normals, uvs, faces, page=page, **settings)
        shared = bake_visibility(positions, normals, uvs, faces, page=page, scene=scene, **settings)
        for name in ("coefficients", "validity", "coverage", "charts", "sample_positions"):
            np.testing.assert_array_equal(shared[name], own[name], err_msg=name)
        assert {k: v for k, v in shared["stats"].items() if "second" not in k} == \
            {k: v for k, v in own["stats"].items() if "second" not in k}
    points = np.float32([[0, 0.01, 0], [1.5, 0.01, 1.5], [0, 1.01, 0]])
    up = np.tile(np.float32([0, 1, 0]), (3, 1))
    point_settings = dict(sample_positions=points, sample_normals=up, order=4, rays_per_point=256)
    np.testing.assert_array_equal(
        bake_point_visibility(positions, normals, faces, scene=scene, **point_settings)["coefficients"],
        bake_point_visibility(positions, normals, faces, **point_settings)["coefficients"])


def test_a_prebuilt_scene_of_other_geometry_is_refused():
    positions, normals, uvs, faces, pages = two_pages()
    scene = PrebuiltScene(positions, faces)
    moved = positions.copy()
    moved[5, 1] += 1e-3
    settings = dict(lightmap_size=(8, 8), order=2, rays_per_texel=16)
    with pytest.raises(ValueError, match="prebuilt scene was built from other"):
        bake_visibility(moved, normals, uvs, faces, scene=scene, **settings)
    with pytest.raises(ValueError, match="prebuilt scene was built from other"):
        bake_visibility(positions, normals, uvs, faces[:3], scene=scene, **settings)
    with pytest.raises(ValueError, match="prebuilt scene was built from other"):
        bake_visibility(positions, normals, uvs, faces, scene=scene, embree_config="threads=1", **settings)
    with pytest.raises(ValueError, match="shape"):
        PrebuiltScene(positions[:, :2], faces)
    with pytest.raises(ValueError, match="past the positions"):
        PrebuiltScene(positions, faces + 8)


SCENE = ('[lightmap]\ntexels_per_metre = 8\nmax_page_size = 64\n'
         '[visibility]\norder = 3\nrays_per_texel = 16\n'
         '[[materials]]\nname = "m"\n[[meshes]]\nprimitive = "plane"\nsize = [12.0, 12.0]\n'
         '[[meshes]]\nprimitive = "box"\nsize = [3.0, 3.0, 3.0]\ntranslation = [0.0, 1.5, 0.0]\n')


def _count_builds(monkeypatch) -> list:
    """A list that gets an entry each time the cooker builds a PrebuiltScene."""
    from prt.cook import distributed

    built, prebuilt_scene = [], distributed.prebuilt_scene

    def counted(*arguments):
        built.append(1)
        return prebuilt_scene(*arguments)

    monkeypatch.setattr(distributed, "prebuilt_scene", counted)
    return built


def test_a_paged_cook_builds_its_scene_once(tmp_path, monkeypatch):
    from prt.cook import distributed

    manifest = tmp_path / "scene.toml"
    manifest.write_text(SCENE)
    built = _count_builds(monkeypatch)
    summary = cook(manifest, tmp_path / "once.prtb", cache_dir=tmp_path / "cache")
    assert summary.pages == 3 and built == [1]
    monkeypatch.setattr(distributed, "prebuilt_scene", lambda *arguments: None)  # each page builds its own
    cook(manifest, tmp_path / "each.prtb", cache_dir=tmp_path / "cache-each")
    assert (tmp_path / "once.prtb").read_bytes() == (tmp_path / "each.prtb").read_bytes()


def test_a_worker_builds_one_scene_for_its_tasks(monkeypatch):
    from prt.cook import distributed

    positions, normals, uvs, faces, pages = two_pages()
    scene = {"positions": positions, "normals": normals, "uv1": uvs, "indices": faces, "triangle_pages": pages}
    settings = dict(lightmap_size=(16, 16), order=3, rays_per_texel=64)
    built = _count_builds(monkeypatch)
    monkeypatch.setattr(distributed, "_worker_scene", None)
    tasks = [distributed._bake_page_on_worker(scene, settings, page, False) for page in (0, 1, 0)]
    assert built == [1]
    for page, task in zip((0, 1, 0), tasks):
        own = distributed.bake_page(scene, settings, page)
        np.testing.assert_array_equal(task["coefficients"], own["coefficients"])
    other = dict(scene, positions=positions + np.float32(0.5))  # another cook's scene: built again
    distributed._bake_page_on_worker(other, settings, 0, False)
    assert built == [1, 1]
