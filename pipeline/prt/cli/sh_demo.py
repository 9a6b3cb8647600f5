"""A short demonstration of the SH core, run by the README's main command until the cooker
and renderer exist: it projects a synthetic sky, computes order-3 irradiance and compares
it with brute-force integration of the same image, rotates the lighting, and windows the
sun's ringing away."""

from __future__ import annotations

import argparse
import time

import numpy as np

from .. import __version__, sh
from . import quiet_broken_pipe


def synthetic_sky(height: int, width: int, sun_elevation_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """A lat-long (y_up) sky: blue gradient above, dim ground below, a small bright sun."""
    directions = sh.latlong_directions(height, width, frame="y_up")
    up = directions[..., 1]
    sky = np.where(up[..., None] > 0,
                   np.array([0.25, 0.45, 0.9]) * (0.4 + 0.6 * up[..., None]),
                   np.array([0.12, 0.1, 0.08]))
    elevation = np.radians(sun_elevation_deg)
    sun = np.array([np.cos(elevation), np.sin(elevation), 0.0])
    sun_disc = (directions @ sun) > np.cos(np.radians(2.0))
    sky[sun_disc] = np.array([5000.0, 4700.0, 4300.0])
    return sky.astype(np.float32), directions


def brute_force_irradiance(image: np.ndarray, directions: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """E(n) = Σ_texels L · max(0, n·ω) · Δω, texel-centre rule with exact solid angles."""
    height, width = image.shape[:2]
    solid = np.repeat(sh.latlong_row_solid_angles(height, width), width)
    cosines = np.clip(directions.reshape(-1, 3) @ normals.T, 0.0, None)  # texels x normals
    return (cosines * solid[:, None]).T @ image.reshape(-1, 3)


@quiet_broken_pipe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-sh-demo", description=__doc__)
    parser.add_argument("--size", type=int, default=256, help="lat-long height in texels (width is twice)")
    parser.add_argument("--sun-elevation", type=float, default=30.0, help="sun elevation in degrees")
    args = parser.parse_args(argv)
    if args.size < 4:
        parser.error("--size must be at least 4")

    print(f"prt {__version__}: SH core demonstration (orders 1..{sh.MAX_SH_ORDER})")
    image, directions = synthetic_sky(args.size, 2 * args.size, args.sun_elevation)
    start = time.perf_counter()
    lighting = sh.project_latlong(image, 3, frame="y_up")
    projection_ms = (time.perf_counter() - start) * 1e3
    print(f"  projected a {args.size}x{2 * args.size} sky (sun {args.sun_elevation:g} deg up) to order 3 "
          f"in {projection_ms:.1f} ms")

    normals = np.array([[0, 1, 0], [1, 0, 0], [0, 0, 1], [-1, 0, 0], [0, -1, 0]], dtype=np.float64)
    irradiance = sh.zonal_rotate(sh.clamped_cosine_zonal(3), normals) @ lighting
    reference = brute_force_irradiance(image, directions, normals)
    peak = reference[:, 1].max()
    print("  order-3 irradiance vs brute-force integration of the image (green channel;")
    print("  errors in % of the peak irradiance, since a strong sun makes order 3 ring):")
    for name, value, truth in zip(["+Y (up)", "+X (sunward)", "+Z", "-X", "-Y (down)"],
                                  irradiance[:, 1], reference[:, 1]):
        print(f"    {name:13s} SH {value:9.3f}   exact {truth:9.3f}   error {100 * (value - truth) / peak:+6.2f}%")

    quarter_turn = sh.rotation_about_axis(np.array([0.0, 1.0, 0.0]), np.pi / 2)
    rotated = sh.sh_rotate(lighting, quarter_turn)
    moved = sh.zonal_rotate(sh.clamped_cosine_zonal(3), quarter_turn @ normals[1]) @ rotated
    print(f"  rotating the lighting 90 deg about +Y moves the sunward irradiance with it: "
          f"{moved[1]:.3f} (was {irradiance[1, 1]:.3f})")

    kernel = sh.clamped_cosine_zonal(3) * np.sqrt(4 * np.pi / (2 * np.arange(3) + 1))
    green = np.ascontiguousarray(lighting[:, 1])
    raw_minimum, _ = sh.sh_minimum(np.repeat(kernel, [1, 3, 5]) * green)
    window = sh.nonnegative_window(green, kernel=kernel)
    print(f"  irradiance minimum over all normals: {raw_minimum:.3f} unwindowed, "
          f"{window['minimum']:.3f} with the non-negative Hann window (width {window['width']:.3f})")

    start = time.perf_counter()
    counts = [sh.gaunt_entry_count(order) for order in range(3, 9)]
    print(f"  Gaunt tensor to order 15 in {(time.perf_counter() - start) * 1e3:.0f} ms; "
          f"unique non-zeros for orders 3..8: {counts}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
