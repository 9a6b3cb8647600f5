"""CPU (float64) evaluation of what the renderer draws, from the same bundle data and the
renderer's debug attributes: the same bilinear visibility weights, the same normal-map
texel (mip level 0, bilinear, repeat), the same LH-table lookup; the render tests' size,
lighting and view. Used by test_render.py; the open plane (conftest.py's open_plane) with
its tolerance also by test_ground_truth.py."""

from __future__ import annotations

import copy

import numpy as np

import prt
from prt.bundle.mips import srgb_to_linear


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
        """Copies with the shading normal tilted by `angle` towards +-tangent and +-bitangent."""
        copies = []
        for axis in (self.tangent, -self.tangent, self.bitangent, -self.bitangent):
            other = copy.copy(self)
            tilted = self.shading + np.tan(angle) * axis
            other.shading = tilted / np.linalg.norm(tilted, axis=1, keepdims=True)
            copies.append(other)
        return copies

    def visibility(self):
        return uv_lookup(self.bundle.visibility.astype(np.float64), self.lightmap_uv, wrap=False)

    def pca_weights(self):
        return uv_lookup(self.bundle.pca.weights.astype(np.float64), self.lightmap_uv, wrap=False)

    def lh_table(self, renderer, table, normals=None):
        """LH at the shading normals (or `normals`) from the uploaded texture (height, width, N², 3)."""
        layers = renderer.lh_texture().astype(np.float64)  # (3 L, H, W, 4)
        count = table.visibility_order ** 2
        group = layers.shape[0] // 3
        per_colour = layers.reshape(3, group, *layers.shape[1:3], 4).transpose(2, 3, 1, 4, 0)
        values = per_colour.reshape(*layers.shape[1:3], group * 4, 3)[:, :, :count]
        normals = self.shading if normals is None else normals
        xy = table.lookup_coordinates(normals.astype(np.float32)).astype(np.float64)
        flat = values.reshape(*values.shape[:2], -1)
        return bilinear(flat, xy[:, 0], xy[:, 1], wrap=False).reshape(-1, count, 3)

    def cosine_basis(self, cosine_order=3):
        return prt.zonal_rotate(prt.clamped_cosine_zonal(cosine_order), self.shading)

    def raw(self, renderer, table):
        return self.albedo / np.pi * np.einsum("pi,pic->pc", self.visibility(), self.lh_table(renderer, table))

    def pca(self, lighting, order, cosine_order=3):
        vectors = np.concatenate([self.bundle.pca.mean[None], self.bundle.pca.basis]).astype(np.float32)
        c = prt.pca_lighting_vectors(lighting, vectors, visibility_order=order,
                                     cosine_order=cosine_order).astype(np.float64)
        h = self.cosine_basis(cosine_order)
        w = np.concatenate([np.ones((len(h), 1)), self.pca_weights()], axis=1)
        return self.albedo / np.pi * np.einsum("pm,mkc,pk->pc", w, c, h)

    def unshadowed(self, lighting):
        return self.albedo / np.pi * (self.cosine_basis() @ lighting[:9].astype(np.float64))

    def ambient_occlusion(self, lighting):
        """AO x unshadowed: AO = clamp(1/π Σ_{k<9} v_k h_k(n_g), 0, 1) about the geometric normal."""
        h = prt.zonal_rotate(prt.clamped_cosine_zonal(3), self.geometric)
        v = self.visibility()
        terms = min(9, v.shape[1])
        occlusion = np.clip(np.einsum("pk,pk->p", v[:, :terms], h[:, :terms]) / np.pi, 0.0, 1.0)
        return occlusion[:, None] * self.unshadowed(lighting)

    def classic_prt(self, renderer, table):
        """Ours with the geometric normal: the per-texel PRT the talk improves on."""
        lh = self.lh_table(renderer, table, normals=self.geometric)
        return self.albedo / np.pi * np.einsum("pi,pic->pc", self.visibility(), lh)


OPEN_PLANE_RAYS = 256  # K of the open plane's bake


def cook_open_plane(directory, albedo: float, order: int, pca_components: int):
    """A 40 m square plane of one grey material, cooked into directory/plane.prtb: an
    unoccluded flat surface whose shading under uniform light L = 1 is exactly its albedo
    (∫ V H₃ = π over the upper hemisphere, the truncated cosine's integral)."""
    from prt.cook import cook

    manifest = directory / "plane.toml"
    manifest.write_text(f'[lightmap]\ntexels_per_metre = 4\n[visibility]\norder = {order}\n'
                        f'pca_components = {pca_components}\nrays_per_texel = {OPEN_PLANE_RAYS}\n[[materials]]\n'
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
