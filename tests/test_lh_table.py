"""The LH table LH(n) = M_L h(n) (runtime/lh/include/prt/lh_table.h):
- every path (scalar, SSE, AVX2/FMA, AVX-512) equals a float64 NumPy evaluation built from
  independently tested pieces (product matrices, rotated zonal h(n)) within the float32
  rounding bound of the two sums involved, for visibility orders 2..8 and cosine orders 3/5/7;
- table lookups with the shader's filtering (bilinear, clamped inside a tile) converge at
  second order to the exact M_L h(n) for every parameterisation (dual paraboloid, octahedral,
  cube map, latitude-longitude); the table is C0 across the dual paraboloid's equator, the
  octahedral folds, the cube's edges and the latitude-longitude seam;
- the PCA path's vectors satisfy c_m · h(n) = b_m · LH(n)."""

import numpy as np
import pytest

import prt

PATHS = [p for p in ("scalar", "sse", "avx2", "avx512") if prt.lh_path_available(p)]
U = 2.0 ** -24


def dense_gaunt(out_order, in_order, light_order):
    indices, values = prt.gaunt_tensor(max(out_order, in_order, light_order))
    tensor = np.zeros((out_order ** 2, in_order ** 2, light_order ** 2))
    for (a, b, c), v in zip(indices, values):
        for i, k, j in {(a, b, c), (a, c, b), (b, a, c), (b, c, a), (c, a, b), (c, b, a)}:
            if i < out_order ** 2 and k < in_order ** 2 and j < light_order ** 2:
                tensor[i, k, j] = v
    return tensor


def reference(table, lighting):
    """float64 LH at the texel directions and its float32 rounding bound."""
    n, nh, nl = table.visibility_order, table.cosine_order, table.lighting_order
    directions = table.texel_directions().reshape(-1, 3).astype(np.float64)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    h = prt.zonal_rotate(prt.clamped_cosine_zonal(nh), directions)
    matrices = np.stack([prt.sh_product_matrix(lighting[:, c].astype(np.float64), n, nh) for c in range(3)])
    exact = np.einsum("tk,cik->tic", h, matrices)
    gaunt = np.abs(dense_gaunt(n, nh, nl))
    absolute = np.einsum("ikj,jc->cik", gaunt, np.abs(lighting.astype(np.float64)))
    # M_L: nl^2 float32 terms per entry; the product: nh^2 more; h itself is rounded to float32.
    bound = (nl * nl + nh * nh + 2) * U * np.einsum("tk,cik->tic", np.abs(h), absolute) + 1e-30
    return exact, bound


LAYOUTS = ["dual_paraboloid", "octahedral", "cube_map", "latitude_longitude"]


@pytest.mark.parametrize("order,cosine", [(2, 3), (3, 3), (4, 3), (6, 3), (8, 3), (4, 5), (6, 7)])
@pytest.mark.parametrize("parameterization", LAYOUTS)
def test_every_path_matches_float64(order, cosine, parameterization):
    table = prt.LhTable(parameterization=parameterization, resolution=8, visibility_order=order, cosine_order=cosine)
    lighting = np.random.default_rng(order * 10 + cosine).normal(size=(table.lighting_order ** 2, 3)).astype(np.float32)
    exact, bound = reference(table, lighting)
    for path in PATHS:
        values = table.update(lighting, path=path).reshape(-1, order * order, 3)
        assert np.all(np.abs(values - exact) <= bound), path
    threaded = table.update(lighting, path=PATHS[-1], threads=3)
    assert np.array_equal(threaded, table.update(lighting, path=PATHS[-1]))


def bilinear_lookup(table, values, directions):
    """The shader's filtering on the CPU: bilinear at the continuous texel coordinates."""
    coordinates = table.lookup_coordinates(directions.astype(np.float32)).astype(np.float64)
    x, y = coordinates[:, 0], coordinates[:, 1]
    x0 = np.minimum(np.floor(x).astype(int), table.width - 2)
    y0 = np.minimum(np.floor(y).astype(int), table.height - 2)
    fx, fy = (x - x0)[:, None, None], (y - y0)[:, None, None]
    return ((1 - fx) * (1 - fy) * values[y0, x0] + fx * (1 - fy) * values[y0, x0 + 1]
            + (1 - fx) * fy * values[y0 + 1, x0] + fx * fy * values[y0 + 1, x0 + 1])


def lookup_error(parameterization, resolution, cosine, order=4, samples=20000):
    table = prt.LhTable(parameterization=parameterization, resolution=resolution, visibility_order=order,
                        cosine_order=cosine)
    rng = np.random.default_rng(7)
    lighting = rng.normal(size=(table.lighting_order ** 2, 3)).astype(np.float32)
    lighting[0] += 4.0  # a positive environment with structure
    values = table.update(lighting).astype(np.float64)
    directions = rng.normal(size=(samples, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    h = prt.zonal_rotate(prt.clamped_cosine_zonal(cosine), directions)
    matrices = np.stack([prt.sh_product_matrix(lighting[:, c].astype(np.float64), order, cosine) for c in range(3)])
    exact = np.einsum("tk,cik->tic", h, matrices)
    error = bilinear_lookup(table, values, directions) - exact
    scale = np.abs(exact).max()
    return float(np.abs(error).max() / scale), float(np.sqrt(np.mean(error ** 2)) / scale)


@pytest.mark.parametrize("parameterization", LAYOUTS)
@pytest.mark.parametrize("cosine", [3, 5])
def test_lookups_converge_at_second_order(parameterization, cosine):
    errors = [lookup_error(parameterization, r, cosine) for r in (16, 32, 64)]
    rms = np.array([e[1] for e in errors])
    ratios = rms[:-1] / rms[1:]
    # bilinear interpolation of a smooth function: error O(h^2), a ratio of 4 per halving
    assert np.all(ratios > 3.0), (errors, ratios)


def test_dual_paraboloid_is_continuous_across_the_equator():
    table = prt.LhTable(resolution=16, visibility_order=4)
    lighting = np.random.default_rng(3).normal(size=(36, 3)).astype(np.float32)
    values = table.update(lighting).astype(np.float64)
    angles = np.linspace(0, 2 * np.pi, 97)
    for epsilon in (1e-3, 1e-5):
        above = np.stack([np.cos(angles), np.full_like(angles, epsilon), np.sin(angles)], axis=1)
        below = above * [1, -1, 1]
        above /= np.linalg.norm(above, axis=1, keepdims=True)
        below /= np.linalg.norm(below, axis=1, keepdims=True)
        gap = np.abs(bilinear_lookup(table, values, above) - bilinear_lookup(table, values, below)).max()
        assert gap < 40 * epsilon * np.abs(values).max()  # Lipschitz in the offset: C0, no seam jump


def test_octahedral_folds_are_continuous():
    table = prt.LhTable(parameterization="octahedral", resolution=16, visibility_order=4)
    values = table.update(np.random.default_rng(4).normal(size=(36, 3)).astype(np.float32)).astype(np.float64)
    directions = table.texel_directions().astype(np.float64)
    r = table.resolution
    # mirror-image edge texels hold the same direction, hence the same value
    np.testing.assert_allclose(directions[0, 1:r // 2], directions[0, r - 2:r // 2 - 1:-1], atol=1e-6)
    np.testing.assert_allclose(values[0, 1:r // 2], values[0, r - 2:r // 2 - 1:-1], rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("parameterization", ["cube_map", "latitude_longitude"])
def test_tile_edges_and_seams_are_continuous(parameterization):
    """Directions just either side of every cube edge (or of the latitude-longitude seam at
    azimuth 0, and around the poles) look up values that differ by O(offset): no seam jump."""
    table = prt.LhTable(parameterization=parameterization, resolution=16, visibility_order=4)
    values = table.update(np.random.default_rng(6).normal(size=(36, 3)).astype(np.float32)).astype(np.float64)
    t = np.linspace(-0.999, 0.999, 61)
    if parameterization == "cube_map":
        # the 12 edges: two components of magnitude 1 (signs), the third along the edge
        edges = [np.stack([sa * np.ones_like(t), sb * np.ones_like(t), t], axis=1)[:, np.roll([0, 1, 2], k)]
                 for k in range(3) for sa in (1, -1) for sb in (1, -1)]
        pairs = []
        for edge in edges:
            sides = np.abs(edge) > 0.9999
            for epsilon in (1e-3, 1e-5):
                a, b = edge.copy(), edge.copy()
                first, second = np.flatnonzero(sides[0])
                a[:, first] *= 1 - epsilon  # just onto the second face
                b[:, second] *= 1 - epsilon  # just onto the first
                pairs.append((a, b, epsilon))
    else:
        phi = np.linspace(0.05, np.pi - 0.05, 61)
        pairs = []
        for epsilon in (1e-3, 1e-5):
            a = np.stack([np.sin(phi) * np.cos(epsilon), np.cos(phi), np.sin(phi) * np.sin(epsilon)], axis=1)
            b = a * [1, 1, -1]  # azimuth 2π − ε
            pairs.append((a, b, epsilon))
            pole_a = np.stack([np.full(61, epsilon), np.ones(61), np.zeros(61)], axis=1)
            azimuths = np.linspace(0, 2 * np.pi, 61)
            pole_b = np.stack([epsilon * np.cos(azimuths), np.ones(61), epsilon * np.sin(azimuths)], axis=1)
            pairs.append((pole_a, pole_b, epsilon))
    for a, b, epsilon in pairs:
        a = a / np.linalg.norm(a, axis=1, keepdims=True)
        b = b / np.linalg.norm(b, axis=1, keepdims=True)
        gap = np.abs(bilinear_lookup(table, values, a) - bilinear_lookup(table, values, b)).max()
        assert gap < 40 * epsilon * np.abs(values).max(), (epsilon, gap)


def test_pca_vectors_match_the_table():
    order, cosine = 4, 3
    table = prt.LhTable(resolution=8, visibility_order=order, cosine_order=cosine)
    rng = np.random.default_rng(5)
    lighting = rng.normal(size=(table.lighting_order ** 2, 3)).astype(np.float32)
    vectors = rng.normal(size=(5, order * order)).astype(np.float32)
    c = prt.pca_lighting_vectors(lighting, vectors, visibility_order=order, cosine_order=cosine)
    lh = table.update(lighting).reshape(-1, order * order, 3).astype(np.float64)
    h = table.cosine_basis().astype(np.float64)
    np.testing.assert_allclose(np.einsum("tk,mkc->tmc", h, c), np.einsum("tic,mi->tmc", lh, vectors),
                               atol=1e-4, rtol=1e-4)


def test_bad_arguments():
    table = prt.LhTable(visibility_order=3)
    with pytest.raises(ValueError, match="shape"):
        table.update(np.zeros((9, 3), np.float32))
    with pytest.raises(ValueError, match="path"):
        table.update(np.zeros((25, 3), np.float32), path="neon")
    with pytest.raises(ValueError, match="cosine order"):
        prt.LhTable(visibility_order=3, cosine_order=4)


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("order", [3, 6, 8])
@pytest.mark.parametrize("aligned", [True, False])
def test_layers_are_the_rows_in_the_textures_layout(path, order, aligned):
    """update_layers_into writes what the renderer uploads: planes colour * L + g of RGBA
    texels, lane l = coefficient 4g + l (zero past N²), bit for bit the rows of update on the
    same path, and as float16 their round-to-nearest halves; on 64-byte aligned planes (the
    AVX2 and AVX-512 paths stream whole vectors there) and on planes that are not; packed,
    and padded to the renderer's upload stride or an odd one, the padding left as it was."""
    table = prt.LhTable(visibility_order=order)
    lighting = np.random.default_rng(order).normal(size=(table.lighting_order ** 2, 3)).astype(np.float32)
    rows = table.update(lighting, path=path).reshape(table.texel_count, order * order, 3)
    layers, texels = table.plane_count // 3, table.texel_count
    expected = np.zeros((3, 4 * layers, texels), np.float32)
    expected[:, :order * order] = rows.transpose(2, 1, 0)
    expected = expected.reshape(3, layers, 4, texels).transpose(0, 1, 3, 2).reshape(-1, texels, 4)
    for dtype in (np.float32, np.float16):
        padded = table.upload_plane_stride(half=dtype == np.float16)
        for stride in sorted({texels, padded, texels + 3}):
            shape = (table.plane_count, stride, 4)
            size = int(np.prod(shape)) * np.dtype(dtype).itemsize
            raw = np.zeros(size + 128, np.uint8)
            offset = (-raw.ctypes.data) % 64 + (0 if aligned else 16)
            planes = raw[offset:offset + size].view(dtype).reshape(shape)
            planes[:] = 7
            table.update_layers_into(lighting, planes, path=path)
            np.testing.assert_array_equal(planes[:, :texels], expected.astype(dtype))
            assert (planes[:, texels:] == 7).all()
    with pytest.raises(ValueError, match=r"plane_count, S, 4\), S >= texel_count"):
        table.update_layers_into(lighting, np.zeros((1, texels, 4), np.float32))
    with pytest.raises(ValueError, match="S >= texel_count"):
        table.update_layers_into(lighting, np.zeros((table.plane_count, texels - 1, 4), np.float32))
    with pytest.raises(ValueError, match="float32 or float16"):
        table.update_layers_into(lighting, np.zeros(expected.shape, np.float64))
