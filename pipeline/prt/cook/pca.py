"""PCA of baked visibility over valid texels: v(x) ≈ mean + Σ_m w_m(x) basis_m.

Float64 accumulations over blocks of texels (the level is never held in float64), BLAS
pinned to one thread (threadpoolctl) so that the reductions, and hence the
bytes of the bundle, do not depend on the machine's thread count. The basis comes from
the eigendecomposition of the N² x N² covariance (numpy.linalg.eigh), components sorted
by decreasing variance, each sign fixed so that its largest-magnitude entry is positive."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits


@dataclass
class PcaResult:
    mean: np.ndarray             # (N²,) float64
    basis: np.ndarray            # (M, N²) float64
    weights: np.ndarray          # (..., M) over coefficients' leading axes (H, W) or (P, H, W), weights_dtype
    captured_variance: list      # fraction of the total variance kept by the first m components, m = 1..N²
    reconstruction_rmse: list    # RMS error over valid texels with the first m components, m = 1..N²


TEXELS_PER_BLOCK = 1 << 16  # the level is read in blocks of texels: float64 only per block


def visibility_pca(coefficients: np.ndarray, validity: np.ndarray, components: int,
                   weights_dtype=np.float64) -> PcaResult:
    """PCA over the valid texels of `coefficients` (..., N²) (one page (H, W, N²) or pages
    (P, H, W, N²)), streamed in blocks of TEXELS_PER_BLOCK texels so that the level is never
    held in float64: a pass for the mean, a pass for the covariance (both accumulated in
    float64, blocks in a fixed order, so the result does not depend on the machine), then
    the weights block by block, stored as `weights_dtype` (the cooker asks for float16,
    the bundle's). The reconstruction RMSE with the first m components follows from the
    discarded eigenvalues: mean over samples and coefficients of the residual² =
    Σ_{k>m} λ_k / N²."""
    *texel_shape, count = coefficients.shape
    flat = coefficients.reshape(-1, count)
    valid = np.asarray(validity).reshape(-1)
    blocks = range(0, len(flat), TEXELS_PER_BLOCK)

    def valid_block(start: int) -> np.ndarray:
        end = start + TEXELS_PER_BLOCK
        return flat[start:end][valid[start:end]].astype(np.float64)

    samples = int(valid.sum())
    if samples == 0:
        raise ValueError("PCA needs at least one valid texel")
    with threadpool_limits(limits=1):
        total = np.zeros(count)
        for start in blocks:
            total += valid_block(start).sum(axis=0)
        mean = total / samples
        covariance = np.zeros((count, count))
        for start in blocks:
            centred = valid_block(start) - mean
            covariance += centred.T @ centred
        covariance /= samples
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)
        order = np.argsort(eigenvalues)[::-1]
        eigenvalues = np.maximum(eigenvalues[order], 0.0)
        basis = eigenvectors[:, order].T
        largest = np.argmax(np.abs(basis), axis=1)
        basis *= np.sign(basis[np.arange(count), largest])[:, None]
        total_variance = eigenvalues.sum()
        captured = (np.cumsum(eigenvalues) / total_variance).tolist() if total_variance > 0 else [1.0] * count
        discarded = np.concatenate([np.cumsum(eigenvalues[::-1])[::-1][1:], [0.0]])  # Σ_{k>m} λ_k, m = 1..N²
        rmse = [float(np.sqrt(max(value, 0.0) / count)) for value in discarded]
        weights = np.empty((len(flat), components), weights_dtype)
        for start in blocks:
            block = flat[start:start + TEXELS_PER_BLOCK].astype(np.float64) - mean
            weights[start:start + TEXELS_PER_BLOCK] = block @ basis[:components].T
    return PcaResult(mean, basis[:components], weights.reshape(*texel_shape, components), captured, rmse)
