"""Representation selection (`order = "auto"`, `pca_components = "auto"`;
pipeline/prt/cook/representation.py and selection.py). What must hold:

- G(n) = M_L h(n) is the projection of L(ω) max(n·ω, 0) to order 8 (against a direct
  quadrature of the order-15 lighting times the order-8 cosine);
- the noise-debiased error is unbiased: a candidate equal to the truth measures zero within
  the estimator's own spread (sqrt(2/n) σ², n samples), a 5% bias measures 5%;
- cutting an order-8 bake to order N gives the order-N bake bit for bit (the premise of
  choosing the order after one bake);
- an open plane needs no visibility ("none" for its mesh), the floor of a deep courtyard
  needs a high order (>= 5: raw order 2 misses the budget three times over);
- the bundle stores what was chosen, the choice and its candidates are in META and in
  `prt-cook info`, and the same inputs give the same bytes whatever the thread count;
- the default stores raw or PCA, not both, unless the manifest asks for both;
- `rays_per_texel = "auto"` traces fewer than its 1,024 rays a texel and says how many;
- manifest errors name the key and the problem;
- `representation = "per_mesh"` stores each mesh as chosen for it in a bundle of format 1.2
  (the open field none, the well's floor order >= 5), which both readers read alike, the
  renderer draws per mesh, and the same inputs cook to the same bytes;
- prt.bench.stored, which judges written bundles against the ground truth, reads a
  representation set as it reads the scene's lightmap."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import prt
from prt.baker import bake_visibility
from prt.bundle import read_bundle
from prt.cook import CookError, cook
from prt.cook import representation as rep
from prt.lighting import sky_lighting

PLANE = """
[lightmap]
texels_per_metre = 4
[visibility]
order = "auto"
pca_components = "auto"
rays_per_texel = 64
error_budget = 0.03
[[materials]]
name = "ground"
[[meshes]]
primitive = "plane"
size = [8.0, 8.0]
"""

# A 4 x 4 m floor at the bottom of 6 m walls: the floor sees a small patch of sky.
WELL = """
[lightmap]
texels_per_metre = 4
[visibility]
order = "auto"
rays_per_texel = 64
error_budget = 0.03
[[materials]]
name = "stone"
[[meshes]]
primitive = "plane"
size = [4.0, 4.0]
[[meshes]]
primitive = "box"
size = [6.0, 6.0, 1.0]
translation = [0.0, 3.0, -2.5]
[[meshes]]
primitive = "box"
size = [6.0, 6.0, 1.0]
translation = [0.0, 3.0, 2.5]
[[meshes]]
primitive = "box"
size = [1.0, 6.0, 4.0]
translation = [-2.5, 3.0, 0.0]
[[meshes]]
primitive = "box"
size = [1.0, 6.0, 4.0]
translation = [2.5, 3.0, 0.0]
"""


def cooked(tmp_path, text, name="scene", **options):
    manifest = tmp_path / f"{name}.toml"
    manifest.write_text(text)
    cook(manifest, tmp_path / f"{name}.prtb", **options)
    return read_bundle(tmp_path / f"{name}.prtb")


@pytest.fixture(scope="module")
def plane(tmp_path_factory):
    return cooked(tmp_path_factory.mktemp("plane"), PLANE)


@pytest.fixture(scope="module")
def well(tmp_path_factory):
    return cooked(tmp_path_factory.mktemp("well"), WELL)


@pytest.mark.parametrize("hour", [7.0, 12.0])
def test_shading_vectors_project_lighting_times_cosine(hour):
    lighting = sky_lighting(rep.LIGHTING_ORDER, hour=hour, sun_window="none")
    matrix = rep.shading_matrices([lighting])[0]
    normals = np.array([[0.0, 1.0, 0.0], [0.3, 0.9, 0.1], [-0.8, 0.1, 0.59]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    found = rep.shading_vectors(normals, matrix)
    directions, weights = prt.sphere_quadrature(2 * rep.LIGHTING_ORDER + 8)  # degree of y_i L h
    y = prt.sh_evaluate(rep.LIGHTING_ORDER, directions)
    radiance = y @ (lighting @ rep.LUMINANCE)
    cosine = prt.zonal_rotate(prt.clamped_cosine_zonal(rep.REFERENCE_ORDER), normals) @ y[:, :64].T
    expected = np.einsum("q,qi,nq->ni", weights * radiance, y[:, :64], cosine)
    assert np.abs(found - expected).max() <= 1e-10 * np.abs(expected).max()


def test_debiased_error_is_unbiased():
    rng = np.random.default_rng(0)
    n = 20000
    truth = rng.uniform(0.5, 2.0, (n, 1))
    sigma = 0.1 * truth
    measured = truth + sigma * rng.normal(size=truth.shape)
    spread = 5 * math.sqrt(2.0 / n) * float((sigma ** 2).sum() / (truth ** 2).sum())  # 5 sigma of e²
    assert rep.relative_error(truth, measured, sigma) ** 2 <= spread
    biased = rep.relative_error(1.05 * truth, measured, sigma)
    assert abs(biased ** 2 - 0.05 ** 2) <= spread + 2 * 0.05 * 0.1 * 5 / math.sqrt(n)  # cross term d·ε


def test_cut_order_8_bake_is_the_order_4_bake():
    box = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (0.0, 1.0) for z in (-0.5, 0.5)], np.float32)
    floor = np.array([[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]], np.float32)
    positions = np.concatenate([floor, box])
    faces = [[0, 2, 1], [0, 3, 2]] + [[4 + a, 4 + b, 4 + c] for a, b, c in (
        (0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1), (2, 3, 7), (2, 7, 6),
        (1, 5, 7), (1, 7, 3), (0, 2, 6), (0, 6, 4))]
    indices = np.array(faces, np.uint32)
    normals = np.zeros_like(positions)
    corners = positions[indices]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    for k in range(3):
        np.add.at(normals, indices[:, k], face)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    uv = (positions[:, [0, 2]] + positions[:, [1]] * 0.37 + 3.5) / 8.0
    arguments = (positions, normals.astype(np.float32), uv.astype(np.float32), indices)
    high = bake_visibility(*arguments, lightmap_size=(32, 32), order=8, rays_per_texel=64, seed=3)
    low = bake_visibility(*arguments, lightmap_size=(32, 32), order=4, rays_per_texel=64, seed=3)
    assert np.array_equal(high["coefficients"][..., :16], low["coefficients"])
    assert np.array_equal(high["validity"], low["validity"])


def test_open_plane_needs_no_visibility(plane):
    report = plane.metadata["selection"]
    (row,) = report["meshes"]
    assert row["choice"] == "none"
    # the bundle cannot store "none" yet: the scene takes its cheapest candidate within the budget
    assert report["met"] and report["scene"]["bytes_per_texel"] == 8


def test_deep_courtyard_floor_needs_a_high_order(well):
    report = well.metadata["selection"]
    floor = report["meshes"][0]
    chosen = next(c for c in floor["candidates"] if c["label"] == floor["choice"])
    order = int(floor["choice"].split("order ")[1])
    assert order >= 5 and chosen["error"] <= report["budget"]
    low = next(c for c in floor["candidates"] if c["label"] == "raw order 2")
    assert low["error"] > 3 * report["budget"]
    unshadowed = next(c for c in floor["candidates"] if c["label"] == "none")
    assert unshadowed["error"] > 1.0  # the open sky is a small part of what the floor's cosine sees


def test_bundle_stores_the_choice(well, plane):
    for bundle in (well, plane):
        scene = bundle.metadata["selection"]["scene"]
        if scene["choice"].startswith("raw"):
            assert bundle.pca is None and bundle.visibility is not None
            assert scene["choice"] == f"raw order {bundle.visibility_order}"
        else:
            assert bundle.visibility is None
            assert scene["choice"] == f"PCA {bundle.pca.components} of order {bundle.visibility_order}"
        assert bundle.metadata["settings"]["order_auto"]


def test_info_shows_the_choice(tmp_path):
    manifest = tmp_path / "plane.toml"
    manifest.write_text(PLANE)
    cook(manifest, tmp_path / "plane.prtb")
    shown = subprocess.run([sys.executable, "-m", "prt.cli.cook", "info", str(tmp_path / "plane.prtb")],
                           capture_output=True, text=True, check=True).stdout
    assert "selection  budget 3%" in shown and "mesh 0: plane" in shown and ": none +0.00%" in shown


def test_selection_does_not_depend_on_threads(tmp_path):
    one = tmp_path / "one"
    every = tmp_path / "every"
    one.mkdir()
    every.mkdir()
    cooked(one, WELL, jobs=1)
    cooked(every, WELL, jobs=0)
    assert (one / "scene.prtb").read_bytes() == (every / "scene.prtb").read_bytes()


def test_recook_hits_the_selection_cache(tmp_path):
    manifest = tmp_path / "plane.toml"
    manifest.write_text(PLANE)
    cook(manifest, tmp_path / "plane.prtb")
    summary = cook(manifest, tmp_path / "plane.prtb")
    assert "selection" in summary.cache_hits and "selection" in summary.line()


@pytest.mark.parametrize("raw, stored", [("", (False, True)), ("raw = true\n", (True, True)),
                                         ("raw = false\n", (False, True))])
def test_raw_or_pca_not_both_by_default(tmp_path, raw, stored):
    text = PLANE.replace('order = "auto"\npca_components = "auto"\n', f"order = 3\npca_components = 4\n{raw}")
    text = text.replace("error_budget = 0.03\n", "")
    bundle = cooked(tmp_path, text)
    assert (bundle.visibility is not None, bundle.pca is not None) == stored


@pytest.mark.parametrize("change, message", [
    (('order = "auto"', 'order = "best"'), 'visibility.order: must be an integer or "auto"'),
    (('pca_components = "auto"', "pca_components = 4"), 'with order = "auto" give 0'),
    (('pca_components = "auto"', 'pca_components = "auto"\nraw = true'), "does not combine"),
    (("error_budget = 0.03", "error_budget = 0.0"), "visibility.error_budget: 0.0 is outside"),
    (('order = "auto"\npca_components = "auto"', "order = 3"), "visibility.error_budget: applies to order"),
    (("[[materials]]", "[selection]\nhours = [25]\n[[materials]]"), "selection.hours: must be a list"),
    (("[[materials]]", "[selection]\nprobes = [\"missing.exr\"]\n[[materials]]"), "file not found"),
    (("[[materials]]", "[selection]\nsun = 1\n[[materials]]"), "selection.sun: must be true or false"),
])
def test_manifest_errors(tmp_path, change, message):
    manifest = tmp_path / "bad.toml"
    manifest.write_text(PLANE.replace(*change))
    with pytest.raises(CookError, match=message.replace("(", r"\(").replace(".", r"\.")):
        cook(manifest, tmp_path / "bad.prtb")
    assert not (tmp_path / "bad.prtb").exists()


def test_selection_table_needs_an_auto(tmp_path):
    manifest = tmp_path / "bad.toml"
    manifest.write_text(PLANE.replace('order = "auto"\npca_components = "auto"\n', "order = 3\n")
                        .replace("error_budget = 0.03\n", "").replace("[[materials]]", "[selection]\n[[materials]]"))
    with pytest.raises(CookError, match="selection: applies to"):
        cook(manifest, tmp_path / "bad.prtb")


@pytest.mark.parametrize("order", [2, 4, 8])
def test_candidate_bytes_follow_the_layers(order):
    raw = rep.Candidate("raw", order, order * order)
    assert raw.bytes_per_texel() == 8 * math.ceil(order * order / 4)
    assert rep.Candidate("pca", order, 4).bytes_per_texel(4) == 16
    options = rep.candidates([order], pca=True, none=True)
    assert options[0].kind == "none"
    costs = [c.cost() for c in options]
    assert costs == sorted(costs)


def test_adaptive_rays_in_the_cook(tmp_path):
    """rays_per_texel = "auto": up to 1,024 rays a texel, stopping at half the budget
    (baker.h); the summary says how many were traced."""
    manifest = tmp_path / "well.toml"
    manifest.write_text(WELL.replace("rays_per_texel = 64", 'rays_per_texel = "auto"'))
    summary = cook(manifest, tmp_path / "well.prtb")
    traced, most = summary.adaptive_rays
    assert 256 * summary.texels <= traced < most == 1024 * summary.texels
    assert "adaptive rays" in summary.line()
    settings = read_bundle(tmp_path / "well.prtb").metadata["settings"]
    assert settings["rays_auto"] and settings["noise_tolerance"] == pytest.approx(0.015)


def test_adaptive_rays_need_no_other_auto(tmp_path):
    text = PLANE.replace('order = "auto"\npca_components = "auto"\n', "order = 3\n")
    text = text.replace("rays_per_texel = 64", 'rays_per_texel = "auto"')
    bundle = cooked(tmp_path, text)
    assert "selection" not in bundle.metadata and bundle.metadata["settings"]["rays_auto"]
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('rays_per_texel = "auto"', 'rays_per_texel = "many"'))
    with pytest.raises(CookError, match='visibility.rays_per_texel: must be an integer or "auto"'):
        cook(bad, tmp_path / "bad.prtb")


@pytest.mark.parametrize("order", [3, 5])
def test_cpca_with_one_cluster_is_pca(order):
    rng = np.random.default_rng(order)
    samples = np.zeros((300, 64))
    samples[:, :order * order] = rng.normal(size=(300, order * order)) * np.linspace(2, 0.1, order * order)
    basis = {order: rep.sample_pca(samples, order), (order, 1): rep.sample_cpca(samples, order, 1)}
    pca = rep.reconstruct(rep.Candidate("pca", order, 4), samples, basis, np.float16)
    cpca = rep.reconstruct(rep.Candidate("cpca", order, 4, 1), samples, basis, np.float16)
    assert np.array_equal(pca, cpca)


def test_cpca_clusters_fit_a_mixture_better():
    """Two well-separated populations, each of rank 2: one PCA of 4 components cannot hold
    both, two clusters of 2 components each hold them exactly (float16 weights aside)."""
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(4, 9))
    first = 5.0 + rng.normal(size=(200, 2)) @ directions[:2]
    second = -5.0 + rng.normal(size=(200, 2)) @ directions[2:]
    samples = np.zeros((400, 64))
    samples[:, :9] = np.concatenate([first, second])
    basis = {(3, 2): rep.sample_cpca(samples, 3, 2), 3: rep.sample_pca(samples, 3)}
    clustered = rep.reconstruct(rep.Candidate("cpca", 3, 2, 2), samples, basis, np.float16)
    single = rep.reconstruct(rep.Candidate("pca", 3, 2), samples, basis, np.float16)
    assert np.abs(clustered - samples).max() < 0.02 < np.abs(single - samples).max()


def test_selection_on_a_paged_lightmap(tmp_path):
    """Pages: each sample reads the page of its triangle; the choice and report are made as
    for one page."""
    text = WELL.replace("texels_per_metre = 4", "texels_per_metre = 8\nmax_page_size = 64")
    bundle = cooked(tmp_path, text)
    assert bundle.pages > 1
    report = bundle.metadata["selection"]
    assert len(report["meshes"]) == 5 and report["scene"]["choice"].startswith("raw order")


def test_a_bad_selection_probe_is_named(tmp_path):
    (tmp_path / "broken.exr").write_bytes(b"not an OpenEXR file")
    manifest = tmp_path / "bad.toml"
    manifest.write_text(PLANE.replace("[[materials]]", '[selection]\nprobes = ["broken.exr"]\n[[materials]]'))
    with pytest.raises(CookError, match="broken.exr"):
        cook(manifest, tmp_path / "bad.prtb")
    assert not (tmp_path / "bad.prtb").exists()


def test_ratio_standard_error_matches_the_spread_over_draws():
    """The delta-method standard error of e² = Σ a / Σ b agrees with the spread of e² over
    400 independent draws of 500 points (within 20%: the spread's own relative error is
    about 1/sqrt(2 x 400) = 3.5%, the first-order formula's bias a few percent at n = 500)."""
    rng = np.random.default_rng(7)
    squares, errors = [], []
    for _ in range(400):
        truth = rng.uniform(0.2, 2.0, (500, 5))
        sigma = 0.05 * truth
        measured = truth + sigma * rng.normal(size=truth.shape)
        shaded = truth * (1 + 0.1 * rng.normal(size=(500, 1)))  # a 10% error, shared by a point's normals
        a, b = rep.point_terms(shaded, measured, sigma)
        squares.append(rep.ratio(a, b))
        errors.append(rep.ratio_standard_error(a, b))
    assert abs(np.mean(errors) / np.std(squares) - 1) < 0.2


# The well with a lone plane 30 m away, open to the sky, each mesh stored as chosen for it.
WELL_AND_FIELD = WELL.replace('order = "auto"\n', 'order = "auto"\nrepresentation = "per_mesh"\n') + """
[[meshes]]
primitive = "plane"
size = [4.0, 4.0]
translation = [30.0, 0.0, 0.0]
"""


@pytest.fixture(scope="module")
def well_and_field(tmp_path_factory):
    directory = tmp_path_factory.mktemp("per_mesh")
    manifest = directory / "scene.toml"
    manifest.write_text(WELL_AND_FIELD)
    summary = cook(manifest, directory / "scene.prtb")
    return summary, read_bundle(directory / "scene.prtb"), directory / "scene.prtb"


def test_per_mesh_stores_each_mesh_as_chosen(well_and_field):
    """representation = "per_mesh": a bundle of format 1.2 whose sets hold each mesh as the
    selection stored it - the open field none, the well's floor raw of order >= 5 - each
    submesh naming the set of its mesh, in less memory than raw order 6."""
    summary, bundle, _ = well_and_field
    assert bundle.metadata["format_version"] == "1.2" and bundle.representation_sets is not None
    report = bundle.metadata["selection"]
    stored = {row["number"]: row["stored"]["label"] for row in report["meshes"]}
    records = bundle.metadata["representation_sets"]
    assert len(records) == len(bundle.representation_sets)
    for record, item in zip(records, bundle.representation_sets):
        assert record["kind"] == item.kind and record["visibility_order"] == item.visibility_order
        for label in record["meshes"]:
            assert stored[int(label.split(":")[0])] == record["representation"]
    field_set = next(n for n, r in enumerate(records) if any(m.startswith("5:") for m in r["meshes"]))
    floor_set = next(n for n, r in enumerate(records) if any(m.startswith("0:") for m in r["meshes"]))
    assert bundle.representation_sets[field_set].kind == "none"
    assert bundle.representation_sets[floor_set].kind == "raw"
    assert bundle.representation_sets[floor_set].visibility_order >= 5
    stored_bytes = sum(r["visibility_bytes"] for r in records)
    assert 0 < stored_bytes < summary.raw_order_6_bytes and "representation sets" in summary.line()
    # every triangle of a mesh lies in that mesh's set: the field's 2 triangles in the none set
    counts = {n: 0 for n in range(len(records))}
    for submesh in bundle.submeshes:
        counts[int(submesh["representation_set"])] += int(submesh["triangle_count"])
    assert counts[field_set] == 2


def test_per_mesh_bundle_reads_and_draws_alike(well_and_field, make_renderer):
    """Both readers read it to the same bundle, and the renderer draws it per mesh: finite,
    lit, the none set's pixels the unoccluded shading."""
    from bundle_samples import assert_same
    from prt.bundle.native import read_bundle_native
    from render_reference import sun_lighting

    _, bundle, path = well_and_field
    assert_same(bundle, read_bundle_native(path))
    renderer = make_renderer(96, 72)
    renderer.load_bundle(str(path))
    renderer.set_camera(eye=(15.0, 25.0, 25.0), target=(15.0, 0.0, 0.0))
    renderer.set_lighting(sun_lighting(10))
    image = renderer.render_image("per_mesh")
    material = renderer.render_image("material", alpha=True)
    drawn = material[..., 3] > 0.5
    assert np.isfinite(image).all() and image[drawn].mean() > 0.01
    none_set = next(n for n, item in enumerate(bundle.representation_sets) if item.kind == "none")
    field = drawn & (np.round(material[..., 1]) == none_set)
    assert field.any()
    np.testing.assert_array_equal(image[field], renderer.render_image("unoccluded")[field])


def test_per_mesh_cooks_are_deterministic(tmp_path, well_and_field):
    """The same inputs give the same bytes (a fresh cache, one thread)."""
    _, _, path = well_and_field
    manifest = tmp_path / "scene.toml"
    manifest.write_text(WELL_AND_FIELD)
    cook(manifest, tmp_path / "scene.prtb", jobs=1)
    assert (tmp_path / "scene.prtb").read_bytes() == path.read_bytes()


@pytest.mark.parametrize("changes, message", [
    ([('representation = "per_mesh"', 'representation = "mesh"')], "visibility.representation: must be one of"),
    ([('order = "auto"\n', "order = 4\n"), ("error_budget = 0.03\n", "")],
     '"per_mesh" needs order or pca_components = "auto"'),
    ([('representation = "per_mesh"', 'representation = "per_mesh"\nraw = true')], "visibility.raw: applies to one"),
])
def test_per_mesh_manifest_errors(tmp_path, changes, message):
    text = WELL_AND_FIELD
    for change in changes:
        text = text.replace(*change)
    manifest = tmp_path / "bad.toml"
    manifest.write_text(text)
    with pytest.raises(CookError, match=message.replace("(", r"\(").replace(".", r"\.")):
        cook(manifest, tmp_path / "bad.prtb")
    assert not (tmp_path / "bad.prtb").exists()


def test_stored_error_reads_sets_as_the_scene_lightmap(well):
    """prt.bench.stored judges a bundle as written: a bundle and its copy as one raw
    representation set over the same lightmap (format 1.2) have the same error at the same
    points, and the floor adds nothing to itself."""
    import dataclasses

    from prt.bench.stored import stored_errors
    from prt.bundle import RepresentationSet
    from prt.cook.selection import selection_lightings

    assert well.visibility is not None
    validity = well.validity if well.validity.ndim == 3 else well.validity[None]
    visibility = well.visibility if well.visibility.ndim == 4 else well.visibility[None]
    submeshes = well.submeshes.copy()
    submeshes["representation_set"] = 0
    as_set = dataclasses.replace(
        well, validity=None, visibility=None, submeshes=submeshes,
        page=np.zeros(len(well.positions), np.uint16) if well.page is None else well.page,
        representation_sets=[RepresentationSet("raw", well.visibility_order, validity, visibility=visibility)])
    sh, truth, names = selection_lightings({"hours": [9.0], "latitude": 45.0, "day_of_year": 172, "turbidity": 3.0,
                                            "sun": False, "probes": []})
    results = stored_errors({"scene": well, "set": as_set}, sh, truth, names, floor="scene", count=256,
                            truth_samples=32)
    assert results["points"] > 128
    assert results["scene"]["added"] == 0.0 and results["set"]["added"] == 0.0
    assert results["set"]["errors"] == results["scene"]["errors"] and results["scene"]["worst"] > 0


def test_a_mesh_can_override_its_representation(tmp_path):
    """[[meshes]] visibility overrides the selection's choice for that mesh alone: the field
    raw order 3, a wall none, the rest as chosen; and it needs representation = "per_mesh"."""
    text = WELL_AND_FIELD.replace('size = [4.0, 4.0]\ntranslation = [30.0, 0.0, 0.0]',
                                  'size = [4.0, 4.0]\ntranslation = [30.0, 0.0, 0.0]\nvisibility = { order = 3 }')
    text = text.replace('translation = [0.0, 3.0, -2.5]', 'translation = [0.0, 3.0, -2.5]\nvisibility = "none"')
    bundle = cooked(tmp_path, text)
    records = bundle.metadata["representation_sets"]
    by_mesh = {int(label.split(":")[0]): record["representation"] for record in records for label in record["meshes"]}
    assert by_mesh[5] == "raw order 3" and by_mesh[1] == "none"
    assert by_mesh[0] != "none"  # the floor as the selection stored it
    manifest = tmp_path / "bad.toml"
    manifest.write_text(text.replace('representation = "per_mesh"\n', ""))
    with pytest.raises(CookError, match=r"meshes\[1\]\.visibility: applies to \[visibility\] representation"):
        cook(manifest, tmp_path / "bad.prtb")


def test_a_mesh_can_be_stored_as_cpca(tmp_path, make_renderer):
    """visibility = {order, pca_components, clusters} stores that mesh as clustered PCA: a
    CPCA set of format 1.4 with at most K clusters of its own, read alike by both readers,
    reconstructing the set's own raw bake within the float16 weights' and the fit's error,
    and drawn per mesh."""
    from bundle_samples import assert_same
    from prt.bundle.native import read_bundle_native
    from render_reference import sun_lighting

    override = 'translation = [0.0, 3.0, -2.5]\nvisibility = { order = 4, pca_components = 4, clusters = 4 }'
    text = WELL_AND_FIELD.replace('translation = [0.0, 3.0, -2.5]', override)
    bundle = cooked(tmp_path, text)
    assert bundle.metadata["format_version"] == "1.4"
    records = bundle.metadata["representation_sets"]
    number = next(n for n, record in enumerate(records) if any(m.startswith("1:") for m in record["meshes"]))
    cpca = bundle.representation_sets[number]
    assert cpca.kind == "cpca" and records[number]["representation"] == "CPCA 4 x 4 of order 4"
    assert 1 <= cpca.clusters <= 4 and cpca.components == 4 and records[number]["clusters"] == cpca.clusters
    assert_same(bundle, read_bundle_native(tmp_path / "scene.prtb"))
    reconstructed = cpca.pca.reconstruct()[cpca.validity]
    assert np.isfinite(reconstructed).all() and np.abs(reconstructed[:, 0]).max() <= 2 * np.sqrt(4 * np.pi)
    renderer = make_renderer(96, 72)
    renderer.load_bundle(str(tmp_path / "scene.prtb"))
    renderer.set_camera(eye=(6.0, 9.0, 9.0), target=(0.0, 2.0, 0.0))
    renderer.set_lighting(sun_lighting(10))
    material = renderer.render_image("material", alpha=True)
    drawn = (material[..., 3] > 0.5) & (np.round(material[..., 1]) == number)
    image = renderer.render_image("per_mesh")
    assert drawn.any() and np.isfinite(image).all() and image[drawn].mean() > 0.005


def test_cpca_is_a_stored_choice_with_pca_components_cpca(tmp_path):
    """pca_components = "cpca" lets each mesh store clustered PCA too: every mesh's stored
    representation is the cheapest (bytes, then frame cost) of all its candidates within
    the budget, CPCA among them; without representation = "per_mesh" it is refused."""
    text = WELL_AND_FIELD.replace('representation = "per_mesh"\n',
                                  'representation = "per_mesh"\npca_components = "cpca"\n')
    bundle = cooked(tmp_path, text)
    report = bundle.metadata["selection"]
    for row in report["meshes"]:
        within = [c for c in row["candidates"] if c["error"] <= report["budget"]]
        if within:
            assert row["stored"]["bytes_per_texel"] == min(c["bytes_per_texel"] for c in within), row["mesh"]
    manifest = tmp_path / "bad.toml"
    manifest.write_text(text.replace('representation = "per_mesh"\n', ""))
    with pytest.raises(CookError, match='pca_components: "cpca" needs representation = "per_mesh"'):
        cook(manifest, tmp_path / "bad.prtb")


def test_frame_cost_model_breaks_ties_in_bytes(tmp_path):
    """Among candidates of equal bytes the one the frame-cost model draws faster comes first:
    raw order 3 before PCA 12 (24 B each) under the shipped llvmpipe model (PCA's layers
    cost more there), PCA 12 first under a model where they cost less (a GPU, as the talk
    measured); fit_model recovers a line from frame ratios; a broken model file is named."""
    from prt.cook.frame_cost import fit_model, load_model

    raw3, pca12 = rep.Candidate("raw", 3, 9), rep.Candidate("pca", 6, 12)
    assert raw3.bytes_per_texel() == pca12.bytes_per_texel() == 24
    shipped = load_model()
    assert shipped["pca"]["per_layer"] > shipped["raw"]["per_layer"]
    assert sorted([pca12, raw3], key=lambda c: c.cost(2, shipped))[0] == raw3
    gpu = {"raw": {"intercept": 1.0, "per_layer": 0.3}, "pca": {"intercept": 1.0, "per_layer": 0.05}}
    assert sorted([raw3, pca12], key=lambda c: c.cost(2, gpu))[0] == pca12
    rows = [{"method": "raw", "order": n, "components": 0, "ratio_to_unshadowed": 1.1 + 0.07 * math.ceil(n * n / 4)}
            for n in (3, 4, 6, 8)]
    rows += [{"method": "pca", "order": 6, "components": m, "ratio_to_unshadowed": 1.0 + 0.2 * math.ceil(m / 4)}
             for m in (4, 12, 24)]
    model = fit_model(rows, "test", "1x1")
    assert model["raw"]["per_layer"] == pytest.approx(0.07) and model["pca"]["intercept"] == pytest.approx(1.0)
    broken = tmp_path / "model.json"
    broken.write_text('{"raw": {"intercept": 1}}')
    with pytest.raises(ValueError, match="model.json: not a frame-cost model"):
        load_model(broken)


def test_a_manifest_names_its_frame_cost_model(tmp_path):
    """[selection] frame_cost: the selection uses that model (its report says so) instead of
    the shipped one, and a broken file is named before the bake."""
    model = {"renderer": "a GPU", "size": "1280x720", "raw": {"intercept": 1.0, "per_layer": 0.3},
             "pca": {"intercept": 1.0, "per_layer": 0.05}}
    (tmp_path / "gpu.json").write_text(json.dumps(model))
    text = PLANE.replace("[[materials]]", '[selection]\nframe_cost = "gpu.json"\n[[materials]]')
    bundle = cooked(tmp_path, text)
    assert bundle.metadata["selection"]["frame_cost_model"]["renderer"] == "a GPU"
    assert bundle.metadata["settings"]["selection"]["frame_cost"] == "gpu.json"  # relative: no absolute path
    (tmp_path / "gpu.json").write_text("{}")
    with pytest.raises(CookError, match=r"selection\.frame_cost: .*gpu\.json: not a frame-cost model"):
        cooked(tmp_path, text, name="broken")
