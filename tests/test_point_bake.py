"""The baker's visibility at points (prt.baker.bake_point_visibility, for vertex sets of
format 1.5) against the same analytic scenes as the lightmap bake (tests/test_baker.py):

- points on an open plane see their upper hemisphere: coefficients within 5 standard errors
  of the scrambled-Sobol sampling bound of its closed-form projection, orders 2..8, also for
  a normal that is not the plane's (the hemisphere turns with it, the plane below cuts it);
- points at the foot of a tall wall see the open quarter-sphere, within the sampling bound
  plus the solid angle the finite wall leaves open;
- the same points give the same bits for 1 and 2 threads; a zero noise tolerance is the
  fixed count, a tolerance traces fewer rays and stays within it; bad points are refused by
  number."""

import numpy as np
import pytest

from prt.baker import bake_point_visibility
from prt.bench.analytic_scenes import MeshBuilder
from reference import real_sh_reference
from test_baker import RAYS, ROUNDING, hemisphere_coefficients, region_rule, sampling_bound


def scene(builder):
    positions, normals, _, indices = builder.mesh((8, 8))
    return positions, normals, indices


def points_on_plane(count, height=0.0, seed=0):
    rng = np.random.default_rng(seed)
    xz = rng.uniform(-3.0, 3.0, (count, 2))
    return np.stack([xz[:, 0], np.full(count, height), xz[:, 1]], axis=1).astype(np.float32)


@pytest.mark.parametrize("order", [2, 4, 6, 8])
def test_points_on_a_plane_see_the_hemisphere(order):
    positions, normals, indices = scene(MeshBuilder().quad((-40, 0, -40), (0, 0, 80), (80, 0, 0)))
    points = points_on_plane(200)
    up = np.tile(np.float32([0, 1, 0]), (len(points), 1))
    result = bake_point_visibility(positions, normals, indices, sample_positions=points, sample_normals=up,
                                   order=order, rays_per_point=RAYS, seed=2)
    assert result["coefficients"].shape == (200, order * order) and result["occlusion_rays"] == 200 * RAYS
    directions, weights = region_rule(order, lambda d: np.ones(len(d), bool))
    bound = sampling_bound(order, directions, weights)
    # nothing above the plane: every ray of the +Y hemisphere is open
    error = np.abs(result["coefficients"] - hemisphere_coefficients(order, [0, 1, 0]))
    assert np.all(error <= bound + ROUNDING), float((error - bound).max())


def test_a_tilted_normal_turns_the_hemisphere_and_the_plane_cuts_it():
    """Points just above a plane with a normal 60° from vertical: rays go over the tilted
    hemisphere, and those below the plane are blocked, so the projection is the hemisphere
    about n restricted to y > 0."""
    order = 4
    positions, normals, indices = scene(MeshBuilder().quad((-400, 0, -400), (0, 0, 800), (800, 0, 0)))
    points = points_on_plane(100, height=0.01, seed=1)
    tilt = np.radians(60.0)
    normal = np.array([np.sin(tilt), np.cos(tilt), 0.0])
    result = bake_point_visibility(positions, normals, indices, sample_positions=points,
                                   sample_normals=np.tile(normal.astype(np.float32), (len(points), 1)), order=order,
                                   rays_per_point=RAYS, seed=4)
    # a product rule over the +Y hemisphere, rotated so that its pole is n: directions about n
    directions, weights = region_rule(order, lambda d: np.ones(len(d), bool))
    c, s = np.cos(tilt), np.sin(tilt)
    rotated = directions @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert np.allclose(rotated @ normal, directions[:, 1])
    visible = rotated[:, 1] > 0
    reference = (real_sh_reference(order, rotated) * (weights * visible)[:, None]).sum(axis=0)
    y = real_sh_reference(order, rotated)
    second = 2 * np.pi * (weights[:, None] * visible[:, None] * y ** 2).sum(axis=0)
    bound = 5 * np.sqrt(3 * np.maximum(second - reference ** 2, 0.0) / RAYS)
    # the plane's edge 400 m away from points 0.01 m above it: below 1e-4 sr, |y_i| <= 0.75
    error = np.abs(result["coefficients"] - reference)
    assert np.all(error <= bound + 2 * np.pi * 1e-4 * 0.75 + ROUNDING), float((error - bound).max())


def test_points_at_the_foot_of_a_wall_see_a_quarter_sphere():
    order, wall = 4, 200.0
    builder = MeshBuilder()
    builder.quad((0, 0, -0.5), (0, 0, 1.0), (0.5, 0, 0))                 # floor strip, +Y
    builder.quad((0, -1, -wall), (0, wall + 1, 0), (0, 0, 2 * wall))     # wall in the x = 0 plane, facing +X
    positions, normals, indices = scene(builder)
    rng = np.random.default_rng(3)
    points = np.stack([rng.uniform(0.01, 0.5, 60), np.zeros(60), rng.uniform(-0.5, 0.5, 60)], 1).astype(np.float32)
    result = bake_point_visibility(positions, normals, indices, sample_positions=points,
                                   sample_normals=np.tile(np.float32([0, 1, 0]), (60, 1)), order=order,
                                   rays_per_point=RAYS, seed=5)
    directions, weights = region_rule(order, lambda d: d[:, 0] > 0)
    open_quarter = (real_sh_reference(order, directions) * weights[:, None]).sum(axis=0)
    bound = sampling_bound(order, directions, weights)
    geometric = 2 * np.pi * points[:, 0].max() / wall * 0.75  # past the wall's side edges (test_baker.py)
    error = np.abs(result["coefficients"] - open_quarter)
    assert np.all(error <= bound + geometric + ROUNDING), float(error.max())


def test_same_bits_for_any_thread_count_and_adaptive_rays():
    builder = MeshBuilder()
    builder.quad((0, 0, -0.5), (0, 0, 1.0), (0.5, 0, 0))
    builder.quad((0, -1, -2), (0, 3, 0), (0, 0, 4))
    positions, normals, indices = scene(builder)
    rng = np.random.default_rng(6)
    points = np.stack([rng.uniform(0.01, 0.5, 300), np.zeros(300), rng.uniform(-0.5, 0.5, 300)], 1).astype(np.float32)
    up = np.tile(np.float32([0, 1, 0]), (300, 1))

    def run(**settings):
        return bake_point_visibility(positions, normals, indices, sample_positions=points, sample_normals=up,
                                     order=4, rays_per_point=1024, seed=7, **settings)

    one, two = run(threads=1), run(threads=2)
    np.testing.assert_array_equal(one["coefficients"], two["coefficients"])
    np.testing.assert_array_equal(run(noise_tolerance=0.0)["coefficients"], one["coefficients"])
    adaptive = run(noise_tolerance=0.02)
    assert adaptive["occlusion_rays"] < one["occlusion_rays"]
    # the cosine-weighted visibility E = Σ_i v_i h_i(up) moves by little (RMS within the tolerance)
    h = np.array([np.pi * 0.282094791773878, 0, 2.09439510239320 * 0.488602511902920, 0] + [0] * 12)
    fixed, settled = one["coefficients"] @ h, adaptive["coefficients"] @ h
    assert np.sqrt(np.mean((settled - fixed) ** 2)) <= 0.02 * max(np.sqrt(np.mean(fixed ** 2)), 0.1 * np.pi)


def test_bad_points_are_refused():
    positions, normals, indices = scene(MeshBuilder().quad((-4, 0, -4), (0, 0, 8), (8, 0, 0)))
    points, up = points_on_plane(4), np.tile(np.float32([0, 1, 0]), (4, 1))
    zero = up.copy()
    zero[3] = 0
    with pytest.raises(ValueError, match="point 3 has a non-finite position or a zero normal"):
        bake_point_visibility(positions, normals, indices, sample_positions=points, sample_normals=zero)
    with pytest.raises(ValueError, match=r"sample_normals must have shape \(S, 3\)"):
        bake_point_visibility(positions, normals, indices, sample_positions=points, sample_normals=up[:3])
    with pytest.raises(ValueError, match="visibility order"):
        bake_point_visibility(positions, normals, indices, sample_positions=points, sample_normals=up, order=9)
