"""Light probes (runtime/lighting/include/prt/probe.h, prt.lighting):
- an OpenEXR lat-long probe loads with its values exactly (float files; half files to half
  precision), any data window, and projects like the array it holds;
- NaN, infinite and negative texels are repaired (counted, with a warning) before they
  reach the SH;
- a synthetic probe of a known band-limited function returns its coefficients within the
  piecewise-constant quadrature error, which halves twice per doubling of the resolution;
- rotating the probe's SH equals projecting the rotated probe; blends are linear and the
  day cycle interpolates between neighbouring keys, wrapping at midnight;
- a missing file, a non-EXR file and a non-2:1 image fail with the file named;
- the C++ loader (prt.lighting.read_probe, prt.load_probe) returns exactly what OpenEXR's
  own Python decoder reads, repaired by a NumPy reference, with the file's pixel type and
  compression, for float/half, scanline/tiled, lossless/lossy compression, offset data
  windows and every kind of bad texel;
- prt-probe reports a synthetic probe's mean radiance (exact solid-angle sum), its
  brightest texel's and dominant light's altitude and azimuth, and its SH;
- sun alignment turns a probe about the vertical so that its light (the luminance moment,
  and the peak of its SH) comes from the sky's sun azimuth at the hour, keeping altitudes;
  at night it leaves the probe alone;
- a probe's dominant light is extracted with its direction, excess irradiance and energy
  share, leaving the surround in its place (energy kept), and none from an overcast probe."""

import json
import math
import warnings

import numpy as np
import OpenEXR
import pytest

import prt
from prt import lighting
from prt.cli.probe import main as probe_main
from prt.lighting import altitude_azimuth
from reference import real_sh_reference


def write_exr(path, rgb, pixel_type=np.float32, compression=OpenEXR.ZIP_COMPRESSION, tiled=False, origin=None,
              alpha=False):
    header = {"compression": compression, "type": OpenEXR.tiledimage if tiled else OpenEXR.scanlineimage}
    if tiled:
        tiles = OpenEXR.TileDescription()
        tiles.xSize, tiles.ySize = 8, 8
        header["tiles"] = tiles
    if origin is not None:  # a data window away from (0, 0)
        low = np.array(origin, np.int32)
        header["dataWindow"] = (low, low + np.array([rgb.shape[1] - 1, rgb.shape[0] - 1], np.int32))
    pixels = np.ascontiguousarray(rgb.astype(pixel_type))
    channels = {name: np.ascontiguousarray(pixels[..., c]) for c, name in enumerate("RGB")}
    if alpha:
        channels["A"] = np.ones(rgb.shape[:2], pixel_type)
    with OpenEXR.File(header, channels) as file:
        file.write(str(path))
    return path


def synthetic_probe(height, coefficients, order):
    """f(ω) = Σ c_i y_i(ω) sampled at the texel centres of a y_up lat-long image."""
    directions = prt.latlong_directions(height, 2 * height, frame="y_up").reshape(-1, 3)
    values = real_sh_reference(order, directions) @ coefficients
    return values.reshape(height, 2 * height, 3)


def test_values_round_trip_and_project_like_the_array(tmp_path):
    rgb = np.random.default_rng(1).random((16, 32, 3)).astype(np.float32) * 5
    image, repairs = prt.load_probe(str(write_exr(tmp_path / "probe.exr", rgb)))
    assert image.dtype == np.float32 and np.array_equal(image, rgb)
    assert repairs == {"nan": 0, "infinite": 0, "negative": 0}
    np.testing.assert_array_equal(lighting.probe_lighting(tmp_path / "probe.exr", 5),
                                  prt.project_latlong(rgb, 5, frame="y_up"))
    half, _ = prt.load_probe(str(write_exr(tmp_path / "half.exr", rgb, np.float16)))
    np.testing.assert_allclose(half, rgb, rtol=2.0 ** -11, atol=0)


def test_bad_texels_are_repaired_with_a_warning(tmp_path):
    rgb = np.ones((8, 16, 3), np.float32)
    rgb[0, 0, 0] = np.nan
    rgb[1, 1, 1] = np.inf
    rgb[2, 2, 2] = -3.0
    rgb[3, 3, 1] = 7.0
    path = write_exr(tmp_path / "bad.exr", rgb)
    with pytest.warns(UserWarning, match="repaired 1 NaN, 1 infinite and 1 negative"):
        image, repairs = prt.load_probe(str(path))
    assert repairs == {"nan": 1, "infinite": 1, "negative": 1}
    assert image[0, 0, 0] == 0.0 and image[1, 1, 1] == 7.0 and image[2, 2, 2] == 0.0
    assert np.isfinite(prt.project_latlong(image, 4)).all()


def test_synthetic_probe_returns_its_coefficients(tmp_path):
    order = 4
    coefficients = 0.2 * np.random.default_rng(2).normal(size=(order * order, 3))
    coefficients[0] += 10.0  # a positive function: probes hold light
    errors = []
    for height in (16, 32, 64):
        path = write_exr(tmp_path / f"synthetic{height}.exr", synthetic_probe(height, coefficients, order))
        errors.append(np.abs(lighting.probe_lighting(path, order) - coefficients).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    # texel-centre samples of a smooth function, projected as a piecewise-constant image:
    # midpoint-rule error O(h^2), a ratio of 4 per halving of the texel size
    assert np.all((ratios > 3.5) & (ratios < 4.5)), (errors, ratios)
    assert errors[-1] < 2e-3 * np.abs(coefficients).max()


def test_rotation_of_sh_equals_rotated_probe(tmp_path):
    order = 3
    coefficients = 0.2 * np.random.default_rng(3).normal(size=(order * order, 3))
    coefficients[0] += 5.0
    rotation = prt.rotation_about_axis(np.array([0.0, 1.0, 0.0]), np.pi / 2)  # a quarter turn about +Y
    height = 64
    path = write_exr(tmp_path / "probe.exr", synthetic_probe(height, coefficients, order))
    rotated_sh = lighting.probe_lighting(path, order, rotation=rotation)
    # The same probe turned a quarter about +Y is the image shifted right by a quarter of
    # its width: R takes +X (left edge) to -Z (a quarter across), so g(-Z) = f(R^T(-Z)) = f(+X).
    image, _ = prt.load_probe(str(path))
    turned = np.roll(image, (2 * height) // 4, axis=1)
    rotated_image = write_exr(tmp_path / "turned.exr", turned)
    from_image = lighting.probe_lighting(rotated_image, order)
    np.testing.assert_allclose(rotated_sh, from_image, atol=1e-9)


def test_blends_and_the_day_cycle():
    a, b, c = (np.full((9, 3), v) for v in (1.0, 2.0, 4.0))
    np.testing.assert_allclose(lighting.blend([a, b], [0.25, 0.75]), np.full((9, 3), 1.75))
    keyed = {6.0: a, 12.0: b, 20.0: c}
    np.testing.assert_allclose(lighting.day_cycle(keyed, 12.0), b)
    np.testing.assert_allclose(lighting.day_cycle(keyed, 9.0), 0.5 * a + 0.5 * b)
    np.testing.assert_allclose(lighting.day_cycle(keyed, 1.0), 0.5 * c + 0.5 * a)  # 20 -> 6 wraps midnight
    np.testing.assert_allclose(lighting.day_cycle(keyed, 25.0), lighting.day_cycle(keyed, 1.0))
    assert prt.day_blend_weights([6.0, 12.0, 20.0], 16.0).sum() == pytest.approx(1.0)
    with pytest.raises(ValueError, match="increase"):
        prt.day_blend_weights([12.0, 6.0], 1.0)
    with pytest.raises(ValueError, match="different shapes"):
        lighting.blend([a, np.ones((16, 3))], [0.5, 0.5])


def test_bad_files_name_the_file(tmp_path):
    with pytest.raises(ValueError, match="missing.exr: probe file not found"):
        prt.load_probe(str(tmp_path / "missing.exr"))
    (tmp_path / "text.exr").write_text("not an image")
    with pytest.raises(ValueError, match="text.exr: not an OpenEXR file"):
        prt.load_probe(str(tmp_path / "text.exr"))
    write_exr(tmp_path / "square.exr", np.ones((8, 8, 3)))
    with pytest.raises(ValueError, match="square.exr: .*twice as wide"):
        prt.load_probe(str(tmp_path / "square.exr"))
    with OpenEXR.File({"type": OpenEXR.scanlineimage}, {"Y": np.ones((8, 16), np.float32)}) as file:
        file.write(str(tmp_path / "grey.exr"))
    for read in (prt.load_probe, lighting.read_probe):
        with pytest.raises(ValueError, match="grey.exr: no R channel"):
            read(str(tmp_path / "grey.exr"))


def bad_texels(height):
    rgb = np.random.default_rng(4).random((height, 2 * height, 3)).astype(np.float32) * 3
    rgb[:, :, 2] = -rgb[:, :, 2] - 1  # a channel with no light at all: +Inf there becomes 0
    rgb[0, 0, 0], rgb[1, 2, 1], rgb[2, 3, 2], rgb[3, 1, 0], rgb[4, 4, 2] = np.nan, np.inf, -np.inf, -2.5, np.inf
    return rgb


READER_CASES = {
    "float zip": dict(),
    "half piz": dict(pixel_type=np.float16, compression=OpenEXR.PIZ_COMPRESSION),
    "dwab (lossy, as the fetched probes)": dict(compression=OpenEXR.DWAB_COMPRESSION),
    "tiled with alpha": dict(tiled=True, alpha=True),
    "offset data window": dict(origin=(5, -3)),
}


def reference_repair(image):
    """probe.h's repair rules, in NumPy: NaN, negative and -Inf texels become 0, +Inf the
    channel's largest finite value (at least 0); returns the counts."""
    finite = np.isfinite(image)
    largest = np.where(finite, image, 0.0).max(axis=(0, 1)).clip(min=0.0).astype(np.float32)
    nan, infinite = np.isnan(image), np.isinf(image)
    negative = finite & (image < 0)
    positive_infinite = infinite & (image > 0)
    image[nan | negative | (infinite & ~positive_infinite)] = 0.0
    image[positive_infinite] = np.broadcast_to(largest, image.shape)[positive_infinite]
    return {"nan": int(nan.sum()), "infinite": int(infinite.sum()), "negative": int(negative.sum())}


@pytest.mark.parametrize("case", READER_CASES)
@pytest.mark.parametrize("texels", ["clean", "bad"])
def test_loader_matches_the_openexr_package(tmp_path, case, texels):
    """The C++ loader (prt.lighting.read_probe) returns what OpenEXR's own Python decoder reads
    from the file, repaired by the NumPy reference, with the file's pixel type and compression
    and one warning naming the file when it repaired anything."""
    height = 16
    rgb = bad_texels(height) if texels == "bad" else np.random.default_rng(5).random((height, 2 * height, 3)) * 4
    path = write_exr(tmp_path / "probe.exr", rgb, **READER_CASES[case])
    with OpenEXR.File(str(path), separate_channels=True) as exr:
        expected = np.stack([np.asarray(exr.channels()[c].pixels, np.float32) for c in "RGB"], axis=-1)
        compression = exr.header()["compression"].name
    expected_repairs = reference_repair(expected)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        probe = lighting.read_probe(path)
    assert probe.image.dtype == np.float32 and np.array_equal(probe.image, expected)
    assert probe.repairs == expected_repairs
    assert [str(w.message) for w in caught] == ([] if sum(expected_repairs.values()) == 0 else [
        f"{path}: repaired {expected_repairs['nan']} NaN, {expected_repairs['infinite']} infinite and "
        f"{expected_repairs['negative']} negative texel values"])
    if texels == "bad" and READER_CASES[case].get("compression") is not OpenEXR.DWAB_COMPRESSION:
        assert probe.repairs == {"nan": 1, "infinite": 3, "negative": 1 + height * 2 * height - 2}
        assert probe.image[1, 2, 1] == probe.image[..., 1].max() and probe.image[4, 4, 2] == 0.0
    assert probe.pixel_type == ("half" if READER_CASES[case].get("pixel_type") is np.float16 else "float")
    assert probe.compression == compression
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        image, repairs = prt.load_probe(str(path))
    assert np.array_equal(image, probe.image) and repairs == probe.repairs


def spot_probe(height, altitude, azimuth):
    """A dim uniform probe (0.5) with one texel of 1000 at the texel nearest the direction."""
    directions = prt.latlong_directions(height, 2 * height, frame="y_up")
    a, z = math.radians(altitude), math.radians(azimuth)
    target = np.array([math.cos(a) * math.sin(z), math.sin(a), -math.cos(a) * math.cos(z)])  # +X east, -Z north
    spot = np.unravel_index(int(np.argmax(directions @ target)), directions.shape[:2])
    rgb = np.full((height, 2 * height, 3), 0.5, np.float32)
    rgb[spot] = 1000.0
    return rgb, directions[spot], spot


def test_probe_tool_reports_light_and_direction(tmp_path, capsys):
    height = 64
    rgb, spot_direction, spot = spot_probe(height, altitude=30.0, azimuth=135.0)  # south-east, a morning sun
    path = write_exr(tmp_path / "spot.exr", rgb)
    assert probe_main([str(path), "--order", "3", "--json", str(tmp_path / "spot.json")]) == 0
    text = capsys.readouterr().out
    assert "spot.exr: 128x64 float, ZIP_COMPRESSION" in text and "0 NaN, 0 infinite, 0 negative" in text
    info = json.loads((tmp_path / "spot.json").read_text())[0]
    solid_angles = prt.latlong_row_solid_angles(height, 2 * height)
    # mean radiance = Σ L dω / 4π with the exact texel solid angles
    expected_mean = 0.5 + (1000.0 - 0.5) * solid_angles[spot[0]] / (4 * math.pi)
    np.testing.assert_allclose(info["mean_radiance"], [expected_mean] * 3, rtol=1e-12)
    np.testing.assert_allclose(info["brightest_direction"], spot_direction, atol=1e-12)
    altitude, azimuth = altitude_azimuth(np.array(info["brightest_direction"]))
    texel_degrees = 180.0 / height  # the spot sits on the texel nearest 30°, 135°
    assert abs(altitude - 30.0) < texel_degrees and abs(azimuth - 135.0) < texel_degrees / math.cos(math.radians(30))
    # the uniform part has no first moment: the dominant light points at the spot
    np.testing.assert_allclose(info["dominant_direction"], spot_direction, atol=1e-9)
    spot_flux = 1000.0 * solid_angles[spot[0]]
    assert info["directionality"] == pytest.approx((spot_flux - 0.5 * solid_angles[spot[0]]) /
                                                   (spot_flux + 0.5 * (4 * math.pi - solid_angles[spot[0]])), rel=1e-9)
    np.testing.assert_array_equal(np.array(info["sh"]), prt.project_latlong(rgb, 3, frame="y_up"))


def test_probe_tool_errors_name_the_file(tmp_path, capsys):
    (tmp_path / "text.exr").write_text("not an image")
    assert probe_main([str(tmp_path / "text.exr")]) == 1
    assert capsys.readouterr().err.strip() == f"prt-probe: {tmp_path / 'text.exr'}: not an OpenEXR file"


@pytest.mark.parametrize("hour", [6.5, 10.0, 16.0, 18.5])
def test_sun_alignment_turns_the_light_to_the_sun(tmp_path, hour):
    height, order = 64, 3
    rgb, spot_direction, _ = spot_probe(height, altitude=30.0, azimuth=225.0)  # a south-western sun
    path = write_exr(tmp_path / "spot.exr", rgb)
    moment = prt.probe_light_moment(rgb)
    np.testing.assert_allclose(moment / np.linalg.norm(moment), spot_direction, atol=1e-9)
    sun = prt.sun_direction(hour=hour)
    rotation = lighting.sun_alignment(rgb, hour)
    turned = rotation @ moment
    assert altitude_azimuth(turned)[1] == pytest.approx(altitude_azimuth(sun)[1], abs=1e-9)
    assert altitude_azimuth(turned)[0] == pytest.approx(altitude_azimuth(moment)[0], abs=1e-9)
    aligned = lighting.probe_lighting(path, order, align_to_sun={"hour": hour})
    np.testing.assert_allclose(aligned, lighting.probe_lighting(path, order, rotation=rotation), atol=1e-12)
    # the SH's peak, searched along the spot's altitude, now lies at the sun's azimuth
    altitude = math.radians(altitude_azimuth(spot_direction)[0])
    azimuths = np.radians(np.arange(0.0, 360.0, 0.25))
    ring = np.stack([math.cos(altitude) * np.sin(azimuths), np.full_like(azimuths, math.sin(altitude)),
                     -math.cos(altitude) * np.cos(azimuths)], axis=1)
    peak = np.degrees(azimuths[np.argmax(real_sh_reference(order, ring) @ aligned[:, 1])])
    difference = (peak - altitude_azimuth(sun)[1] + 180.0) % 360.0 - 180.0
    assert abs(difference) <= 0.25


def test_sun_alignment_leaves_night_alone(tmp_path):
    rgb, _, _ = spot_probe(32, altitude=20.0, azimuth=100.0)
    np.testing.assert_array_equal(lighting.sun_alignment(rgb, 0.0), np.eye(3))
    path = write_exr(tmp_path / "spot.exr", rgb)
    with pytest.raises(ValueError, match="not both"):
        lighting.probe_lighting(path, 3, rotation=np.eye(3), align_to_sun={"hour": 12.0})
    np.testing.assert_array_equal(prt.probe_light_moment(np.zeros((8, 16, 3), np.float32)), np.zeros(3))


def test_day_cycle_of_probes_is_the_blend_of_sun_aligned_probes(tmp_path):
    """DayCycle (day_cycle.h, shared by prt-demo and prt-contact-sheet) at any hour is the
    day_cycle blend of each key probe's SH turned by sun_alignment at its key hour."""
    hours = [hour for hour, _ in lighting.DAY_CYCLE_KEYS]
    assert len(hours) == 6 and hours == sorted(hours) and all(0 <= h < 24 for h in hours)
    order = 4
    images = [spot_probe(16, altitude, azimuth)[0].astype(np.float32)
              for altitude, azimuth in [(10, 80), (40, 120), (60, 180), (40, 240), (10, 290), (30, 0)]]
    cycle = lighting.DayCycle(images, order, day_of_year=100.0, latitude=30.0)
    keyed = {}
    for (hour, _), image in zip(lighting.DAY_CYCLE_KEYS, images):
        rotation = lighting.sun_alignment(image, hour, day_of_year=100.0, latitude=30.0)
        keyed[hour] = prt.sh_rotate(np.ascontiguousarray(prt.project_latlong(image, order, frame="y_up")), rotation)
    for hour in (0.0, 6.5, 8.0, 12.0, 17.2, 21.0, 23.9):
        np.testing.assert_allclose(cycle.lighting(hour), lighting.day_cycle(keyed, hour), rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="one per key"):
        lighting.DayCycle(images[:5], order)


@pytest.mark.parametrize("direction", [(0.3, 0.8, -0.52), (-0.9, 0.2, 0.39), (0.0, 0.999, 0.045)],
                         ids=["high", "low", "near the zenith"])
def test_extract_sun_recovers_a_disc_and_keeps_the_energy(direction):
    """A uniform sky of 0.5 with a 1° disc of known direction and radiance: the extracted
    light points at the disc (within a texel), carries its excess irradiance Σ (L - 0.5) Ω
    (to float32 rounding), and the probe left behind is the sky alone; probe and light hold
    the original's energy. A probe without a dominant light gives None."""
    from prt.lighting import extract_sun

    height, width = 256, 512
    directions = prt.latlong_directions(height, width)
    solid = np.repeat(np.asarray(prt.latlong_row_solid_angles(height, width))[:, None], width, axis=1)
    sun = np.asarray(direction) / np.linalg.norm(direction)
    disc = directions @ sun >= np.cos(np.radians(1.0))
    image = np.full((height, width, 3), 0.5)
    image[disc] = [4000.0, 3600.0, 3000.0]
    found = extract_sun(image.astype(np.float32))
    luminance = lighting.LUMINANCE
    expected_fraction = (((image[disc] - 0.5) @ luminance) * solid[disc]).sum() / ((image @ luminance) * solid).sum()
    assert found is not None and found.fraction == pytest.approx(expected_fraction, rel=1e-5)
    texel = np.pi / height
    assert np.degrees(np.arccos(np.clip(found.direction @ sun, -1, 1))) < np.degrees(texel)
    expected = ((image[disc] - 0.5) * solid[disc][:, None]).sum(axis=0)
    np.testing.assert_allclose(found.irradiance, expected, rtol=1e-5)
    np.testing.assert_allclose(found.image, 0.5, rtol=1e-6)
    kept = (found.image.astype(np.float64) * solid[..., None]).sum(axis=(0, 1)) + found.irradiance
    np.testing.assert_allclose(kept, (image * solid[..., None]).sum(axis=(0, 1)), rtol=1e-6)
    overcast = 0.5 + 0.1 * directions[..., 1:2] * np.ones(3)
    assert extract_sun(overcast.astype(np.float32)) is None
