"""Headless rendering of bundles (runtime/gl: renderer.h, render_method.h, scene_view.h):
the Renderer and its methods, the camera a viewer of a bundle uses, display tone mapping
and frame timing."""

from __future__ import annotations

import statistics
from collections.abc import Sequence

import numpy as np

from ._runtime import RENDER_METHODS, Camera, OrbitView, Renderer, bundle_view, orbit_camera


def tone_map(image: np.ndarray, exposure: float = 1.0) -> np.ndarray:
    """Linear radiance to 8-bit sRGB for display, as prt-demo writes its PNGs: Reinhard
    x / (1 + x) after the exposure, then the sRGB transfer function (IEC 61966-2-1)."""
    x = np.maximum(image * exposure, 0.0)
    x = x / (1.0 + x)
    x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.round(np.clip(x, 0, 1) * 255).astype(np.uint8)


def frame_ms(renderer: Renderer, methods: Sequence[str], frames: int) -> dict[str, float]:
    """Median draw time (ms, CPU wall clock around draw + glFinish) of each method over
    `frames` frames, drawn in turn so that drift hits every method alike, after one
    untimed warm-up frame each (shader variants, caches)."""
    if frames < 1:
        raise ValueError("frame_ms: frames must be at least 1")
    timed: dict[str, list[float]] = {method: [] for method in methods}
    for method in timed:
        renderer.render(method)
    for _ in range(frames):
        for method, samples in timed.items():
            renderer.render(method)
            samples.append(renderer.timings["draw_us"] / 1000.0)
    return {method: statistics.median(samples) for method, samples in timed.items()}


__all__ = ["RENDER_METHODS", "Camera", "OrbitView", "Renderer", "bundle_view", "frame_ms", "orbit_camera", "tone_map"]
