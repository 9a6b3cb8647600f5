"""prt-contact-sheet: renders a bundle across the day, headless, into one PNG.

--lighting sky (default): six times of day under the Preetham sky with its sun drawn
analytically (Renderer.set_sun, its shadow from a --shadow-map of 2048 texels a side;
--sun sh puts it Hann-windowed in the SH instead; latitude
45°N, midsummer, turbidity 3 unless --latitude, --day, --turbidity say otherwise;
prt.sky_lighting) and two real probes (courtyard, sunset). --lighting probes:
six times of day from the real probes blended through the day (sunrise 06:30, courtyard
10:00, city 13:00, forest 16:00, sunset 18:30, night 22:00; prt.lighting.DayCycle, the
day cycle prt-demo shows), each turned about the vertical so its light comes from the sky's
sun azimuth at its key hour (prt.lighting.sun_alignment; night is left as it is), and the
studio and interior probes. --lighting windows: the sky at --hour (default 07:00, a low,
strong sun) with each sun window (none, hann, lanczos, sinc4, nonnegative), ours (raw)
above and unshadowed below, printing each tile's lowest radiance and its share of negative
pixels (where SH ringing goes below zero). Each tile shows its sky (with the sun's disc) or
probe behind the scene (--background none: black) and is tone-mapped with the ACES fit
(--tone reinhard for Reinhard) after an exposure derived from its lighting (--exposure auto:
a white up-facing surface at middle grey; or a number). Tiles are labelled; the camera is prt-demo's
(prt.render.bundle_view: the manifest's [camera], else the geometry framed). Probes come from
scripts/fetch-probes.sh (assets/probes)."""

from __future__ import annotations

import argparse
import io
import sys
import warnings
from pathlib import Path

import numpy as np

from ..atomic import atomic_write_bytes
from ..bundle import BundleError
from ..lighting import (DAY_CYCLE_KEYS, SUN_SOLID_ANGLE, probe_day_cycle, read_probe, sky_lighting, sky_radiance,
                        sun_direction, sun_radiance)
from ..render import TONE_CURVES, Renderer, auto_exposure, bundle_view, tone_map
from ..sh import latlong_directions, project_latlong
from . import quiet_broken_pipe

HOURS = (6.5, 9.0, 12.0, 15.0, 18.0, 21.0)
SKY_HOURS = (6.0, 8.0, 10.5, 13.0, 16.5, 19.0)
SINGLE = {"probes": ("studio", "interior"), "sky": ("courtyard", "sunset"), "windows": ()}
WINDOWS = ("none", "hann", "lanczos", "sinc4", "nonnegative")


def clock(hour: float) -> str:
    return f"{int(hour):02d}:{int(round((hour % 1) * 60)):02d}"


def sky_settings(args) -> dict:
    return {"day_of_year": args.day, "latitude": args.latitude, "turbidity": args.turbidity}


def parse_arguments(argv):
    root = Path(__file__).resolve().parents[3]
    parser = argparse.ArgumentParser(prog="prt-contact-sheet", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("bundle", type=Path)
    parser.add_argument("-o", "--output", type=Path, required=True, help="PNG to write")
    parser.add_argument("--probes", type=Path, default=root / "assets" / "probes")
    parser.add_argument("--size", default="480x270", help="tile size")
    parser.add_argument("--method", default="auto", choices=["auto", "raw", "pca", "per_mesh", "unshadowed"],
                        help="sky and probes sheets; auto: per_mesh for a bundle with a representation per mesh, "
                             "raw where the bundle has it, else PCA (the windows sheet draws that and unshadowed)")
    parser.add_argument("--exposure", default="auto",
                        help="auto (default: a white up-facing surface at middle grey under each tile's lighting, "
                             "prt.render.auto_exposure) or a number")
    parser.add_argument("--tone", default="aces", choices=list(TONE_CURVES),
                        help="display curve: the ACES fit (default) or Reinhard")
    parser.add_argument("--background", default="environment", choices=["environment", "none"],
                        help="draw each tile's sky (with the sun's disc) or probe behind the scene (default)")
    parser.add_argument("--lighting", default="sky", choices=["sky", "probes", "windows"])
    parser.add_argument("--latitude", type=float, default=45.0, help="sky: degrees north (default 45)")
    parser.add_argument("--day", type=float, default=172.0, help="sky: day of year (default 172, midsummer)")
    parser.add_argument("--turbidity", type=float, default=3.0, help="sky: haze, 1.7..12 (default 3)")
    parser.add_argument("--hour", type=float, default=7.0, help="windows sheet: solar time (default 7)")
    parser.add_argument("--sun", default="analytic", choices=["analytic", "sh"],
                        help="sky sheet: the sun per pixel (analytic, the default: Renderer.set_sun) or in the SH "
                             "lighting (Hann-windowed); the windows sheet always puts it in the SH")
    parser.add_argument("--shadow-map", type=int, default=2048,
                        help="texels per side of the analytic sun's shadow map (default 2048; 0: the baked "
                             "visibility's shadow)")
    args = parser.parse_args(argv)
    try:
        args.width, args.height = (int(v) for v in args.size.split("x"))
        assert args.width > 0 and args.height > 0
    except (ValueError, AssertionError):
        parser.error(f"--size must look like 480x270, got '{args.size}'")
    try:
        sky_lighting(1, hour=args.hour, height=4, **sky_settings(args))
    except ValueError as error:
        parser.error(str(error))
    if args.exposure != "auto":
        try:
            args.exposure = float(args.exposure)
            assert args.exposure > 0
        except (ValueError, AssertionError):
            parser.error(f"--exposure must be auto or a positive number, got '{args.exposure}'")
    return args


def sky_image(args, hour: float, height: int = 128) -> np.ndarray:
    """The Preetham sky at `hour` as a lat-long image (the background; its sun is the disc
    the renderer draws)."""
    directions = latlong_directions(height, 2 * height)
    return sky_radiance(directions, hour=hour, **sky_settings(args)).astype(np.float32)


def tiles_for(args, order: int) -> list[tuple]:
    """(label, SH lighting, method, analytic sun: (direction, irradiance) or None,
    background lat-long image or None) per tile."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the probes' negative texels are repaired (docs/lighting.md)
        singles = {name: read_probe(args.probes / f"{name}.exr").image for name in SINGLE[args.lighting]}
        if args.lighting == "probes":
            # each probe turned so its light comes from the sky's sun azimuth at its key hour
            cycle = probe_day_cycle(args.probes, order, day_of_year=args.day, latitude=args.latitude)
            tiles = [(f"{clock(h)}  probe day cycle", cycle.lighting(h), args.method, None, None) for h in HOURS]
        elif args.lighting == "sky":
            hemisphere = "N" if args.latitude >= 0 else "S"
            where = f"{abs(args.latitude):g}{hemisphere}, day {args.day:g}, T {args.turbidity:g}"
            analytic = args.sun == "analytic"
            tiles = [(f"{clock(h)}  sky, {where}", sky_lighting(order, hour=h, sun=not analytic, **sky_settings(args)),
                      args.method, sun_of(args, h) if analytic else None, sky_image(args, h)) for h in SKY_HOURS]
        else:
            tiles = [(f"{clock(args.hour)} {method}, sun window {window}",
                      sky_lighting(order, hour=args.hour, sun_window=window, **sky_settings(args)), method, None,
                      sky_image(args, args.hour)) for method in (args.method, "unshadowed") for window in WINDOWS]
    return tiles + [(f"probe: {name}", project_latlong(image, order, frame="y_up"), args.method, None, image)
                    for name, image in singles.items()]


def sun_of(args, hour: float) -> tuple:
    """The sky's sun at `hour` for Renderer.set_sun: its direction and irradiance (radiance x solid angle)."""
    settings = sky_settings(args)
    direction = sun_direction(hour=hour, day_of_year=settings["day_of_year"], latitude=settings["latitude"])
    return tuple(direction), tuple(SUN_SOLID_ANGLE * sun_radiance(hour=hour, **settings))


@quiet_broken_pipe
def main(argv: list[str] | None = None) -> int:
    from PIL import Image, ImageDraw

    args = parse_arguments(argv)
    needed = list(SINGLE[args.lighting]) + ([name for _, name in DAY_CYCLE_KEYS] if args.lighting == "probes" else [])
    missing = [name for name in needed if not (args.probes / f"{name}.exr").is_file()]
    if missing:
        print(f"prt-contact-sheet: {args.probes}: missing probes {', '.join(missing)} (run scripts/fetch-probes.sh)",
              file=sys.stderr)
        return 1
    width, height = args.width, args.height
    try:
        renderer = Renderer(width=width, height=height)
        renderer.load_bundle(str(args.bundle))
        view = bundle_view(str(args.bundle), aspect=width / height)
    except (BundleError, RuntimeError) as error:
        print(f"prt-contact-sheet: {error}", file=sys.stderr)
        return 1
    if view.note:
        print(f"prt-contact-sheet: {args.bundle}: {view.note}; framing the geometry")
    renderer.set_camera(view.camera())
    try:
        renderer.sun_shadow_map = args.shadow_map
    except ValueError as error:
        print(f"prt-contact-sheet: --shadow-map: {error}", file=sys.stderr)
        return 2
    if args.method == "auto":
        args.method = renderer.default_method
    drawn = renderer.render_image("material", alpha=True)[..., 3] > 0.5
    tiles = tiles_for(args, renderer.lighting_order)
    columns = len(WINDOWS) if args.lighting == "windows" else 4
    sheet = Image.new("RGB", (columns * width, -(-len(tiles) // columns) * height))
    for index, (label, lighting, method, sun, background) in enumerate(tiles):
        renderer.set_lighting(np.ascontiguousarray(lighting, dtype=np.float32))
        if sun is None:
            renderer.clear_sun()
        else:
            renderer.set_sun(direction=sun[0], irradiance=sun[1])
        if background is not None and args.background == "environment":
            renderer.set_environment(np.ascontiguousarray(background, dtype=np.float32))
        else:
            renderer.clear_environment()
        exposure = args.exposure if args.exposure != "auto" else auto_exposure(
            lighting, *(sun if sun is not None else (None, None)))
        radiance = renderer.render_image(method)
        if args.lighting == "windows":
            pixels = radiance[drawn]
            print(f"prt-contact-sheet: {label}: lowest radiance {pixels.min():+.4f} (mean {pixels.mean():.4f}), "
                  f"negative pixels {100 * (pixels < 0).any(axis=-1).mean():.2f}%")
        tile = Image.fromarray(tone_map(radiance, exposure, args.tone))
        draw = ImageDraw.Draw(tile)
        draw.rectangle([0, 0, 8 + 7 * len(label), 16], fill=(0, 0, 0))
        draw.text((4, 3), label, fill=(255, 255, 255))
        sheet.paste(tile, ((index % columns) * width, (index // columns) * height))
    buffer = io.BytesIO()
    sheet.save(buffer, format="PNG")
    try:
        atomic_write_bytes(args.output, buffer.getvalue())
    except OSError as error:  # a full disk, a read-only folder: the message names the file
        print(f"prt-contact-sheet: {error}", file=sys.stderr)
        return 1
    print(f"prt-contact-sheet: wrote {args.output} ({len(tiles)} tiles of {width}x{height})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
