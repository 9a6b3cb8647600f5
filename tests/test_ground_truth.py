"""The Monte Carlo reference (prt.ground_truth, pipeline/ground_truth/src/ground_truth.cpp) against
closed forms, each within 5 of its own reported standard errors (plus float32 rounding):
- an open plane under a uniform sky gives S = 1; with the shading normal tilted by a, the
  horizon clips the cosine lobe: S = (1 + cos a) / 2; light only from below gives 0;
- a square roof of half-width a at height h over a point removes its form factor: four
  corner rectangles of Hottel's parallel case, each (1/2π)·2·X/√(1+X²)·atan(X/√(1+X²)),
  X = a/h;
- a random piecewise-constant environment on a tilted normal equals its texel-by-texel
  quadrature (the MIS estimator is unbiased for what the SH projection sees);
- the sun adds E cos θ / π unless something is in the way;
- the standard errors are honest (z-scores over many points have unit spread);
- results are bit-identical for 1 and 2 threads and reruns; bad input raises ValueError."""

import math

import numpy as np
import pytest

import prt
from prt import ground_truth as gt
from render_reference import open_plane_tolerance

PLANE = (np.array([[-200, 0, -200], [200, 0, -200], [200, 0, 200], [-200, 0, 200]], np.float32),
         np.array([[0, 2, 1], [0, 3, 2]], np.uint32))
UP = np.array([0.0, 1.0, 0.0], np.float32)


def points_on_plane(count, seed=0):
    rng = np.random.default_rng(seed)
    points = np.zeros((count, 3), np.float32)
    points[:, [0, 2]] = rng.uniform(-1, 1, size=(count, 2))
    return points, np.tile(UP, (count, 1))


def within(mean, expected, error, sigmas=5.0):
    return np.all(np.abs(mean - expected) <= sigmas * error + 1e-6 * (1 + np.abs(expected)))


def test_open_plane_under_a_uniform_sky():
    points, normals = points_on_plane(8)
    mean, error = gt.shading(*PLANE, points, normals, normals, gt.Lighting(np.ones((16, 32, 3), np.float32)),
                             samples=2048)
    assert within(mean, 1.0, error) and error.max() < 0.02


@pytest.mark.parametrize("tilt_degrees", [20.0, 60.0, 85.0])
def test_tilted_shading_normal_is_clipped_by_the_horizon(tilt_degrees):
    a = math.radians(tilt_degrees)
    points, normals = points_on_plane(8, seed=1)
    shading_normals = np.tile(np.array([math.sin(a), math.cos(a), 0.0], np.float32), (8, 1))
    mean, error = gt.shading(*PLANE, points, normals, shading_normals, gt.Lighting(np.ones((16, 32, 3), np.float32)),
                             samples=2048)
    assert within(mean, (1 + math.cos(a)) / 2, error)


def test_light_from_below_the_horizon_never_arrives():
    environment = np.zeros((16, 32, 3), np.float32)
    environment[8:] = 5.0  # the lower hemisphere only
    points, normals = points_on_plane(4)
    mean, error = gt.shading(*PLANE, points, normals, normals, gt.Lighting(environment), samples=256)
    assert np.all(mean == 0) and np.all(error == 0)


@pytest.mark.parametrize("half_width, height", [(1.0, 1.0), (0.5, 2.0), (3.0, 0.5)])
def test_square_roof_removes_its_form_factor(half_width, height):
    a, h = half_width, height
    roof = np.array([[-a, h, -a], [a, h, -a], [a, h, a], [-a, h, a]], np.float32)
    positions = np.concatenate([PLANE[0], roof])
    indices = np.concatenate([PLANE[1], np.array([[4, 5, 6], [4, 6, 7]], np.uint32)])
    x = a / h
    corner = (x / math.sqrt(1 + x * x) * math.atan(x / math.sqrt(1 + x * x))) * 2 / (2 * math.pi)
    form_factor = 4 * corner  # the square seen from the point below its centre
    points = np.zeros((4, 3), np.float32)
    normals = np.tile(UP, (4, 1))
    mean, error = gt.shading(positions, indices, points, normals, normals,
                             gt.Lighting(np.ones((16, 32, 3), np.float32)), samples=4096)
    assert within(mean, 1 - form_factor, error)


def texel_quadrature(environment, normal, subdivisions=48):
    """1/π Σ over texels of L ∫ max(n·ω, 0) dω, the integral by the midpoint rule in
    (cos θ, φ) on a fine grid inside each texel (exact in solid angle)."""
    height, width = environment.shape[:2]
    total = np.zeros(3)
    for row in range(height):
        t0, t1 = math.pi * row / height, math.pi * (row + 1) / height
        c = np.cos(t0) + (np.arange(subdivisions) + 0.5) / subdivisions * (np.cos(t1) - np.cos(t0))
        for column in range(width):
            p = 2 * math.pi * (column + (np.arange(subdivisions) + 0.5) / subdivisions) / width
            cc, pp = np.meshgrid(c, p, indexing="ij")
            ss = np.sqrt(1 - cc * cc)
            d = np.stack([ss * np.cos(pp), cc, -ss * np.sin(pp)], axis=-1)  # y_up (sh_projection.cpp)
            cosine = np.clip(d @ normal, 0, None) * (d[..., 1] > 0)  # the plane's horizon
            solid_angle = (np.cos(t0) - np.cos(t1)) * 2 * math.pi / width
            total += environment[row, column] * cosine.mean() * solid_angle
    return total / math.pi


def test_random_environment_matches_texel_quadrature():
    rng = np.random.default_rng(3)
    environment = (rng.random((8, 16, 3)) ** 4 * 20).astype(np.float32)  # a few bright texels
    normal = np.array([0.5, 0.8, -0.33])
    normal /= np.linalg.norm(normal)
    points, normals = points_on_plane(16, seed=4)
    mean, error = gt.shading(*PLANE, points, normals, np.tile(normal.astype(np.float32), (16, 1)),
                             gt.Lighting(environment), samples=4096)
    expected = texel_quadrature(environment.astype(np.float64), normal)
    assert within(mean, expected, error)


def test_sun_adds_its_cosine_unless_blocked():
    zenith = math.radians(60.0)
    sun = np.array([math.sin(zenith), math.cos(zenith), 0.0])
    irradiance = np.array([3.0, 2.0, 1.0])
    points, normals = points_on_plane(4)
    lighting = gt.Lighting(np.zeros((8, 16, 3), np.float32), sun, irradiance)
    mean, _ = gt.shading(*PLANE, points, normals, normals, lighting, samples=16)
    np.testing.assert_allclose(mean, np.tile(irradiance * math.cos(zenith) / math.pi, (4, 1)), rtol=1e-6)
    # between the points and the sun
    wall = np.array([[1.5, -1, -5], [1.5, 5, -5], [1.5, 5, 5], [1.5, -1, 5]], np.float32)
    positions = np.concatenate([PLANE[0], wall])
    indices = np.concatenate([PLANE[1], np.array([[4, 5, 6], [4, 6, 7]], np.uint32)])
    shadowed, _ = gt.shading(positions, indices, points, normals, normals, lighting, samples=16)
    assert np.all(shadowed == 0)


def test_standard_errors_are_honest():
    """z = (mean - truth) / standard error over 400 independent points: unit spread."""
    points, normals = points_on_plane(400, seed=5)
    a = math.radians(40.0)
    shading_normals = np.tile(np.array([0.0, math.cos(a), math.sin(a)], np.float32), (400, 1))
    mean, error = gt.shading(*PLANE, points, normals, shading_normals, gt.Lighting(np.ones((8, 16, 3), np.float32)),
                             samples=256)
    z = (mean[:, 0] - (1 + math.cos(a)) / 2) / error[:, 0]
    # the spread of 400 unit normals is 1 within about ±0.035 (1 sigma); allow 5 of those
    assert abs(np.std(z) - 1.0) < 0.18 and abs(np.mean(z)) < 0.25


def test_deterministic_across_threads_and_runs():
    rng = np.random.default_rng(6)
    environment = rng.random((8, 16, 3)).astype(np.float32)
    points, normals = points_on_plane(300, seed=7)
    lighting = gt.Lighting(environment)
    one = gt.shading(*PLANE, points, normals, normals, lighting, samples=64, threads=1)
    two = gt.shading(*PLANE, points, normals, normals, lighting, samples=64, threads=2)
    again = gt.shading(*PLANE, points, normals, normals, lighting, samples=64, threads=2)
    for a, b in ((one, two), (two, again)):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    other_seed = gt.shading(*PLANE, points, normals, normals, lighting, samples=64, seed=1)
    assert not np.array_equal(one[0], other_seed[0])


def test_bad_input():
    points, normals = points_on_plane(2)
    with pytest.raises(ValueError, match="environment"):
        gt.shading(*PLANE, points, normals, normals, gt.Lighting(np.ones((8, 8, 3), np.float32)))
    with pytest.raises(ValueError, match="non-negative"):
        gt.shading(*PLANE, points, normals, normals, gt.Lighting(-np.ones((8, 16, 3), np.float32)))
    with pytest.raises(ValueError, match="one row per point"):
        gt.shading(*PLANE, points, normals[:1], normals, gt.Lighting(np.ones((8, 16, 3), np.float32)))
    with pytest.raises(ValueError, match="out of range"):
        gt.shading(PLANE[0], PLANE[1] + 10, points, normals, normals, gt.Lighting(np.ones((8, 16, 3), np.float32)))
    with pytest.raises(ValueError, match="samples"):
        gt.shading(*PLANE, points, normals, normals, gt.Lighting(np.ones((8, 16, 3), np.float32)), samples=0)


def test_sky_lighting_matches_the_runtime_sky():
    lighting = gt.sky(hour=9.0, height=32)
    directions = prt.latlong_directions(32, 64, frame="y_up").reshape(-1, 3)
    np.testing.assert_allclose(lighting.environment.reshape(-1, 3), prt.sky_radiance(directions, hour=9.0), rtol=1e-6)
    np.testing.assert_allclose(lighting.sun_irradiance, prt.SUN_SOLID_ANGLE * prt.sun_radiance(hour=9.0))


def test_reference_image_of_an_open_plane_is_its_albedo(open_plane, make_renderer):
    """Pixel for pixel through the renderer's debug passes: under L = 1 an unoccluded flat
    plane gives I = albedo exactly, so the reference image equals the albedo within its
    own noise, and the runtime (which is exact here up to float16 storage and the bake's
    noise, tests/test_render.py) agrees with it."""
    rho = 0.6
    bundle = open_plane(rho, order=3, pca_components=0)
    renderer = make_renderer(96, 64)
    renderer.load_bundle(str(bundle))
    renderer.set_camera(eye=(0.0, 3.0, 4.0), target=(0.0, 0.0, 0.0))
    lighting = np.zeros((25, 3), np.float32)
    lighting[0] = np.sqrt(4 * np.pi)
    renderer.set_lighting(lighting)
    reference = gt.render(renderer, bundle, gt.Lighting(np.ones((16, 32, 3), np.float32)), samples=512)
    drawn = reference["drawn"]
    assert drawn.sum() > 2000
    assert np.abs(renderer.render_image("position", alpha=True)[..., 1][drawn]).max() < 1e-4  # the plane is y = 0
    np.testing.assert_allclose(renderer.render_image("face_normal")[drawn], np.tile([0.0, 1.0, 0.0], (drawn.sum(), 1)),
                               atol=1e-3)  # from screen-space derivatives of the position
    image, error = reference["image"][drawn], reference["standard_error"][drawn]
    assert within(image, rho, error)
    runtime = renderer.render_image("raw")[drawn]
    tolerance = open_plane_tolerance(rho)
    assert np.all(np.abs(runtime - image) <= 5 * error + tolerance)


@pytest.mark.slow
def test_accuracy_benchmark_ranks_ours_above_unshadowed(tmp_path):
    """prt-bench accuracy end to end on a small image: every variant is compared with the
    reference, and precomputed visibility beats the unshadowed baseline by far more than
    the reference's noise (the technique's reason to exist)."""
    import json

    from prt.bench.accuracy import main

    assert main(["--size", "64x36", "--time-size", "64x36", "--hours", "17", "--samples", "32", "--frames", "1",
                 "--json", str(tmp_path / "accuracy.json"), "--chart", str(tmp_path / "accuracy.png")]) == 0
    result = json.loads((tmp_path / "accuracy.json").read_text())
    errors = {row["label"]: row["mean_relative_rmse"] for row in result["rows"]}
    assert len(errors) == 11 and (tmp_path / "accuracy.png").stat().st_size > 10_000
    noise = result["reference_relative_noise_max"]
    assert errors["raw order 6"] + 5 * noise < errors["unshadowed"]
    assert errors["PCA 24"] + 5 * noise < errors["unshadowed"]


@pytest.mark.slow
def test_accuracy_sweep_shows_where_pca_fails(tmp_path):
    """--sweep pca: one or two components cannot hold a low sun's shadows (the
    'tiny PCA M' failure, docs/accuracy.md), sixteen (= N² at order 4) reproduce raw; the error stays finite."""
    import json

    from prt.bench.accuracy import main

    assert main(["--sweep", "pca", "--size", "64x36", "--time-size", "32x18", "--hours", "7", "--samples", "32",
                 "--frames", "1", "--json", str(tmp_path / "pca.json")]) == 0
    result = json.loads((tmp_path / "pca.json").read_text())
    errors = {row["pca_components"]: row["lightings"]["7h"]["relative_rmse"] for row in result["rows"]}
    assert sorted(errors) == [1, 2, 4, 8, 12, 16] and all(np.isfinite(list(errors.values())))
    assert errors[1] > errors[16] + 5 * result["reference_relative_noise_max"]


@pytest.mark.slow
def test_accuracy_sweep_of_normal_strength_stays_bounded(tmp_path):
    """--sweep normals: normal maps at 0..4 times their strength push shading normals past
    the geometric horizon; the error against the reference stays finite and grows by less
    than half (measured on the full-size figures: +17% at most, docs/accuracy.md)."""
    import json

    from prt.bench.accuracy import main

    assert main(["--sweep", "normals", "--size", "64x36", "--time-size", "32x18", "--hours", "7", "--samples", "64",
                 "--frames", "1", "--json", str(tmp_path / "normals.json")]) == 0
    result = json.loads((tmp_path / "normals.json").read_text())
    errors = {row["normal_strength"]: row["lightings"]["7h"]["relative_rmse"] for row in result["rows"]}
    assert sorted(errors) == [0.0, 1.0, 2.0, 4.0] and all(np.isfinite(list(errors.values())))
    assert errors[4.0] < 1.5 * errors[0.0] + 5 * result["reference_relative_noise_max"]


@pytest.mark.slow
def test_baked_bounces_bring_the_methods_closer_to_the_reference_with_bounces(tmp_path):
    """--indirect 2 with --bounces 4: every variant drawn with its baked bounced light is
    closer to the reference with bounces than without it. Both are compared with the same
    reference, so its noise adds nearly the same to both errors (it enters their difference
    only through the cross term with the change, far below the noise itself): each pair must
    improve, and the improvement averaged over the pairs must exceed the reference's noise."""
    import json

    from prt.bench.accuracy import main

    assert main(["--sweep", "lh", "--size", "64x36", "--time-size", "32x18", "--hours", "12", "--samples", "256",
                 "--frames", "1", "--bounces", "4", "--indirect", "2", "--json", str(tmp_path / "indirect.json")]) == 0
    result = json.loads((tmp_path / "indirect.json").read_text())
    assert result["bounces"] == 4
    errors = {row["label"]: row["lightings"]["12h"]["relative_rmse"] for row in result["rows"]}
    noise = result["reference_relative_noise_max"]
    pairs = [(label, label + ", + indirect") for label in errors if not label.endswith(", + indirect")]
    # raw orders 4 and 6, four layouts at R = 32 and two at equal texels (octahedral 45, cube map 18)
    assert len(pairs) == 12 and all(second in errors for _, second in pairs)
    assert all(errors[second] < errors[first] for first, second in pairs), errors
    assert np.mean([errors[first] - errors[second] for first, second in pairs]) > noise, (errors, noise)
    assert all(row["indirect_bytes_per_texel"] == 56 for row in result["rows"] if row["indirect"])
