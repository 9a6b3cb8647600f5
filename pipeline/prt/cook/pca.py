"""PCA of baked visibility over valid texels: v(x) ≈ mean + Σ_m w_m(x) basis_m.

Float64, BLAS pinned to one thread (threadpoolctl) so that the reductions, and hence the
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
    weights: np.ndarray          # (..., M) float64 over coefficients' leading axes (H, W) or (P, H, W)
    captured_variance: list      # fraction of the total variance kept by the first m components, m = 1..N²
    reconstruction_rmse: list    # RMS error over valid texels with the first m components, m = 1..N²


def visibility_pca(coefficients: np.ndarray, validity: np.ndarray, components: int) -> PcaResult:
    *texel_shape, count = coefficients.shape
    with threadpool_limits(limits=1):
        samples = coefficients[validity].astype(np.float64)
        if len(samples) == 0:
            raise ValueError("PCA needs at least one valid texel")
        mean = samples.mean(axis=0)
        centred = samples - mean
        covariance = centred.T @ centred / len(samples)
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)
        order = np.argsort(eigenvalues)[::-1]
        eigenvalues = np.maximum(eigenvalues[order], 0.0)
        basis = eigenvectors[:, order].T
        largest = np.argmax(np.abs(basis), axis=1)
        basis *= np.sign(basis[np.arange(count), largest])[:, None]
        total = eigenvalues.sum()
        captured = (np.cumsum(eigenvalues) / total).tolist() if total > 0 else [1.0] * count
        projected = centred @ basis.T
        rmse = []
        for m in range(1, count + 1):
            residual = centred - projected[:, :m] @ basis[:m]
            rmse.append(float(np.sqrt(np.mean(residual ** 2))))
        weights = (coefficients.reshape(-1, count).astype(np.float64) - mean) @ basis[:components].T
    return PcaResult(mean, basis[:components], weights.reshape(*texel_shape, components), captured, rmse)
