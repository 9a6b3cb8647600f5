"""The Embree visibility baker against analytic scenes and independent references.

- Plane: every texel sees its upper hemisphere; coefficients equal its closed-form
  projection within 5 standard errors of the sampling bound (scrambled Sobol: variance
  <= 3 σ²/K, Owen 1997).
- Foot of a tall wall: half of the hemisphere is open; a quadrature over the open
  quarter-sphere, plus the solid angle the finite wall leaves open, bounds the error.
- Closed box through a floor: floor texels inside the solid are classified invalid (and
  dilated from valid neighbours), those outside are valid; a room's inner walls are valid.
- A sealed room of thin slabs on a floor: no light leaks in (exact zeros inside).
- Split charts: bilinear lookups on both sides of every UV seam agree after stitching.
- trimesh's ray queries (embreex) give an independent estimate that agrees within the
  combined sampling error.
- Bit-identical results for 1 and 2 threads and across runs; progress, errors, bad input."""

import numpy as np
import pytest
import trimesh
from numpy.polynomial import Legendre

import prt
from prt.baker import bake_visibility
from prt.bench.analytic_scenes import MeshBuilder, floor
from reference import real_sh_reference

RAYS = 256
# float32 accumulation of K terms 2π y_i / K, |y_i| <= 1.1 up to order 8: at most K u 2π 1.1
ROUNDING = RAYS * 2.0 ** -24 * 2 * np.pi * 1.1


def hemisphere_coefficients(order, normal):
    """∫_{n·ω > 0} y(ω) dω: zonal a_l = 2π sqrt((2l+1)/4π) ∫_0^1 P_l, rotated to n."""
    zonal = np.array([2 * np.pi * np.sqrt((2 * band + 1) / (4 * np.pi)) * Legendre.basis(band).integ(lbnd=0.0)(1.0)
                      for band in range(order)])
    return prt.zonal_rotate(zonal, np.asarray(normal, float))


def region_rule(order, inside, nodes=96):
    """Directions and weights of a Gauss-Legendre product rule on the upper (+Y) hemisphere
    restricted to inside(directions); used for references with a straight boundary."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    t = (x + 1) / 2  # cos of the angle from +Y, in (0, 1)
    phi = np.pi * (x + 1)
    tt, pp = np.meshgrid(t, phi, indexing="ij")
    s = np.sqrt(1 - tt ** 2)
    directions = np.stack([s * np.cos(pp), tt, s * np.sin(pp)], axis=-1).reshape(-1, 3)
    weights = np.outer(w / 2, w * np.pi).reshape(-1)
    keep = inside(directions)
    return directions[keep], weights[keep]


def sampling_bound(order, directions, weights, rays=RAYS, sigmas=5.0):
    """Per-coefficient bound sigmas * sqrt(3 σ²/K) with σ² the variance of 2π V y_i under
    uniform hemisphere sampling (V = 1 on the given directions)."""
    y = real_sh_reference(order, directions)
    second_moment = 2 * np.pi * (weights[:, None] * y ** 2).sum(axis=0)
    mean = (weights[:, None] * y).sum(axis=0)
    variance = np.maximum(second_moment - mean ** 2, 0.0)
    return sigmas * np.sqrt(3 * variance / rays)


def bake(builder, lightmap=(32, 32), **settings):
    positions, normals, uvs, indices = builder.mesh(lightmap)
    settings.setdefault("rays_per_texel", RAYS)
    return bake_visibility(positions, normals, uvs, indices, lightmap_size=lightmap, **settings), (positions, indices)


@pytest.mark.parametrize("order", [2, 4, 6, 8])
def test_plane_matches_the_hemisphere(order):
    result, _ = bake(MeshBuilder().quad((-4, 0, -4), (0, 0, 8), (8, 0, 0)), lightmap=(16, 16), order=order, seed=3)
    coefficients = result["coefficients"][result["coverage"]]
    reference = hemisphere_coefficients(order, [0, 1, 0])
    directions, weights = region_rule(order, lambda d: np.ones(len(d), bool))
    bound = sampling_bound(order, directions, weights)
    assert result["stats"]["invalid_texels"] == 0
    assert np.all(np.abs(coefficients - reference) <= bound + ROUNDING)


def test_foot_of_a_tall_wall_sees_half_the_hemisphere():
    order = 4
    size, wall = 0.5, 200.0
    builder = MeshBuilder()
    builder.quad((0, 0, -size), (0, 0, 2 * size), (size, 0, 0))           # floor strip x in [0, 0.5], +Y
    builder.quad((0, -1, -wall), (0, wall + 1, 0), (0, 0, 2 * wall))      # wall in the x = 0 plane, facing +X
    result, _ = bake(builder, lightmap=(16, 16), order=order, seed=5)
    samples = result["sample_positions"]
    on_floor = result["coverage"] & (np.abs(result["sample_normals"][..., 1] - 1) < 1e-6)
    assert on_floor.sum() > 20
    directions, weights = region_rule(order, lambda d: d[:, 0] > 0)
    open_quarter = (real_sh_reference(order, directions) * weights[:, None]).sum(axis=0)
    bound = sampling_bound(order, directions, weights)
    # The finite wall leaves directions past its side edges open: at distance d <= 0.5 from a
    # wall of half-width 200 that solid angle is below 2π d / 200, and |y_i| <= 0.75 (l <= 3).
    geometric = 2 * np.pi * samples[on_floor][:, 0].max() / wall * 0.75
    error = np.abs(result["coefficients"][on_floor] - open_quarter)
    assert np.all(error <= bound + geometric + ROUNDING), (error.max(), bound.min(), geometric)


def test_box_through_a_floor_makes_texels_inside_invalid():
    builder = floor(MeshBuilder(), 2.0).box((-1, -0.5, -1), (1, 0.5, 1))
    lightmap = (96, 96)
    result, (positions, indices) = bake(builder, lightmap=lightmap, order=3, rays_per_texel=64, seed=1)
    # The floor is the first quad: its chart fills the first cell of a 3x3 grid of cells.
    floor_texels = result["coverage"] & (np.abs(result["sample_normals"][..., 1] - 1) < 1e-6) \
        & (np.abs(result["sample_positions"][..., 1]) < 1e-3)
    x, z = result["sample_positions"][..., 0], result["sample_positions"][..., 2]
    texel = 4.0 / (96 // 3 - 2)  # metres per texel on the floor chart
    inside = floor_texels & (np.abs(x) < 1 - texel) & (np.abs(z) < 1 - texel)
    outside = floor_texels & ((np.abs(x) > 1 + texel) | (np.abs(z) > 1 + texel))
    assert inside.sum() > 50 and outside.sum() > 50
    assert not result["validity"][inside].any()
    assert result["validity"][outside].all()
    # invalid texels are filled from valid neighbours of the same chart, not left at zero
    assert result["stats"]["unfilled_texels"] == 0
    assert result["stats"]["invalid_texels"] >= inside.sum()


def test_room_inner_walls_are_valid():
    builder = MeshBuilder().box((-2, 0, -2), (2, 2.5, 2), inward=True)
    result, _ = bake(builder, lightmap=(48, 48), order=3, rays_per_texel=64)
    assert result["stats"]["covered_texels"] > 500
    assert result["stats"]["invalid_texels"] == 0
    # closed room: nothing escapes
    assert np.abs(result["coefficients"][result["coverage"]]).max() == 0.0


def test_sealed_room_of_thin_slabs_does_not_leak():
    thickness, half, height = 0.01, 1.5, 2.0
    builder = floor(MeshBuilder(), 4.0)
    for low, high in [((-half, -0.05, -half - thickness), (half, height, -half)),
                      ((-half, -0.05, half), (half, height, half + thickness)),
                      ((-half - thickness, -0.05, -half), (-half, height, half)),
                      ((half, -0.05, -half), (half + thickness, height, half)),
                      ((-half - thickness, height, -half - thickness), (half + thickness, height + thickness,
                                                                         half + thickness))]:
        builder.box(low, high)
    result, _ = bake(builder, lightmap=(96, 96), order=4, rays_per_texel=128, seed=2)
    samples = result["sample_positions"]
    on_floor = result["coverage"] & result["validity"] & (np.abs(samples[..., 1]) < 1e-3)
    inside = on_floor & (np.abs(samples[..., 0]) < half) & (np.abs(samples[..., 2]) < half)
    outside = on_floor & ((np.abs(samples[..., 0]) > half + thickness) | (np.abs(samples[..., 2]) > half + thickness))
    assert inside.sum() > 30 and outside.sum() > 100
    assert np.abs(result["coefficients"][inside]).max() == 0.0  # not a single ray leaked in
    assert result["coefficients"][outside][:, 0].min() > 0.1


def bilinear(image, u, v):
    height, width = image.shape[:2]
    px, py = u * width - 0.5, v * height - 0.5
    x0, y0 = np.floor(px).astype(int), np.floor(py).astype(int)
    fx, fy = (px - x0)[..., None], (py - y0)[..., None]

    def cx(x):
        return np.clip(x, 0, width - 1)

    def cy(y):
        return np.clip(y, 0, height - 1)

    return ((1 - fx) * (1 - fy) * image[cy(y0), cx(x0)] + fx * (1 - fy) * image[cy(y0), cx(x0 + 1)]
            + (1 - fx) * fy * image[cy(y0 + 1), cx(x0)] + fx * fy * image[cy(y0 + 1), cx(x0 + 1)])


def seam_lookups(result, uvs, indices):
    """Bilinear lookups at matching points on both sides of every split diagonal."""
    pairs = []
    for first in range(0, len(indices), 2):
        a, b = indices[first], indices[first + 1]  # (p0, p1, p2) and (p0, p2, p3): diagonal p0-p2
        t = np.linspace(0.05, 0.95, 19)[:, None]
        ua = uvs[a[0]] + t * (uvs[a[2]] - uvs[a[0]])
        ub = uvs[b[0]] + t * (uvs[b[1]] - uvs[b[0]])
        pairs.append((bilinear(result["coefficients"], ua[:, 0], ua[:, 1]),
                      bilinear(result["coefficients"], ub[:, 0], ub[:, 1])))
    return np.concatenate([p[0] for p in pairs]), np.concatenate([p[1] for p in pairs])


def test_split_charts_are_stitched():
    builder = MeshBuilder()
    builder.quad((-3, 0, -3), (0, 0, 6), (6, 0, 0), split_diagonal=True)          # ground
    builder.quad((-0.5, 0, -0.5), (0, 1.5, 0), (1, 0, 0), split_diagonal=True)    # walls of a block
    builder.quad((-0.5, 0, -0.5), (0, 0, 1), (0, 1.5, 0), split_diagonal=True)
    builder.quad((0.5, 0, -0.5), (0, 1.5, 0), (0, 0, 1), split_diagonal=True)
    builder.quad((-0.5, 1.5, -0.5), (0, 0, 1), (1, 0, 0), split_diagonal=True)
    lightmap = (96, 96)
    positions, normals, uvs, indices = builder.mesh(lightmap)
    settings = dict(lightmap_size=lightmap, order=3, rays_per_texel=64, seed=4)
    raw = bake_visibility(positions, normals, uvs, indices, stitch_seams=False, **settings)
    stitched = bake_visibility(positions, normals, uvs, indices, **settings)
    assert stitched["stats"]["seam_edges"] == 5
    side_a, side_b = seam_lookups(raw, uvs, indices)
    before = np.sqrt(np.mean((side_a - side_b) ** 2))
    side_a, side_b = seam_lookups(stitched, uvs, indices)
    after = np.sqrt(np.mean((side_a - side_b) ** 2))
    assert before > 0.02  # sampling noise and visibility gradients differ across the seam
    # λ = 1e-3 trades agreement against fidelity; the remaining mismatch is a few ‰ of it
    assert after < 0.02 * before, (before, after)


def test_trimesh_estimate_agrees():
    """Independent estimate at sampled texels: uniform random hemisphere rays through
    trimesh's ray queries (embreex backend), same origins, projected in NumPy."""
    order, reference_rays = 4, 4096
    builder = floor(MeshBuilder(), 3.0).box((-0.6, 0, -0.6), (0.6, 1.2, 0.6)).box((1.0, 0, -2), (1.4, 2.5, 2))
    result, (positions, indices) = bake(builder, lightmap=(48, 48), order=order, seed=8)
    mesh = trimesh.Trimesh(positions, indices, process=False)
    intersector = trimesh.ray.ray_pyembree.RayMeshIntersector(mesh)
    rng = np.random.default_rng(0)
    candidates = np.argwhere(result["coverage"] & result["validity"])
    chosen = candidates[rng.choice(len(candidates), size=24, replace=False)]
    worst = 0.0
    for y, x in chosen:
        origin = result["sample_positions"][y, x].astype(float)
        normal = result["sample_normals"][y, x].astype(float)
        u = rng.random((reference_rays, 2))
        z, phi = u[:, 0], 2 * np.pi * u[:, 1]
        tangent = np.cross(normal, [1.0, 0, 0] if abs(normal[0]) < 0.9 else [0, 1.0, 0])
        tangent /= np.linalg.norm(tangent)
        bitangent = np.cross(normal, tangent)
        r = np.sqrt(1 - z ** 2)
        directions = (r * np.cos(phi))[:, None] * tangent + (r * np.sin(phi))[:, None] * bitangent \
            + z[:, None] * normal
        starts = np.tile(origin + 1e-4 * normal, (reference_rays, 1))
        visible = ~intersector.intersects_any(starts, directions)
        samples = 2 * np.pi * real_sh_reference(order, directions) * visible[:, None]
        estimate = samples.mean(axis=0)
        variance = samples.var(axis=0)
        # baked: <= 3σ²/K (scrambled Sobol); reference: σ²/K_ref (Monte Carlo)
        bound = 5 * np.sqrt(3 * variance / RAYS + variance / reference_rays) + ROUNDING
        error = np.abs(result["coefficients"][y, x] - estimate)
        assert np.all(error <= bound), (y, x, error, bound)
        worst = max(worst, float((error / bound).max()))
    assert worst > 0.0


def test_bit_identical_across_threads_and_runs():
    builder = floor(MeshBuilder(), 2.0).box((-0.5, -0.2, -0.5), (0.5, 0.8, 0.5))
    positions, normals, uvs, indices = builder.mesh((40, 40))
    settings = dict(lightmap_size=(40, 40), order=5, rays_per_texel=64, seed=9, supersamples=2)
    one = bake_visibility(positions, normals, uvs, indices, threads=1, **settings)
    two = bake_visibility(positions, normals, uvs, indices, threads=2, **settings)
    again = bake_visibility(positions, normals, uvs, indices, threads=2, **settings)
    for key in ("coefficients", "validity", "coverage", "charts", "sample_positions"):
        assert one[key].tobytes() == two[key].tobytes() == again[key].tobytes(), key
    other_seed = bake_visibility(positions, normals, uvs, indices, threads=2, **{**settings, "seed": 10})
    assert other_seed["coefficients"].tobytes() != one["coefficients"].tobytes()


def test_small_and_degenerate_triangles():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1], [0.2, 0, 0.2], [0.21, 0, 0.2], [0.2, 0, 0.21],
                          [0.5, 0, 0.5], [0.6, 0, 0.5], [0.7, 0, 0.5]], np.float32)
    uvs = np.array([[0.5, 0.5], [0.9, 0.5], [0.5, 0.9], [0.1, 0.1], [0.102, 0.1], [0.1, 0.102],
                    [0.2, 0.8], [0.3, 0.8], [0.4, 0.8]], np.float32)  # last triangle: zero UV area
    indices = np.array([[0, 2, 1], [3, 5, 4], [6, 8, 7]], np.uint32)
    normals = np.tile(np.float32([0, 1, 0]), (len(positions), 1))
    result = bake_visibility(positions, normals, uvs, indices, lightmap_size=(16, 16), order=3, rays_per_texel=32)
    assert result["stats"]["degenerate_uv_triangles"] == 1
    assert result["coverage"][1, 1]  # the sub-texel triangle still owns its texel
    assert np.isfinite(result["coefficients"]).all()


def test_progress_is_reported():
    calls = []
    builder = floor(MeshBuilder(), 1.0)
    positions, normals, uvs, indices = builder.mesh((64, 64))
    bake_visibility(positions, normals, uvs, indices, lightmap_size=(64, 64), order=3, rays_per_texel=512,
                    progress=lambda done, total, phase: calls.append((done, total, phase)))
    assert calls and calls[-1][2] == "finished" and calls[-1][0] == calls[-1][1] == 3 * 64 * 64
    assert all(a[0] <= b[0] for a, b in zip(calls, calls[1:]))


def test_errors():
    positions, normals, uvs, indices = floor(MeshBuilder(), 1.0).mesh((8, 8))
    with pytest.raises(ValueError, match="visibility order"):
        bake_visibility(positions, normals, uvs, indices, lightmap_size=(8, 8), order=9)
    with pytest.raises(ValueError, match="out of range"):
        bake_visibility(positions, normals, uvs, indices + 100, lightmap_size=(8, 8))
    with pytest.raises(ValueError, match="shape"):
        bake_visibility(positions[:, :2], normals, uvs, indices, lightmap_size=(8, 8))
    with pytest.raises(RuntimeError, match="Embree"):
        bake_visibility(positions, normals, uvs, indices, lightmap_size=(8, 8), embree_config="threads=many,bogus")
    with pytest.raises(RuntimeError, match="progress failed"):
        def failing(done, total, phase):
            raise RuntimeError("progress failed")
        bake_visibility(positions, normals, uvs, indices, lightmap_size=(8, 8), progress=failing)
