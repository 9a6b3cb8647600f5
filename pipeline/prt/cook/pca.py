"""PCA of baked visibility over valid texels: v(x) ≈ mean + Σ_m w_m(x) basis_m.

Float64 accumulations over blocks of texels (the level is never held in float64; a paged
bake's pages are read one at a time, and never held together), BLAS
pinned to one thread (threadpoolctl) so that the reductions, and hence the
bytes of the bundle, do not depend on the machine's thread count. The basis comes from
the eigendecomposition of the N² x N² covariance (numpy.linalg.eigh), components sorted
by decreasing variance, each sign fixed so that its largest-magnitude entry is positive."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from ..bundle import PagedArray


@dataclass
class PcaResult:
    mean: np.ndarray             # (N²,) float64
    basis: np.ndarray            # (M, N²) float64
    weights: np.ndarray          # (..., M) over coefficients' leading axes (H, W) or (P, H, W), weights_dtype
    captured_variance: list      # fraction of the total variance kept by the first m components, m = 1..N²
    reconstruction_rmse: list    # RMS error over valid texels with the first m components, m = 1..N²


TEXELS_PER_BLOCK = 1 << 16  # the level is read in blocks of texels: float64 only per block


class _Texels:
    """Coefficients (..., N²) as rows of texels (texels, N²): a NumPy array, or a PagedArray
    read a page at a time, in the same row order. The blocks are the same rows either way (a
    block may straddle two pages), so every sum, and hence every byte of the result, is that
    of the whole array. A paged array's blocks are copies, and each page is let go before
    the next is read, so one page is in memory however the blocks are held."""

    def __init__(self, coefficients):
        *shape, self.count = coefficients.shape
        self.shape = tuple(shape)
        self._coefficients = coefficients
        self._paged = isinstance(coefficients, PagedArray)
        self._pages = coefficients.pages if self._paged else 1

    def _page(self, number: int) -> np.ndarray:
        if self._paged:
            return self._coefficients.page(number).reshape(-1, self.count)
        return self._coefficients.reshape(-1, self.count)

    def blocks(self):
        """(first row, rows) for consecutive blocks of TEXELS_PER_BLOCK rows (the last one shorter)."""
        first, carried = 0, None
        for number in range(self._pages):
            rows = self._page(number)
            taken = 0
            if carried is not None:  # a block begun on the page before
                taken = min(TEXELS_PER_BLOCK - len(carried), len(rows))
                carried = np.concatenate([carried, rows[:taken]])
                if len(carried) == TEXELS_PER_BLOCK:
                    yield first, carried
                    first, carried = first + TEXELS_PER_BLOCK, None
            while len(rows) - taken >= TEXELS_PER_BLOCK:
                end = taken + TEXELS_PER_BLOCK
                yield first, rows[taken:end].copy() if self._paged else rows[taken:end]
                first, taken = first + TEXELS_PER_BLOCK, end
            if taken < len(rows):
                carried = rows[taken:].copy()
            del rows
        if carried is not None:
            yield first, carried

    def take(self, rows: np.ndarray) -> np.ndarray:
        """The rows at ascending indices `rows`."""
        if not self._paged:
            return self._page(0)[rows]
        per_page = math.prod(self._coefficients.page_shape[:-1])
        taken = []
        for number in range(self._pages):
            mine = rows[(rows >= number * per_page) & (rows < (number + 1) * per_page)]
            if len(mine):
                taken.append(self._page(number)[mine - number * per_page])
        return np.concatenate(taken) if taken else np.empty((0, self.count), self._coefficients.dtype)


def visibility_pca(coefficients: np.ndarray, validity: np.ndarray, components: int,
                   weights_dtype=np.float64) -> PcaResult:
    """PCA over the valid texels of `coefficients` (..., N²) (one page (H, W, N²) or pages
    (P, H, W, N²), a NumPy array or a PagedArray), streamed in blocks of TEXELS_PER_BLOCK
    texels so that the level is never held in float64: a pass for the mean, a pass for the
    covariance (both accumulated in float64, blocks in a fixed order, so the result does
    not depend on the machine), then the weights block by block, stored as `weights_dtype`
    (the cooker asks for float16, the bundle's). The reconstruction RMSE with the first m
    components follows from the discarded eigenvalues: mean over samples and coefficients
    of the residual² = Σ_{k>m} λ_k / N²."""
    texels = _Texels(coefficients)
    count = texels.count
    valid = np.asarray(validity).reshape(-1)

    def valid_blocks():
        for first, block in texels.blocks():
            yield block[valid[first:first + len(block)]].astype(np.float64)

    samples = int(valid.sum())
    if samples == 0:
        raise ValueError("PCA needs at least one valid texel")
    with threadpool_limits(limits=1):
        total = np.zeros(count)
        for block in valid_blocks():
            total += block.sum(axis=0)
        mean = total / samples
        covariance = np.zeros((count, count))
        for block in valid_blocks():
            centred = block - mean
            covariance += centred.T @ centred
        covariance /= samples
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)
        order = np.argsort(eigenvalues)[::-1]
        eigenvalues = np.maximum(eigenvalues[order], 0.0)
        basis = _signed(eigenvectors[:, order].T)
        total_variance = eigenvalues.sum()
        captured = (np.cumsum(eigenvalues) / total_variance).tolist() if total_variance > 0 else [1.0] * count
        discarded = np.concatenate([np.cumsum(eigenvalues[::-1])[::-1][1:], [0.0]])  # Σ_{k>m} λ_k, m = 1..N²
        rmse = [float(np.sqrt(max(value, 0.0) / count)) for value in discarded]
        weights = np.empty((len(valid), components), weights_dtype)
        for first, block in texels.blocks():
            weights[first:first + len(block)] = (block.astype(np.float64) - mean) @ basis[:components].T
    return PcaResult(mean, basis[:components], weights.reshape(*texels.shape, components), captured, rmse)


@dataclass
class CpcaResult:
    means: np.ndarray            # (K, N²) float64
    bases: np.ndarray            # (K, M, N²) float64, rows orthonormal within a cluster
    weights: np.ndarray          # (..., M) over coefficients' leading axes, weights_dtype
    clusters: np.ndarray         # (...) uint8: each texel's cluster, < K
    rmse: float                  # RMS error over valid texels and coefficients, with the stored weights
    texels_per_cluster: list     # valid texels of each cluster


CPCA_REFINEMENTS = 4       # rounds of refit-then-reassign after the k-means start
CPCA_START_SAMPLES = 1 << 16  # valid texels, evenly strided, that the k-means start runs on


def visibility_cpca(coefficients: np.ndarray, validity: np.ndarray, clusters: int, components: int,
                    weights_dtype=np.float16, refinements: int = CPCA_REFINEMENTS) -> CpcaResult:
    """Clustered PCA of `coefficients` (..., N²) (Sloan, Hall, Hart and Snyder, "Clustered
    principal components for precomputed radiance transfer", SIGGRAPH 2003): each texel x
    of cluster k reconstructs as mean_k + Σ_m w_m(x) basis_k,m.

    The start is representation.sample_cpca (k-means from a deterministic farthest-point
    seeding, then each cluster's PCA) on at most CPCA_START_SAMPLES valid texels taken at an
    even stride. Then `refinements` rounds of: every texel to the cluster whose M-component
    projection leaves the least residual, |x - mean_k|² - |B_k (x - mean_k)|²; each cluster
    refitted (mean and covariance of its valid members, accumulated in float64 block by
    block in a fixed order, BLAS on one thread: the same bytes on every machine). A last
    assignment gives the clusters and the weights, stored as `weights_dtype`. Texels the bake
    left invalid (dilated) take the cluster that reconstructs them best, as valid ones do.
    Clusters that end empty are dropped, so K may come out below `clusters` (never 0)."""
    from .representation import sample_cpca

    texels = _Texels(coefficients)
    count = texels.count
    valid = np.asarray(validity).reshape(-1).astype(bool)
    samples = int(valid.sum())
    if samples == 0:
        raise ValueError("CPCA needs at least one valid texel")
    if not 1 <= clusters <= 256 or not 1 <= components <= count:
        raise ValueError(f"CPCA of {clusters} clusters x {components} components of {count} coefficients")
    with threadpool_limits(limits=1):
        valid_rows = np.flatnonzero(valid)
        start = texels.take(valid_rows[::max(1, samples // CPCA_START_SAMPLES)]).astype(np.float64)
        pairs = sample_cpca(start, int(round(math.sqrt(count))), clusters)
        means = np.array([mean for mean, _ in pairs])
        bases = np.array([_signed(rows[:components]) for _, rows in pairs])

        def assign(block: np.ndarray) -> np.ndarray:
            residual = np.empty((len(block), len(means)))
            for k in range(len(means)):
                centred = block - means[k]
                projected = centred @ bases[k].T
                residual[:, k] = (centred ** 2).sum(axis=1) - (projected ** 2).sum(axis=1)
            return np.argmin(residual, axis=1)

        for _ in range(refinements):
            totals = np.zeros((len(means), count))
            products = np.zeros((len(means), count, count))
            members = np.zeros(len(means), np.int64)
            for first, rows in texels.blocks():
                block = rows[valid[first:first + len(rows)]].astype(np.float64)
                member = assign(block)
                for k in range(len(means)):
                    mine = block[member == k]
                    members[k] += len(mine)
                    totals[k] += mine.sum(axis=0)
                    products[k] += mine.T @ mine
            kept = np.flatnonzero(members > 0)
            means = totals[kept] / members[kept, None]
            covariances = products[kept] / members[kept, None, None] - means[:, :, None] * means[:, None, :]
            refitted = []
            for covariance in covariances:
                eigenvalues, eigenvectors = np.linalg.eigh(covariance)
                refitted.append(_signed(eigenvectors[:, np.argsort(eigenvalues)[::-1]].T[:components]))
            bases = np.array(refitted)
        assigned = np.empty(len(valid), np.int64)

        def assign_all() -> None:
            for first, rows in texels.blocks():
                assigned[first:first + len(rows)] = assign(rows.astype(np.float64))

        assign_all()
        used = np.unique(assigned[valid])
        if len(used) < len(means):  # a cluster no valid texel chose: drop it, renumber the rest
            means, bases = means[used], bases[used]
            assign_all()
        weights = np.empty((len(valid), components), weights_dtype)
        squared, per_cluster = 0.0, np.zeros(len(means), np.int64)
        for first, rows in texels.blocks():
            block = rows.astype(np.float64)
            member = assigned[first:first + len(rows)]
            centred = block - means[member]
            stored = np.einsum("ti,tmi->tm", centred, bases[member]).astype(weights_dtype)
            weights[first:first + TEXELS_PER_BLOCK] = stored
            rebuilt = means[member] + np.einsum("tm,tmi->ti", stored.astype(np.float64), bases[member])
            mask = valid[first:first + TEXELS_PER_BLOCK]
            squared += float(((rebuilt - block)[mask] ** 2).sum())
            per_cluster += np.bincount(member[mask], minlength=len(means))
    return CpcaResult(means, bases, weights.reshape(*texels.shape, components),
                      assigned.reshape(texels.shape).astype(np.uint8), math.sqrt(squared / (samples * count)),
                      per_cluster.tolist())


def _signed(rows: np.ndarray) -> np.ndarray:
    """Basis rows with each one's largest-magnitude entry positive (eigh leaves the sign to
    the LAPACK build)."""
    largest = np.argmax(np.abs(rows), axis=1)
    return rows * np.sign(rows[np.arange(len(rows)), largest])[:, None]
