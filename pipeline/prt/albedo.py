"""The diffuse reflectance of a scene's triangles (SceneAlbedo), for the Monte Carlo
reference's bounces (prt.ground_truth) and the indirect-light bake (prt.baker.bake_indirect):
each triangle's material colour times its sRGB albedo texture (pipeline/raytrace/include/
prt_raytrace/albedo.h does the lookup)."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .bundle import read_bundle

__all__ = ["SceneAlbedo", "bundle_albedo", "scene_albedo"]


@dataclass
class SceneAlbedo:
    """The diffuse reflectance of the traced triangles, for the bounces: triangle t has
    albedo colour[m] x texture (sRGB RGBA8, level 0, bilinear, repeating) at
    uvs x uv_transform[m, :2] + uv_transform[m, 2:], m = triangle_material[t]."""

    triangle_material: np.ndarray  # (T,) uint32
    colour: np.ndarray  # (M, 3) float32, linear, each in [0, 1]
    uv_transform: np.ndarray | None = None  # (M, 4) scale u, v, offset u, v
    texture: np.ndarray | None = None  # (M,) int32 index into textures or -1
    textures: tuple = ()  # (H, W, 4) uint8 each
    uvs: np.ndarray | None = None  # (V, 2) float32 material UVs

    @staticmethod
    def uniform(triangle_count: int, colour) -> SceneAlbedo:
        """One untextured colour on every triangle."""
        return SceneAlbedo(np.zeros(triangle_count, np.uint32),
                           np.asarray(colour, np.float32).reshape(1, 3) * np.ones((1, 3), np.float32))

    def arguments(self) -> dict:
        return {"triangle_material": np.asarray(self.triangle_material, np.uint32),
                "material_colour": np.asarray(self.colour, np.float32), "material_uv": self.uv_transform,
                "material_texture": self.texture, "textures": list(self.textures), "uvs": self.uvs}


def bundle_albedo(bundle) -> SceneAlbedo:
    """The SceneAlbedo of a Bundle's triangles, as its materials shade them."""
    triangle_material = np.zeros(len(bundle.indices), np.uint32)
    for submesh in bundle.submeshes:
        first = int(submesh["first_triangle"])
        triangle_material[first:first + int(submesh["triangle_count"])] = submesh["material"]
    materials = bundle.materials
    transform = np.concatenate([materials["uv_scale"], materials["uv_offset"]], axis=1).astype(np.float32)
    return SceneAlbedo(triangle_material, np.ascontiguousarray(materials["albedo"][:, :3], np.float32), transform,
                       np.asarray(materials["albedo_texture"], np.int32),
                       tuple(np.ascontiguousarray(t.levels[0]) for t in bundle.textures),
                       np.asarray(bundle.uv0, np.float32))


def scene_albedo(bundle_path: str | os.PathLike) -> SceneAlbedo:
    """The SceneAlbedo of a bundle file's triangles, as its materials shade them."""
    return bundle_albedo(read_bundle(bundle_path))
