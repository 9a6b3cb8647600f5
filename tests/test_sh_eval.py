"""SH evaluation must follow the convention of docs/sh-conventions.md exactly:
- orthonormal: |∫ y_i y_j - δ_ij| < 1e-12 up to order 15 by a quadrature exact for the degree;
- equal to SciPy's sph_harm_y made real (with the Condon-Shortley phase) to 1e-12 at random
  directions and at the poles;
- float32 input stays float32 and agrees with float64 to float precision;
- bad input (non-unit directions, bad order, bad shape) raises ValueError."""

import numpy as np
import pytest

import prt
from reference import product_rule, random_directions, real_sh_reference


@pytest.mark.parametrize("order", [1, 2, 3, 6, 8, 15])
def test_orthonormal_by_exact_quadrature(order):
    directions, weights = product_rule(2 * (order - 1))
    y = prt.sh_evaluate(order, directions)
    gram = (y * weights[:, None]).T @ y
    assert np.abs(gram - np.eye(order * order)).max() < 1e-12


def test_matches_scipy_at_random_directions_and_poles():
    order = prt.MAX_SH_ORDER
    special_directions = np.array([[0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0],
                                   [np.sqrt(0.5), np.sqrt(0.5), 0]])
    directions = np.concatenate([random_directions(500, seed=1), special_directions])
    ours = prt.sh_evaluate(order, directions)
    reference = real_sh_reference(order, directions)
    assert np.abs(ours - reference).max() < 1e-12


def test_band_one_signs_follow_condon_shortley():
    c = np.sqrt(3.0 / (4.0 * np.pi))
    y = prt.sh_evaluate(2, np.eye(3))
    # rows: +x, +y, +z; columns y_00, y_1-1 = -c y, y_10 = c z, y_11 = -c x
    np.testing.assert_allclose(y[:, 1:], [[0, 0, -c], [-c, 0, 0], [0, c, 0]], atol=1e-15)


def test_float32_stays_float32_and_agrees():
    directions = random_directions(300, seed=2)
    y64 = prt.sh_evaluate(8, directions)
    y32 = prt.sh_evaluate(8, directions.astype(np.float32))
    assert y32.dtype == np.float32 and y64.dtype == np.float64
    # Inputs rounded to float32 (~6e-8 relative) move y by |∇y| * 6e-8 with |∇y| <~ l^2 / sqrt(4 pi);
    # the recurrences add a few ulp more. 1e-5 is about 100x that bound's worst case at order 8.
    assert np.abs(y32 - y64).max() < 1e-5


def test_batch_shape_is_kept():
    directions = random_directions(12, seed=3).reshape(3, 4, 3)
    assert prt.sh_evaluate(4, directions).shape == (3, 4, 16)


def test_rejects_bad_input():
    with pytest.raises(ValueError, match="unit vector"):
        prt.sh_evaluate(3, np.array([[0.0, 0.0, 2.0]]))
    with pytest.raises(ValueError, match="order"):
        prt.sh_evaluate(16, np.array([[0.0, 0.0, 1.0]]))
    with pytest.raises(ValueError, match="shape"):
        prt.sh_evaluate(3, np.zeros((4, 2)))


def test_index_helpers():
    assert prt.sh_coefficient_count(6) == 36
    assert prt.sh_index(2, -2) == 4 and prt.sh_index(3, 3) == 15


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_the_earlier_argument_order_still_works_with_a_deprecation_warning(dtype):
    """sh_evaluate takes (order, directions), as sh.h does; (directions, order) is kept for one
    release and gives the same values with a DeprecationWarning."""
    directions = random_directions(5, seed=4).astype(dtype)
    with pytest.warns(DeprecationWarning, match="sh_evaluate"):
        legacy = prt.sh_evaluate(directions, 3)
    np.testing.assert_array_equal(legacy, prt.sh_evaluate(3, directions))
    assert legacy.dtype == dtype
