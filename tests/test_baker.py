"""The Embree visibility baker against analytic scenes and independent references.

- Plane: every texel sees its upper hemisphere; coefficients equal its closed-form
  projection within 5 standard errors of the sampling bound (scrambled Sobol: variance
  <= 3 σ²/K, Owen 1997). That bound is loose for l >= 2, so per band: the norm of the
  coefficients averaged over ~16,000 texels with K = 1024 is within 2% of the closed form's
  (and bands whose closed form is zero stay at noise level), orders 2..8.
- Foot of a 1 km wall: the open quarter-sphere's band norms, within 2% the same way.
- Foot of a tall wall: half of the hemisphere is open; a quadrature over the open
  quarter-sphere, plus the solid angle the finite wall leaves open, bounds the error.
- Closed box through a floor: floor texels inside the solid are classified invalid (and
  dilated from valid neighbours), those outside are valid; a room's inner walls are valid.
- A sealed room of thin slabs on a floor: no light leaks in (exact zeros inside).
- Split charts: bilinear lookups on both sides of every UV seam agree after stitching.
- trimesh's ray queries (embreex) give an independent estimate that agrees within the
  combined sampling error.
- Bit-identical results for 1 and 2 threads and across runs; progress, errors, bad input.
- Adaptive ray counts: a zero tolerance is the fixed bake bit for bit; a tolerance keeps the
  texels' cosine-weighted visibility within it of the K = 1024 bake (RMS), with fewer rays."""

import numpy as np
import pytest
import trimesh
from numpy.polynomial import Legendre

import prt
from prt.baker import bake_visibility, footprint_stats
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


BAND_TOLERANCE = 0.02  # relative error allowed in a band's coefficient norm
NORM_RAYS = 1024       # K of the band-norm tests


def bands(order):
    return np.repeat(np.arange(order), 2 * np.arange(order) + 1)


def band_norm_budget(order, reference, directions, weights, rays, texels, leak=0.0):
    """Per band l, what the norm of the texel-averaged coefficients may differ from the
    reference's by, from the sampling and rounding bounds alone (the test asserts that this
    is below the BAND_TOLERANCE it applies, so that a correct baker meets the 2% bound with
    4 standard errors to spare):

    - sampling: a texel's estimate of the projection onto the reference's unit band
      direction ĉ_l has variance <= 3 σ²/K (scrambled (0, 2)-sequence, Owen 1997), σ² the
      variance of 2π V ĉ_l·y_l(ω) under uniform hemisphere sampling, computed by the
      quadrature (directions, weights) of the open region; texels are scrambled
      independently, so the average of T has standard error se_l = sqrt(3 σ²/(K T)); the
      norm moves by the error along ĉ_l plus at most E‖e‖²/(2‖c_l‖) from the rest, with
      E‖e‖² <= 3 tr Σ_l/(K T); 4 se_l of margin;
    - float32 accumulation of K terms y(ω_k): per coefficient (K - 1) u Σ_k |y(ω_k)| · 2π/K,
      and Σ_m (Σ_k |y_lm(ω_k)|)² <= K Σ_k Σ_m y_lm(ω_k)² = K² (2l+1)/4π (addition
      theorem), so ‖Δc_l‖ <= 2π K u sqrt((2l+1)/4π), plus 2u ‖c_l‖ for the final scaling;
    - leak: directions the finite scene leaves open beyond the analytic region, solid angle
      <= leak, move c_l by at most leak · sqrt((2l+1)/4π).

    Returns (norms ‖c_l‖, budget_l for bands with non-zero norm, noise_l for zero bands:
    4 sqrt(3 tr Σ_l/(K T)) + rounding + leak)."""
    u = 2.0 ** -24
    y = real_sh_reference(order, directions)
    band = bands(order)
    norms = np.array([np.linalg.norm(reference[band == b]) for b in range(order)])
    budget, noise = np.zeros(order), np.zeros(order)
    for b in range(order):
        mask = band == b
        spread = np.sqrt((2 * b + 1) / (4 * np.pi))
        trace = 2 * np.pi * np.sum(weights[:, None] * y[:, mask] ** 2) - norms[b] ** 2
        rounding = 2 * np.pi * rays * u * spread + 2 * u * norms[b]
        if norms[b] > 1e-9:
            along = y[:, mask] @ (reference[mask] / norms[b])
            variance = 2 * np.pi * np.sum(weights * along ** 2) - norms[b] ** 2
            se = np.sqrt(3 * variance / (rays * texels))
            budget[b] = 4 * se + 3 * trace / (rays * texels) / (2 * norms[b]) + rounding + leak * spread
        else:
            noise[b] = 4 * np.sqrt(3 * trace / (rays * texels)) + rounding + leak * spread
    return norms, budget, noise


def check_band_norms(order, coefficients, reference, directions, weights, leak=0.0):
    """The band-norm assertion shared by the plane and the wall (see band_norm_budget)."""
    norms, budget, noise = band_norm_budget(order, reference, directions, weights, NORM_RAYS, len(coefficients),
                                            leak=leak)
    nonzero = norms > 1e-9
    assert np.all(budget[nonzero] <= BAND_TOLERANCE * norms[nonzero]), (budget / np.maximum(norms, 1e-300))
    average = coefficients.astype(np.float64).mean(axis=0)
    band = bands(order)
    measured = np.array([np.linalg.norm(average[band == b]) for b in range(order)])
    relative = np.abs(measured - norms) / np.where(nonzero, norms, 1.0)
    assert np.all(relative[nonzero] <= BAND_TOLERANCE), relative
    assert np.all(measured[~nonzero] <= noise[~nonzero]), (measured, noise)


# Lightmap side per order for the plane: T = (side - 2)² texels, enough that the budget of
# the order's weakest non-zero band (l = 3, 5, 7: ‖c_l‖ = 0.586, 0.367, 0.268) fits 2%.
PLANE_SIDE = {2: 64, 3: 64, 4: 64, 5: 96, 6: 96, 7: 128, 8: 128}


@pytest.mark.parametrize("order", [2, 3, 4, 5, 6, 7, 8])
def test_plane_band_norms_are_within_two_percent(order):
    """Unoccluded plane (V = the upper hemisphere, zonal about +Y): for every band whose
    closed-form norm ‖c_l‖ = |2π sqrt((2l+1)/4π) ∫_0^1 P_l| is non-zero (l = 0 and odd l),
    the norm of the coefficients averaged over T texels is within 2% of it, and bands with a
    zero closed form (even l >= 2) stay below 4 rms of the sampling noise. Expected standard
    error of the average (band_norm_budget, conservative 3 σ²/K, K = 1024): for the weakest
    band, 0.26% of ‖c_3‖ (T = 3,844), 0.28% of ‖c_5‖ (T = 8,836), 0.28% of ‖c_7‖
    (T = 15,876); measured spreads are ~100 times smaller (Sobol on a smooth integrand)."""
    side = PLANE_SIDE[order]
    result, _ = bake(MeshBuilder().quad((-4, 0, -4), (0, 0, 8), (8, 0, 0)), lightmap=(side, side), order=order,
                     seed=11, rays_per_texel=NORM_RAYS)
    texels = result["coverage"] & result["validity"]
    assert texels.sum() == (side - 2) ** 2
    directions, weights = region_rule(order, lambda d: np.ones(len(d), bool))
    check_band_norms(order, result["coefficients"][texels], hemisphere_coefficients(order, [0, 1, 0]),
                     directions, weights)


def quarter_sphere_rule(nodes=64):
    """Gauss-Legendre product rule on {x > 0, y > 0} in spherical angles about +Z: polar
    θ in (0, π), azimuth φ in (0, π/2), weight sin θ dθ dφ. The region's boundary lies on
    the rule's edges and the SH are trigonometric polynomials in (θ, φ), so it converges
    exponentially (64 nodes: rounding level for order 8)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    theta, phi = np.pi * (x + 1) / 2, np.pi * (x + 1) / 4
    tt, pp = np.meshgrid(theta, phi, indexing="ij")
    directions = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], axis=-1).reshape(-1, 3)
    weights = np.outer(w * np.pi / 2 * np.sin(theta), w * np.pi / 4).reshape(-1)
    return directions, weights


@pytest.mark.parametrize("order", [4, 8])
def test_foot_of_a_wall_band_norms_are_within_two_percent(order):
    """A floor strip x in [0, 0.05] m at the foot of a wall (the plane x = 0, facing +X, 1 km
    high and 2 km wide): each texel sees the quarter-sphere {x > 0, y > 0}, whose bands are
    all non-zero (even ones included). The norm of each band of the coefficients averaged
    over the T = 14,868 floor texels is within 2% of the quarter-sphere's (by quadrature).
    Expected standard error of the average (band_norm_budget, conservative 3 σ²/K):
    at most 0.30% of the norm (l = 7, ‖c_7‖ = 0.19, K = 1024). The wall's edges leave open
    a solid angle below 2d/H + 2d/(W - |z|) + 2d/(W + |z|) (half-planes beyond an edge at
    distance D subtend 2 atan(d/D)), 3.0e-4 sr for d <= 0.05 m, a band error of at most
    0.17% of ‖c_7‖."""
    strip, height, half_width = 0.05, 1000.0, 1000.0
    builder = MeshBuilder()
    builder.quad((0, 0, -0.5), (0, 0, 1.0), (strip, 0, 0))                                  # floor, +Y
    builder.quad((0, -1, -half_width), (0, height + 1, 0), (0, 0, 2 * half_width))          # wall, +X
    lightmap = (128, 128)
    positions, normals, uvs, indices = builder.mesh(lightmap)
    # the floor's chart: texel rows 1..118 over the full width; the wall's: a 4 x 4 corner
    for first, (x0, y0, w, h) in ((0, (1, 1, 126, 118)), (4, (1, 122, 4, 4))):
        uvs[first:first + 4] = np.array([(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)]) / 128
    result = bake_visibility(positions, normals, uvs, indices, lightmap_size=lightmap, order=order, seed=12,
                             rays_per_texel=NORM_RAYS)
    on_floor = result["coverage"] & result["validity"] & (np.abs(result["sample_normals"][..., 1] - 1) < 1e-6)
    assert on_floor.sum() == 126 * 118
    samples = result["sample_positions"][on_floor]
    d, z = float(samples[:, 0].max()), float(np.abs(samples[:, 2]).max())
    assert 0 < samples[:, 0].min() and d <= strip
    leak = 2 * d / height + 2 * d / (half_width - z) + 2 * d / (half_width + z)
    directions, weights = quarter_sphere_rule()
    quarter = weights @ real_sh_reference(order, directions)
    check_band_norms(order, result["coefficients"][on_floor], quarter, directions, weights, leak=leak)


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


def jacobi_dilation(values, charts, filled, eligible, gutter, passes=None):
    """The reference dilation in float32 (lightmap_filter.h): each pass, from the state before
    it, fills every eligible unfilled texel that has filled 8-neighbours of its chart (gutter:
    of their most common chart, ties to the lowest id) with their mean, summed in row-major
    neighbour order; until nothing changes, or `passes` times."""
    height, width, _ = values.shape
    offsets = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]
    done = 0
    while passes is None or done < passes:
        done += 1
        updates = []
        for y, x in zip(*np.nonzero(eligible & ~filled)):
            near = [(y + dy, x + dx) for dy, dx in offsets
                    if 0 <= y + dy < height and 0 <= x + dx < width and filled[y + dy, x + dx]]
            if not near:
                continue
            chart = charts[y, x]
            if gutter:
                ids = [int(charts[n]) for n in near]
                chart = min(ids, key=lambda i: (-ids.count(i), i))
            same = [n for n in near if charts[n] == chart]
            if not same:
                continue
            total = np.zeros(values.shape[2], np.float32)
            for n in same:
                total = total + values[n]
            updates.append((y, x, chart, total / np.float32(len(same))))
        for y, x, chart, value in updates:
            values[y, x], charts[y, x], filled[y, x] = value, chart, True
        if not updates:
            break


def test_dilation_is_jacobi_passes_from_the_valid_texels():
    """With stitching off, the baked lightmap is its valid texels dilated by the reference
    Jacobi passes: the invalid covered texels under a box until none is left, then `gutter`
    rings around the charts; the same bits and the same chart ids."""
    builder = floor(MeshBuilder(), 2.0).box((-1, -0.5, -1), (1, 0.5, 1))
    result, _ = bake(builder, lightmap=(48, 48), order=3, rays_per_texel=16, seed=2, gutter=3, stitch_seams=False)
    coverage, validity = result["coverage"].astype(bool), result["validity"].astype(bool)
    assert (coverage & ~validity).sum() > 20  # the floor under the box
    values = np.where((coverage & validity)[..., None], result["coefficients"], 0.0).astype(np.float32)
    charts = np.where(coverage, result["charts"], -1)
    filled = coverage & validity
    jacobi_dilation(values, charts, filled, coverage, gutter=False)
    jacobi_dilation(values, charts, filled, ~coverage, gutter=True, passes=3)
    assert (filled & ~coverage).sum() > 100  # gutter rings were made
    np.testing.assert_array_equal(np.asarray(result["charts"])[filled], charts[filled])
    np.testing.assert_array_equal(result["coefficients"][filled], values[filled])


def test_a_gutter_texel_takes_the_chart_whose_footprint_it_is_in():
    """A gutter texel inside one chart's bilinear footprint (the texels lookups inside its
    triangles read) takes that chart and its values, even where another chart's covered
    texels are most of its neighbours: on a 16² lightmap, chart A is a sliver of texel
    (4, 8), so its lookups read column 5, rows 7..9, whose neighbours in column 6 are three
    covered texels of chart B (a strip at u in [6.6, 6.9] texels, whose own footprint
    starts at column 6). The majority rule alone would give them to B. The bake counts the
    footprints' texels as derived by hand from the 2 x 2 squares."""
    side = 16
    uv = np.array([[4.80, 8.40], [4.95, 8.40], [4.80, 8.60],     # A
                   [6.60, 6.20], [6.90, 6.20], [6.60, 9.80]]) / side  # B
    positions = np.array([[0, 0, 0], [0.01, 0, 0], [0, 0, -0.01],
                          [5, 0, 0], [5.1, 0, 0], [5, 0, -1]], np.float32)
    normals = np.tile(np.float32([0, 1, 0]), (6, 1))
    result = bake_visibility(positions, normals, uv.astype(np.float32), np.arange(6, dtype=np.uint32).reshape(2, 3),
                             lightmap_size=(side, side), order=2, rays_per_texel=16, classification_rays=0,
                             stitch_seams=False)
    coverage, charts, values = result["coverage"], np.asarray(result["charts"]), result["coefficients"]
    assert coverage[8, 4] and coverage[7:10, 6].all() and not coverage[7:10, 5].any()
    a, b = charts[8, 4], charts[8, 6]
    assert a != b and result["stats"]["shared_footprint_texels"] == 0
    # A's lookups read columns 4..5 of rows 7..9, B's columns 6..7 of rows 5..10
    assert result["stats"]["footprint_texels"] == 2 * 3 + 2 * 6
    assert (charts[7:10, 5] == a).all()
    np.testing.assert_array_equal(values[7:10, 5], np.broadcast_to(values[8, 4], (3, values.shape[2])))
    # a lookup at A's centroid reads texels (4..5, 7..8): all of them A's
    centroid = uv[:3].mean(axis=0) * side - 0.5
    x, y = np.floor(centroid).astype(int)
    assert (charts[y:y + 2, x:x + 2] == a).all()
    # the same count from the UVs alone, without a bake; B moved half a texel towards A
    # (u from 6.1: column 5's square reaches 6.5) shares column 5 with A's footprint
    indices = np.arange(6, dtype=np.uint32).reshape(2, 3)
    assert footprint_stats(uv.astype(np.float32), indices, lightmap_size=(side, side)) == {
        "footprint_texels": 18, "shared_footprint_texels": 0}
    closer = uv.copy()
    closer[3:, 0] -= 0.5 / side
    stats = footprint_stats(closer.astype(np.float32), indices, lightmap_size=(side, side))
    assert stats["shared_footprint_texels"] == 3  # column 5, rows 7..9
    # a triangle on another page is not in this page's footprints
    assert footprint_stats(closer.astype(np.float32), indices, lightmap_size=(side, side),
                           triangle_pages=np.array([0, 1], np.uint32))["shared_footprint_texels"] == 0
    # charts that touch in UV at a corner (a pinch: no shared edge, one surface) are one piece,
    # whose footprints may overlap; moved apart by a hundredth of a texel they are two
    pinch = np.concatenate([uv[:3], np.array([[4.95, 8.40], [5.60, 8.10], [5.60, 8.90]]) / side])
    assert footprint_stats(pinch.astype(np.float32), indices, lightmap_size=(side, side))[
        "shared_footprint_texels"] == 0
    pinch[3:, 0] += 0.01 / side
    assert footprint_stats(pinch.astype(np.float32), indices, lightmap_size=(side, side))[
        "shared_footprint_texels"] > 0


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
    assert calls and calls[-1][2] == "finished" and calls[-1][0] == calls[-1][1] == 2 * 64 * 64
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


def test_a_page_bakes_only_its_triangles_and_every_triangle_occludes():
    """Lightmap pages: a floor (page 0) under a roof (page 1) share the same lightmap UVs.
    Baking page 0 rasterises only the floor, whose texels the roof still shades; baking page
    1 gives the roof's texels, which see the open sky as a roof baked alone does."""
    floor_quad = [[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]]
    roof_quad = [[-1, 1, -1], [1, 1, -1], [1, 1, 1], [-1, 1, 1]]
    uv = [[0.05, 0.05], [0.95, 0.05], [0.95, 0.95], [0.05, 0.95]]
    quad_faces = np.array([[0, 2, 1], [0, 3, 2]])  # counter-clockwise seen from +Y
    positions = np.array(floor_quad + roof_quad, np.float32)
    normals = np.tile(np.array([0, 1, 0], np.float32), (8, 1))
    uvs = np.array(uv + uv, np.float32)
    faces = np.concatenate([quad_faces, quad_faces + 4]).astype(np.uint32)
    pages = np.array([0, 0, 1, 1], np.uint32)
    settings = dict(lightmap_size=(16, 16), order=3, rays_per_texel=256, stitch_seams=False)
    floor_page = bake_visibility(positions, normals, uvs, faces, triangle_pages=pages, page=0, **settings)
    roof_page = bake_visibility(positions, normals, uvs, faces, triangle_pages=pages, page=1, **settings)
    roof_alone = bake_visibility(positions[4:], normals[4:], uvs[4:], quad_faces.astype(np.uint32), **settings)
    floor_alone = bake_visibility(positions[:4], normals[:4], uvs[:4], quad_faces.astype(np.uint32), **settings)
    for result in (floor_page, roof_page):
        np.testing.assert_array_equal(result["coverage"], roof_alone["coverage"])  # same UV square
    covered = roof_alone["coverage"]
    np.testing.assert_allclose(roof_page["coefficients"][covered], roof_alone["coefficients"][covered], atol=1e-6)
    # the roof (2 m square, 1 m above) subtends 4 arcsin(1/2) = 2.09 sr of the floor centre's
    # 2 pi: visible fraction 2/3 there, a little more at the texels around it
    visible = floor_page["coefficients"][6:10, 6:10, 0] / floor_alone["coefficients"][6:10, 6:10, 0]
    assert np.all(visible < 0.75) and visible.min() == pytest.approx(2 / 3, abs=0.05)
    with pytest.raises(ValueError, match="triangle_pages"):
        bake_visibility(positions, normals, uvs, faces, triangle_pages=pages[:3], page=0, **settings)


def cosine_weighted(result, order):
    """E = Σ v_i h_i(n_g) per covered texel: its shading under uniform light (order-N cosine)."""
    covered = result["coverage"]
    normals = result["sample_normals"][covered].astype(np.float64)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return (result["coefficients"][covered] * prt.zonal_rotate(prt.clamped_cosine_zonal(order), normals)).sum(axis=1)


@pytest.fixture(scope="module")
def occluded_scene():
    """A box and a wall on a floor: open, half-open and shadowed texels."""
    builder = floor(MeshBuilder(), 3.0).box((-0.5, 0.0, -0.5), (0.5, 1.0, 0.5)).box((1.1, 0.0, -1.5),
                                                                                    (1.3, 2.0, 1.5))
    return builder.mesh((64, 64))


def test_zero_noise_tolerance_is_the_fixed_bake(occluded_scene):
    settings = dict(lightmap_size=(64, 64), order=4, rays_per_texel=256, seed=3)
    fixed = bake_visibility(*occluded_scene, **settings)
    zero = bake_visibility(*occluded_scene, noise_tolerance=0.0, **settings)
    assert fixed["coefficients"].tobytes() == zero["coefficients"].tobytes()
    assert zero["stats"]["occlusion_rays"] == fixed["stats"]["covered_texels"] * 256


@pytest.mark.parametrize("tolerance", [0.025, 0.05])
def test_adaptive_rays_converge_to_the_fixed_bake(occluded_scene, tolerance):
    """Adaptive ray counts (baker.h: a texel stops once E_n moved by at most the tolerance over
    two doublings) against K = 1024 for every texel: the RMS over texels of |E_adaptive −
    E_K| / max(E_K, 0.1 π) stays within the tolerance (the stopping rule bounds the change
    still to come by about the last change), every texel traces 256..K rays, and the bake
    traces fewer rays than the fixed one; the same bytes on 1 and 2 threads."""
    order, rays = 4, 1024
    settings = dict(lightmap_size=(64, 64), order=order, rays_per_texel=rays, seed=3)
    fixed = bake_visibility(*occluded_scene, **settings)
    adaptive = bake_visibility(*occluded_scene, noise_tolerance=tolerance, threads=2, **settings)
    single = bake_visibility(*occluded_scene, noise_tolerance=tolerance, threads=1, **settings)
    assert adaptive["coefficients"].tobytes() == single["coefficients"].tobytes()
    reference = cosine_weighted(fixed, order)
    change = np.abs(cosine_weighted(adaptive, order) - reference) / np.maximum(reference, 0.1 * np.pi)
    assert np.sqrt((change ** 2).mean()) <= tolerance
    covered = int(fixed["stats"]["covered_texels"])
    traced = int(adaptive["stats"]["occlusion_rays"])
    assert 256 * covered <= traced < 0.6 * rays * covered


def test_noise_tolerance_is_checked(occluded_scene):
    with pytest.raises(ValueError, match="noise tolerance"):
        bake_visibility(*occluded_scene, lightmap_size=(64, 64), noise_tolerance=-0.1)
