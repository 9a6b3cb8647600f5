"""prt-probe: what a lat-long OpenEXR light probe holds, before it lights a scene.

For each probe: size, pixel type, compression, the texels repaired (NaN, infinite,
negative), the mean radiance (RGB, the probe's units), the brightest texel's direction and
the dominant light direction (the luminance-weighted mean direction, which is what the SH
linear band carries), as altitude above the horizon and compass azimuth (world frame of
docs/sh-conventions.md: +Y up, +X east, +Z south). --order N adds the probe's RGB SH
coefficients (y_up frame) to the JSON. Exit 1 with one line naming the file on bad input."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from ..atomic import atomic_write_bytes
from ..lighting import LUMINANCE, altitude_azimuth, probe_light_moment, read_probe
from ..sh import MAX_SH_ORDER, latlong_directions, latlong_row_solid_angles, project_latlong
from . import quiet_broken_pipe


def describe(path: Path, order: int | None) -> dict:
    probe = read_probe(path, warn=False)  # the repairs are reported below instead
    image = probe.image.astype(np.float64)
    directions = latlong_directions(probe.height, probe.width, frame="y_up")
    solid_angle = latlong_row_solid_angles(probe.height, probe.width)[:, None]
    luminance = image @ LUMINANCE
    total_solid_angle = solid_angle.sum() * probe.width
    mean_radiance = (image * solid_angle[..., None]).sum(axis=(0, 1)) / total_solid_angle
    brightest = np.unravel_index(int(np.argmax(luminance)), luminance.shape)
    info = {
        "file": str(path),
        "width": probe.width,
        "height": probe.height,
        "pixel_type": probe.pixel_type,
        "compression": probe.compression,
        "repaired": probe.repairs,
        "mean_radiance": [float(v) for v in mean_radiance],
        "peak_luminance": float(luminance[brightest]),
        "brightest_direction": [float(v) for v in directions[brightest]],
    }
    # ∫ Y ω dω / ∫ Y dω: its direction is the dominant light's, its length the directionality
    moment = probe_light_moment(probe.image)
    norm = float(np.linalg.norm(moment))
    info["directionality"] = norm
    info["dominant_direction"] = [float(v) for v in moment / norm] if norm > 0 else None
    if order is not None:
        info["sh_order"] = order
        info["sh"] = project_latlong(probe.image, order, frame="y_up").tolist()
    return info


def format_text(info: dict) -> str:
    repaired = info["repaired"]
    altitude, azimuth = altitude_azimuth(np.array(info["brightest_direction"]))
    lines = [
        f"{info['file']}: {info['width']}x{info['height']} {info['pixel_type']}, {info['compression']}",
        f"  repaired texel values: {repaired['nan']} NaN, {repaired['infinite']} infinite, "
        f"{repaired['negative']} negative",
        "  mean radiance (RGB): " + " ".join(f"{v:.4g}" for v in info["mean_radiance"]),
        f"  brightest texel: luminance {info['peak_luminance']:.4g} at altitude {altitude:.1f}°, "
        f"azimuth {azimuth:.1f}°",
    ]
    if info["dominant_direction"] is not None:
        altitude, azimuth = altitude_azimuth(np.array(info["dominant_direction"]))
        lines.append(f"  dominant light: altitude {altitude:.1f}°, azimuth {azimuth:.1f}° "
                     f"(directionality {info['directionality']:.3f})")
    return "\n".join(lines)


@quiet_broken_pipe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-probe", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("probes", type=Path, nargs="+", help="lat-long OpenEXR files")
    parser.add_argument("--order", type=int, default=None, help="add RGB SH coefficients of this order to the JSON")
    parser.add_argument("--json", type=Path, default=None, help="write the figures as JSON here ('-': stdout)")
    args = parser.parse_args(argv)
    if args.order is not None and not 1 <= args.order <= MAX_SH_ORDER:
        parser.error(f"--order must be in 1..{MAX_SH_ORDER}")
    infos = []
    for path in args.probes:
        try:
            infos.append(describe(path, args.order))
        except ValueError as error:
            print(f"prt-probe: {error}", file=sys.stderr)
            return 1
    if args.json is None or str(args.json) != "-":
        print("\n".join(format_text(info) for info in infos))
    if args.json is not None:
        text = json.dumps(infos, indent=2) + "\n"
        if str(args.json) == "-":
            sys.stdout.write(text)
        else:
            try:
                atomic_write_bytes(args.json, text.encode("utf-8"))
            except OSError as error:  # the message names the file
                print(f"prt-probe: {error}", file=sys.stderr)
                return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
