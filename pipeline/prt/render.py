"""Headless rendering of bundles (runtime/gl: renderer.h, render_method.h, scene_view.h):
the Renderer and its methods, the camera a viewer of a bundle uses, display tone mapping
and frame timing."""

from __future__ import annotations

import statistics
from collections.abc import Sequence

import numpy as np

from ._runtime import RENDER_METHODS, Camera, OrbitView, Renderer, bundle_view, orbit_camera


TONE_CURVES = ("reinhard", "aces")


def tone_map(image: np.ndarray, exposure: float = 1.0, curve: str = "reinhard") -> np.ndarray:
    """Linear radiance to 8-bit sRGB for display, as prt-demo does: after the exposure,
    Reinhard x / (1 + x), or "aces": the filmic curve fitted to the ACES reference rendering
    and output transforms by Narkowicz (2015), x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)
    clamped to [0, 1]; then the sRGB transfer function (IEC 61966-2-1)."""
    if curve not in TONE_CURVES:
        raise ValueError(f"tone_map: curve must be one of {', '.join(TONE_CURVES)}, not {curve!r}")
    x = np.maximum(image * exposure, 0.0)
    if curve == "aces":
        x = np.clip(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    else:
        x = x / (1.0 + x)
    x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.round(np.clip(x, 0, 1) * 255).astype(np.uint8)


def auto_exposure(lighting: np.ndarray, sun_direction=None, sun_irradiance=None, key: float = 0.18) -> float:
    """The exposure that puts a white Lambertian surface facing up, unoccluded, at `key`
    (photographic middle grey) under `lighting` ((n², 3) RGB SH) and the analytic sun, if
    given: key π / E, E the luminance of its irradiance Σ_k L_k h_k(up) (order-3 cosine) +
    E_sun max(s_y, 0). Derived from the lighting, not the image, so a change of hour moves
    the exposure as a camera's metering would (prt-demo's --exposure auto)."""
    from .lighting import LUMINANCE
    from .sh import clamped_cosine_zonal, zonal_rotate

    lighting = np.asarray(lighting, np.float64)
    terms = min(9, len(lighting))
    h = np.asarray(zonal_rotate(clamped_cosine_zonal(3), np.array([[0.0, 1.0, 0.0]])), np.float64)[0][:terms]
    irradiance = float(h @ lighting[:terms] @ LUMINANCE)
    if sun_direction is not None and sun_irradiance is not None:
        irradiance += max(float(sun_direction[1]), 0.0) * float(np.asarray(sun_irradiance, np.float64) @ LUMINANCE)
    return key * np.pi / irradiance if irradiance > 0 else 1.0


def frame_ms(renderer: Renderer, methods: Sequence[str], frames: int, clock: str = "wall") -> dict[str, float]:
    """Median draw time (ms) of each method over `frames` frames, drawn in turn so that
    drift hits every method alike, after one untimed warm-up frame each (shader variants,
    caches). `clock`: "wall", the CPU's around draw + glFinish, or "gpu", the
    GL_TIME_ELAPSED query around the frame's commands. Which to trust: trusted_clock.
    Each frame ends with glFinish (Renderer.finish_frames, restored afterwards), so that
    both clocks time that frame alone."""
    if clock not in ("wall", "gpu"):
        raise ValueError(f"frame_ms: clock must be wall or gpu, not {clock!r}")
    key = "draw_us" if clock == "wall" else "gpu_draw_us"
    if frames < 1:
        raise ValueError("frame_ms: frames must be at least 1")
    timed: dict[str, list[float]] = {method: [] for method in methods}
    pipelined = not renderer.finish_frames
    renderer.finish()
    renderer.finish_frames = True
    try:
        for method in timed:
            renderer.render(method)
        for _ in range(frames):
            for method, samples in timed.items():
                renderer.render(method)
                samples.append(renderer.timings[key] / 1000.0)
    finally:
        renderer.finish_frames = not pipelined
    return {method: statistics.median(samples) for method, samples in timed.items()}


# Tile sides R that give each LH table layout about 2,000 texels (the dual paraboloid's
# 2 x 32 x 32 = 2,048): octahedral 45² = 2,025, cube map 6 x 18² = 1,944, latitude-longitude
# 2 x 32 x 32 = 2,048, for comparisons at equal table size (Renderer.lh_resolution).
EQUAL_TEXEL_RESOLUTION = {"dual_paraboloid": 32, "octahedral": 45, "cube_map": 18, "latitude_longitude": 32}


def trusted_clock(renderer: Renderer) -> str:
    """"wall" on a CPU rasteriser (llvmpipe, softpipe: its timer query covers only part of
    the work, 2.7 ms of a 40 ms frame in one measurement here and 19.4 of 19.6 ms in
    another), "gpu" on a GPU (the wall clock there adds the driver's and the readback's
    latency to the GPU's work)."""
    description = renderer.context_description.lower()
    return "wall" if "llvmpipe" in description or "softpipe" in description else "gpu"


__all__ = ["EQUAL_TEXEL_RESOLUTION", "RENDER_METHODS", "TONE_CURVES", "Camera", "OrbitView", "Renderer",
           "auto_exposure", "bundle_view", "frame_ms", "orbit_camera", "tone_map", "trusted_clock"]
