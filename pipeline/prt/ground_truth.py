"""Monte Carlo ground truth for the whole pipeline (docs/design.md, "Ground truth").

What the runtime approximates, computed without SH: at each surface point,

    I(x) = albedo(x) · S(x),   S(x) = 1/π ∫ L(ω) V(x, ω) [n_g·ω > 0] max(n_s·ω, 0) dω,

with the exact Embree visibility of the bundle's own triangles, the surface blocking
everything below its geometric horizon, the normal-mapped shading normal n_s, the full
environment as a piecewise-constant lat-long image (y_up, the function the SH projection
integrates) and the sun as a small distant disc. With `bounces` > 0 the blocked directions
see the surfaces they hit, diffuse with the scene's albedo (SceneAlbedo: each material's
colour times its sRGB texture), so S gains the inter-reflected light. Estimator and noise:
pipeline/ground_truth/include/prt_ground_truth/ground_truth.h (cosine and environment sampling combined
with the balance heuristic; iid standard error per point).

render() draws the same camera as the runtime: the renderer's debug passes give each
pixel's world position, triangle (face) normal, shading normal and albedo, so the reference
image compares with the runtime's pixel for pixel."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass

import numpy as np

from . import _ground_truth
from .albedo import SceneAlbedo, scene_albedo
from .bundle import BundleReader
from .lighting import SUN_SOLID_ANGLE, sky_radiance, sun_direction, sun_radiance
from .sh import latlong_directions


@dataclass
class Lighting:
    """A distant environment for the reference: radiance image plus an optional sun."""

    environment: np.ndarray  # (H, 2H, 3) float32, y_up lat-long
    sun_direction: np.ndarray | None = None  # unit, towards the sun
    sun_irradiance: np.ndarray | None = None  # RGB radiance x solid angle


def sky(hour: float = 10.5, day_of_year: float = 172.0, latitude: float = 45.0, turbidity: float = 3.0,
        ground=(0.05, 0.05, 0.05), height: int = 256) -> Lighting:
    """The Preetham sky of prt.sky_lighting as an image, with its sun as a disc."""
    directions = latlong_directions(height, 2 * height, frame="y_up")
    radiance = sky_radiance(directions.reshape(-1, 3), hour=hour, day_of_year=day_of_year, latitude=latitude,
                                     turbidity=turbidity, ground=ground)
    sun = sun_direction(hour=hour, day_of_year=day_of_year, latitude=latitude)
    disc = SUN_SOLID_ANGLE * sun_radiance(hour=hour, day_of_year=day_of_year, latitude=latitude, turbidity=turbidity)
    return Lighting(radiance.reshape(height, 2 * height, 3).astype(np.float32), sun, disc)


def shading(positions: np.ndarray, indices: np.ndarray, points: np.ndarray, geometric_normals: np.ndarray,
            shading_normals: np.ndarray, lighting: Lighting, samples: int = 256, seed: int = 0,
            threads: int = 0, bounces: int = 0, albedo: SceneAlbedo | None = None) -> tuple[np.ndarray, np.ndarray]:
    """S and its standard error, (n, 3) each, at `points` of the scene (positions, indices);
    `bounces` > 0 follows diffuse paths over `albedo` (required then) for up to that many hits."""
    if bounces > 0 and albedo is None:
        raise ValueError("ground truth: bounces need the scene's albedo (SceneAlbedo)")
    surfaces = albedo.arguments() if albedo is not None and bounces > 0 else {}
    sun = {}
    if lighting.sun_direction is not None:
        sun = {"sun_direction": np.asarray(lighting.sun_direction, np.float32).tolist(),
               "sun_irradiance": np.asarray(lighting.sun_irradiance, np.float32).tolist()}
    result = _ground_truth.ground_truth_shading(positions, indices, points, geometric_normals, shading_normals,
                                                lighting.environment, samples=samples, seed=seed, threads=threads,
                                                bounces=bounces, **sun, **surfaces)
    return result["mean"], result["standard_error"]


@dataclass
class Surface:
    """What the reference needs of the scene and of each drawn pixel, from the bundle and
    the renderer's debug passes for its current camera."""

    positions: np.ndarray  # (V, 3) the bundle's triangles, for visibility
    indices: np.ndarray  # (T, 3)
    drawn: np.ndarray  # (H, W) bool
    points: np.ndarray  # (n, 3) world positions of the drawn pixels
    geometric_normals: np.ndarray  # (n, 3) the triangle's normal, as the bake's hemisphere
    shading_normals: np.ndarray  # (n, 3) normal-mapped
    albedo: np.ndarray  # (n, 3)

    def digest(self) -> str:
        """Equal digests, equal references (for a given lighting, sample count and seed):
        bundles that differ only in how visibility is stored or compressed share one."""
        hash_ = hashlib.sha256()
        for array in (self.positions, self.indices, self.drawn, self.points, self.geometric_normals,
                      self.shading_normals, self.albedo):
            hash_.update(np.ascontiguousarray(array).tobytes())
        return hash_.hexdigest()


def surface(renderer, bundle_path: str | os.PathLike) -> Surface:
    """The Surface of the renderer's current camera and bundle (loaded from `bundle_path`)."""
    reader = BundleReader(os.fspath(bundle_path))
    position = renderer.render_image("position", alpha=True)
    drawn = position[..., 3] > 0.5
    return Surface(positions=np.asarray(reader.array("VPOS"), np.float32),
                   indices=np.asarray(reader.array("INDX"), np.uint32), drawn=drawn,
                   points=position[..., :3][drawn], geometric_normals=renderer.render_image("face_normal")[drawn],
                   shading_normals=renderer.render_image("shading_normal")[drawn],
                   albedo=renderer.render_image("albedo")[drawn])


def render_surface(pixels: Surface, lighting: Lighting, samples: int = 256, seed: int = 0, threads: int = 0,
                   bounces: int = 0, albedo: SceneAlbedo | None = None) -> dict:
    """The reference image of a Surface: {"image": (H, W, 3), "standard_error": (H, W, 3),
    "drawn": (H, W) bool}; with `bounces`, over the scene's `albedo`."""
    mean, error = shading(pixels.positions, pixels.indices, pixels.points, pixels.geometric_normals,
                          pixels.shading_normals, lighting, samples=samples, seed=seed, threads=threads,
                          bounces=bounces, albedo=albedo)
    image = np.zeros(pixels.drawn.shape + (3,), np.float32)
    standard_error = np.zeros_like(image)
    image[pixels.drawn] = pixels.albedo * mean
    standard_error[pixels.drawn] = pixels.albedo * error
    return {"image": image, "standard_error": standard_error, "drawn": pixels.drawn}


def render(renderer, bundle_path: str | os.PathLike, lighting: Lighting, samples: int = 256, seed: int = 0,
           threads: int = 0, bounces: int = 0) -> dict:
    """The reference image for the renderer's current camera and bundle (loaded from
    `bundle_path`): {"image": (H, W, 3), "standard_error": (H, W, 3), "drawn": (H, W) bool};
    `bounces` > 0 adds that many diffuse bounces over the bundle's own materials."""
    albedo = scene_albedo(bundle_path) if bounces > 0 else None
    return render_surface(surface(renderer, bundle_path), lighting, samples=samples, seed=seed, threads=threads,
                          bounces=bounces, albedo=albedo)
