"""Diffuse inter-reflection in the Monte Carlo reference (prt.ground_truth, `bounces` > 0), against
closed forms, each within 5 of its own reported standard errors (plus float32 rounding):
- albedo 0, or no bounces, gives the direct-only estimate bit for bit (bounces draw from their
  own random stream);
- a white plane under a uniform sky gains nothing: none of its directions hits anything;
- white furnace: with albedo 1 in a uniform environment of radiance L, whatever a point sees is
  at radiance L, so S = L everywhere in an open box, however many times the light bounced;
- an integrating sphere (a polyhedral sphere of albedo a with a polygonal port at the top): a wall
  point's direct term is L f_i, f_i its exact form factor to the port polygon (Lambert's contour
  integral), and what it does not see of the port is wall, so S_i = L f_i + a (1 - f_i) (an average
  of S over the wall). Since L > a S everywhere, the bounds after k bounces follow the recurrence
  M_k = L f_max + a (1 - f_max) M_(k-1) (m_k likewise with f_min), M_0 = L f_max; k -> infinity:
  S in [L f_min / (1 - a (1 - f_min)), L f_max / (1 - a (1 - f_max))];
- an albedo texture is decoded from sRGB, looked up through the material's UV transform, and
  a texel of value c reflects as the untextured colour c does, bit for bit;
- results are bit-identical for 1 and 2 threads; bad albedo input raises ValueError."""

import math

import numpy as np
import pytest

from prt import ground_truth as gt

UNIFORM = gt.Lighting(np.ones((16, 32, 3), np.float32))


def within(mean, expected, error, sigmas=5.0):
    return np.all(np.abs(mean - expected) <= sigmas * error + 1e-6 * (1 + np.abs(expected)))


def open_box():
    """A unit cube without its top: floor y = 0, walls to y = 1, as 10 triangles."""
    corners = np.array([[x, y, z] for y in (0, 1) for z in (0, 1) for x in (0, 1)], np.float32)
    quads = [(0, 1, 3, 2), (0, 4, 5, 1), (1, 5, 7, 3), (3, 7, 6, 2), (2, 6, 4, 0)]
    indices = np.array([tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))], np.uint32)
    return corners, indices


def floor_points(count, seed=0):
    rng = np.random.default_rng(seed)
    points = np.zeros((count, 3), np.float32)
    points[:, [0, 2]] = rng.uniform(0.1, 0.9, size=(count, 2))
    return points, np.tile(np.array([0, 1, 0], np.float32), (count, 1))


def test_no_albedo_no_bounce_is_the_direct_estimate():
    positions, indices = open_box()
    points, normals = floor_points(16)
    direct = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=128)
    black = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=128, bounces=8,
                       albedo=gt.SceneAlbedo.uniform(len(indices), (0, 0, 0)))
    none = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=128, bounces=0,
                      albedo=gt.SceneAlbedo.uniform(len(indices), (1, 1, 1)))
    for other in (black, none):
        assert np.array_equal(other[0], direct[0]) and np.array_equal(other[1], direct[1])
    grey = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=128, bounces=8,
                      albedo=gt.SceneAlbedo.uniform(len(indices), (0.5, 0.5, 0.5)))
    assert np.all(grey[0] > direct[0])


def test_white_plane_under_a_uniform_sky_gains_nothing():
    positions = np.array([[-50, 0, -50], [50, 0, -50], [50, 0, 50], [-50, 0, 50]], np.float32)
    indices = np.array([[0, 2, 1], [0, 3, 2]], np.uint32)
    points = np.zeros((4, 3), np.float32)
    normals = np.tile(np.array([0, 1, 0], np.float32), (4, 1))
    direct = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=256)
    white = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=256, bounces=16,
                       albedo=gt.SceneAlbedo.uniform(2, (1, 1, 1)))
    assert np.array_equal(white[0], direct[0])


@pytest.mark.parametrize("radiance", [1.0, 2.5])
def test_white_furnace(radiance):
    positions, indices = open_box()
    points, normals = floor_points(24, seed=1)
    lighting = gt.Lighting(np.full((16, 32, 3), radiance, np.float32))
    mean, error = gt.shading(positions, indices, points, normals, normals, lighting, samples=1024, bounces=1024,
                             albedo=gt.SceneAlbedo.uniform(len(indices), (1, 1, 1)))
    direct, _ = gt.shading(positions, indices, points, normals, normals, lighting, samples=1024)
    assert within(mean, radiance, error)
    average_error = np.sqrt(np.sum(error ** 2, axis=0)) / len(mean)
    assert within(mean.mean(axis=0), radiance, average_error)
    assert np.all(direct < 0.95 * radiance)  # the walls do hide part of the sky


def integrating_sphere(port_rings=10, rings=48, segments=96):
    """A unit sphere inscribed polyhedron without the caps above ring `port_rings`: its
    triangles, their inward normals and centroids, and the port polygon (the open ring)."""
    theta = np.arange(port_rings, rings + 1) * math.pi / rings
    phi = np.arange(segments) * 2 * math.pi / segments
    ring = np.stack([np.sin(theta)[:, None] * np.cos(phi), np.repeat(np.cos(theta)[:, None], segments, 1),
                     np.sin(theta)[:, None] * np.sin(phi)], axis=-1)  # (R, S, 3)
    positions = ring.reshape(-1, 3)
    triangles = []
    for r in range(len(theta) - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            triangles += [(a, c, b)] if r == len(theta) - 2 else [(a, c, b), (b, c, d)]
    indices = np.array(triangles, np.uint32)
    corners = positions[indices]
    centroids = corners.mean(axis=1)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals *= -np.sign(np.sum(normals * centroids, axis=1))[:, None]  # inward
    return positions.astype(np.float32), indices, centroids, normals, ring[0]


def form_factor_to_polygon(points, normals, polygon):
    """Lambert's contour integral: F = 1/(2π) |Σ_k γ_k n·(r_k × r_k+1)/|r_k × r_k+1||, γ_k the
    angle between consecutive corner directions r_k (the polygon fully above the points)."""
    r = polygon[None, :, :] - points[:, None, :]
    r /= np.linalg.norm(r, axis=2, keepdims=True)
    r_next = np.roll(r, -1, axis=1)
    cross = np.cross(r, r_next)
    gamma = np.arccos(np.clip(np.sum(r * r_next, axis=2), -1, 1))
    cross /= np.linalg.norm(cross, axis=2, keepdims=True)
    return np.abs(np.sum(gamma * np.sum(cross * normals[:, None, :], axis=2), axis=1)) / (2 * math.pi)


def sphere_bounds(f_min, f_max, albedo, bounces):
    low, high = f_min, f_max  # after 0 bounces: direct only, L = 1
    for _ in range(bounces):
        low, high = f_min + albedo * (1 - f_min) * low, f_max + albedo * (1 - f_max) * high
    return low, high


@pytest.mark.parametrize("albedo, bounces", [(0.0, 0), (0.5, 1), (0.8, 2), (0.8, 1024)])
def test_integrating_sphere(albedo, bounces):
    positions, indices, centroids, normals, port = integrating_sphere()
    # f over the whole wall, from every face's centroid (the direct fractions vary smoothly)
    f_wall = form_factor_to_polygon(centroids, normals, port)
    f_min, f_max = f_wall.min(), f_wall.max()
    chosen = np.random.default_rng(3).choice(len(indices), 40, replace=False)
    points, point_normals = centroids[chosen].astype(np.float32), normals[chosen].astype(np.float32)
    mean, error = gt.shading(positions, indices, points, point_normals, point_normals, UNIFORM, samples=1024,
                             bounces=bounces, albedo=gt.SceneAlbedo.uniform(len(indices), (albedo,) * 3))
    if bounces == 0:
        assert within(mean, f_wall[chosen][:, None], error)  # the direct term, point by point
    low, high = sphere_bounds(f_min, f_max, albedo, bounces)
    slack = 5 * error + 1e-6
    assert np.all(mean >= low - slack) and np.all(mean <= high + slack)
    # and the average over the (independent) points, with its own standard error
    average, average_error = mean.mean(axis=0), np.sqrt(np.sum(error ** 2, axis=0)) / len(mean)
    assert np.all(average >= low - 5 * average_error) and np.all(average <= high + 5 * average_error)
    assert error.max() < 0.1 * high  # a test with room to fail


def test_albedo_texture_reflects_as_its_colour():
    positions, indices = open_box()
    points, normals = floor_points(8, seed=2)
    texel = 188  # sRGB
    linear = ((texel / 255 + 0.055) / 1.055) ** 2.4
    texture = np.zeros((1, 2, 4), np.uint8)
    texture[0, 1] = (texel, texel, texel, 255)  # texel 0 black, texel 1 grey
    uvs = np.full((len(positions), 2), 0.25, np.float32)  # texel 0's centre
    common = dict(samples=128, bounces=4)
    untextured = gt.shading(positions, indices, points, normals, normals, UNIFORM,
                            albedo=gt.SceneAlbedo.uniform(len(indices), (linear,) * 3), **common)
    grey = gt.SceneAlbedo(np.zeros(len(indices), np.uint32), np.ones((1, 3), np.float32),
                          np.array([[1, 1, 0.5, 0]], np.float32), np.array([0], np.int32), (texture,), uvs)
    textured = gt.shading(positions, indices, points, normals, normals, UNIFORM, albedo=grey, **common)
    assert np.allclose(textured[0], untextured[0], rtol=1e-5, atol=1e-7)
    black = gt.SceneAlbedo(grey.triangle_material, grey.colour, np.array([[1, 1, 0, 0]], np.float32), grey.texture,
                           grey.textures, uvs)
    direct = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=128)
    assert np.array_equal(gt.shading(positions, indices, points, normals, normals, UNIFORM, albedo=black,
                                     **common)[0], direct[0])


def test_bounces_are_deterministic_across_threads():
    positions, indices = open_box()
    points, normals = floor_points(64, seed=4)
    albedo = gt.SceneAlbedo.uniform(len(indices), (0.7, 0.5, 0.3))
    one = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=64, bounces=8, albedo=albedo,
                     threads=1)
    two = gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=64, bounces=8, albedo=albedo,
                     threads=2)
    assert np.array_equal(one[0], two[0]) and np.array_equal(one[1], two[1])


def test_bad_albedo_input():
    positions, indices = open_box()
    points, normals = floor_points(2)

    def run(**kwargs):
        return gt.shading(positions, indices, points, normals, normals, UNIFORM, samples=4, **kwargs)

    with pytest.raises(ValueError, match="albedo"):
        run(bounces=2)
    with pytest.raises(ValueError, match="names material 3"):
        run(bounces=2, albedo=gt.SceneAlbedo(np.full(len(indices), 3, np.uint32), np.ones((1, 3), np.float32)))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        run(bounces=2, albedo=gt.SceneAlbedo.uniform(len(indices), (1.5, 1, 1)))
    with pytest.raises(ValueError, match="bounces must be"):
        run(bounces=-1, albedo=gt.SceneAlbedo.uniform(len(indices), (1, 1, 1)))
    with pytest.raises(ValueError, match="texture"):
        run(bounces=2, albedo=gt.SceneAlbedo(np.zeros(len(indices), np.uint32), np.ones((1, 3), np.float32),
                                             texture=np.array([2], np.int32), uvs=np.zeros((8, 2), np.float32)))


def test_a_bundles_albedo_is_its_materials(sample_bundle_path):
    """scene_albedo reads each triangle's material, colour, UV transform and albedo texture."""
    from prt.bundle import read_bundle
    bundle = read_bundle(sample_bundle_path)
    albedo = gt.scene_albedo(sample_bundle_path)
    for submesh in bundle.submeshes:
        first, count = int(submesh["first_triangle"]), int(submesh["triangle_count"])
        assert np.all(albedo.triangle_material[first:first + count] == submesh["material"])
    np.testing.assert_array_equal(albedo.colour, bundle.materials["albedo"][:, :3])
    np.testing.assert_array_equal(albedo.texture, bundle.materials["albedo_texture"])
    np.testing.assert_array_equal(albedo.uv_transform[:, :2], bundle.materials["uv_scale"])
    assert [t.shape for t in albedo.textures] == [t.levels[0].shape for t in bundle.textures]


def test_reference_image_of_an_open_plane_gains_nothing_from_bounces(open_plane, make_renderer):
    bundle = open_plane(0.6, order=3, pca_components=0)
    renderer = make_renderer(48, 32)
    renderer.load_bundle(str(bundle))
    renderer.set_camera(eye=(0.0, 3.0, 4.0), target=(0.0, 0.0, 0.0))
    direct = gt.render(renderer, bundle, UNIFORM, samples=64)
    bounced = gt.render(renderer, bundle, UNIFORM, samples=64, bounces=4)
    assert direct["drawn"].sum() > 500
    assert np.array_equal(direct["image"], bounced["image"])
