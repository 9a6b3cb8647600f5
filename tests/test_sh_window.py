"""Windowing against ringing must do what it claims, measured independently of the C++
minimum search (a dense grid plus Nelder-Mead in SciPy):
- the band weights follow their formulas (Hann, Lanczos, sinc^4; width = order by default);
- on a delta light (a synthetic sun) at orders 3..8, each window's minimum/peak ratio is
  smaller in magnitude than with no window;
- the C++ global minimum agrees with the independent one;
- the non-negative window makes the order-3 irradiance of a sun-dominated synthetic sky
  non-negative, is the widest Hann window that does so, and leaves already non-negative
  functions alone; a negative mean is a ValueError."""

import numpy as np
import pytest

import prt
from reference import global_minimum_on_sphere, random_directions, real_sh_reference


def delta_coefficients(order, direction):
    return prt.sh_evaluate(order, np.asarray(direction, dtype=np.float64))


def zonal_minimum_to_peak(order, weights):
    """A windowed delta at +z is zonal: f(γ) = Σ_l w_l (2l+1)/(4π) P_l(cos γ). Dense 1-D minimum."""
    gamma = np.linspace(0, np.pi, 400001)
    series = np.polynomial.legendre.legval(np.cos(gamma), weights * (2 * np.arange(order) + 1) / (4 * np.pi))
    return series.min() / series[0]


@pytest.mark.parametrize("order", [3, 4, 5, 6, 7, 8])
def test_window_formulas(order):
    band = np.arange(order)
    x = np.pi * band / order
    sinc = np.ones(order)
    sinc[1:] = np.sin(x[1:]) / x[1:]
    np.testing.assert_allclose(prt.sh_window_weights("hann", order), 0.5 * (1 + np.cos(x)), atol=1e-15)
    np.testing.assert_allclose(prt.sh_window_weights("lanczos", order), sinc, atol=1e-15)
    np.testing.assert_allclose(prt.sh_window_weights("sinc4", order), sinc ** 4, atol=1e-15)
    np.testing.assert_array_equal(prt.sh_window_weights("none", order), np.ones(order))
    # an explicit width: bands at or past it vanish
    wide = prt.sh_window_weights("hann", order, width=order - 1.5)
    assert wide[-1] == 0.0 and wide[0] == 1.0


@pytest.mark.parametrize("order", [3, 4, 5, 6, 7, 8])
@pytest.mark.parametrize("kind", ["hann", "lanczos", "sinc4"])
def test_windows_reduce_ringing_of_a_delta(order, kind):
    none = zonal_minimum_to_peak(order, np.ones(order))
    assert none < -0.1  # the truncated delta rings
    windowed = zonal_minimum_to_peak(order, prt.sh_window_weights(kind, order))
    assert abs(windowed) < abs(none)
    # The same through the full machinery: a delta in an arbitrary direction, windowed.
    direction = np.array([0.6, 0.0, 0.8])
    coefficients = prt.apply_band_weights(prt.sh_window_weights(kind, order), delta_coefficients(order, direction))
    value, _ = prt.sh_minimum(coefficients)
    peak = float(real_sh_reference(order, direction[None])[0] @ coefficients)
    assert abs(value / peak - windowed) < 1e-6


@pytest.mark.parametrize("order", [2, 3, 6, 9])
def test_minimum_agrees_with_independent_search(order):
    coefficients = np.random.default_rng(order).normal(size=order * order)
    value, direction = prt.sh_minimum(coefficients)
    independent = global_minimum_on_sphere(lambda d: real_sh_reference(order, d) @ coefficients)
    assert abs(value - independent) < 1e-9
    assert abs(np.linalg.norm(direction) - 1) < 1e-12
    assert abs(float(real_sh_reference(order, direction[None])[0] @ coefficients) - value) < 1e-12


def sun_dominated_sky(order=3):
    """Uniform sky radiance 0.02 plus a sun (delta) of power 8 at 25° elevation (world +Y up)."""
    elevation = np.radians(25.0)
    sun = np.array([np.cos(elevation), np.sin(elevation), 0.0])
    light = 8.0 * delta_coefficients(order, sun)
    light[0] += 0.02 * np.sqrt(4 * np.pi)
    return light


def irradiance_kernel(order=3):
    return prt.clamped_cosine_zonal(order) * np.sqrt(4 * np.pi / (2 * np.arange(order) + 1))


def per_coefficient(band_factors, order=3):
    return np.repeat(band_factors, 2 * np.arange(order) + 1)


def test_nonnegative_window_for_order3_irradiance():
    light = sun_dominated_sky()
    kernel = irradiance_kernel()
    irradiance = per_coefficient(kernel) * light

    def reconstruct(coefficients):
        return lambda d: real_sh_reference(3, d) @ coefficients

    assert global_minimum_on_sphere(reconstruct(irradiance)) < -0.05  # unwindowed: rings negative

    result = prt.nonnegative_window(light, kernel=kernel)
    assert np.isfinite(result["width"]) and result["minimum"] >= 0.0
    np.testing.assert_allclose(result["weights"], prt.sh_window_weights("hann", 3, width=result["width"]))
    windowed = per_coefficient(result["weights"]) * irradiance
    peak = float(np.max(real_sh_reference(3, random_directions(2000, seed=1)) @ windowed))
    assert global_minimum_on_sphere(reconstruct(windowed)) >= -1e-12 * peak
    # widest: a 1% wider Hann window rings negative again
    wider = per_coefficient(prt.sh_window_weights("hann", 3, width=result["width"] * 1.01)) * irradiance
    assert global_minimum_on_sphere(reconstruct(wider)) < 0.0


def test_nonnegative_window_leaves_non_negative_functions_alone():
    light = np.zeros(9)
    light[0] = 1.0
    light[2] = 0.2
    result = prt.nonnegative_window(light)
    assert result["width"] == np.inf
    np.testing.assert_array_equal(result["weights"], np.ones(3))


def test_nonnegative_window_rejects_negative_mean():
    light = np.zeros(9)
    light[0] = -1.0
    with pytest.raises(ValueError, match="negative"):
        prt.nonnegative_window(light)


def test_bad_window_kind():
    with pytest.raises(ValueError, match="window kind"):
        prt.sh_window_weights("gauss", 3)
