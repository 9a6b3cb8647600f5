"""[indirect] in the manifest: the cook bakes the bounced-light transfer of its one lightmap
over the scene's own materials (prt.baker.bake_indirect) and stores it as INDT (format 1.3):
- the bundle has the transfer at every valid texel and in a dilated ring around each chart
  (the renderer's bilinear lookup at an edge must not fetch gutter zeros), its settings and
  ray counts in META, and the renderer draws it;
- the same manifest cooks to the same bytes, and without [indirect] there is no INDT;
- a red box on a grey floor bounces red: the floor sees nothing but the box and the sky, so
  after one bounce its transfer's red-to-green ratio is the box's albedo ratio (9, within
  float16 rounding), and the floor next to the box gets more of it than far from it;
- indirect.pca_components = M stores it PCA-compressed (INDM, INDB, INDW): at M = 27 the
  reconstruction equals the raw transfer within the float16 steps of both, and the captured
  variance of M is in META;
- bad [indirect] settings are CookErrors naming the key."""

import numpy as np
import pytest

from prt.bundle import read_bundle
from prt.cook import CookError, cook

SCENE = """
[lightmap]
texels_per_metre = 6
[visibility]
order = 3
rays_per_texel = 64
{indirect}
[[materials]]
name = "floor"
albedo = [0.8, 0.8, 0.8]
[[materials]]
name = "red"
albedo = [0.9, 0.1, 0.1]
[[meshes]]
primitive = "plane"
size = [6.0, 6.0]
material = "floor"
[[meshes]]
primitive = "box"
size = [1.2, 1.6, 1.2]
translation = [0.0, 0.8, 0.0]
material = "red"
"""


def cook_scene(tmp_path, indirect: str, folder: str = "first"):
    """The scene cooked in its own folder (the manifest's name is part of the bundle) without a cache."""
    directory = tmp_path / folder
    directory.mkdir()
    manifest = directory / "scene.toml"
    manifest.write_text(SCENE.format(indirect=indirect))
    output = directory / "scene.prtb"
    cook(manifest, output, force=True)
    return output


def test_cooked_transfer_is_stored_dilated_and_drawn(tmp_path, make_renderer):
    path = cook_scene(tmp_path, "[indirect]\nbounces = 2\nrays_per_texel = 64")
    bundle = read_bundle(path)
    assert bundle.metadata["format_version"] == "1.3"
    assert bundle.metadata["indirect"]["bounces"] == 2 and bundle.metadata["indirect"]["unlit_hits"] == 0
    assert bundle.metadata["settings"]["indirect"] == {"bounces": 2, "rays_per_texel": 64}
    transfer = bundle.indirect.astype(np.float64)
    nonzero = np.abs(transfer).sum(axis=(2, 3)) > 0
    valid = bundle.validity
    lit = valid & nonzero  # the box's top sees only sky: no bounced light there
    beside_lit = np.zeros_like(valid)
    padded = np.pad(lit, 1)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            beside_lit |= padded[1 + dy:1 + dy + lit.shape[0], 1 + dx:1 + dx + lit.shape[1]]
    gutter = beside_lit & ~valid
    assert gutter.sum() > 50 and np.all(nonzero[gutter])  # dilated into the gutter ring around lit texels
    assert lit.sum() > 0.5 * valid.sum()
    from prt.bundle.summary import format_summary, summarize
    assert "indirect   order-3 transfer per colour, float16; 2 bounces, 64 rays a texel" in format_summary(
        summarize(path))
    renderer = make_renderer(64, 48)
    renderer.load_bundle(str(path))
    assert renderer.has_indirect and renderer.indirect
    second = cook_scene(tmp_path, "[indirect]\nbounces = 2\nrays_per_texel = 64", folder="again")
    assert path.read_bytes() == second.read_bytes()
    plain = read_bundle(cook_scene(tmp_path, "", folder="plain"))
    assert plain.indirect is None and "indirect" not in plain.metadata


def test_a_red_box_bounces_red_onto_the_floor(tmp_path):
    bundle = read_bundle(cook_scene(tmp_path, "[indirect]\nbounces = 1"))
    floor = bundle.submeshes[0]
    triangles = bundle.indices[int(floor["first_triangle"]):int(floor["first_triangle"]) + int(floor["triangle_count"])]
    uv = bundle.uv1[np.unique(triangles)]
    height, width = bundle.validity.shape
    x0, y0 = (uv.min(axis=0) * [width, height]).astype(int) + 1
    x1, y1 = (uv.max(axis=0) * [width, height]).astype(int) - 1
    constant = bundle.indirect[y0:y1, x0:x1, :, 0].astype(np.float64)  # the uniform-sky term, per colour
    lit = bundle.validity[y0:y1, x0:x1] & (constant[..., 1] > 1e-3)
    ratio = constant[..., 0][lit] / constant[..., 1][lit]
    assert lit.sum() > 100
    assert np.all(np.abs(ratio - 9.0) <= 9.0 * 2 * 2.0 ** -11 + 1e-6)
    yy, xx = np.mgrid[:lit.shape[0], :lit.shape[1]]
    distance = np.hypot(yy - (lit.shape[0] - 1) / 2, xx - (lit.shape[1] - 1) / 2) / max(lit.shape)
    near, far = lit & (distance < 0.2), lit & (distance > 0.4)
    assert np.median(constant[..., 0][near]) > 2 * np.median(constant[..., 0][far])


def test_pca_compressed_transfer(tmp_path):
    raw = read_bundle(cook_scene(tmp_path, "[indirect]\nbounces = 2", folder="raw")).indirect.astype(np.float64)
    full = read_bundle(cook_scene(tmp_path, "[indirect]\nbounces = 2\npca_components = 27", folder="full"))
    assert full.indirect is None and full.indirect_pca.components == 27
    pca = full.indirect_pca
    weights = pca.weights.astype(np.float64)
    rebuilt = (pca.mean + weights @ pca.basis.astype(np.float64)).reshape(raw.shape)
    step = 2.0 ** -11  # float16's relative step
    bound = step * (np.abs(raw) + (np.abs(weights) @ np.abs(pca.basis)).reshape(raw.shape)) + 1e-7
    valid = full.validity
    assert np.all(np.abs(rebuilt - raw)[valid] <= bound[valid])
    four = read_bundle(cook_scene(tmp_path, "[indirect]\nbounces = 2\npca_components = 4", folder="four"))
    report = four.metadata["indirect"]["pca"]
    assert report["components"] == 4 and 0 < report["captured_variance"] <= 1 and report["rmse"] >= 0
    assert four.metadata["settings"]["indirect"]["pca_components"] == 4


@pytest.mark.parametrize("table, message", [
    ("[indirect]\nbounces = 0", "indirect.bounces"),
    ("[indirect]\nbounces = 65", "indirect.bounces"),
    ("[indirect]\nrays = 8", "indirect.rays"),
    ("[indirect]\nrays_per_texel = 0", "indirect.rays_per_texel"),
    ("[indirect]\npca_components = 28", "indirect.pca_components"),
])
def test_bad_indirect_settings(tmp_path, table, message):
    with pytest.raises(CookError, match=message):
        cook_scene(tmp_path, table)


def test_the_transfer_dilation_keeps_to_the_bakes_charts():
    """cooker.dilated with the bake's chart of each texel: a gutter texel of chart A takes the
    mean of A's texels beside it only, even where chart B's valid texels are most of its
    neighbours (charts whose footprints touch at padding 0); without charts it takes all."""
    from prt.cook.cooker import dilated

    values = np.zeros((3, 4, 1))
    values[:, 0], values[:, 2:] = 1.0, 5.0  # A's column, B's columns
    valid = np.zeros((3, 4), bool)
    valid[:, 0] = valid[:, 2:] = True
    charts = np.array([[0, 0, 1, 1]] * 3)  # column 1: A's gutter (the bake gave it to A)
    np.testing.assert_array_equal(dilated(values, valid, 1, charts)[:, 1, 0], 1.0)
    np.testing.assert_array_equal(dilated(values, valid, 1)[1, 1, 0], (3 * 1.0 + 3 * 5.0) / 6)
