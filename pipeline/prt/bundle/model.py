"""In-memory form of a bundle: what the writer takes and the reader returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import format as fmt


class BundleError(ValueError):
    """A bundle that cannot be written or read, with the file and the reason."""


class PagedArray:
    """A (P, ...) array kept one page at a time: page(i) loads or computes page i (a lightmap
    page's visibility, which the cooker keeps in its stage cache from the moment the page's
    bake ends), so a level's pages are never in memory together. The writer streams it into
    its chunk page by page; whatever needs the whole array takes np.asarray of it (every page
    at once)."""

    def __init__(self, pages: int, page_shape: tuple, dtype, load):
        self.pages, self.page_shape, self.dtype, self._load = int(pages), tuple(page_shape), np.dtype(dtype), load
        self.converted_from = None  # set by astype: the pages before conversion (which the writer converts by layers)

    @property
    def shape(self) -> tuple:
        return (self.pages, *self.page_shape)

    @property
    def ndim(self) -> int:
        return 1 + len(self.page_shape)

    def page(self, number: int) -> np.ndarray:
        values = np.asarray(self._load(number))
        if values.shape != self.page_shape or values.dtype != self.dtype:
            raise BundleError(f"page {number} is {values.dtype.name} {values.shape}, "
                              f"not {self.dtype.name} {self.page_shape}")
        return values

    def map(self, function, page_shape: tuple, dtype) -> PagedArray:
        """Each page passed through `function` as it is read (a page of `page_shape` and
        `dtype`, which page() checks)."""
        return PagedArray(self.pages, page_shape, dtype, lambda number: function(self.page(number)))

    def astype(self, dtype) -> PagedArray:
        """The same pages converted as each is read."""
        dtype = np.dtype(dtype)
        if dtype == self.dtype:
            return self
        converted = self.map(lambda values: values.astype(dtype), self.page_shape, dtype)
        converted.converted_from = self
        return converted

    def __array__(self, dtype=None, copy=None):
        whole = np.empty(self.shape, self.dtype)
        for number in range(self.pages):
            whole[number] = self.page(number)
        return whole if dtype is None else whole.astype(dtype, copy=False)

    def __getitem__(self, index):
        return np.asarray(self)[index]

    def reshape(self, *shape):
        return np.asarray(self).reshape(*shape)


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
class ClusteredPcaVisibility:
    """Clustered PCA (CPCA): a texel x of cluster k = clusters[x] reconstructs as
    v(x) ≈ means[k] + Σ_m weights[x, m] bases[k, m]."""

    means: np.ndarray     # (K, N²) float32
    bases: np.ndarray     # (K, M, N²) float32
    weights: np.ndarray   # (P, H, W, M) float16
    clusters: np.ndarray  # (P, H, W) uint8, each < K

    @property
    def components(self) -> int:
        return int(self.bases.shape[1])

    @property
    def cluster_count(self) -> int:
        return int(self.means.shape[0])

    def reconstruct(self) -> np.ndarray:
        """(P, H, W, N²) float64 visibility, texel by texel from its own cluster."""
        weights = self.weights.astype(np.float64)
        means, bases = self.means.astype(np.float64), self.bases.astype(np.float64)
        clusters = self.clusters.astype(np.intp)
        return means[clusters] + np.einsum("...m,...mi->...i", weights, bases[clusters])


@dataclass
class RepresentationSet:
    """One lightmap of a bundle with representation sets (format 1.2): the submeshes that
    name it draw with its representation. Kind "none" has no texels (unshadowed); kind
    "vertex" (format 1.5) has no texels either but a visibility vector per vertex of a range of
    the bundle's vertices, interpolated across each triangle."""

    kind: str                              # "raw", "pca", "cpca", "none" or "vertex"
    visibility_order: int = 0              # N (0 for none)
    validity: np.ndarray | None = None     # (P, H, W) bool; None for none and vertex
    visibility: np.ndarray | None = None   # raw: (P, H, W, N²), vertex: (C, N²); float16 or float32
    pca: PcaVisibility | ClusteredPcaVisibility | None = None  # pca, cpca: weights (P, H, W, M)
    first_vertex: int = 0                  # vertex (format 1.5): its C vertices are first_vertex.. + C - 1

    @property
    def vertex_count(self) -> int:
        return int(len(self.visibility)) if self.kind == "vertex" else 0

    @property
    def lightmap_size(self) -> tuple[int, int]:
        return (0, 0) if self.validity is None else (int(self.validity.shape[2]), int(self.validity.shape[1]))

    @property
    def pages(self) -> int:
        return 0 if self.validity is None else int(self.validity.shape[0])

    @property
    def components(self) -> int:
        return self.pca.components if self.pca is not None else 0

    @property
    def clusters(self) -> int:
        return self.pca.cluster_count if self.kind == "cpca" else 0

    def bytes_per_texel(self, raw_bytes: int = 2) -> int:
        """Visibility bytes per lightmap texel as stored (layers of four; CPCA adds its
        one-byte cluster number), mask excluded."""
        if self.kind == "raw":
            return 4 * ((self.visibility_order ** 2 + 3) // 4) * raw_bytes
        if self.kind in ("pca", "cpca"):
            return 4 * ((self.components + 3) // 4) * 2 + (self.kind == "cpca")
        return 0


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
    visibility_order: int           # with representation sets: the largest order of the sets (0: all none)
    validity: np.ndarray | None     # (H, W) bool; (P, H, W) for a paged lightmap; None with representation sets
    visibility: np.ndarray | PagedArray | None = None   # (H, W, N²) float16 or float32; (P, H, W, N²) paged
    pca: PcaVisibility | None = None
    textures: list[Texture] = field(default_factory=list)
    page: np.ndarray | None = None  # (V,) uint16 lightmap page of each vertex (of its set, with sets); None: one page
    representation_sets: list[RepresentationSet] | None = None  # format 1.2: the submeshes' lightmaps
    indirect: np.ndarray | None = None  # (H, W, 3, 9) float16: bounced-light transfer (format 1.3, INDT); unpaged only
    # or the transfer PCA-compressed (INDM, INDB, INDW): mean (27,), basis (M, 27) float32, weights (H, W, M) float16
    indirect_pca: PcaVisibility | None = None

    @property
    def lightmap_size(self) -> tuple[int, int]:
        """(width, height) of a page, in texels ((0, 0) with representation sets: see each set)."""
        if self.validity is None:
            return 0, 0
        return int(self.validity.shape[-1]), int(self.validity.shape[-2])

    @property
    def pages(self) -> int:
        if self.representation_sets is not None:
            return max([s.pages for s in self.representation_sets] + [1])
        return 1 if self.page is None else int(self.validity.shape[0])


def submesh_records(submeshes: list[tuple]) -> np.ndarray:
    """[(first_triangle, triangle_count, material[, representation set]), ...] -> records."""
    records = np.zeros(len(submeshes), dtype=fmt.SUBMESH_RECORD)
    for record, (first, count, material, *representation) in zip(records, submeshes):
        record["first_triangle"], record["triangle_count"], record["material"] = first, count, material
        record["representation_set"] = representation[0] if representation else 0
    return records


def material_record(albedo=(1.0, 1.0, 1.0, 1.0), uv_scale=(1.0, 1.0), uv_offset=(0.0, 0.0), albedo_texture=-1,
                    normal_texture=-1, normal_strength=1.0) -> np.ndarray:
    record = np.zeros((), dtype=fmt.MATERIAL_RECORD)
    record["albedo"], record["uv_scale"], record["uv_offset"] = albedo, uv_scale, uv_offset
    record["albedo_texture"], record["normal_texture"] = albedo_texture, normal_texture
    record["normal_strength"] = normal_strength
    return record
