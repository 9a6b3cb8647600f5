"""The Gaunt tensor Γ_ijk = ∫ y_i y_j y_k and the products built on it must be exact:
- unique non-zero counts (i <= j <= k < N^2) for orders 3..8 are 25, 77, 238, 549, 1196, 2300;
- every stored entry obeys the selection rules (even band sum, triangle inequality, |m| sum
  rule with an even count of negative m), and nothing is missing: the sparse tensor equals a
  dense one computed independently (SciPy's SH, NumPy's Gauss-Legendre) to 1e-12;
- the product via Γ equals pointwise multiply-and-reproject by exact quadrature to 1e-10 for
  orders up to 15, and the product matrix applies the same product for any
  (output, input, factor) orders;
- the product of orders A and B has nothing above band A + B - 2."""

import numpy as np
import pytest

import prt
from reference import product_rule, real_sh_reference


def band_and_m(index):
    band = np.floor(np.sqrt(index)).astype(int)
    return band, index - band * (band + 1)


@pytest.mark.parametrize("order,count", [(3, 25), (4, 77), (5, 238), (6, 549), (7, 1196), (8, 2300)])
def test_unique_nonzero_counts(order, count):
    indices, values = prt.gaunt_tensor(order)
    assert prt.gaunt_entry_count(order) == count
    assert indices.shape == (count, 3) and values.shape == (count,)


def test_selection_rules_hold_up_to_order_15():
    indices, values = prt.gaunt_tensor(prt.MAX_SH_ORDER)
    assert np.all(indices[:, 0] <= indices[:, 1]) and np.all(indices[:, 1] <= indices[:, 2])
    bands, ms = band_and_m(indices)
    l1, l2, l3 = bands.T
    assert np.all((l1 + l2 + l3) % 2 == 0)
    assert np.all((l1 <= l2 + l3) & (l2 <= l1 + l3) & (l3 <= l1 + l2))
    a, b, c = np.abs(ms).T
    assert np.all((a == b + c) | (b == a + c) | (c == a + b))
    assert np.all((ms < 0).sum(axis=1) % 2 == 0)
    assert np.all(np.abs(values) >= 1e-12)


def test_sparse_tensor_equals_independent_dense_tensor():
    order = 6
    n = order * order
    directions, weights = product_rule(3 * (order - 1))
    y = real_sh_reference(order, directions)
    dense = np.einsum("p,pi,pj,pk->ijk", weights, y, y, y)
    dense[np.abs(dense) < 1e-12] = 0.0
    indices, values = prt.gaunt_tensor(order)
    sparse = np.zeros((n, n, n))
    for (i, j, k), v in zip(indices, values):
        for perm in {(i, j, k), (i, k, j), (j, i, k), (j, k, i), (k, i, j), (k, j, i)}:
            sparse[perm] = v
    assert np.abs(sparse - dense).max() < 1e-12


@pytest.mark.parametrize("order_f,order_g,out_order",
                         [(3, 3, 5), (6, 4, 9), (8, 8, 15), (15, 1, 15), (4, 12, 15), (8, 8, 8), (2, 3, 1)])
def test_product_equals_pointwise_reprojection(order_f, order_g, out_order):
    rng = np.random.default_rng(order_f * 100 + order_g)
    f = rng.normal(size=order_f ** 2)
    g = rng.normal(size=order_g ** 2)
    degree = (order_f - 1) + (order_g - 1) + (out_order - 1)
    directions, weights = product_rule(degree)
    values = (real_sh_reference(order_f, directions) @ f) * (real_sh_reference(order_g, directions) @ g)
    reference = (real_sh_reference(out_order, directions) * (weights * values)[:, None]).sum(axis=0)
    assert np.abs(prt.sh_product(f, g, out_order) - reference).max() < 1e-10


@pytest.mark.parametrize("order_f,out_order,in_order", [(3, 3, 3), (8, 8, 3), (4, 6, 3), (13, 6, 3), (2, 15, 14)])
def test_product_matrix_applies_the_product(order_f, out_order, in_order):
    rng = np.random.default_rng(7)
    f = rng.normal(size=order_f ** 2)
    g = rng.normal(size=in_order ** 2)
    matrix = prt.sh_product_matrix(f, out_order, in_order)
    assert matrix.shape == (out_order ** 2, in_order ** 2)
    np.testing.assert_allclose(matrix @ g, prt.sh_product(f, g, out_order), atol=1e-12)


def test_square_product_matrix_is_symmetric():
    f = np.random.default_rng(8).normal(size=25)
    matrix = prt.sh_product_matrix(f, 6, 6)
    assert np.abs(matrix - matrix.T).max() < 1e-15


@pytest.mark.parametrize("order_a,order_b", [(2, 2), (3, 4), (6, 3), (8, 7)])
def test_band_limit_of_a_product(order_a, order_b):
    rng = np.random.default_rng(9)
    product = prt.sh_product(rng.normal(size=order_a ** 2), rng.normal(size=order_b ** 2), order_a + order_b)
    top_band = order_a + order_b - 1
    assert np.abs(product[top_band ** 2:]).max() == 0.0
    assert np.abs(product[(top_band - 1) ** 2:top_band ** 2]).max() > 1e-3


def test_rejects_non_square_lengths():
    with pytest.raises(ValueError, match="square"):
        prt.sh_product(np.ones(5), np.ones(4), 3)
