"""PCA of baked visibility (prt.cook.pca.visibility_pca) on synthetic visibility with a
known spectrum: the covariance of the valid texels is Q diag(λ) Qᵀ by construction (a
random rotation Q, distinct λ), the data are rounded to float32 as the baker's are, and
invalid texels hold values far from the valid ones.

- components come out in decreasing captured variance, and the first M capture as much as
  the best M of the full basis and as the top M eigenvalues of numpy.linalg.eigh / the
  singular values of numpy.linalg.svd of the same centred data;
- the basis is orthonormal, each vector's largest-magnitude entry positive;
- the reconstruction error with M components is the sum of the discarded eigenvalues, and
  the reported captured variance and RMSE agree with it;
- invalid texels do not enter the mean or the basis, but get weights (their projection).

Tolerances. float64 (the function's and the test's own arithmetic): a covariance entry is a
sum of S products, and eigh is backward stable (error ≲ n ε ‖C‖ with n = N² for n x n), so
eigenvalues and captured variances agree to TOL64 = (S + n²) ε64 trace(C), ε64 = 2^-53,
which is below 1e-12 here. Against the designed spectrum the data's float32 rounding
E (|E_ij| <= u |X_ij|, u = 2^-24) moves the covariance by at most
δ = (2 ‖X_c‖₂ ‖E‖_F + ‖E‖_F²) / S with ‖E‖_F <= u ‖X‖_F, so by Weyl's inequality each
eigenvalue moves by at most δ (about 2e-7 here, well below the spectrum's smallest gap)."""

import numpy as np
import pytest

from prt.cook.pca import visibility_pca

SIZE = (64, 64)
EPS64 = 2.0 ** -53
U32 = 2.0 ** -24


def synthetic(order, seed=0, invalid_fraction=0.3):
    """(coefficients (H, W, n) float32, validity (H, W), designed spectrum λ (descending),
    float32 rounding bound δ of the valid texels' covariance eigenvalues)."""
    n = order * order
    rng = np.random.default_rng(seed)
    validity = rng.random(SIZE) >= invalid_fraction
    count = int(validity.sum())
    spectrum = 0.8 / (1.0 + np.arange(n)) ** 2  # distinct; smallest gap 0.8 (1/(n-1)² - 1/n²)
    rotation, r = np.linalg.qr(rng.normal(size=(n, n)))
    rotation *= np.sign(np.diag(r))
    # scores with zero mean and identity covariance over the valid texels (up to rounding):
    # orthonormal columns spanning centred Gaussian columns, hence orthogonal to (1, ..., 1)
    gaussian = rng.normal(size=(count, n))
    scores = np.linalg.qr(gaussian - gaussian.mean(axis=0))[0] * np.sqrt(count)
    mean = np.concatenate([[1.2], 0.4 * rng.normal(size=n - 1)])
    valid = mean + (scores * np.sqrt(spectrum)) @ rotation.T
    coefficients = np.empty((*SIZE, n))
    coefficients[validity] = valid
    # invalid texels (inside solids, dilated): far from the valid ones, with their own structure
    coefficients[~validity] = 30.0 + 5.0 * rng.normal(size=((~validity).sum(), n))
    coefficients = coefficients.astype(np.float32)
    x = coefficients[validity].astype(np.float64)
    centred_norm = np.sqrt(count * spectrum[0])  # ‖X_c‖₂ of the float64 data
    rounding = U32 * np.linalg.norm(x)            # ‖E‖_F bound
    delta = (2 * centred_norm * rounding + rounding ** 2) / count
    return coefficients, validity, spectrum, delta


def reference_spectrum(coefficients, validity):
    """Eigenvalues (descending) of the valid texels' covariance, from numpy.linalg.eigh and
    from numpy.linalg.svd of the centred data, the covariance itself and TOL64."""
    x = coefficients[validity].astype(np.float64)
    centred = x - x.mean(axis=0)
    covariance = centred.T @ centred / len(x)
    eigenvalues = np.linalg.eigh(covariance)[0][::-1]
    singular = np.linalg.svd(centred, compute_uv=False) ** 2 / len(x)
    n = x.shape[1]
    tolerance = (len(x) + n * n) * EPS64 * np.trace(covariance)
    return eigenvalues, singular, covariance, tolerance


@pytest.mark.parametrize("order", [4, 6])
def test_components_are_sorted_by_captured_variance(order):
    """The full basis (M = N²) comes out in decreasing variance of the weights over the valid
    texels; each variance is the matching eigenvalue of the test's own eigh (within TOL64)
    and of the designed spectrum (within the float32 Weyl bound δ), and captured_variance is
    their normalised cumulative sum."""
    coefficients, validity, spectrum, delta = synthetic(order)
    eigenvalues, _, _, tolerance = reference_spectrum(coefficients, validity)
    result = visibility_pca(coefficients, validity, order * order)
    weights = result.weights[validity]
    assert np.abs(weights.mean(axis=0)).max() <= 1e-12  # centred: the variance is the mean square
    variance = np.mean(weights ** 2, axis=0)
    assert np.all(np.diff(variance) < 0), variance
    assert np.abs(variance - eigenvalues).max() <= tolerance
    assert np.abs(variance - spectrum).max() <= delta + tolerance
    np.testing.assert_allclose(result.captured_variance, np.cumsum(eigenvalues) / eigenvalues.sum(),
                               rtol=0, atol=tolerance / eigenvalues.sum())


@pytest.mark.parametrize("order", [4, 6])
def test_first_components_capture_the_most_variance(order):
    """For every M, the variance captured by the first M components is at least that of any
    other M components of the full basis (the best M-subset: the M largest), equals the sum
    of the M largest eigenvalues of numpy.linalg.eigh and of the squared singular values of
    numpy.linalg.svd (/S) of the same centred data, and is at least that of random
    M-dimensional subspaces (Ky Fan), all within TOL64."""
    coefficients, validity, _, _ = synthetic(order, seed=1)
    eigenvalues, singular, covariance, tolerance = reference_spectrum(coefficients, validity)
    n = order * order
    basis = visibility_pca(coefficients, validity, n).basis
    variance = np.einsum("mi,ij,mj->m", basis, covariance, basis)  # captured by each component
    best = np.sort(variance)[::-1]
    rng = np.random.default_rng(2)
    for m in range(1, n + 1):
        first = variance[:m].sum()
        assert first >= best[:m].sum() - tolerance, m
        assert abs(first - eigenvalues[:m].sum()) <= tolerance, m
        assert abs(first - singular[:m].sum()) <= tolerance, m
        subspace, _ = np.linalg.qr(rng.normal(size=(n, m)))
        assert first >= np.trace(subspace.T @ covariance @ subspace) - tolerance, m


@pytest.mark.parametrize("order", [4, 6])
def test_basis_is_orthonormal(order):
    """B Bᵀ = I for the returned M x N² basis within float64 rounding (Householder/QR
    eigenvectors are orthonormal to O(n ε), taken as n² ε64), and within 2u + that after the
    float32 rounding the bundle stores; each vector's largest-magnitude entry is positive."""
    coefficients, validity, _, _ = synthetic(order, seed=3)
    n = order * order
    for components in (n // 3, n):
        basis = visibility_pca(coefficients, validity, components).basis
        assert basis.shape == (components, n)
        gram_error = np.abs(basis @ basis.T - np.eye(components)).max()
        assert gram_error <= n * n * EPS64, gram_error
        stored = basis.astype(np.float32).astype(np.float64)
        assert np.abs(stored @ stored.T - np.eye(components)).max() <= 2 * U32 + n * n * EPS64
        largest = basis[np.arange(components), np.argmax(np.abs(basis), axis=1)]
        assert np.all(largest > 0)


@pytest.mark.parametrize("order", [4, 6])
def test_reconstruction_error_is_the_sum_of_discarded_eigenvalues(order):
    """With M components, the mean squared residual of mean + weights · basis over the valid
    texels (summed over the N² coefficients) equals Σ_{k>=M} λ_k: of the test's eigh within
    TOL64, of the designed spectrum within (N² - M) δ (float32 rounding of the data, Weyl);
    reconstruction_rmse[M - 1]² · N² (an RMS over texels and coefficients) is the same."""
    coefficients, validity, spectrum, delta = synthetic(order, seed=4)
    eigenvalues, _, _, tolerance = reference_spectrum(coefficients, validity)
    n = order * order
    x = coefficients[validity].astype(np.float64)
    for components in (1, n // 4, n // 2, n - 1):
        result = visibility_pca(coefficients, validity, components)
        residual = x - (result.mean + result.weights[validity] @ result.basis)
        error = np.sum(residual ** 2) / len(x)
        discarded = eigenvalues[components:].sum()
        assert abs(error - discarded) <= tolerance, (components, error, discarded)
        assert abs(error - spectrum[components:].sum()) <= (n - components) * delta + tolerance, components
        assert abs(result.reconstruction_rmse[components - 1] ** 2 * n - discarded) <= tolerance, components
    assert result.reconstruction_rmse[-1] ** 2 * n <= tolerance  # all N² components: exact


def test_invalid_texels_are_left_out_of_the_fit_but_get_weights():
    """Only valid texels enter the mean and the basis: they equal the PCA of the valid texels
    alone (within TOL64), and the mean is theirs, although the invalid texels (30 % of them,
    around 30 instead of about 1) would dominate both; every texel, invalid ones included,
    gets the weights (v - mean) · basisᵀ (an N²-term float64 dot product on both sides, so
    they differ by at most 2 N² ε64 Σ |v - mean| |b|). The mean of S values is good to
    S ε64 max |v|; the basis vectors to 2 TOL64 / (smallest eigenvalue gap) (Davis-Kahan).
    A mask with no valid texel is refused."""
    order = 4
    n = order * order
    coefficients, validity, _, _ = synthetic(order, seed=5)
    eigenvalues, _, _, tolerance = reference_spectrum(coefficients, validity)
    result = visibility_pca(coefficients, validity, 6)
    valid = coefficients[validity].astype(np.float64)
    alone = visibility_pca(valid[None], np.ones((1, len(valid)), bool), 6)
    mean_tolerance = len(valid) * EPS64 * np.abs(valid).max()
    assert np.abs(result.mean - valid.mean(axis=0)).max() <= mean_tolerance
    assert np.abs(result.mean - alone.mean).max() <= 2 * mean_tolerance
    gap = (-np.diff(eigenvalues))[:6].min()  # to the neighbours of the first 6 eigenvalues
    assert np.abs(result.basis - alone.basis).max() <= 2 * tolerance / gap
    np.testing.assert_allclose(result.captured_variance, alone.captured_variance, rtol=0, atol=tolerance)
    centred = coefficients.astype(np.float64) - result.mean
    projection = centred @ result.basis.T
    bound = 2 * n * EPS64 * np.abs(centred) @ np.abs(result.basis).T
    assert result.weights.shape == (*SIZE, 6)
    assert np.all(np.abs(result.weights - projection) <= bound + 1e-300)
    assert np.abs(result.weights[~validity]).max() > 10  # the invalid texels really are far away
    with pytest.raises(ValueError, match="valid texel"):
        visibility_pca(coefficients, np.zeros(SIZE, bool), 6)
