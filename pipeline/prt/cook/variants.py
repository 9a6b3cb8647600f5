"""Variants of a scene manifest for sweeps and benchmarks: the parsed TOML with another
[visibility] table (and optionally another lightmap density or normal strength), written
next to the other variants with every relative path made absolute."""

from __future__ import annotations

import tomllib
from pathlib import Path

import tomli_w

from ..atomic import atomic_write_text


def _absolute(value: str, base: Path) -> str:
    return str((base / value).resolve())


def variant_data(scene: Path, order: int, components: int, rays_per_texel: int = 128, storage: str = "float16",
                 normal_strength: float | None = None, texels_per_metre: float | None = None,
                 indirect_bounces: int = 0) -> dict:
    """The manifest `scene` as parsed TOML, changed: a new [visibility] (seed 1; raw
    visibility only when there is no PCA), optionally [lightmap].texels_per_metre, every
    material's normal_strength and [indirect] with that many bounces (none: no [indirect]);
    mesh files and texture files absolute."""
    data = tomllib.loads(scene.read_text(encoding="utf-8"))
    data["visibility"] = {"order": order, "pca_components": components, "rays_per_texel": rays_per_texel, "seed": 1,
                          "storage": storage, "raw": components == 0}
    data.pop("indirect", None)
    if indirect_bounces:
        data["indirect"] = {"bounces": indirect_bounces}
    if texels_per_metre is not None:
        data.setdefault("lightmap", {})["texels_per_metre"] = texels_per_metre
    base = scene.resolve().parent
    for material in data.get("materials", []):
        if normal_strength is not None:
            material["normal_strength"] = normal_strength
        for key in ("albedo_texture", "normal_texture"):
            if isinstance(material.get(key), str):
                material[key] = _absolute(material[key], base)
    for mesh in data.get("meshes", []):
        if isinstance(mesh.get("file"), str):
            mesh["file"] = _absolute(mesh["file"], base)
    return data


def variant_manifest(scene: Path, directory: Path, order: int, components: int, rays_per_texel: int = 128,
                     storage: str = "float16", normal_strength: float | None = None,
                     texels_per_metre: float | None = None, indirect_bounces: int = 0) -> Path:
    """Write variant_data(...) to `directory` under a name that spells the settings; returns its path."""
    data = variant_data(scene, order, components, rays_per_texel, storage, normal_strength, texels_per_metre,
                        indirect_bounces)
    suffix = ("" if normal_strength is None else f"_n{normal_strength:g}") + (
        "" if texels_per_metre is None else f"_d{texels_per_metre:g}") + (
        f"_i{indirect_bounces}" if indirect_bounces else "")
    path = directory / f"{scene.stem}_{order}_{components}_{rays_per_texel}_{storage}{suffix}.toml"
    atomic_write_text(path, tomli_w.dumps(data))
    return path
