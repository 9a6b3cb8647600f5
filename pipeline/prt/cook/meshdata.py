"""The mesh record every importer hands the cooker (geometry.py, gltf.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class MeshData:
    positions: np.ndarray            # (V, 3) float64, world space
    normals: np.ndarray              # (V, 3) float64, unit
    indices: np.ndarray              # (T, 3) int64
    uv0: np.ndarray | None = None    # (V, 2)
    uv1: np.ndarray | None = None    # (V, 2)
    tangents: np.ndarray | None = None  # (V, 4)
    degenerate_triangles: int = 0
    material: int | None = None      # glTF: the primitive's material index (None: no material)
    repaired_normals: int = 0        # zero-length normals recomputed (transformed())


def triangles_by_entry(entry: np.ndarray, count: int) -> list[np.ndarray]:
    """Triangle numbers of each manifest mesh entry 0..count-1 (`entry`: (T,) entry of each
    triangle), each in triangle order, found in one stable sort (not a scan per entry)."""
    order = np.argsort(entry, kind="stable")
    bounds = np.searchsorted(entry[order], np.arange(count + 1))
    return [order[bounds[number]:bounds[number + 1]] for number in range(count)]
