"""Distant lighting (runtime/lighting: sky.h, probe.h, day_cycle.h): the Preetham sky and its
sun, lat-long OpenEXR light probes read by the C++ loader, their SH (rotated by exact SH
rotation) and blends, the probe day cycle, and directions as altitude and azimuth.

Lighting is RGB SH in the y_up world frame (docs/sh-conventions.md) at any order; the
renderer uses order N + N_H - 1 (Renderer.lighting_order)."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import _runtime
from ._runtime import (
    DAY_CYCLE_KEYS,
    SUN_SOLID_ANGLE,
    DayCycle,
    azimuth_turn,
    day_blend_weights,
    load_probe,
    probe_light_moment,
    sky_lighting,
    sky_radiance,
    sun_direction,
    sun_radiance,
)

# Rec. 709 / sRGB luminance weights: the primaries of the sky model and the probes.
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


@dataclass(frozen=True)
class ProbeFile:
    """A probe as the C++ loader read it: the repaired image and what the file held."""

    image: np.ndarray  # (height, width, 3) float32, repaired
    repairs: dict[str, int]  # {"nan", "infinite", "negative"}: texel values repaired
    pixel_type: str  # "half", "float", "uint", or "mixed" when R, G and B differ
    compression: str  # OpenEXR's name, e.g. "ZIP_COMPRESSION"

    @property
    def height(self) -> int:
        return int(self.image.shape[0])

    @property
    def width(self) -> int:
        return int(self.image.shape[1])


def read_probe(path: str | os.PathLike, warn: bool = True) -> ProbeFile:
    """Read and repair the lat-long OpenEXR probe in `path` (probe.h's rules: R, G, B of the
    data window, row 0 at the top, twice as wide as high; NaN and negative texels become 0,
    +Inf the channel's largest finite value, in one UserWarning when `warn`). ValueError
    names the file and the problem."""
    found = _runtime.read_probe(os.fspath(path), warn=warn)
    return ProbeFile(image=found["image"], repairs=found["repairs"], pixel_type=found["pixel_type"],
                     compression=found["compression"])


def altitude_azimuth(direction: np.ndarray) -> tuple[float, float]:
    """Degrees above the horizon and compass azimuth (north 0, east 90) of a unit vector in
    the world frame (+Y up, +X east, +Z south)."""
    x, y, z = (float(v) for v in direction)
    altitude = math.degrees(math.asin(max(-1.0, min(1.0, y))))
    azimuth = math.degrees(math.atan2(x, -z)) % 360.0
    return altitude, azimuth


def sun_alignment(image: np.ndarray, hour: float, day_of_year: float = 172.0, latitude: float = 45.0) -> np.ndarray:
    """The rotation about +Y that turns a probe's light (its luminance moment) to the sky's
    sun azimuth at solar time `hour`; the identity while the sun is below the horizon
    (day_cycle.h's sun_alignment)."""
    return _runtime.sun_alignment(probe_light_moment(image), hour=hour, day_of_year=day_of_year, latitude=latitude)


def probe_lighting(path: str | os.PathLike, order: int, rotation: np.ndarray | None = None,
                   align_to_sun: Mapping[str, float] | None = None) -> np.ndarray:
    """(order², 3) RGB SH of the probe in `path`, optionally rotated by the 3x3 `rotation`
    (the lighting arriving from R ω is the probe's lighting from ω), or turned about +Y so
    its light comes from the sky's sun azimuth: align_to_sun={"hour": h, "day_of_year": ..,
    "latitude": ..} (see sun_alignment)."""
    image = read_probe(path).image
    if align_to_sun is not None:
        if rotation is not None:
            raise ValueError("probe_lighting: give rotation or align_to_sun, not both")
        rotation = sun_alignment(image, **align_to_sun)
    coefficients = _runtime.project_latlong(image, order, frame="y_up")
    if rotation is not None:
        coefficients = _runtime.sh_rotate(np.ascontiguousarray(coefficients), np.asarray(rotation, dtype=np.float64))
    return coefficients


@dataclass(frozen=True)
class ExtractedSun:
    """A probe's dominant light taken out of it (extract_sun): the probe without it, and the
    light as Renderer.set_sun takes it."""

    image: np.ndarray         # (H, W, 3) float32: the probe, the light's texels replaced by their surround
    direction: np.ndarray     # (3,) unit, towards the light (y_up frame)
    irradiance: np.ndarray    # (3,) RGB: Σ (L - surround) Ω over the light's texels
    fraction: float           # of the probe's luminance ∫ Y dΩ that the light carries
    solid_angle: float        # steradians of the texels taken


def extract_sun(image: np.ndarray, radius_degrees: float = 4.0, min_fraction: float = 0.05) -> ExtractedSun | None:
    """The probe's dominant light, when it has one (probe.h extract_dominant_light, which
    prt-demo uses too): the texels within `radius_degrees` of its brightest texel that are
    brighter than their surround (the median of the ring out to twice the radius), less that
    surround, as a distant light of direction their energy-weighted mean and irradiance their
    Σ (L - surround) Ω. The probe keeps the surround in their place, so the two together hold
    the probe's energy exactly. None when that light carries less than `min_fraction` of the
    probe's ∫ Y dΩ (an overcast probe or an interior: no sun to take out). Its SH
    (project_latlong of `image`) then rings less, and the light gets an exact cosine and a
    sharp shadow (docs/accuracy.md)."""
    found = _runtime.extract_dominant_light(np.ascontiguousarray(image, np.float32), radius_degrees=radius_degrees,
                                            min_fraction=min_fraction)
    if found is None:
        return None
    return ExtractedSun(image=found["image"], direction=found["direction"], irradiance=found["irradiance"],
                        fraction=float(found["fraction"]), solid_angle=float(found["solid_angle"]))


def blend(lightings: Sequence[np.ndarray], weights: Sequence[float]) -> np.ndarray:
    """Σ w_k L_k: SH lighting is linear, so a blend of probes is the blend of their SH."""
    if len(lightings) != len(weights) or not lightings:
        raise ValueError("blend: need one weight per lighting, and at least one")
    shapes = {np.shape(lighting) for lighting in lightings}
    if len(shapes) != 1:
        raise ValueError(f"blend: lightings have different shapes {sorted(shapes)}")
    return sum(float(w) * np.asarray(lighting, dtype=np.float64) for lighting, w in zip(lightings, weights))


def day_cycle(keyed: Mapping[float, np.ndarray], hour: float) -> np.ndarray:
    """Lighting at time of day `hour` from any lightings keyed by hour: linear between the
    two neighbouring keys, wrapping at midnight (the blend the DayCycle of real probes uses)."""
    hours = sorted(keyed)
    weights = day_blend_weights(hours, hour)
    return blend([keyed[h] for h in hours], weights)


def probe_day_cycle(directory: str | os.PathLike, order: int, day_of_year: float = 172.0,
                    latitude: float = 45.0) -> DayCycle:
    """The DayCycle of the probes named by DAY_CYCLE_KEYS in `directory` (<name>.exr), as
    prt-demo builds it; the probes' repair warnings are left to the caller's filters."""
    images = [read_probe(os.path.join(directory, f"{name}.exr")).image for _, name in DAY_CYCLE_KEYS]
    return DayCycle(images, order, day_of_year=day_of_year, latitude=latitude)


__all__ = [
    "DAY_CYCLE_KEYS",
    "LUMINANCE",
    "SUN_SOLID_ANGLE",
    "DayCycle",
    "ProbeFile",
    "altitude_azimuth",
    "azimuth_turn",
    "blend",
    "day_blend_weights",
    "day_cycle",
    "extract_sun",
    "ExtractedSun",
    "load_probe",
    "probe_day_cycle",
    "probe_light_moment",
    "probe_lighting",
    "read_probe",
    "sky_lighting",
    "sky_radiance",
    "sun_alignment",
    "sun_direction",
    "sun_radiance",
]
