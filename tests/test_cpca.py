"""Clustered PCA of a baked lightmap (prt.cook.pca.visibility_cpca) as the cooker stores it:
at K = 1 it is the PCA of visibility_pca (same mean and basis to rounding, weights within a
float16 step); on a mixture of low-rank clusters it finds the clusters and reconstructs to
float16 precision where one PCA of the same size cannot; texels left invalid by the bake
take the cluster that reconstructs them; the result does not depend on the run."""

from __future__ import annotations

import numpy as np
import pytest

from prt.cook.pca import visibility_cpca, visibility_pca


def mixture(seed: int = 0, height: int = 40, width: int = 50, count: int = 16, rank: int = 2, clusters: int = 3):
    """(H, W, count) coefficients: each texel from one of `clusters` affine subspaces of
    dimension `rank` far apart, and the generating cluster of each texel."""
    rng = np.random.default_rng(seed)
    origins = rng.normal(scale=4.0, size=(clusters, count))
    spans = rng.normal(size=(clusters, rank, count))
    truth = rng.integers(0, clusters, size=(height, width))
    weights = rng.normal(size=(height, width, rank))
    values = origins[truth] + np.einsum("hwr,hwri->hwi", weights, spans[truth])
    return values.astype(np.float32), truth


def test_one_cluster_is_pca():
    values, _ = mixture(seed=1)
    validity = np.ones(values.shape[:2], bool)
    cpca = visibility_cpca(values, validity, 1, 4)
    pca = visibility_pca(values, validity, 4, weights_dtype=np.float16)
    assert cpca.means.shape == (1, 16) and np.all(cpca.clusters == 0)
    np.testing.assert_allclose(cpca.means[0], pca.mean, atol=1e-10)
    np.testing.assert_allclose(cpca.bases[0], pca.basis, atol=1e-8)
    step = 2.0 ** -10 * np.abs(pca.weights.astype(np.float64))  # one float16 step at most
    assert np.all(np.abs(cpca.weights.astype(np.float64) - pca.weights.astype(np.float64)) <= step + 1e-12)


def test_clusters_of_a_mixture_are_found():
    """Three rank-2 clusters: CPCA 3 x 2 reconstructs to the float16 storage of its weights
    (relative 2^-11 of |w| |basis| per coefficient, under 1e-3 here); PCA 2 of the whole
    misses by orders of magnitude more, and PCA 6 (the same values a texel) too."""
    values, truth = mixture()
    validity = np.ones(values.shape[:2], bool)
    cpca = visibility_cpca(values, validity, 3, 2)
    assert cpca.means.shape[0] == 3 and sorted(cpca.texels_per_cluster) == sorted(np.bincount(truth.ravel()))
    # the clusters are the generating ones, up to their numbering
    pairs = set(zip(truth.ravel().tolist(), cpca.clusters.ravel().tolist()))
    assert len(pairs) == 3
    assert cpca.rmse < 1e-3
    for components in (2, 6):
        assert visibility_pca(values, validity, components).reconstruction_rmse[components - 1] > 100 * cpca.rmse


def test_invalid_texels_take_the_cluster_that_reconstructs_them():
    values, truth = mixture(seed=2)
    validity = np.random.default_rng(3).random(values.shape[:2]) > 0.2
    cpca = visibility_cpca(values, validity, 3, 2)
    mapping = {t: c for t, c in zip(truth[validity].tolist(), cpca.clusters[validity].tolist())}
    assert len(mapping) == 3
    np.testing.assert_array_equal(cpca.clusters[~validity], np.vectorize(mapping.get)(truth[~validity]))


def test_empty_clusters_are_dropped_and_the_result_repeats():
    values, _ = mixture(seed=4, clusters=2)
    validity = np.ones(values.shape[:2], bool)
    first = visibility_cpca(values, validity, 8, 2)
    again = visibility_cpca(values, validity, 8, 2)
    assert 2 <= first.means.shape[0] <= 8 and int(first.clusters.max()) < first.means.shape[0]
    assert all(count > 0 for count in first.texels_per_cluster)
    for name in ("means", "bases", "weights", "clusters"):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))


@pytest.mark.parametrize("clusters,components,message", [(0, 2, "CPCA of 0 clusters"), (257, 2, "257 clusters"),
                                                         (2, 17, "17 components")])
def test_bad_sizes_are_refused(clusters, components, message):
    values, _ = mixture()
    with pytest.raises(ValueError, match=message):
        visibility_cpca(values, np.ones(values.shape[:2], bool), clusters, components)
