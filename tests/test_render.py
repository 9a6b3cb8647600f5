"""Headless renders (EGL on llvmpipe) equal a float64 CPU evaluation of the same formula
from the same bundle data and the renderer's own debug attributes (tests/render_reference.py):
ours at orders 3, 4, 6, ours-PCA and the baselines (unshadowed, ambient occlusion x
unshadowed, classic PRT with the geometric normal); the table methods use an LH table
computed independently in float64, and the renderer's uploaded LH texture equals that table
within float32 rounding. Tolerances come from the texture filtering precision (below) and
float32 rounding. Also: PCA with M = N² matches raw within storage
precision plus the measured table error; a constant white environment on an unoccluded
flat plane renders as its albedo; SH-rotated lighting renders like lighting projected from
the rotated source; corrupt or newer bundles raise BundleError with the reason; a paged
lightmap draws each triangle from its own page; a bundle of mixed representations (format
1.2) draws each submesh in its own set's, visibility a vertex (1.5) included."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import prt
from prt.bundle import (BundleError, ClusteredPcaVisibility, RepresentationSet, read_bundle, submesh_records,
                        write_bundle)
from prt.cook import cook
from render_reference import RENDER_SIZE as SIZE
from render_reference import (Evaluation, IndependentLhTable, open_plane_tolerance, setup_view, sun_lighting,
                              uv_lookup)
from bundle_samples import rewrite_header

# Filtering precision of 8-bit textures on llvmpipe: a filtered unorm8 (or sRGB8) value is
# delivered to within one 8-bit step. For the sRGB albedo that step is at most
# 2.3 / 255 in linear units (the sRGB curve's largest slope, at 1.0); for the normal map a
# step in each component of m = 2 rgb - 1 is 2 / 255, which tilts the shading normal by at
# most sqrt(2) * 2 / 255 radians. The CPU evaluation is repeated with the normal tilted by
# that angle in any direction (Evaluation.tilt_spread); that spread bounds the normal's share
# of the difference.
ALBEDO_STEP = 2.3 / 255
NORMAL_TILT = np.sqrt(2.0) * 2.0 / 255
SCENE = """
[lightmap]
texels_per_metre = 6
[visibility]
order = {order}
pca_components = {pca}
raw = true
rays_per_texel = 64
[[materials]]
name = "floor"
albedo_texture = {{ generator = "tiles", size = 64, seed = 1 }}
normal_texture = {{ generator = "tiles", size = 64, seed = 1 }}
uv_scale = [0.5, 0.5]
[[materials]]
name = "brick"
albedo = [0.9, 0.8, 0.7]
normal_texture = {{ generator = "bricks", size = 64, seed = 2 }}
normal_strength = 0.7
[[meshes]]
primitive = "plane"
size = [5.0, 5.0]
material = "floor"
[[meshes]]
primitive = "box"
size = [1.2, 1.6, 1.2]
translation = [0.0, 0.8, 0.0]
material = "brick"
"""


@pytest.fixture
def renderer(make_renderer):
    r = make_renderer(*SIZE)
    r.base_level_only = True
    return r


@pytest.fixture(scope="module", params=[3, 4, 6])
def scene(request, tmp_path_factory):
    order = request.param
    directory = tmp_path_factory.mktemp(f"render{order}")
    manifest = directory / "scene.toml"
    manifest.write_text(SCENE.format(order=order, pca=order * order))
    cook(manifest, directory / "scene.prtb")
    return order, directory / "scene.prtb", read_bundle(directory / "scene.prtb")


def interior_pixels(renderer, count=400, seed=0):
    """Pixels whose 3x3 neighbourhood lies on one material away from lightmap chart edges."""
    material = renderer.render_image("material", alpha=True)
    uv1 = renderer.render_image("uv1")
    drawn = material[..., 3] > 0.5
    ok = drawn.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            shifted = np.roll(np.roll(drawn, dy, 0), dx, 1) & (
                np.roll(np.roll(material[..., 0], dy, 0), dx, 1) == material[..., 0])
            jump = np.abs(np.roll(np.roll(uv1, dy, 0), dx, 1) - uv1).max(axis=-1) < 0.02
            ok &= shifted & jump
    ok[[0, -1], :] = False
    ok[:, [0, -1]] = False
    rows, columns = np.nonzero(ok)
    chosen = np.random.default_rng(seed).choice(len(rows), size=min(count, len(rows)), replace=False)
    return rows[chosen], columns[chosen]


def attributes_at(renderer, rows, columns):
    return {name: renderer.render_image(name, alpha=True)[rows, columns]
            for name in ("material", "uv0", "uv1", "normal", "tangent")}


def test_methods_match_cpu_evaluation(renderer, scene):
    """Every method's pixels equal the float64 CPU formula (raw and classic PRT from the
    independent float64 LH table) within 8-bit filtering, float32 shader arithmetic and, for
    the table methods, the float32 rounding bound of the renderer's LH table."""
    order, path, bundle = scene
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    rows, columns = interior_pixels(renderer)
    evaluation = Evaluation(bundle, attributes_at(renderer, rows, columns))
    lh = IndependentLhTable(order, 3, lighting)
    evaluate = {"raw": lambda e: e.raw(lh), "pca": lambda e: e.pca(lighting, order),
                "unshadowed": lambda e: e.unshadowed(lighting),
                "ambient_occlusion": lambda e: e.ambient_occlusion(lighting),
                "classic_prt": lambda e: e.classic_prt(lh)}
    table_rounding = {"raw": evaluation.lh_rounding(lh),
                      "classic_prt": evaluation.lh_rounding(lh, normals=evaluation.geometric)}
    for method, formula in evaluate.items():
        cpu = formula(evaluation)
        tilt = evaluation.tilt_spread(formula, NORMAL_TILT)
        shading = cpu / np.maximum(evaluation.albedo, 1e-12)
        bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(shading) + tilt + table_rounding.get(method, 0.0)
                 + 1e-5 * np.abs(cpu) + 1e-6)  # float32 arithmetic in the shader
        gpu = renderer.render_image(method)[rows, columns].astype(np.float64)
        error = np.abs(gpu - cpu)
        assert np.all(error <= bound), (method, float(error.max()), float((error / bound).max()))


@pytest.mark.parametrize("cosine_order", [3, 5, 7])
def test_lh_texture_matches_an_independent_float64_table(renderer, scene, cosine_order):
    """The LH texture as uploaded (renderer.lh_texture(), layers colour · ceil(N²/4) + i // 4,
    lane i % 4) equals LH(n) = M_L h(n) computed here in float64 without the C++ SH, Gaunt or
    LH code (render_reference.IndependentLhTable) at every texel, for visibility orders
    3, 4, 6 and cosine orders 3, 5, 7: the difference is within the float32 rounding bound
    of the kernel's two sums, (N_L² + N_H² + 2) 2^-24 Σ_k |h_k| Σ_j |Γ_ikj L_j| per entry, and
    the padding lanes are exactly zero. The lighting is random in every band up to N + N_H - 2,
    so a dropped or misplaced lighting band, coefficient, colour or layer shows."""
    order, path, _ = scene
    lighting_order = order + cosine_order - 1
    rng = np.random.default_rng(10 * order + cosine_order)
    lighting = rng.normal(size=(lighting_order ** 2, 3)).astype(np.float32)
    lighting[0] += 4.0
    renderer.load_bundle(str(path))
    renderer.cosine_order = cosine_order
    try:
        assert renderer.lighting_order == lighting_order
        renderer.set_lighting(lighting)
        layers = renderer.lh_texture().astype(np.float64)
    finally:
        renderer.cosine_order = 3
    lh = IndependentLhTable(order, cosine_order, lighting)
    expected, bound = lh.texture_layers(), lh.texture_layers(lh.bound)
    group = -(-order * order // 4)
    assert layers.shape == (3 * group, lh.table.height, lh.table.width, 4) == expected.shape
    # the bound is a few 1e-5 of the table's values at most, so the comparison is sharp
    assert bound.max() < 1e-4 * np.abs(expected).max()
    error = np.abs(layers - expected)
    assert np.all(error <= bound), (float(error.max()), float((error / np.maximum(bound, 1e-300)).max()))
    coefficient = 4 * (np.arange(3 * group) % group)[:, None] + np.arange(4)  # (layer, lane) -> i
    assert np.all(layers.transpose(0, 3, 1, 2)[coefficient >= order * order] == 0.0)  # padding lanes


@pytest.mark.parametrize("cosine_order", [5, 7])
def test_higher_cosine_orders_match_cpu_evaluation(renderer, scene, cosine_order):
    """N_H = 5, 7: the raw table and the PCA path's h(n) (evaluated in the shader by the
    associated-Legendre recurrence) equal the CPU formula at the lighting order N + N_H - 1,
    within the same bounds as N_H = 3; the renderer goes back to 3 afterwards."""
    order, path, bundle = scene
    lighting = sun_lighting(order + cosine_order - 1)
    setup_view(renderer, path, lighting)
    renderer.cosine_order = cosine_order
    try:
        renderer.set_lighting(lighting)
        rows, columns = interior_pixels(renderer)
        evaluation = Evaluation(bundle, attributes_at(renderer, rows, columns))
        lh = IndependentLhTable(order, cosine_order, lighting)
        evaluate = {"raw": lambda e: e.raw(lh), "pca": lambda e: e.pca(lighting, order, cosine_order)}
        table_rounding = {"raw": evaluation.lh_rounding(lh)}
        for method, formula in evaluate.items():
            cpu = formula(evaluation)
            tilt = evaluation.tilt_spread(formula, NORMAL_TILT)
            shading = cpu / np.maximum(evaluation.albedo, 1e-12)
            bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(shading) + tilt
                     + table_rounding.get(method, 0.0) + 1e-5 * np.abs(cpu) + 1e-6)
            gpu = renderer.render_image(method)[rows, columns].astype(np.float64)
            error = np.abs(gpu - cpu)
            assert np.all(error <= bound), (method, float(error.max()), float((error / bound).max()))
        # the higher-order cosine changes the picture (its l = 4, 6 terms are not zero)
        with_higher = renderer.render_image("raw")
        renderer.cosine_order = 3
        assert np.abs(renderer.render_image("raw") - with_higher).max() > 1e-3
    finally:
        renderer.cosine_order = 3
    with pytest.raises(ValueError, match="3, 5 or 7"):
        renderer.cosine_order = 4


def test_pca_with_all_components_matches_raw(renderer, scene):
    """M = N²: PCA reproduces raw up to float16 weight storage plus the table's own error
    (raw reads the filtered LH table, PCA evaluates h(n) exactly), both measured here on
    the CPU, plus the filtering bounds of the two GPU images."""
    order, path, bundle = scene
    lighting = sun_lighting(order + 2, seed=1)
    setup_view(renderer, path, lighting)
    rows, columns = interior_pixels(renderer, seed=1)
    evaluation = Evaluation(bundle, attributes_at(renderer, rows, columns))
    lh = IndependentLhTable(order, 3, lighting)
    raw_cpu = evaluation.raw(lh)
    exact_lh = np.einsum("pk,cik->pic", evaluation.cosine_basis(), np.stack(
        [prt.sh_product_matrix(lighting[:, c].astype(np.float64), order, 3) for c in range(3)]))
    table_error = np.abs(
        evaluation.albedo / np.pi * np.einsum("pi,pic->pc", evaluation.visibility(), exact_lh) - raw_cpu)
    # float16 weights and visibility: relative step 2^-11 of each stored value
    weights = np.abs(evaluation.pca_weights())
    c = prt.pca_lighting_vectors(lighting, np.concatenate([bundle.pca.mean[None], bundle.pca.basis]).astype(np.float32),
                                 visibility_order=order, cosine_order=3).astype(np.float64)
    h = evaluation.cosine_basis()
    per_component = np.abs(np.einsum("mkc,pk->pmc", c[1:], h))
    storage = evaluation.albedo / np.pi * (2.0 ** -11 * np.einsum("pm,pmc->pc", weights, per_component)
                                           + 2.0 ** -11 * np.einsum("pi,pic->pc", np.abs(evaluation.visibility()),
                                                                    np.abs(exact_lh)))
    tilt = evaluation.tilt_spread(lambda e: e.raw(lh), NORMAL_TILT)
    filtering = 2 * (ALBEDO_STEP * np.abs(raw_cpu) / np.maximum(evaluation.albedo, 1e-12) + tilt)
    filtering += evaluation.lh_rounding(lh)  # the GPU's table is float32, raw_cpu's float64
    raw = renderer.render_image("raw")[rows, columns].astype(np.float64)
    pca = renderer.render_image("pca")[rows, columns].astype(np.float64)
    assert np.all(np.abs(pca - raw) <= table_error + storage + filtering + 1e-5 * np.abs(raw) + 1e-6)


def test_white_environment_on_an_open_plane_gives_the_albedo(renderer, open_plane):
    """L = 1 everywhere, V = the upper hemisphere, flat normal: ∫ V H₃ = π exactly (the
    truncated cosine's integral over the hemisphere), so I = ρ. Tolerance: float16 storage
    of v (2^-11 relative on the terms, Σ|v_i LH_i| <= 2π) and the bake's own sampling error
    of the DC and band-1 terms on a plane (float32 accumulation of K terms)."""
    rho = 0.6
    renderer.load_bundle(str(open_plane(rho, order=4, pca_components=16)))
    renderer.set_camera(eye=(0.0, 3.0, 4.0), target=(0.0, 0.0, 0.0))
    lighting = np.zeros((36, 3), np.float32)
    lighting[0] = np.sqrt(4 * np.pi)
    renderer.set_lighting(lighting)
    tolerance = open_plane_tolerance(rho)
    for method in ("raw", "pca", "unshadowed"):
        image = renderer.render_image(method, alpha=True)
        drawn = image[..., 3] > 0.5
        assert drawn.sum() > 1000
        assert np.abs(image[..., :3][drawn] - rho).max() <= tolerance, method


def test_rotated_lighting_renders_like_the_rotated_source(renderer, scene):
    order, path, _ = scene
    lighting_order = order + 2
    coefficients = sun_lighting(lighting_order, seed=2).astype(np.float64)
    rotation = prt.rotation_about_axis(np.array([0.2, 1.0, -0.3]), 0.9)
    directions, weights = prt.sphere_quadrature(2 * (lighting_order - 1))
    source = prt.sh_evaluate(lighting_order, directions @ rotation) @ coefficients  # f(Rᵀω)
    projected = prt.project_samples(directions, source, weights, lighting_order)
    renderer.load_bundle(str(path))
    renderer.set_camera(eye=(3.0, 2.4, 3.4), target=(0.0, 0.5, 0.0))
    renderer.set_lighting(prt.sh_rotate(coefficients, rotation).astype(np.float32))
    rotated = renderer.render_image("raw")
    renderer.set_lighting(projected.astype(np.float32))
    from_source = renderer.render_image("raw")
    assert np.abs(rotated - from_source).max() <= 1e-4 * np.abs(from_source).max()


def test_bad_bundles_raise_with_the_reason(renderer, scene, tmp_path):
    _, path, _ = scene
    data = bytearray(path.read_bytes())
    future = tmp_path / "future.prtb"
    future.write_bytes(bytes(rewrite_header(bytearray(data), major=2)))
    with pytest.raises(BundleError, match="future.prtb: format version 2.0 is newer"):
        renderer.load_bundle(str(future))
    data[len(data) // 2] ^= 0xFF
    corrupt = tmp_path / "corrupt.prtb"
    corrupt.write_bytes(bytes(data))
    with pytest.raises(BundleError, match="corrupt.prtb: .*(CRC|invalid)"):
        renderer.load_bundle(str(corrupt))
    with pytest.raises(ValueError, match="method"):
        renderer.render_image("phong")


@pytest.mark.parametrize("backend, named", [("osmesa", "OSMesa"), ("egl-device", "EGL device"),
                                            ("egl-surfaceless", "EGL surfaceless")])
def test_other_backends_render_like_egl(renderer, scene, tmp_path, backend, named):
    """The fallback backend (OSMesa), EGL's device platform (Mesa's software device here, a
    GPU where there is one) and the surfaceless platform draw the same image as the default
    backend (all of them run Mesa's llvmpipe here). Each runs in its own process: one
    headless backend per process (runtime/gl/include/prt/gl_context.h)."""
    order, path, _ = scene
    script = f"""
import numpy as np, prt, sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
from render_reference import RENDER_SIZE as SIZE, setup_view, sun_lighting
r = prt.Renderer(width=SIZE[0], height=SIZE[1], backend={backend!r})
assert r.context_description.startswith({named!r}), r.context_description
r.base_level_only = True
setup_view(r, {str(path)!r}, sun_lighting({order + 2}))
np.save({str(tmp_path / "other.npy")!r}, r.render_image("raw"))
"""
    completed = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert renderer.context_description.startswith("EGL")
    setup_view(renderer, path, sun_lighting(order + 2))
    egl = renderer.render_image("raw")
    other = np.load(tmp_path / "other.npy")
    assert np.abs(egl - other).max() <= 1e-5 * np.abs(egl).max()


@pytest.mark.parametrize("layout, resolution", [("octahedral", 32), ("cube_map", 32), ("latitude_longitude", 32),
                                                ("octahedral", 45), ("cube_map", 18), ("dual_paraboloid", 20)])
def test_other_table_layouts_match_cpu_evaluation(renderer, scene, layout, resolution):
    """The octahedral, cube-map and latitude-longitude LH tables (Renderer.lh_parameterization),
    at R = 32 and at the equal-texel resolutions (Renderer.lh_resolution; the dual paraboloid
    at 20 too): raw and classic PRT equal the CPU formula from an independent float64 table of
    the same layout and resolution within the bounds of test_methods_match_cpu_evaluation;
    switching back gives the dual paraboloid's image at R = 32 bit for bit, and the lighting
    is kept across the switch."""
    order, path, bundle = scene
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    dual = renderer.render_image("raw")
    rows, columns = interior_pixels(renderer)
    evaluation = Evaluation(bundle, attributes_at(renderer, rows, columns))
    renderer.lh_parameterization = layout
    renderer.lh_resolution = resolution
    try:
        assert renderer.lh_parameterization == layout and renderer.lh_resolution == resolution
        assert renderer.lh_texture().shape[1:3] == IndependentLhTable(order, 3, lighting, resolution=resolution,
                                                                      parameterization=layout).values.shape[:2]
        lh = IndependentLhTable(order, 3, lighting, resolution=resolution, parameterization=layout)
        for method, geometric in (("raw", False), ("classic_prt", True)):
            def formula(e, geometric=geometric):
                values = e.lh_table(lh, normals=e.geometric if geometric else None)
                return e.albedo / np.pi * np.einsum("pi,pic->pc", e.visibility(), values)

            cpu = formula(evaluation)
            rounding = evaluation.lh_rounding(lh, normals=evaluation.geometric if geometric else None)
            bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
                     + evaluation.tilt_spread(formula, NORMAL_TILT) + rounding + 1e-5 * np.abs(cpu) + 1e-6)
            error = np.abs(renderer.render_image(method)[rows, columns].astype(np.float64) - cpu)
            assert np.all(error <= bound), (method, float(error.max()), float((error / bound).max()))
        with pytest.raises(ValueError, match="cube_map or latitude_longitude"):
            renderer.lh_parameterization = "cube"
        with pytest.raises(ValueError, match="2..256 texels per tile side"):
            renderer.lh_resolution = 1
    finally:
        renderer.lh_parameterization = "dual_paraboloid"
        renderer.lh_resolution = 32
    np.testing.assert_array_equal(renderer.render_image("raw"), dual)


def test_every_render_method_draws(renderer, scene):
    """Each name of prt.render.RENDER_METHODS (the C++ table the shader's defines come from)
    draws a finite image, the shading methods light the scene, and render + read_pixels is
    render_image."""
    order, path, _ = scene
    setup_view(renderer, path, sun_lighting(order + 2))
    assert prt.render.RENDER_METHODS[:5] == ("raw", "pca", "unshadowed", "ambient_occlusion", "classic_prt")
    drawn = renderer.render_image("material", alpha=True)[..., 3] > 0.5
    for method in prt.render.RENDER_METHODS:
        if method == "per_mesh":  # a bundle with representation sets only (test_per_mesh_draws_each_set...)
            with pytest.raises(RuntimeError, match="per_mesh needs a bundle with representation sets"):
                renderer.render(method)
            continue
        renderer.render(method)
        image = renderer.read_pixels()
        assert np.isfinite(image).all(), method
        np.testing.assert_array_equal(image, renderer.render_image(method), err_msg=method)
        if method in prt.render.RENDER_METHODS[:5]:
            assert image[drawn].mean() > 0.01, method


def _sets_copy(bundle, order):
    """`bundle` (raw order `order` and PCA) as format 1.2 with three sets over the same
    lightmap: the floor (submesh 0) raw cut to order 3, the box's first half of triangles
    PCA (the bundle's own), its second half none."""
    first, count = (int(v) for v in bundle.submeshes[1].tolist()[:2])
    half = count // 2
    submeshes = submesh_records([(*bundle.submeshes[0].tolist()[:3], 0),
                                 (first, half, int(bundle.submeshes[1]["material"]), 1),
                                 (first + half, count - half, int(bundle.submeshes[1]["material"]), 2)])
    validity = bundle.validity[None]
    sets = [RepresentationSet("raw", 3, validity, visibility=np.ascontiguousarray(bundle.visibility[None, ..., :9])),
            RepresentationSet("pca", order, validity, pca=dataclasses.replace(bundle.pca,
                                                                               weights=bundle.pca.weights[None])),
            RepresentationSet("none")]
    return dataclasses.replace(bundle, submeshes=submeshes, visibility=None, pca=None, validity=None,
                               visibility_order=order, page=np.zeros(len(bundle.positions), np.uint16),
                               representation_sets=sets)


def test_per_mesh_draws_each_set_in_its_representation(renderer, scene, tmp_path):
    """A bundle of mixed representations (format 1.2) in one frame: each pixel equals the
    float64 CPU formula of its set's representation - raw order 3 against an independent
    order-3 LH table (the renderer reads the first layers of its order-N table: that they
    are the order-3 table is what this checks), PCA against M_L^T b_m, none as
    albedo/pi sqrt(4 pi) LH_0 - within the bounds of test_methods_match_cpu_evaluation; the
    PCA and none pixels are also bit for bit the one-representation bundle's pca and
    unoccluded images (the same shader code with that set's textures)."""
    order, path, bundle = scene
    file = tmp_path / "sets.prtb"
    write_bundle(file, _sets_copy(bundle, order))
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    whole = {method: renderer.render_image(method) for method in ("pca", "unoccluded")}
    setup_view(renderer, file, lighting)
    assert renderer.has_representation_sets and renderer.default_method == "per_mesh"
    with pytest.raises(RuntimeError, match="draw per_mesh"):
        renderer.render("raw")
    rows, columns = interior_pixels(renderer)
    attributes = attributes_at(renderer, rows, columns)
    which = np.round(attributes["material"][:, 1]).astype(int)
    assert set(which) == {0, 1, 2}
    evaluation = Evaluation(bundle, attributes)
    # the independent tables of orders 3 and 2 from the lighting they need (a prefix of the
    # frame's), the rounding bounds from the renderer's own order-N table
    order_3, unit = IndependentLhTable(3, 3, lighting[:25]), IndependentLhTable(2, 3, lighting[:16])
    full = IndependentLhTable(order, 3, lighting)
    raw_3 = uv_lookup(bundle.visibility[..., :9].astype(np.float64), evaluation.lightmap_uv, wrap=False)
    formulas = {
        0: lambda e: e.albedo / np.pi * np.einsum("pi,pic->pc", raw_3, e.lh_table(order_3)),
        1: lambda e: e.pca(lighting, order),
        2: lambda e: e.albedo / np.pi * np.sqrt(4 * np.pi) * e.lh_table(unit)[:, 0],
    }
    bound = full.lookup(evaluation.shading, full.bound)
    rounding = {0: evaluation.albedo / np.pi * np.einsum("pi,pic->pc", np.abs(raw_3), bound[:, :9]),
                1: 0.0, 2: evaluation.albedo / np.pi * np.sqrt(4 * np.pi) * bound[:, 0]}
    gpu = renderer.render_image("per_mesh")[rows, columns].astype(np.float64)
    for number, formula in formulas.items():
        cpu = formula(evaluation)
        bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
                 + evaluation.tilt_spread(formula, NORMAL_TILT) + rounding[number] + 1e-5 * np.abs(cpu) + 1e-6)
        error = np.abs(gpu - cpu)[which == number]
        assert np.all(error <= bound[which == number]), (number, float(error.max()))
    image = renderer.render_image("per_mesh")
    set_of_pixel = np.round(renderer.render_image("material", alpha=True)[..., 1]).astype(int)
    drawn = renderer.render_image("material", alpha=True)[..., 3] > 0.5
    np.testing.assert_array_equal(image[drawn & (set_of_pixel == 1)], whole["pca"][drawn & (set_of_pixel == 1)])
    np.testing.assert_array_equal(image[drawn & (set_of_pixel == 2)],
                                  whole["unoccluded"][drawn & (set_of_pixel == 2)])


def _vertex_copy(bundle, order, coefficients_of):
    """`bundle` as format 1.5 with two sets: the floor (submesh 0) a vertex set of order
    `order` over the vertices its triangles use, coefficients_of(positions) at each (float32),
    every other submesh the bundle's raw lightmap."""
    first, count = (int(v) for v in bundle.submeshes[0].tolist()[:2])
    used = bundle.indices[first:first + count]
    low, high = int(used.min()), int(used.max())
    values = coefficients_of(bundle.positions[low:high + 1].astype(np.float64)).astype(np.float32)
    submeshes = submesh_records([(*record.tolist()[:3], int(number > 0))
                                 for number, record in enumerate(bundle.submeshes)])
    sets = [RepresentationSet("vertex", order, visibility=values, first_vertex=low),
            RepresentationSet("raw", order, bundle.validity[None],
                              visibility=np.ascontiguousarray(bundle.visibility[None]))]
    return dataclasses.replace(bundle, submeshes=submeshes, visibility=None, pca=None, validity=None,
                               visibility_order=order, page=np.zeros(len(bundle.positions), np.uint16),
                               representation_sets=sets)


def test_vertex_set_interpolates_visibility_across_triangles(renderer, scene, tmp_path):
    """A vertex set (format 1.5) draws ρ/π Σ_i v_i(x) LH_i(n) with v the perspective-correct
    interpolation of its vertices' coefficients. The coefficients are an affine function of
    position, v(p) = a + B p, so the interpolation at any pixel is exactly v at the pixel's
    interpolated position (the renderer's own "position" output): a vertex read from the
    wrong row, a group out of place or a wrong first vertex breaks that (rolling the rows by
    one vertex fails it). The raw set beside it (a second program in the same frame) still
    equals its formula; both within the bounds of test_methods_match_cpu_evaluation, plus
    float32 interpolation (1e-5 of |a| + |B p|)."""
    order, path, bundle = scene
    rng = np.random.default_rng(order)
    count = order * order
    offset = rng.uniform(-0.6, 0.6, count)
    offset[0] = 2.5
    slope = rng.uniform(-0.5, 0.5, (count, 3))
    file = tmp_path / "vertex.prtb"
    write_bundle(file, _vertex_copy(bundle, order, lambda p: offset + p @ slope.T))
    assert read_bundle(file).metadata["format_version"] == "1.5"
    lighting = sun_lighting(order + 2)
    setup_view(renderer, file, lighting)
    assert renderer.default_method == "per_mesh"
    rows, columns = interior_pixels(renderer)
    attributes = attributes_at(renderer, rows, columns)
    which = np.round(attributes["material"][:, 1]).astype(int)
    assert set(which) == {0, 1}
    position = renderer.render_image("position")[rows, columns, :3].astype(np.float64)
    evaluation = Evaluation(bundle, attributes)
    full = IndependentLhTable(order, 3, lighting)
    magnitude = np.abs(offset) + np.abs(position) @ np.abs(slope).T
    visibility = {0: offset + position @ slope.T,
                  1: uv_lookup(bundle.visibility.astype(np.float64), evaluation.lightmap_uv, wrap=False)}
    table_bound = full.lookup(evaluation.shading, full.bound)
    lh = np.abs(evaluation.lh_table(full))
    gpu = renderer.render_image("per_mesh")[rows, columns].astype(np.float64)
    for number, values in visibility.items():
        def formula(e, values=values):
            return e.albedo / np.pi * np.einsum("pi,pic->pc", values, e.lh_table(full))
        cpu = formula(evaluation)
        interpolation = 1e-5 * magnitude if number == 0 else np.zeros_like(values)
        bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
                 + evaluation.tilt_spread(formula, NORMAL_TILT)
                 + evaluation.albedo / np.pi * np.einsum("pi,pic->pc", np.abs(values), table_bound)
                 + evaluation.albedo / np.pi * np.einsum("pi,pic->pc", interpolation, lh)
                 + 1e-5 * np.abs(cpu) + 1e-6)
        error = np.abs(gpu - cpu)[which == number]
        assert np.all(error <= bound[which == number]), (number, float(error.max()))


CPCA_CLUSTERS, CPCA_COMPONENTS = 3, 4


def _cpca_of(visibility: np.ndarray, clusters: np.ndarray, components: int) -> ClusteredPcaVisibility:
    """A CPCA of raw (P, H, W, N²) visibility over the given cluster of each texel: per
    cluster the mean and leading right-singular vectors of its texels, weights as float16."""
    flat, numbers = visibility.reshape(-1, visibility.shape[-1]).astype(np.float64), clusters.reshape(-1)
    count = int(numbers.max()) + 1
    means = np.zeros((count, flat.shape[1]))
    bases = np.zeros((count, components, flat.shape[1]))
    weights = np.zeros((len(flat), components))
    for k in range(count):
        members = flat[numbers == k]
        means[k] = members.mean(axis=0)
        bases[k] = np.linalg.svd(members - means[k], full_matrices=False)[2][:components]
        weights[numbers == k] = (members - means[k]) @ bases[k].T
    return ClusteredPcaVisibility(means.astype(np.float32), bases.astype(np.float32),
                                  weights.reshape(clusters.shape + (components,)).astype(np.float16),
                                  clusters.astype(np.uint8))


def _cpca_copy(bundle, order, clusters: np.ndarray, components: int = CPCA_COMPONENTS):
    """`bundle` as one CPCA set over its own lightmap (format 1.4)."""
    visibility = bundle.visibility[None].astype(np.float64)
    cpca = _cpca_of(visibility, clusters, components)
    submeshes = submesh_records([(*record.tolist()[:3], 0) for record in bundle.submeshes])
    return dataclasses.replace(bundle, submeshes=submeshes, visibility=None, pca=None, validity=None,
                               visibility_order=order, page=np.zeros(len(bundle.positions), np.uint16),
                               representation_sets=[RepresentationSet("cpca", order, bundle.validity[None], pca=cpca)])


def _stripes(height: int, width: int, count: int) -> np.ndarray:
    """(1, H, W) cluster numbers in `count` vertical stripes of the lightmap, so that cluster
    boundaries cross every chart."""
    return np.broadcast_to(np.arange(width) * count // width, (1, height, width)).copy()


@pytest.mark.parametrize("cosine_order", [3, 5])
def test_cpca_set_matches_cpu_evaluation(renderer, scene, tmp_path, cosine_order):
    """A CPCA set (K = 3 clusters in stripes of the lightmap, M = 4) draws, per pixel, the
    float64 CPU formula ρ/π Σ_i v_i(x) LH_i(n) with v the bilinear filtering of each texel's
    own-cluster reconstruction, mean_k + Σ_m w_m basis_k,m, and LH_i = (M_L h(n))_i exactly:
    the pixels whose footprint lies in one cluster (the filtered-weights path) and those
    across a cluster boundary (each texel shaded from its own cluster, then blended), both
    within the bounds of test_methods_match_cpu_evaluation."""
    order, path, bundle = scene
    height, width = bundle.validity.shape
    clusters = _stripes(height, width, CPCA_CLUSTERS)
    cpca_bundle = _cpca_copy(bundle, order, clusters)
    file = tmp_path / "cpca.prtb"
    write_bundle(file, cpca_bundle)
    lighting = sun_lighting(order + cosine_order - 1)
    setup_view(renderer, file, lighting)
    renderer.cosine_order = cosine_order
    try:
        renderer.set_lighting(lighting)
        rows, columns = interior_pixels(renderer, count=1200)
        evaluation = Evaluation(bundle, attributes_at(renderer, rows, columns))
        reconstructed = cpca_bundle.representation_sets[0].pca.reconstruct()[0]
        visibility = uv_lookup(reconstructed, evaluation.lightmap_uv, wrap=False)
        # each visibility coefficient's lighting vector: M_L^T e_i
        unit = prt.pca_lighting_vectors(lighting, np.eye(order * order, dtype=np.float32), visibility_order=order,
                                        cosine_order=cosine_order).astype(np.float64)

        def formula(e):
            return e.albedo / np.pi * np.einsum("pi,ikc,pk->pc", visibility, unit, e.cosine_basis(cosine_order))

        cpu = formula(evaluation)
        bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
                 + evaluation.tilt_spread(formula, NORMAL_TILT) + 1e-5 * np.abs(cpu) + 1e-6)
        gpu = renderer.render_image("per_mesh")[rows, columns].astype(np.float64)
        error = np.abs(gpu - cpu)
        assert np.all(error <= bound), (float(error.max()), float((error / bound).max()))
        # both paths ran: pixels whose 2 x 2 footprint spans two clusters, and pixels inside one
        x = np.clip(evaluation.lightmap_uv[:, 0] * width - 0.5, 0, width - 1)
        left, right = clusters[0, 0, np.floor(x).astype(int)], clusters[0, 0, np.ceil(x).astype(int)]
        assert 10 < np.count_nonzero(left != right) < len(x) - 10
    finally:
        renderer.cosine_order = 3


def test_cpca_with_one_cluster_draws_as_pca(renderer, scene, tmp_path):
    """CPCA at K = 1 holding the bundle's own PCA (its mean, basis and weights, every texel
    in cluster 0) draws the PCA image to float32 rounding: the one-cluster path is PCA's
    shading with the cluster's vectors."""
    order, path, bundle = scene
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    pca = renderer.render_image("pca")
    one = ClusteredPcaVisibility(bundle.pca.mean[None], bundle.pca.basis[None], bundle.pca.weights[None],
                                 np.zeros((1,) + bundle.validity.shape, np.uint8))
    submeshes = submesh_records([(*record.tolist()[:3], 0) for record in bundle.submeshes])
    file = tmp_path / "one.prtb"
    write_bundle(file, dataclasses.replace(
        bundle, submeshes=submeshes, visibility=None, pca=None, validity=None, page=np.zeros(len(bundle.positions),
                                                                                            np.uint16),
        representation_sets=[RepresentationSet("cpca", order, bundle.validity[None], pca=one)]))
    setup_view(renderer, file, lighting)
    image = renderer.render_image("per_mesh")
    np.testing.assert_allclose(image, pca, rtol=1e-5, atol=1e-6)


SUN = np.array([0.45, 0.6, 0.66]) / np.linalg.norm([0.45, 0.6, 0.66])
SUN_IRRADIANCE = (3.0, 2.8, 2.5)


@pytest.mark.parametrize("window", ["none", "hann"])
def test_analytic_sun_matches_cpu_evaluation(renderer, scene, window):
    """With the analytic sun every method adds ρ/π E max(n·s, 0) [n_g·s > 0] clamp(V(s), 0, 1)
    to what it drew without it: raw and PCA with V from their visibility (unwindowed, the
    default, or Hann-windowed at the bundle's order), classic PRT with the geometric normal, unshadowed and unoccluded
    with V = 1. The sun term's share is held to the bounds of test_methods_match_cpu_evaluation
    (its tilt spread included); where V(s) is within float16 storage of a clamp edge
    the clamp may go either way, so those pixels are left out."""
    order, path, bundle = scene
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    rows, columns = interior_pixels(renderer)
    evaluation = Evaluation(bundle, attributes_at(renderer, rows, columns))
    without = {m: renderer.render_image(m)[rows, columns].astype(np.float64)
               for m in ("raw", "pca", "classic_prt", "unshadowed", "unoccluded")}
    renderer.set_sun(direction=tuple(SUN), irradiance=SUN_IRRADIANCE, window=window)
    assert renderer.has_sun
    raw_v, raw_clamped = evaluation.sun_visibility(SUN, window)
    pca_v, pca_clamped = evaluation.sun_visibility(SUN, window, source="pca")
    # float16 steps of v times Σ|w y| bound how far the shader's V can be from the CPU's
    edge = 2.0 ** -11 * np.abs(evaluation.visibility()).sum(axis=1) * np.abs(prt.sh_evaluate(order, SUN[None])).max()
    terms = {
        "raw": (lambda e: e.sun(SUN, SUN_IRRADIANCE, raw_clamped), raw_v),
        "pca": (lambda e: e.sun(SUN, SUN_IRRADIANCE, pca_clamped), pca_v),
        "classic_prt": (lambda e: e.sun(SUN, SUN_IRRADIANCE, raw_clamped, normals=e.geometric), raw_v),
        "unshadowed": (lambda e: e.sun(SUN, SUN_IRRADIANCE, np.ones(len(e.albedo))), None),
        "unoccluded": (lambda e: e.sun(SUN, SUN_IRRADIANCE, np.ones(len(e.albedo))), None),
    }
    lit = 0
    for method, (formula, unclamped) in terms.items():
        cpu = formula(evaluation)
        gpu = renderer.render_image(method)[rows, columns].astype(np.float64) - without[method]
        keep = np.ones(len(cpu), bool) if unclamped is None else (
            (np.abs(unclamped) > edge + 1e-4) & (np.abs(unclamped - 1) > edge + 1e-4))
        tilt = evaluation.tilt_spread(formula, NORMAL_TILT)
        bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
                 + tilt + 1e-5 * (np.abs(cpu) + np.abs(without[method])) + 1e-6)
        if unclamped is not None:  # V's float16 rounding, within the clamp
            bound += evaluation.albedo / np.pi * np.asarray(SUN_IRRADIANCE)[None] * edge[:, None]
        error = np.abs(gpu - cpu)[keep]
        assert keep.sum() > len(keep) // 2, method
        assert np.all(error <= bound[keep]), (method, float(error.max()), float((error / bound[keep]).max()))
        lit += int((cpu[keep].max(axis=1) > 1e-3).sum())
    assert lit > 0
    renderer.clear_sun()
    assert not renderer.has_sun
    np.testing.assert_array_equal(renderer.render_image("raw")[rows, columns], without["raw"])


BOX = (np.array([-0.6, 0.0, -0.6]), np.array([0.6, 1.6, 0.6]))  # the render scene's box (SCENE)
# from behind the box as the render view sees it: its shadow falls towards the camera
SHADOW_SUN = np.array([-0.6, 0.5, -0.62]) / np.linalg.norm([-0.6, 0.5, -0.62])


def sun_reaches(points, direction, low=BOX[0], high=BOX[1]):
    """Whether the ray from each point towards the sun misses the box (slab test, t > 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = 1.0 / np.asarray(direction, np.float64)
        near = (low[None] - points) * inverse
        far = (high[None] - points) * inverse
    entry = np.minimum(near, far).max(axis=1)
    leave = np.maximum(near, far).min(axis=1)
    return ~(leave >= np.maximum(entry, 1e-6))


def test_sun_shadow_map_gives_the_hard_shadow(renderer, scene):
    """With the sun's shadow map, the sun term of raw, PCA and unoccluded is ρ/π E max(n·s, 0)
    [n_g·s > 0] V with V the exact hard shadow of the box (a ray-box test from each pixel's
    world position), 0 or 1, wherever the shadow does not change within 3 map texels of the
    pixel (the PCF footprint and the depth bias sit closer to the edge); the baked V(s)
    cannot do that (its shadow is soft), and the unshadowed baseline stays unshadowed."""
    order, path, bundle = scene
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    rows, columns = interior_pixels(renderer, count=2000)
    evaluation = Evaluation(bundle, attributes_at(renderer, rows, columns))
    position = renderer.render_image("position", alpha=True)[rows, columns, :3].astype(np.float64)
    methods = ("raw", "pca", "unoccluded", "unshadowed")
    without = {m: renderer.render_image(m)[rows, columns].astype(np.float64) for m in methods}
    renderer.sun_shadow_map = 2048
    renderer.set_sun(direction=tuple(SHADOW_SUN), irradiance=SUN_IRRADIANCE)
    corners = np.array([[-2.5, 0.0, -2.5], [2.5, 1.6, 2.5]])
    texel = np.linalg.norm(corners[1] - corners[0]) / 2048  # 2 r / resolution
    start = position + evaluation.geometric * 1e-4
    visible = sun_reaches(start, SHADOW_SUN)
    steady = np.ones(len(start), bool)
    for angle in np.linspace(0.0, 2 * np.pi, 8, endpoint=False):
        shift = 3 * texel * np.array([np.cos(angle), 0.0, np.sin(angle)])
        steady &= sun_reaches(start + shift, SHADOW_SUN) == visible
    assert (~visible & steady).sum() > 20 and (visible & steady).sum() > 20  # shadow and light both judged
    for method in methods:
        gpu = renderer.render_image(method)[rows, columns].astype(np.float64) - without[method]
        exact = visible.astype(float) if method != "unshadowed" else np.ones(len(visible))
        formula = lambda e, v=exact: e.sun(SHADOW_SUN, SUN_IRRADIANCE, v)  # noqa: E731
        cpu = formula(evaluation)
        bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
                 + evaluation.tilt_spread(formula, NORMAL_TILT) + 1e-5 * (np.abs(cpu) + np.abs(without[method]))
                 + 1e-6)
        error = np.abs(gpu - cpu)[steady]
        assert np.all(error <= bound[steady]), (method, float(error.max()))
    renderer.sun_shadow_map = 0
    baked = renderer.render_image("raw")[rows, columns].astype(np.float64) - without["raw"]
    hard = evaluation.sun(SHADOW_SUN, SUN_IRRADIANCE, visible.astype(float))
    assert np.abs(baked - hard)[steady].max() > 0.05 * np.abs(hard).max()  # the bake's shadow is soft


@pytest.mark.parametrize("direction", [(0.6, 0.0, 0.8), (0.3, -0.5, 0.81), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)],
                         ids=["on the horizon", "below the horizon", "along the box's sides", "grazing the ground"])
def test_analytic_sun_is_stable_where_methods_fail(renderer, scene, direction):
    """A sun on the horizon, below it, exactly along the box's vertical faces and grazing the
    ground, with the baked V(s) and with a shadow map: every shading method's image stays
    finite, non-negative and bounded by what the sun can add (ρ/π E, V in [0, 1]) over the
    image without it."""
    order, path, _ = scene
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    methods = ("raw", "pca", "classic_prt", "unshadowed", "unoccluded")
    without = {m: renderer.render_image(m) for m in methods}
    renderer.set_sun(direction=direction, irradiance=SUN_IRRADIANCE)
    for method, shadow_map in ((m, s) for s in (0, 1024) for m in methods):
        renderer.sun_shadow_map = shadow_map
        image = renderer.render_image(method)
        added = image - without[method]
        assert np.isfinite(image).all(), method
        assert (added >= -1e-5 * np.abs(without[method]) - 1e-6).all(), (method, float(added.min()))
        assert (added <= np.asarray(SUN_IRRADIANCE) / np.pi * (1 + 1e-5) + 1e-6).all(), method
    renderer.sun_shadow_map = 0
    with pytest.raises(ValueError, match="irradiance must be finite"):
        renderer.set_sun(direction=direction, irradiance=(-1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="64..8192"):
        renderer.sun_shadow_map = 16


def _paged_copy(bundle, pages, vertex_page, fill):
    """`bundle` (one page) as a paged lightmap: page p holds fill(p, layer array) of every
    per-texel array, and vertex v is on page vertex_page[v]."""
    def paged(values):
        return None if values is None else np.stack([fill(p, values) for p in range(pages)])

    copy = dataclasses.replace(bundle, validity=paged(bundle.validity), visibility=paged(bundle.visibility),
                               page=np.asarray(vertex_page, np.uint16))
    if bundle.pca is not None:
        copy.pca = dataclasses.replace(bundle.pca, weights=paged(bundle.pca.weights))
    return copy


def test_paged_bundles_draw_each_triangle_from_its_page(renderer, scene, tmp_path):
    """A paged lightmap (format 1.1) draws every triangle from its own page: with the baked
    data on page 1 only (page 0 zero) and every vertex on page 1 the image is the one-page
    bundle's, bit for bit, for each shading method; with both pages holding the data and
    the triangles of the second submesh on page 1 (their vertices duplicated) it is too;
    and with the data on page 0 only but the vertices on page 1 the shadowed methods
    change (the page attribute is what selects the layer)."""
    order, path, bundle = scene
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    methods = ("raw", "pca", "ambient_occlusion")
    expected = {method: renderer.render_image(method) for method in methods}
    every_vertex = np.ones(len(bundle.positions), np.uint16)

    def keep_on(page_with_data):
        return lambda page, values: values if page == page_with_data else np.zeros_like(values)

    cases = {"data on page 1": _paged_copy(bundle, 2, every_vertex, keep_on(1)),
             "data on page 0, vertices on page 1": _paged_copy(bundle, 2, every_vertex, keep_on(0))}
    # the second submesh's triangles on page 1: its vertices duplicated there
    first, count, _ = (int(v) for v in bundle.submeshes[1].tolist()[:3])
    moved = bundle.indices[first:first + count]
    used = np.unique(moved)
    renumber = np.full(len(bundle.positions), -1, np.int64)
    renumber[used] = len(bundle.positions) + np.arange(len(used))
    split = dataclasses.replace(
        bundle, **{name: np.concatenate([getattr(bundle, name), getattr(bundle, name)[used]])
                   for name in ("positions", "normals", "tangents", "uv0", "uv1")})
    split.indices = bundle.indices.copy()
    split.indices[first:first + count] = renumber[moved]
    vertex_page = np.concatenate([np.zeros(len(bundle.positions)), np.ones(len(used))])
    cases["second submesh on page 1"] = _paged_copy(split, 2, vertex_page, lambda page, values: values)
    for name, paged in cases.items():
        file = tmp_path / f"{name.replace(' ', '-').replace(',', '')}.prtb"
        write_bundle(file, paged)
        setup_view(renderer, file, lighting)  # loading a bundle resets the lighting
        for method in methods:
            image = renderer.render_image(method)
            if name.startswith("data on page 0"):
                assert np.abs(image - expected[method]).max() > 1e-3, (name, method)
            else:
                np.testing.assert_array_equal(image, expected[method], err_msg=f"{name}: {method}")


def test_environment_fills_the_background_with_the_sun_disc(renderer, scene):
    """set_environment: where the scene leaves the frame empty, the shading methods show the
    lat-long image in the pixel's view direction (a smooth test image, read back within its
    bilinear filtering), with alpha 0, and the analytic sun's disc (its radiance, irradiance /
    solid angle) where the view meets the sun; the debug outputs and the scene's own pixels
    are unchanged."""
    order, path, _ = scene
    setup_view(renderer, path, sun_lighting(order + 2))  # eye (3, 2.4, 3.4), target (0, 0.5, 0), fov 50
    before = renderer.render_image("raw", alpha=True)
    material = renderer.render_image("material", alpha=True)
    height, width = 128, 256
    directions = prt.latlong_directions(height, width)
    image = (0.5 + 0.5 * directions[..., [1, 0, 2]]).astype(np.float32)  # colour = f(d), smooth
    renderer.set_environment(image)
    eye, target = np.array([3.0, 2.4, 3.4]), np.array([0.0, 0.5, 0.0])
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    empty = material[..., 3] < 0.5
    rows, columns = np.nonzero(empty)
    tan = np.tan(np.radians(50.0) / 2)
    aspect = renderer.width / renderer.height
    x = (2 * (columns + 0.5) / renderer.width - 1) * tan * aspect
    y = (1 - 2 * (rows + 0.5) / renderer.height) * tan
    view = forward[None] + x[:, None] * right[None] + y[:, None] * up[None]
    view /= np.linalg.norm(view, axis=1, keepdims=True)
    sun = view[int(np.argmax(columns))]  # a pixel centre on the right, in the sky
    renderer.set_sun(direction=tuple(sun), irradiance=(1e-3, 1e-3, 1e-3))
    after = renderer.render_image("raw", alpha=True)
    assert renderer.has_environment
    assert empty.mean() > 0.05 and np.all(after[empty][:, 3] == 0.0)
    expected = 0.5 + 0.5 * view[:, [1, 0, 2]]
    shown = after[rows, columns, :3].astype(np.float64)
    near_sun = view @ sun > np.cos(np.radians(1.0))
    step = 0.5 * np.pi / height  # the image's change over one texel, at most
    assert np.all(np.abs(shown - expected)[~near_sun] <= step + 1e-4)
    disc = 1e-3 / prt.SUN_SOLID_ANGLE
    assert shown[near_sun].max() > disc  # the disc, over the environment
    drawn = ~empty
    np.testing.assert_array_equal(after[drawn], renderer.render_image("raw", alpha=True)[drawn])
    renderer.clear_sun()
    np.testing.assert_array_equal(renderer.render_image("raw", alpha=True)[drawn], before[drawn])
    np.testing.assert_array_equal(renderer.render_image("material", alpha=True), material)
    renderer.clear_environment()
    np.testing.assert_array_equal(renderer.render_image("raw", alpha=True), before)


@pytest.mark.parametrize("method", ["raw", "pca", "classic_prt", "unoccluded"])
def test_bounced_light_matches_cpu_evaluation(renderer, scene, tmp_path, method):
    """A bundle with an indirect-light transfer (format 1.3, INDT): the bounced term each method
    adds, the image with it less the image without (Renderer.indirect), equals
    albedo Σ_j L'_cj T_cj(uv1) from the bundle's float16 transfer, L' the first nine lighting
    coefficients plus, with the analytic sun on, E y_j(s); unshadowed adds nothing."""
    order, _, bundle = scene
    rng = np.random.default_rng(order)
    height, width = bundle.validity.shape
    with_bounces = dataclasses.replace(
        bundle, indirect=rng.uniform(0.0, 0.2, size=(height, width, 3, 9)).astype(np.float16))
    path = tmp_path / "bounced.prtb"
    write_bundle(path, with_bounces)
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    assert renderer.has_indirect and renderer.indirect
    rows, columns = interior_pixels(renderer)
    evaluation = Evaluation(with_bounces, attributes_at(renderer, rows, columns))
    transfer = uv_lookup(with_bounces.indirect.reshape(height, width, 27).astype(np.float64), evaluation.lightmap_uv,
                         wrap=False).reshape(-1, 3, 9)
    for sun in (None, (np.array([0.3, 0.8, 0.5]) / np.linalg.norm([0.3, 0.8, 0.5]), (2.0, 1.8, 1.5))):
        light = lighting[:9].astype(np.float64)
        if sun is not None:
            renderer.set_sun(direction=tuple(sun[0]), irradiance=sun[1])
            light = light + np.outer(prt.sh_evaluate(3, sun[0][None, :])[0], sun[1])
        renderer.indirect = False
        direct = renderer.render_image(method)[rows, columns].astype(np.float64)
        renderer.indirect = True
        bounced = renderer.render_image(method)[rows, columns].astype(np.float64) - direct
        cpu = evaluation.albedo * np.einsum("pcj,jc->pc", transfer, light)
        bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
                 + 1e-5 * (np.abs(cpu) + np.abs(direct)) + 1e-6)
        error = np.abs(bounced - cpu)
        assert np.all(error <= bound), (method, sun is not None, float(error.max()), float((error / bound).max()))
        assert np.abs(cpu).max() > 0.01
    renderer.clear_sun()
    renderer.indirect = False
    unshadowed = renderer.render_image("unshadowed")
    renderer.indirect = True
    np.testing.assert_array_equal(renderer.render_image("unshadowed"), unshadowed)


@pytest.mark.parametrize("components", [3, 27])
def test_pca_compressed_bounced_light_matches_cpu_evaluation(renderer, scene, tmp_path, components):
    """The transfer PCA-compressed (INDM, INDB, INDW): the bounced term equals
    albedo (d_0 + Σ_m w_m(uv1) d_m), d_m = L' . (mean, basis_m), from the bundle's own mean,
    basis and float16 weights, with the sun on (its projection in L')."""
    order, _, bundle = scene
    rng = np.random.default_rng(components)
    height, width = bundle.validity.shape
    pca = prt.bundle.PcaVisibility(rng.uniform(0.0, 0.1, 27).astype(np.float32),
                                   rng.normal(0.0, 0.05, size=(components, 27)).astype(np.float32),
                                   rng.normal(0.0, 1.0, size=(height, width, components)).astype(np.float16))
    with_bounces = dataclasses.replace(bundle, indirect_pca=pca)
    path = tmp_path / "bounced-pca.prtb"
    write_bundle(path, with_bounces)
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    assert renderer.has_indirect
    sun = np.array([0.3, 0.8, 0.5]) / np.linalg.norm([0.3, 0.8, 0.5])
    renderer.set_sun(direction=tuple(sun), irradiance=(2.0, 1.8, 1.5))
    light = lighting[:9].astype(np.float64) + np.outer(prt.sh_evaluate(3, sun[None, :])[0], (2.0, 1.8, 1.5))
    rows, columns = interior_pixels(renderer)
    evaluation = Evaluation(with_bounces, attributes_at(renderer, rows, columns))
    weights = uv_lookup(pca.weights.astype(np.float64), evaluation.lightmap_uv, wrap=False)
    transfer = (pca.mean.astype(np.float64) + weights @ pca.basis.astype(np.float64)).reshape(-1, 3, 9)
    renderer.indirect = False
    direct = renderer.render_image("raw")[rows, columns].astype(np.float64)
    renderer.indirect = True
    bounced = renderer.render_image("raw")[rows, columns].astype(np.float64) - direct
    cpu = evaluation.albedo * np.einsum("pcj,jc->pc", transfer, light)
    bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
             + 1e-5 * (np.abs(cpu) + np.abs(direct) + evaluation.albedo * np.einsum(
                 "pcj,jc->pc", np.abs(transfer), np.abs(light))) + 1e-6)
    error = np.abs(bounced - cpu)
    assert np.all(error <= bound), (float(error.max()), float((error / bound).max()))
    assert np.abs(cpu).max() > 0.01


def test_half_precision_table_matches_cpu_evaluation(renderer, scene):
    """Renderer.lh_precision = "float16": the table is stored as RGBA16F (filled from the
    mapped upload buffer as half floats); raw and classic PRT equal the CPU formula from the
    independent float64 table within the float32 bounds plus the half rounding of every entry
    (relative step 2^-11, filtered by the same bilinear weights), the texture read back holds
    exactly float16 values, and switching back gives the float32 image bit for bit."""
    order, path, bundle = scene
    lighting = sun_lighting(order + 2)
    setup_view(renderer, path, lighting)
    single = renderer.render_image("raw")
    rows, columns = interior_pixels(renderer)
    evaluation = Evaluation(bundle, attributes_at(renderer, rows, columns))
    renderer.lh_precision = "float16"
    try:
        assert renderer.lh_precision == "float16"
        layers = renderer.lh_texture()
        np.testing.assert_array_equal(layers, layers.astype(np.float16).astype(np.float32))
        lh = IndependentLhTable(order, 3, lighting)
        for method, geometric in (("raw", False), ("classic_prt", True)):
            normals = evaluation.geometric if geometric else None

            def formula(e, normals=normals):
                return e.albedo / np.pi * np.einsum("pi,pic->pc", e.visibility(), e.lh_table(lh, normals=normals))

            cpu = formula(evaluation)
            half = evaluation.albedo / np.pi * np.einsum(
                "pi,pic->pc", np.abs(evaluation.visibility()),
                lh.lookup(evaluation.shading if normals is None else normals, np.abs(lh.values))) * 2.0 ** -11
            bound = (ALBEDO_STEP * evaluation.textured[:, None] * np.abs(cpu / np.maximum(evaluation.albedo, 1e-12))
                     + evaluation.tilt_spread(formula, NORMAL_TILT) + evaluation.lh_rounding(lh, normals=normals)
                     + half + 1e-5 * np.abs(cpu) + 1e-6)
            error = np.abs(renderer.render_image(method)[rows, columns].astype(np.float64) - cpu)
            assert np.all(error <= bound), (method, float(error.max()), float((error / bound).max()))
        with pytest.raises(ValueError, match="float32 or float16"):
            renderer.lh_precision = "float8"
    finally:
        renderer.lh_precision = "float32"
    np.testing.assert_array_equal(renderer.render_image("raw"), single)
