"""CPU (float64) evaluation of what the renderer draws, from the same bundle data and the
renderer's debug attributes: the same bilinear visibility weights, the same normal-map
texel (mip level 0, bilinear, repeat), the same LH-table lookup, but of an LH table built
here in float64 from SciPy's SH and NumPy's Gauss-Legendre (IndependentLhTable), not of
the renderer's own texture; the render tests' size, lighting and view. Used by
test_render.py; the open plane (conftest.py's open_plane) with its tolerance also by
test_ground_truth.py."""

from __future__ import annotations

import copy

import numpy as np

import prt
from prt.bundle.mips import srgb_to_linear
from reference import product_rule, real_sh_reference

U32 = 2.0 ** -24  # unit roundoff of float32


def bilinear(image, x, y, wrap):
    """image (H, W, C); x, y continuous texel coordinates with centres at integers."""
    height, width = image.shape[:2]
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    if wrap:
        ix = lambda i: np.mod(i, width)   # noqa: E731
        iy = lambda i: np.mod(i, height)  # noqa: E731
    else:
        ix = lambda i: np.clip(i, 0, width - 1)   # noqa: E731
        iy = lambda i: np.clip(i, 0, height - 1)  # noqa: E731
    return ((1 - fx) * (1 - fy) * image[iy(y0), ix(x0)] + fx * (1 - fy) * image[iy(y0), ix(x0 + 1)]
            + (1 - fx) * fy * image[iy(y0 + 1), ix(x0)] + fx * fy * image[iy(y0 + 1), ix(x0 + 1)])


def uv_lookup(image, uv, wrap):
    height, width = image.shape[:2]
    return bilinear(image, uv[:, 0] * width - 0.5, uv[:, 1] * height - 0.5, wrap)


def clamped_cosine_coefficients(cosine_order, directions):
    """h_lm(n) = 2π ∫_0^1 t P_l(t) dt · y_lm(n) (= z_l √(4π/(2l+1)) y_lm, docs/sh-conventions.md),
    l < cosine_order, from NumPy's Legendre polynomials and SciPy's SH: (n, cosine_order²)."""
    t = np.polynomial.Polynomial([0.0, 1.0])
    moments = [2 * np.pi * (t * np.polynomial.Legendre.basis(band).convert(kind=np.polynomial.Polynomial)).integ(
        lbnd=0.0)(1.0) for band in range(cosine_order)]
    return real_sh_reference(cosine_order, directions) * np.repeat(moments, 2 * np.arange(cosine_order) + 1)


class IndependentLhTable:
    """LH(n) = M_L h(n) at the texel directions of the renderer's table layout (dual
    paraboloid, R = 32), in float64 and without the C++ SH, Gaunt or LH code:
    Γ_ikj = ∫ y_i y_k y_j by NumPy's Gauss-Legendre product rule, exact for the degree
    (N-1) + (N_H-1) + (N_L-1) of the product (values below 1e-10 are quadrature rounding of
    exact zeros; the smallest non-zero Gaunt coefficient to order 14 is 9.5e-5), with SciPy's
    SH; M_L[i][k] = Σ_j Γ_ikj L_j; h(n) from clamped_cosine_coefficients.

    values, bound: (height, width, N², 3). bound is the float32 rounding bound of the
    renderer's computation of each entry: M_L is a float32 sum of at most N_L² products
    Γ L and LH a float32 sum of N_H² products M_L h, with Γ and h rounded to float32 once:
    (N_L² + N_H² + 2) u Σ_k |h_k| Σ_j |Γ_ikj| |L_j|, u = 2^-24 (first order in u; the
    lighting is float32 on both sides, so it adds nothing)."""

    def __init__(self, visibility_order, cosine_order, lighting, resolution=32, parameterization="dual_paraboloid"):
        self.table = prt.LhTable(resolution=resolution, visibility_order=visibility_order, cosine_order=cosine_order,
                                 parameterization=parameterization)
        n, nh, nl = visibility_order, cosine_order, visibility_order + cosine_order - 1
        lighting = np.asarray(lighting, np.float64)
        assert lighting.shape == (nl * nl, 3), lighting.shape
        directions, weights = product_rule((n - 1) + (nh - 1) + (nl - 1))
        y = real_sh_reference(nl, directions)
        gaunt = np.tensordot((weights[:, None] * y[:, :n * n])[:, :, None] * y[:, None, :nh * nh], y, axes=(0, 0))
        gaunt[np.abs(gaunt) < 1e-10] = 0.0
        matrices = np.einsum("ikj,jc->cik", gaunt, lighting)
        absolute = np.einsum("ikj,jc->cik", np.abs(gaunt), np.abs(lighting))
        texels = self.table.texel_directions().reshape(-1, 3).astype(np.float64)
        texels /= np.linalg.norm(texels, axis=1, keepdims=True)
        h = clamped_cosine_coefficients(nh, texels)
        shape = (self.table.height, self.table.width, n * n, 3)
        self.values = np.einsum("tk,cik->tic", h, matrices).reshape(shape)
        self.bound = ((nl * nl + nh * nh + 2) * U32 * np.einsum("tk,cik->tic", np.abs(h), absolute)).reshape(shape)

    def texture_layers(self, array=None):
        """`values` (or `array`) in the renderer's texture layout: (3 ceil(N²/4), H, W, 4),
        layer colour · ceil(N²/4) + i // 4, lane i % 4, unused lanes zero (docs/design.md)."""
        array = self.values if array is None else array
        height, width, count, _ = array.shape
        group = -(-count // 4)
        padded = np.zeros((height, width, 4 * group, 3))
        padded[:, :, :count] = array
        return padded.reshape(height, width, group, 4, 3).transpose(4, 2, 0, 1, 3).reshape(3 * group, height, width, 4)

    def lookup(self, normals, array=None):
        """Bilinear lookup of `values` (or `array`) at the table coordinates of `normals`,
        as the shader filters: (pixels, N², 3)."""
        array = self.values if array is None else array
        xy = self.table.lookup_coordinates(np.asarray(normals, np.float32)).astype(np.float64)
        flat = array.reshape(*array.shape[:2], -1)
        return bilinear(flat, xy[:, 0], xy[:, 1], wrap=False).reshape(len(xy), *array.shape[2:])


class Evaluation:
    """Per-pixel CPU terms for the pixels given by (rows, columns) of the debug passes."""

    def __init__(self, bundle, attributes):
        self.bundle = bundle
        material = np.round(attributes["material"][:, 0]).astype(int)
        records = bundle.materials[material]
        uv = attributes["uv0"][:, :2] * records["uv_scale"] + records["uv_offset"]
        n = attributes["normal"][:, :3].astype(np.float64)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        t = attributes["tangent"][:, :3].astype(np.float64)
        w = attributes["tangent"][:, 3].astype(np.float64)
        t = t - n * np.sum(n * t, axis=1, keepdims=True)
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        b = w[:, None] * np.cross(n, t)
        shading = n.copy()
        albedo = records["albedo"][:, :3].astype(np.float64)
        for index, record in enumerate(bundle.materials):
            mask = material == index
            if not mask.any():
                continue
            if record["normal_texture"] >= 0:
                level0 = bundle.textures[record["normal_texture"]].levels[0].astype(np.float64)
                m = uv_lookup(level0[..., :3] / 255.0 * 2 - 1, uv[mask], wrap=True)
                m[:, :2] *= record["normal_strength"]
                shading[mask] = t[mask] * m[:, :1] + b[mask] * m[:, 1:2] + n[mask] * m[:, 2:3]
            if record["albedo_texture"] >= 0:
                level0 = bundle.textures[record["albedo_texture"]].levels[0]
                albedo[mask] *= uv_lookup(srgb_to_linear(level0[..., :3]), uv[mask], wrap=True)
        self.shading = shading / np.linalg.norm(shading, axis=1, keepdims=True)
        self.geometric = n
        self.albedo = albedo
        self.textured = records["albedo_texture"] >= 0
        self.lightmap_uv = attributes["uv1"][:, :2].astype(np.float64)
        self.tangent, self.bitangent = t, b

    def perturbed(self, angle: float) -> list[Evaluation]:
        """Copies with the shading normal tilted by `angle` towards +tangent, -tangent,
        +bitangent and -bitangent, in that order."""
        copies = []
        for axis in (self.tangent, -self.tangent, self.bitangent, -self.bitangent):
            other = copy.copy(self)
            tilted = self.shading + np.tan(angle) * axis
            other.shading = tilted / np.linalg.norm(tilted, axis=1, keepdims=True)
            copies.append(other)
        return copies

    def tilt_spread(self, formula, angle: float) -> np.ndarray:
        """How far `formula` (Evaluation -> values) moves when the shading normal tilts by up
        to `angle` in any direction. To first order the change along a unit direction d of
        the tangent plane is g . d, with g the gradient there; its largest value over all d is
        |g| = sqrt(g_t^2 + g_b^2), up to sqrt(2) times the largest change along the tangent or
        the bitangent alone, so the spreads along the two axes are added in quadrature."""
        centre = formula(self)
        along = [np.abs(formula(other) - centre) for other in self.perturbed(angle)]
        return np.hypot(np.maximum(along[0], along[1]), np.maximum(along[2], along[3]))

    def visibility(self):
        return uv_lookup(self.bundle.visibility.astype(np.float64), self.lightmap_uv, wrap=False)

    def pca_weights(self):
        return uv_lookup(self.bundle.pca.weights.astype(np.float64), self.lightmap_uv, wrap=False)

    def lh_table(self, lh, normals=None):
        """LH at the shading normals (or `normals`), bilinear from the independent float64
        table `lh` (IndependentLhTable): (pixels, N², 3)."""
        return lh.lookup(self.shading if normals is None else normals)

    def lh_rounding(self, lh, normals=None):
        """What the renderer's float32 table may add to raw (or classic PRT with `normals`):
        ρ/π Σ_i |v_i| · (bilinear of the per-texel rounding bound); the bilinear weights are
        in [0, 1] and sum to 1, so they filter the bound as they filter the error."""
        bound = lh.lookup(self.shading if normals is None else normals, lh.bound)
        return self.albedo / np.pi * np.einsum("pi,pic->pc", np.abs(self.visibility()), bound)

    def cosine_basis(self, cosine_order=3):
        return prt.zonal_rotate(prt.clamped_cosine_zonal(cosine_order), self.shading)

    def raw(self, lh):
        return self.albedo / np.pi * np.einsum("pi,pic->pc", self.visibility(), self.lh_table(lh))

    def pca(self, lighting, order, cosine_order=3):
        vectors = np.concatenate([self.bundle.pca.mean[None], self.bundle.pca.basis]).astype(np.float32)
        c = prt.pca_lighting_vectors(lighting, vectors, visibility_order=order,
                                     cosine_order=cosine_order).astype(np.float64)
        h = self.cosine_basis(cosine_order)
        w = np.concatenate([np.ones((len(h), 1)), self.pca_weights()], axis=1)
        return self.albedo / np.pi * np.einsum("pm,mkc,pk->pc", w, c, h)

    def sun_visibility(self, direction, window: str, source: str = "raw", order: int | None = None):
        """V(s) = Σ_i w_l v_i y_i(s) clamped to [0, 1] (renderer.h set_sun), from the raw
        visibility (cut to `order`) or the PCA reconstruction, unclamped and clamped."""
        if source == "raw":
            v = self.visibility()
            count = v.shape[1] if order is None else order * order
            v = v[:, :count]
        else:
            v = self.bundle.pca.mean[None].astype(np.float64) + self.pca_weights() @ self.bundle.pca.basis.astype(
                np.float64)
            count = v.shape[1]
        n = int(round(np.sqrt(count)))
        weights = np.repeat(prt.sh_window_weights(window, n), 2 * np.arange(n) + 1)
        y = prt.sh_evaluate(n, np.asarray(direction, np.float64)[None])[0]
        raw = v @ (weights * y)
        return raw, np.clip(raw, 0.0, 1.0)

    def sun(self, direction, irradiance, visibility, normals=None):
        """ρ/π E max(n·s, 0) [n_g·s > 0] V: the analytic sun's term, (pixels, 3)."""
        s = np.asarray(direction, np.float64)
        n = self.shading if normals is None else normals
        facing = np.maximum(n @ s, 0.0) * (self.geometric @ s > 0)
        return self.albedo / np.pi * np.asarray(irradiance, np.float64)[None] * (facing * visibility)[:, None]

    def unshadowed(self, lighting):
        return self.albedo / np.pi * (self.cosine_basis() @ lighting[:9].astype(np.float64))

    def ambient_occlusion(self, lighting):
        """AO x unshadowed: AO = clamp(1/π Σ_{k<9} v_k h_k(n_g), 0, 1) about the geometric normal."""
        h = prt.zonal_rotate(prt.clamped_cosine_zonal(3), self.geometric)
        v = self.visibility()
        terms = min(9, v.shape[1])
        occlusion = np.clip(np.einsum("pk,pk->p", v[:, :terms], h[:, :terms]) / np.pi, 0.0, 1.0)
        return occlusion[:, None] * self.unshadowed(lighting)

    def classic_prt(self, lh):
        """Ours with the geometric normal: the per-texel PRT the talk improves on."""
        values = self.lh_table(lh, normals=self.geometric)
        return self.albedo / np.pi * np.einsum("pi,pic->pc", self.visibility(), values)


OPEN_PLANE_RAYS = 256  # K of the open plane's bake


def cook_open_plane(directory, albedo: float, order: int, pca_components: int):
    """A 40 m square plane of one grey material, cooked into directory/plane.prtb: an
    unoccluded flat surface whose shading under uniform light L = 1 is exactly its albedo
    (∫ V H₃ = π over the upper hemisphere, the truncated cosine's integral)."""
    from prt.cook import cook

    manifest = directory / "plane.toml"
    manifest.write_text(f'[lightmap]\ntexels_per_metre = 4\n[visibility]\norder = {order}\n'
                        f'pca_components = {pca_components}\nraw = true\nrays_per_texel = {OPEN_PLANE_RAYS}\n'
                        '[[materials]]\n'
                        f'name = "m"\nalbedo = [{albedo}, {albedo}, {albedo}]\n'
                        '[[meshes]]\nprimitive = "plane"\nsize = [40.0, 40.0]\n')
    cook(manifest, directory / "plane.prtb")
    return directory / "plane.prtb"


def open_plane_tolerance(albedo: float) -> float:
    """How far the runtime's shading of that plane may be from its albedo: float16 storage of
    v (2^-11 relative on the terms, Σ|v_i LH_i| <= 2π) plus the bake's float32 accumulation
    of K terms in the four coefficients (DC and band 1) the plane's shading depends on, with
    10% margin."""
    return albedo / np.pi * (2.0 ** -11 * 2 * np.pi + OPEN_PLANE_RAYS * 2.0 ** -24 * 2 * np.pi * 1.1 * 4) + 1e-5


# The render tests' image size and view (tests/test_render.py).
RENDER_SIZE = (160, 120)


def sun_lighting(order, seed=0):
    """A positive sky with a Hann-windowed sun, order `order` RGB."""
    rng = np.random.default_rng(seed)
    sun = np.array([0.5, 0.75, 0.3])
    sun /= np.linalg.norm(sun)
    window = np.repeat(prt.sh_window_weights("hann", order), 2 * np.arange(order) + 1)
    lighting = np.outer(window * prt.sh_evaluate(order, sun[None])[0], [2.5, 2.3, 2.0])
    lighting[0] += np.sqrt(4 * np.pi) * np.array([0.3, 0.35, 0.45])
    lighting[1:4] += 0.05 * rng.normal(size=(3, 3))
    return lighting.astype(np.float32)


def setup_view(renderer, bundle_path, lighting):
    """Load the bundle, look at the render scene from its test camera, set the lighting."""
    renderer.load_bundle(str(bundle_path))
    renderer.set_camera(eye=(3.0, 2.4, 3.4), target=(0.0, 0.5, 0.0))
    renderer.set_lighting(lighting)
