"""The indirect-light bake (prt.baker.bake_indirect, pipeline/baker/src/indirect_bake.cpp) on an
open box of five inward-facing unit squares, each its own lightmap chart:
- white furnace: with albedo 1 and a uniform environment, whatever a texel sees is at the
  environment's radiance, so the direct and bounced transfer add up to it: with Y_0 = 1/√(4π),
  √(4π) (D_0 + T_c0) ≤ 1 (float rounding aside), and since each bounce pass multiplies the
  remaining gap by a blocked fraction f_b(x) ≤ max f_b = 1 − min √(4π) D_0 (all from the bake
  itself), the gap after B bounces is at most (max f_b)^B; bounced light grows with B at every
  texel (the operator is non-negative);
- albedo 0 bounces nothing: the transfer is exactly zero, and the direct part does not depend
  on the albedo;
- each colour bounces with its own albedo: transfer[c] scales with a_c at one bounce;
- against the Monte Carlo reference with the same bounces under a uniform sky (its bounced
  part: the reference with bounces less the one without, which share their first rays), the
  mean over the texels agrees within 5 standard errors of the reference's mean plus the bake's
  own noise (Owen-scrambled Sobol: variance ≤ 3σ²/K per texel, σ ≤ a since every ray's term
  is at most a·Y_0); the lightmap lookups' interpolation is not in that bound, so the test
  also says it is below the noise here;
- results are bit-identical for 1 and 2 threads; bad input raises ValueError."""

import numpy as np
import pytest

from prt import baker
from prt import ground_truth as gt
from prt.albedo import SceneAlbedo

Y0 = 1.0 / np.sqrt(4 * np.pi)


def open_box_charted():
    """Floor y = 0 and walls of the unit cube, front faces inward, each square in its own cell
    of a 3 x 2 lightmap atlas with an 8% margin."""
    quads = [((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)), ((0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)),
             ((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)), ((1, 0, 1), (1, 1, 1), (0, 1, 1), (0, 0, 1)),
             ((0, 0, 1), (0, 1, 1), (0, 1, 0), (0, 0, 0))]
    positions, uvs, normals, indices = [], [], [], []
    for face, quad in enumerate(quads):
        quad = np.array(quad, np.float64)
        normal = np.cross(quad[1] - quad[0], quad[2] - quad[0])
        if np.dot(normal, 0.5 - quad.mean(axis=0)) < 0:  # turn the front face inward
            quad, normal = quad[::-1], -normal
        cell = np.array([face % 3, face // 3])
        corner_uvs = (np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) * 0.84 + 0.08 + cell) / [3, 2]
        base = len(positions)
        positions += list(quad)
        uvs += list(corner_uvs)
        normals += [normal / np.linalg.norm(normal)] * 4
        indices += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return (np.array(positions, np.float32), np.array(normals, np.float32), np.array(uvs, np.float32),
            np.array(indices, np.uint32))


@pytest.fixture(scope="module")
def box():
    mesh = open_box_charted()
    return mesh, baker.bake_visibility(*mesh, lightmap_size=(96, 64), order=3, rays_per_texel=64)


def test_white_furnace(box):
    mesh, bake = box
    valid = bake["validity"]
    assert valid.sum() > 3000
    white = SceneAlbedo.uniform(len(mesh[3]), (1, 1, 1))
    result = baker.bake_indirect(*mesh, bake, white, bounces=64)
    assert result["unlit_hits"] == 0 and result["hits"] > 0
    direct = result["direct"][..., 0][valid]
    blocked = 1 - direct / Y0
    total = (direct[:, None] + result["transfer"][..., 0][valid]) / Y0  # (texels, colour)
    assert np.all(total <= 1 + 1e-5)
    assert np.all(total >= 1 - blocked.max() ** 64 - 1e-5)
    fewer = baker.bake_indirect(*mesh, bake, white, bounces=4)["transfer"][..., 0][valid]
    assert np.all(fewer <= result["transfer"][..., 0][valid] + 1e-6)
    assert np.all(fewer > 0)


def test_no_albedo_no_bounce_and_colours_apart(box):
    mesh, bake = box
    triangles = len(mesh[3])
    black = baker.bake_indirect(*mesh, bake, SceneAlbedo.uniform(triangles, (0, 0, 0)))
    assert not black["transfer"].any()
    coloured = baker.bake_indirect(*mesh, bake, SceneAlbedo.uniform(triangles, (1.0, 0.5, 0.25)))
    np.testing.assert_array_equal(coloured["direct"], black["direct"])
    red, green, blue = (coloured["transfer"][:, :, c] for c in range(3))
    np.testing.assert_allclose(green, 0.5 * red, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(blue, 0.25 * red, rtol=1e-5, atol=1e-9)
    assert red[bake["validity"]][:, 0].min() > 0


def test_agrees_with_the_reference_with_bounces(box):
    mesh, bake = box
    valid = bake["validity"]
    albedo = SceneAlbedo.uniform(len(mesh[3]), (0.6, 0.6, 0.6))
    rays = 128
    transfer = baker.bake_indirect(*mesh, bake, albedo, bounces=8, rays_per_texel=rays)["transfer"]
    bounced = transfer[..., 0, 0][valid] / Y0  # S under L = 1: L_0 = √(4π)
    chosen = np.arange(0, valid.sum(), 7)
    points = bake["sample_positions"][valid][chosen].astype(np.float32)
    normals = bake["sample_normals"][valid][chosen].astype(np.float32)
    uniform = gt.Lighting(np.ones((16, 32, 3), np.float32))
    with_bounces, error = gt.shading(mesh[0], mesh[3], points, normals, normals, uniform, samples=1024, bounces=8,
                                     albedo=albedo)
    direct, direct_error = gt.shading(mesh[0], mesh[3], points, normals, normals, uniform, samples=1024)
    reference = (with_bounces - direct)[:, 0]
    reference_error = np.sqrt(np.sum(error[:, 0] ** 2 + direct_error[:, 0] ** 2)) / len(chosen)
    bake_error = np.sqrt(3 / rays) * 0.6 / np.sqrt(len(chosen))
    assert abs(bounced[chosen].mean() - reference.mean()) <= 5 * (reference_error + bake_error)
    assert reference.mean() > 20 * (reference_error + bake_error)  # room to fail


def test_deterministic_across_threads(box):
    mesh, bake = box
    albedo = SceneAlbedo.uniform(len(mesh[3]), (0.8, 0.6, 0.4))
    one = baker.bake_indirect(*mesh, bake, albedo, bounces=3, rays_per_texel=32, threads=1)
    two = baker.bake_indirect(*mesh, bake, albedo, bounces=3, rays_per_texel=32, threads=2)
    for key in ("direct", "transfer"):
        np.testing.assert_array_equal(one[key], two[key])


def test_bad_input(box):
    mesh, bake = box
    albedo = SceneAlbedo.uniform(len(mesh[3]), (1, 1, 1))
    with pytest.raises(ValueError, match="bounces must be"):
        baker.bake_indirect(*mesh, bake, albedo, bounces=0)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        baker.bake_indirect(*mesh, bake, SceneAlbedo.uniform(len(mesh[3]), (2, 1, 1)))
    with pytest.raises(ValueError, match="shape"):
        baker.bake_indirect(*mesh, {**bake, "sample_positions": bake["sample_positions"][:-1]}, albedo)
