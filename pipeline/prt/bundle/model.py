"""In-memory form of a bundle: what the writer takes and the reader returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import format as fmt


class BundleError(ValueError):
    """A bundle that cannot be written or read, with the file and the reason."""


@dataclass
class Texture:
    """RGBA8 texture with its mip chain, level 0 first; each level (height, width, 4) uint8."""

    format: int
    levels: list[np.ndarray]

    @property
    def width(self) -> int:
        return int(self.levels[0].shape[1])

    @property
    def height(self) -> int:
        return int(self.levels[0].shape[0])


@dataclass
class PcaVisibility:
    """v(x) ≈ mean + Σ_m weights[..., m] basis[m]."""

    mean: np.ndarray      # (N²,) float32
    basis: np.ndarray     # (M, N²) float32
    weights: np.ndarray   # (H, W, M) float16; (P, H, W, M) for a paged lightmap

    @property
    def components(self) -> int:
        return int(self.basis.shape[0])


@dataclass
class Bundle:
    metadata: dict[str, Any]
    positions: np.ndarray           # (V, 3) float32
    normals: np.ndarray             # (V, 3) float32
    tangents: np.ndarray            # (V, 4) float32, w = handedness ±1
    uv0: np.ndarray                 # (V, 2) float32, material UVs
    uv1: np.ndarray                 # (V, 2) float32, lightmap UVs
    indices: np.ndarray             # (T, 3) uint32
    submeshes: np.ndarray           # structured, format.SUBMESH_RECORD
    materials: np.ndarray           # structured, format.MATERIAL_RECORD
    visibility_order: int
    validity: np.ndarray            # (H, W) bool; (P, H, W) for a paged lightmap
    visibility: np.ndarray | None = None   # (H, W, N²) float16 or float32; (P, H, W, N²) paged
    pca: PcaVisibility | None = None
    textures: list[Texture] = field(default_factory=list)
    page: np.ndarray | None = None  # (V,) uint16 lightmap page of each vertex; None: one page (format 1.0)

    @property
    def lightmap_size(self) -> tuple[int, int]:
        """(width, height) of a page, in texels."""
        return int(self.validity.shape[-1]), int(self.validity.shape[-2])

    @property
    def pages(self) -> int:
        return 1 if self.page is None else int(self.validity.shape[0])


def submesh_records(submeshes: list[tuple[int, int, int]]) -> np.ndarray:
    """[(first_triangle, triangle_count, material), ...] -> records."""
    records = np.zeros(len(submeshes), dtype=fmt.SUBMESH_RECORD)
    for record, (first, count, material) in zip(records, submeshes):
        record["first_triangle"], record["triangle_count"], record["material"] = first, count, material
    return records


def material_record(albedo=(1.0, 1.0, 1.0, 1.0), uv_scale=(1.0, 1.0), uv_offset=(0.0, 0.0), albedo_texture=-1,
                    normal_texture=-1, normal_strength=1.0) -> np.ndarray:
    record = np.zeros((), dtype=fmt.MATERIAL_RECORD)
    record["albedo"], record["uv_scale"], record["uv_offset"] = albedo, uv_scale, uv_offset
    record["albedo_texture"], record["normal_texture"] = albedo_texture, normal_texture
    record["normal_strength"] = normal_strength
    return record
