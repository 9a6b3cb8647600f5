"""SH rotation D(R) maps the coefficients of f to those of f(Rᵀω), band by band:
- D(R) equals the projection ∫ y_i(ω) y_j(Rᵀω) dω by exact quadrature (1e-12, order 8);
- rotate-then-evaluate equals evaluate at the rotated direction, and D(A)D(B) = D(AB),
  both to 1e-10 in double up to order 15, including near-identity and near-180° rotations;
- float32 copies of the band blocks are orthogonal to 1e-6;
- non-rotations (reflections, scaled matrices) raise ValueError."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import prt
from reference import product_rule, random_directions, real_sh_reference

ANGLES = [0.0, 1e-9, 1e-4, 0.8, 2.2, np.pi - 1e-7, np.pi]


def rotation(angle, seed):
    axis = random_directions(1, seed=seed)[0]
    return prt.rotation_about_axis(axis, angle)


def test_rotation_about_axis_matches_scipy():
    axis = np.array([0.2, -0.5, 0.7])
    np.testing.assert_allclose(prt.rotation_about_axis(axis, 1.3),
                               Rotation.from_rotvec(axis / np.linalg.norm(axis) * 1.3).as_matrix(), atol=1e-15)


@pytest.mark.parametrize("angle", ANGLES)
def test_matrix_equals_projection_of_rotated_basis(angle):
    order = 8
    r = rotation(angle, seed=11)
    directions, weights = product_rule(2 * (order - 1))
    rotated = real_sh_reference(order, directions @ r)  # y_j(Rᵀω): rows ω, (Rᵀω)ᵀ = ωᵀR
    reference = (real_sh_reference(order, directions) * weights[:, None]).T @ rotated
    assert np.abs(prt.sh_rotation_matrix(r, order) - reference).max() < 1e-12


@pytest.mark.parametrize("angle", ANGLES)
def test_rotate_then_evaluate(angle):
    order = prt.MAX_SH_ORDER
    r = rotation(angle, seed=12)
    coefficients = np.random.default_rng(1).normal(size=(order * order, 2))
    rotated = prt.sh_rotate(coefficients, r)
    directions = random_directions(200, seed=13)
    np.testing.assert_allclose(prt.sh_evaluate(order, directions @ r.T) @ rotated,
                               prt.sh_evaluate(order, directions) @ coefficients, atol=1e-10, rtol=0)


@pytest.mark.parametrize("angle", ANGLES)
def test_homomorphism(angle):
    order = prt.MAX_SH_ORDER
    a, b = rotation(angle, seed=14), rotation(1.9, seed=15)
    product = prt.sh_rotation_matrix(a, order) @ prt.sh_rotation_matrix(b, order)
    assert np.abs(product - prt.sh_rotation_matrix(a @ b, order)).max() < 1e-10


@pytest.mark.parametrize("angle", ANGLES)
def test_float32_blocks_are_orthogonal(angle):
    for band, block in enumerate(prt.sh_rotation_bands(rotation(angle, seed=16), prt.MAX_SH_ORDER)):
        b32 = block.astype(np.float32).astype(np.float64)
        assert block.shape == (2 * band + 1, 2 * band + 1)
        assert np.abs(b32 @ b32.T - np.eye(2 * band + 1)).max() < 1e-6


def test_identity_and_inverse():
    order = 10
    np.testing.assert_allclose(prt.sh_rotation_matrix(np.eye(3), order), np.eye(order * order), atol=1e-15)
    r = rotation(1.234, seed=17)
    d, d_inverse = prt.sh_rotation_matrix(r, order), prt.sh_rotation_matrix(r.T, order)
    np.testing.assert_allclose(d_inverse, d.T, atol=1e-12)


def test_rejects_non_rotations():
    with pytest.raises(ValueError, match="reflection"):
        prt.sh_rotation_matrix(np.diag([1.0, 1.0, -1.0]), 3)
    with pytest.raises(ValueError, match="orthogonal"):
        prt.sh_rotation_matrix(2 * np.eye(3), 3)
    with pytest.raises(ValueError, match="3 x 3"):
        prt.sh_rotation_matrix(np.eye(4), 3)
