"""The Preetham sky and sun (runtime/lighting/include/prt/sky.h) behave as daylight does:
- the sun's position follows the declination and hour angle (noon due south in the
  northern summer at altitude 90° - |latitude - declination|; on the equinox it rises at
  06:00 in the east and stands at the zenith at noon on the equator);
- the zenith gets brighter as the sun climbs; the sky near the sun gets warmer (redder
  against blue) as the sun sets; the sun's disc dims and reddens at low elevation and with
  haze; the ground below the horizon has the ground colour;
- the SH lighting is the projection of the sky plus the sun's disc, whose windowed delta
  carries the disc's irradiance in its DC term; the non-negative window keeps the
  reconstructed radiance >= 0.
- after sunset the sky keeps the distribution of a sun on the horizon at its azimuth and
  dims as the AMS Glossary's clear-sky twilight illuminances do (about 500 lux at sunset,
  2.75 at -6 degrees, 0.008 at -12, 6e-4 at -18, log-linear between, held below), so night
  is dark; the sun's disc is gone;
- at the zenith and off it, for turbidities 2..10 and sun zenith angles 0..80 degrees, the
  sky is the paper's appendix A.2 formulas (zenith Y_z, x_z, y_z and the Perez ratio),
  transcribed here independently of runtime/lighting/src/sky.cpp, through the IEC 61966-2-1 XYZ ->
  linear sRGB matrix, to float64 rounding.
Checking the outputs against the paper's published figures is not done here: no digitised
figures are available offline (docs/lighting.md)."""

import numpy as np
import pytest

import prt
from reference import global_minimum_on_sphere, real_sh_reference


def altitude_degrees(direction):
    return np.degrees(np.arcsin(direction[1]))


def test_sun_position():
    declination = np.degrees(0.4093 * np.sin(2 * np.pi * (172 - 81) / 368))
    noon = prt.sun_direction(hour=12.0, day_of_year=172, latitude=45.0)
    assert abs(noon[0]) < 1e-12 and noon[2] > 0  # due south (+Z)
    assert altitude_degrees(noon) == pytest.approx(90 - abs(45 - declination), abs=1e-9)
    sunrise = prt.sun_direction(hour=6.0, day_of_year=81, latitude=30.0)
    assert abs(altitude_degrees(sunrise)) < 1e-9 and sunrise[0] > 0.99  # on the horizon, in the east
    np.testing.assert_allclose(prt.sun_direction(hour=12.0, day_of_year=81, latitude=0.0), [0, 1, 0], atol=1e-12)
    evening = prt.sun_direction(hour=17.0, day_of_year=172, latitude=45.0)
    assert evening[0] < 0  # afternoon sun in the west


def test_zenith_brightens_as_the_sun_climbs():
    zenith = np.array([[0.0, 1.0, 0.0]])
    values = [prt.sky_radiance(zenith, hour=h)[0, 1] for h in (7.0, 8.0, 9.0, 10.0, 11.0, 12.0)]
    assert np.all(np.diff(values) > 0), values


def test_sky_near_the_sun_warms_at_sunset():
    def colour_ratio(hour):
        sun = prt.sun_direction(hour=hour)
        near = sun + np.array([0.0, 0.15, 0.0])
        near /= np.linalg.norm(near)
        rgb = prt.sky_radiance(near[None], hour=hour)[0]
        return rgb[0] / rgb[2]

    assert colour_ratio(19.5) > colour_ratio(12.0) * 1.2


def test_sun_dims_and_reddens_low_and_hazy():
    high, low = prt.sun_radiance(hour=12.0), prt.sun_radiance(hour=19.0)  # sunset is near 19:45 here
    assert low.sum() > 0
    assert low.sum() < high.sum() and low[0] / low[2] > high[0] / high[2]
    hazy = prt.sun_radiance(hour=12.0, turbidity=8.0)
    assert hazy.sum() < high.sum()
    night = prt.sun_radiance(hour=0.0)
    assert np.all(night == 0)


def test_ground_below_the_horizon():
    np.testing.assert_allclose(prt.sky_radiance(np.array([[0.0, -1.0, 0.0]]), ground=(0.1, 0.2, 0.3))[0],
                               [0.1, 0.2, 0.3])


def test_lighting_is_sky_projection_plus_the_sun():
    order = 4
    with_sun = prt.sky_lighting(order, hour=10.0, sun_window="none")
    height = 128
    directions = prt.latlong_directions(height, 2 * height, frame="y_up")
    sky = prt.sky_radiance(directions.reshape(-1, 3), hour=10.0).reshape(height, 2 * height, 3)
    projected = prt.project_latlong(sky, order, frame="y_up")
    disc = prt.SUN_SOLID_ANGLE * prt.sun_radiance(hour=10.0)
    sun = prt.sun_direction(hour=10.0)
    np.testing.assert_allclose(with_sun - projected, np.outer(real_sh_reference(order, sun[None])[0], disc),
                               rtol=1e-9, atol=1e-12)
    # the sun outshines the sky's DC at mid-morning, as daylight does
    assert disc[1] * real_sh_reference(1, sun[None])[0, 0] > 0.5 * projected[0, 1]


def test_nonnegative_window_keeps_radiance_positive():
    order = 6
    raw = prt.sky_lighting(order, hour=16.0, sun_window="none")[:, 1]
    windowed = prt.sky_lighting(order, hour=16.0, sun_window="nonnegative")[:, 1]
    # prt.sh_evaluate is checked against SciPy in test_sh_eval.py; it keeps the search fast
    evaluate = lambda c: lambda d: prt.sh_evaluate(order, np.ascontiguousarray(d)) @ c  # noqa: E731
    assert global_minimum_on_sphere(evaluate(raw)) < 0  # the truncated sun rings
    peak = float(np.max(real_sh_reference(order, prt.latlong_directions(32, 64).reshape(-1, 3)) @ windowed))
    assert global_minimum_on_sphere(evaluate(windowed)) >= -1e-9 * peak


def test_bad_settings():
    with pytest.raises(ValueError, match="turbidity"):
        prt.sky_lighting(3, turbidity=50.0)
    with pytest.raises(ValueError, match="sun_window"):
        prt.sky_lighting(3, sun_window="box")


def preetham_xyY(turbidity, sun_zenith, view_zenith, gamma):
    """Preetham, Shirley & Smits 1999, appendix A.2, as printed: the Perez function
    F(θ, γ) = (1 + A e^(B/cos θ))(1 + C e^(Dγ) + E cos²γ) with A..E linear in T, scaled so
    the zenith takes Y_z (kcd/m²), x_z, y_z."""
    t = turbidity
    rows = {
        "Y": [(0.1787, -1.4630), (-0.3554, 0.4275), (-0.0227, 5.3251), (0.1206, -2.5771), (-0.0670, 0.3703)],
        "x": [(-0.0193, -0.2592), (-0.0665, 0.0008), (-0.0004, 0.2125), (-0.0641, -0.8989), (-0.0033, 0.0452)],
        "y": [(-0.0167, -0.2608), (-0.0950, 0.0092), (-0.0079, 0.2102), (-0.0441, -1.6537), (-0.0109, 0.0529)],
    }

    def perez(channel, theta, g):
        a, b, c, d, e = (slope * t + offset for slope, offset in rows[channel])
        return (1 + a * np.exp(b / np.cos(theta))) * (1 + c * np.exp(d * g) + e * np.cos(g) ** 2)

    chi = (4.0 / 9.0 - t / 120.0) * (np.pi - 2 * sun_zenith)
    zenith = {"Y": (4.0453 * t - 4.9710) * np.tan(chi) - 0.2155 * t + 2.4192}
    angles = np.array([sun_zenith ** 3, sun_zenith ** 2, sun_zenith, 1.0])
    turbidities = np.array([t * t, t, 1.0])
    zenith["x"] = turbidities @ np.array([[0.00166, -0.00375, 0.00209, 0.0], [-0.02903, 0.06377, -0.03202, 0.00394],
                                          [0.11693, -0.21196, 0.06052, 0.25886]]) @ angles
    zenith["y"] = turbidities @ np.array([[0.00275, -0.00610, 0.00317, 0.0], [-0.04214, 0.08970, -0.04153, 0.00516],
                                          [0.15346, -0.26756, 0.06670, 0.26688]]) @ angles
    return {c: zenith[c] * perez(c, view_zenith, gamma) / perez(c, 0.0, sun_zenith) for c in "xyY"}


def xyY_to_linear_srgb(x, y, luminance):
    xyz = np.array([x / y * luminance, luminance, (1 - x - y) / y * luminance])
    return np.array([[3.2406, -1.5372, -0.4986], [-0.9689, 1.8758, 0.0415], [0.0557, -0.2040, 1.0570]]) @ xyz


@pytest.mark.parametrize("turbidity", [2.0, 3.0, 6.0, 10.0])
@pytest.mark.parametrize("sun_zenith_degrees", [0.0, 30.0, 60.0, 80.0])
def test_sky_is_the_papers_formulas(turbidity, sun_zenith_degrees):
    # on the equinox (declination 0 for day 81) the noon sun stands |latitude| from the zenith, due south
    sun = prt.sun_direction(hour=12.0, day_of_year=81, latitude=sun_zenith_degrees)
    sun_zenith = np.arccos(sun[1])
    assert np.degrees(sun_zenith) == pytest.approx(sun_zenith_degrees, abs=1e-9)
    directions = np.array([[0.0, 1.0, 0.0], [0.6, 0.64, -0.48], [0.0, 0.5, 0.75 ** 0.5], [-0.8, 0.2, 0.0],
                           [0.0, 0.05, -1.0]])  # the last one 3 degrees above the northern horizon
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    rgb = prt.sky_radiance(directions, hour=12.0, day_of_year=81, latitude=sun_zenith_degrees, turbidity=turbidity)
    for direction, value in zip(directions, rgb):
        gamma = np.arccos(np.clip(direction @ sun, -1, 1))
        xyY = preetham_xyY(turbidity, sun_zenith, np.arccos(direction[1]), gamma)
        expected = np.maximum(xyY_to_linear_srgb(xyY["x"], xyY["y"], xyY["Y"]) / 10.0, 0.0)  # 1 sky unit = 10 kcd/m²
        np.testing.assert_allclose(value, expected, rtol=1e-12, atol=1e-15)


def hour_of_elevation(elevation_degrees, day_of_year=172, latitude=45.0):
    """The evening solar hour at which the sun's centre stands at `elevation_degrees`."""
    low, high = 12.0, 24.0  # elevation falls monotonically from noon to midnight
    for _ in range(80):
        middle = 0.5 * (low + high)
        sun = prt.sun_direction(hour=middle, day_of_year=day_of_year, latitude=latitude)
        if altitude_degrees(sun) > elevation_degrees:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


def test_twilight_dims_the_sky_to_night():
    zenith = np.array([[0.0, 1.0, 0.0]])
    sunset = prt.sky_radiance(zenith, hour=hour_of_elevation(0.0))[0]
    illuminance = {0.0: 497.5, -6.0: 2.75, -12.0: 0.008, -18.0: 6e-4}  # lux, AMS Glossary (clear sky)
    for elevation, lux in illuminance.items():
        # the zenith's angle to a sun on the horizon is 90 degrees at any azimuth: only the dimming differs
        np.testing.assert_allclose(prt.sky_radiance(zenith, hour=hour_of_elevation(elevation))[0],
                                   sunset * lux / illuminance[0.0], rtol=1e-6)
    between = prt.sky_radiance(zenith, hour=hour_of_elevation(-3.0))[0]
    np.testing.assert_allclose(between, sunset * np.sqrt(2.75 / 497.5), rtol=1e-6)  # log-linear: the geometric mean
    midnight = prt.sky_radiance(zenith, hour=0.0)[0]  # the sun 21.6 degrees below
    np.testing.assert_allclose(midnight, sunset * 6e-4 / 497.5, rtol=1e-6)
    assert np.all(prt.sun_radiance(hour=hour_of_elevation(-1.0)) == 0)
    # the horizon glow stays at the sun's azimuth
    sun = prt.sun_direction(hour=hour_of_elevation(-6.0))
    towards = np.array([sun[0], 0.1, sun[2]]) / np.linalg.norm([sun[0], 0.1, sun[2]])
    away = towards * np.array([-1.0, 1.0, -1.0])
    hour = hour_of_elevation(-6.0)
    assert prt.sky_radiance(towards[None], hour=hour)[0, 1] > 2 * prt.sky_radiance(away[None], hour=hour)[0, 1]
