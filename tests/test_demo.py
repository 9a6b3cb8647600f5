"""prt-demo renders the shipped scene headless to a PNG through EGL, opens a real GLFW
window under Xvfb (and saves its last frame), prints the talk-style benchmark table, and
fails with one clear line for a bad bundle or a missing display. Headless, it looks
through the bundle's camera hint under the Preetham sky at --hour: its PNG is the Python
renderer's image for that camera and prt.sky_lighting, tone-mapped the same way, to the
8-bit step (a few silhouette pixels may move with the float rounding of the orbit); a
camera hint it cannot use is named and the geometry is framed as for a bundle without one."""

import dataclasses
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from PIL import Image

import prt
from prt.bundle import read_bundle, write_bundle
from prt.render import tone_map
from prt.cook import cook
from prt.cook.variants import variant_data

ROOT = Path(__file__).resolve().parents[1]
BUILD = Path(os.environ.get("PRT_BUILD_DIR", ROOT / "build" / "python"))
DEMO = BUILD / "runtime" / "prt-demo"


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    assert DEMO.exists(), f"{DEMO} is missing: build with scripts/bootstrap.sh"
    directory = tmp_path_factory.mktemp("demo")
    # the corner with raw visibility beside its PCA (asked for: by default a bundle holds one), so
    # that every method the demo draws is there
    data = variant_data(ROOT / "assets" / "scenes" / "corner.toml", 4, 8)
    data["visibility"]["raw"] = True
    (directory / "corner.toml").write_text(tomli_w.dumps(data))
    cook(directory / "corner.toml", directory / "corner.prtb")
    return directory / "corner.prtb"


def test_default_method_is_what_the_bundle_stores(tmp_path):
    """A bundle with PCA only (the default when PCA is asked for) draws PCA without --method."""
    cook(ROOT / "assets" / "scenes" / "corner.toml", tmp_path / "corner.prtb")
    result = run(DEMO, tmp_path / "corner.prtb", "--headless", "--out", tmp_path / "frame.png", "--size", "64x36")
    assert result.returncode == 0, result.stderr
    pixels = np.asarray(Image.open(tmp_path / "frame.png"))
    assert (pixels.max(axis=-1) > 0).mean() > 0.2


def run(*arguments, env=None, timeout=300):
    return subprocess.run([str(a) for a in arguments], capture_output=True, text=True, timeout=timeout, env=env)


def test_headless_png(bundle, tmp_path):
    out = tmp_path / "frame.png"
    completed = run(DEMO, bundle, "--headless", "--out", out, "--size", "320x180", "--background", "none")
    assert completed.returncode == 0, completed.stderr
    image = np.asarray(Image.open(out))
    assert image.shape == (180, 320, 3)
    drawn = image.max(axis=-1) > 0  # without the environment the background is black
    assert 0.2 < drawn.mean() < 1 and image[drawn].mean() > 60 and image[drawn].std() > 10, (
        drawn.mean(), image[drawn].mean())
    # by default the sky fills the rest: no black pixel left
    with_sky = tmp_path / "sky.png"
    assert run(DEMO, bundle, "--headless", "--out", with_sky, "--size", "320x180").returncode == 0
    assert (np.asarray(Image.open(with_sky)).max(axis=-1) > 0).all()


def test_window_under_xvfb(bundle, tmp_path):
    assert shutil.which("xvfb-run"), "xvfb-run is missing: scripts/bootstrap.sh installs xvfb"
    out = tmp_path / "window.png"
    completed = run("xvfb-run", "-a", DEMO, bundle, "--size", "320x180", "--frames", "3", "--out", out)
    assert completed.returncode == 0, completed.stderr
    assert np.asarray(Image.open(out)).shape == (180, 320, 3)


def test_bench_table(bundle, tmp_path):
    """The talk's table in one command: every bundle's methods (named by what they store),
    the unshadowed baseline once, with and without the LH update, and pipelined (no glFinish,
    the GL timer read as each frame completes), as JSON and Markdown."""
    report, markdown = tmp_path / "bench.json", tmp_path / "bench.md"
    model = read_bundle(bundle)
    raw_only = tmp_path / "raw_only.prtb"
    write_bundle(raw_only, dataclasses.replace(model, pca=None))
    completed = run(DEMO, bundle, raw_only, "--bench", "--frames", "2", "--size", "160x90", "--json", report,
                    "--markdown", markdown)
    assert completed.returncode == 0, completed.stderr
    order, components = model.visibility_order, model.pca.components
    names = {"unshadowed", f"raw order {order}", f"PCA {components} (order {order})"}
    for method in names:
        assert method in completed.stdout and f"| {method} |" in markdown.read_text()
    document = json.loads(report.read_text())
    figures = document["methods"]
    again = f"raw order {order} [raw_only.prtb]"  # the same kind from another bundle: named by its file
    assert set(figures) == names | {again} and figures[again]["bundle"] == str(raw_only)
    # (llvmpipe's timer reads 0 for some pipelined frames: its clock covers part of the work)
    assert all(v["with_lh_update_ms"] > 0 and v["without_lh_update_ms"] > 0 and v["gl_timer_draw_ms"] >= 0
               and v["pipelined_ms"] > 0 and v["gl_timer_finished_draw_ms"] > 0 for v in figures.values())
    # a CPU rasteriser's timer query covers part of the work only: the wall clock is trusted there
    assert document["trusted_clock"] == ("wall" if "llvmpipe" in document["context"] else "gl_timer")
    # each frame's lighting (the sky's projection here) and LH update, timed in the same run
    assert document["lighting"] == "sky"
    assert all(v["lh_update_us"] > 0 and v["lighting_us"] > 0 for v in figures.values())
    assert "| LH update (µs) | lighting (µs) |" in markdown.read_text()
    assert "| pipelined (ms) | fps |" in markdown.read_text()
    assert not list(tmp_path.glob("*.tmp"))


def test_bench_with_the_day_cycle(bundle, tmp_path):
    """--bench --probes DIR lights each frame with the day cycle's blend of its probes and
    times the blend beside the LH update; a folder without the day's probes is refused."""
    from test_probe import write_exr

    report, probes = tmp_path / "bench.json", tmp_path / "probes"
    probes.mkdir()
    rng = np.random.default_rng(3)
    for name in ("sunrise", "courtyard", "city", "forest", "sunset", "night"):  # the day's keys (day_cycle.h)
        write_exr(probes / f"{name}.exr", (0.5 + rng.random((16, 32, 3))).astype(np.float32))
    completed = run(DEMO, bundle, "--bench", "--frames", "2", "--size", "160x90", "--probes", probes, "--json", report)
    assert completed.returncode == 0, completed.stderr
    document = json.loads(report.read_text())
    assert document["lighting"] == "day_cycle" and "the day cycle's probe blend" in completed.stdout
    assert all(v["lighting_us"] > 0 and v["lh_update_us"] > 0 for v in document["methods"].values())
    completed = run(DEMO, bundle, "--bench", "--probes", tmp_path)
    assert completed.returncode == 2 and "needs the day's six probes" in completed.stderr


def test_errors(bundle, tmp_path):
    broken = tmp_path / "broken.prtb"
    broken.write_bytes(bundle.read_bytes()[:1000])
    completed = run(DEMO, broken, "--headless", "--out", tmp_path / "x.png")
    assert completed.returncode == 1 and "broken.prtb" in completed.stderr and len(completed.stderr.splitlines()) == 1
    environment = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    completed = run(DEMO, bundle, env=environment)
    assert completed.returncode == 1 and "--headless" in completed.stderr
    assert run(DEMO, "--bogus").returncode == 2
    for arguments, message in ((("--turbidity", "50"), "turbidity must be in 1.7..12"),
                               (("--hour", "noon"), "--hour needs a number, got 'noon'"),
                               (("--sun-window", "box"), "--sun-window must be"),
                               (("--cosine-order", "4"), "--cosine-order must be 3, 5 or 7"),
                               (("--exposure", "-1"), "--exposure must be auto or a positive number"),
                               (("--tone", "hable"), "--tone must be aces or reinhard"),
                               (("--shadow-map", "10"), "--shadow-map must be 0 or 64..8192")):
        completed = run(DEMO, bundle, "--headless", *arguments)
        assert completed.returncode == 2 and message in completed.stderr, completed.stderr


def test_sky_options_change_the_light(bundle, tmp_path):
    """A hazier, later sky at another latitude lights the scene differently; the same options twice
    give the same PNG."""
    def render(name, *options):
        out = tmp_path / name
        completed = run(DEMO, bundle, "--headless", "--out", out, "--size", "160x90", "--exposure", "1",
                        "--background", "none", *options)
        assert completed.returncode == 0, completed.stderr
        return np.asarray(Image.open(out)).astype(int)

    default = render("default.png")
    hazy = render("hazy.png", "--turbidity", "8", "--hour", "17", "--latitude", "60", "--day", "300",
                  "--sun-window", "nonnegative")
    again = render("again.png", "--turbidity", "8", "--hour", "17", "--latitude", "60", "--day", "300",
                   "--sun-window", "nonnegative")
    assert np.array_equal(hazy, again)
    drawn = default.max(axis=-1) > 0
    assert np.abs(hazy - default)[drawn].mean() > 10  # 8-bit steps: a different light


def with_camera(bundle, path, camera):
    model = read_bundle(bundle)
    write_bundle(path, dataclasses.replace(model, metadata={**model.metadata, "camera": camera}))
    return path


def test_headless_looks_through_the_bundle_camera_under_the_sky(bundle, tmp_path, make_renderer):
    camera = {"eye": [2.6, 1.7, 3.1], "target": [-0.6, 0.7, -0.8], "fov": 40.0}
    hinted = with_camera(bundle, tmp_path / "hinted.prtb", camera)
    out = tmp_path / "hinted.png"
    size = (200, 120)
    completed = run(DEMO, hinted, "--headless", "--out", out, "--size", f"{size[0]}x{size[1]}", "--hour", "15.5",
                    "--exposure", "1.7")
    assert completed.returncode == 0 and completed.stdout.count("\n") == 1, completed.stdout + completed.stderr
    assert "exposure 1.7 ACES" in completed.stdout
    demo = np.asarray(Image.open(out)).astype(int)

    renderer = make_renderer(*size)
    renderer.load_bundle(str(hinted))
    distance = float(np.linalg.norm(np.subtract(camera["eye"], camera["target"])))
    renderer.set_camera(eye=camera["eye"], target=camera["target"], fov=camera["fov"], near=0.01 * distance,
                        far=100 * distance)  # the demo's planes (runtime/demo/scene_view.cpp)
    # the demo's default sky: the dome in the SH, the sun analytic with its 2048-texel shadow
    # map, the sky (and the sun's disc) behind the scene, the ACES curve
    renderer.sun_shadow_map = 2048
    lighting = prt.sky_lighting(renderer.lighting_order, hour=15.5, height=64, sun=False)
    renderer.set_lighting(lighting.astype(np.float32))
    sun = (tuple(prt.sun_direction(hour=15.5)), tuple(prt.SUN_SOLID_ANGLE * prt.sun_radiance(hour=15.5)))
    renderer.set_sun(direction=sun[0], irradiance=sun[1])
    renderer.set_environment(prt.sky_radiance(prt.latlong_directions(128, 256), hour=15.5).astype(np.float32))
    expected = tone_map(renderer.render_image("raw"), 1.7, "aces").astype(int)
    renderer.sun_shadow_map = 0
    renderer.clear_environment()
    # and the automatic exposure is the lighting's (prt.render.auto_exposure)
    auto = run(DEMO, hinted, "--headless", "--out", tmp_path / "auto.png", "--size", "64x40", "--hour", "15.5")
    reported = float(auto.stdout.split("exposure ")[1].split()[0])
    assert reported == pytest.approx(prt.render.auto_exposure(lighting, *sun), rel=1e-5)
    difference = np.abs(demo - expected).max(axis=-1)
    assert np.mean(difference <= 1) > 0.999, np.mean(difference <= 1)

    # the same bundle without the hint is framed from its bounds: a different picture
    framed = tmp_path / "framed.png"
    assert run(DEMO, bundle, "--headless", "--out", framed, "--size", f"{size[0]}x{size[1]}",
               "--hour", "15.5", "--exposure", "1.7").returncode == 0
    assert np.mean(np.abs(np.asarray(Image.open(framed)).astype(int) - expected).max(axis=-1) <= 1) < 0.5


@pytest.mark.parametrize("camera, reason", [
    ({"eye": [1, 2], "target": [0, 0, 0]}, "three finite numbers"),
    ({"eye": [1, 2, 3], "target": [0, 0, 0], "fov": 500}, "fov"),
    ({"eye": [1, 2, 3], "target": [1, 2, 3]}, "coincide"),
    ("north", "three finite numbers"),
])
def test_unusable_camera_hint_is_named_and_the_geometry_framed(bundle, tmp_path, camera, reason):
    broken = with_camera(bundle, tmp_path / "broken.prtb", camera)
    completed = run(DEMO, broken, "--headless", "--out", tmp_path / "broken.png", "--size", "160x90")
    assert completed.returncode == 0 and reason in completed.stdout and "framing the geometry" in completed.stdout
    assert run(DEMO, bundle, "--headless", "--out", tmp_path / "plain.png", "--size", "160x90").returncode == 0
    assert (tmp_path / "broken.png").read_bytes() == (tmp_path / "plain.png").read_bytes()


def test_gpu_bench_script_writes_the_table(bundle, tmp_path):
    """scripts/gpu-bench.sh (what a GPU machine runs, building nothing) over a folder of
    bundles writes the table as JSON and Markdown, naming the clock it trusts."""
    folder = tmp_path / "bundles"
    folder.mkdir()
    shutil.copy(bundle, folder / "a.prtb")
    completed = run("bash", ROOT / "scripts" / "gpu-bench.sh", tmp_path / "out", "--bundles", folder,
                    "--size", "64x36", "--frames", "1")
    assert completed.returncode == 0, completed.stderr
    document = json.loads((tmp_path / "out" / "gpu-bench.json").read_text())
    assert "unshadowed" in document["methods"] and document["trusted_clock"] in ("wall", "gl_timer")
    assert "| unshadowed |" in (tmp_path / "out" / "gpu-bench.md").read_text()


def test_gpu_bench_pack_runs_without_the_build(bundle, tmp_path):
    """gpu-bench.sh --pack makes a folder that draws the table on a machine with nothing of
    ours installed: prt-demo, the libraries it loads (not Mesa's CPU rasteriser: OSMesa is
    loaded only for its own backend), the bundles and run.sh, which works from an empty
    environment after the folder is moved; with run.sh's LD_LIBRARY_PATH the loader takes the
    packed libraries, not this machine's."""
    folder = tmp_path / "bundles"
    folder.mkdir()
    shutil.copy(bundle, folder / "a.prtb")
    pack = tmp_path / "pack"
    completed = run("bash", ROOT / "scripts" / "gpu-bench.sh", "--pack", pack, "--bundles", folder)
    assert completed.returncode == 0, completed.stderr
    libraries = {path.name for path in (pack / "lib").iterdir()}
    assert {"libglfw.so.3", "libEGL.so.1"} <= libraries and {"a.prtb"} == {p.name for p in (pack / "bundles").iterdir()}
    assert not [name for name in libraries if "OSMesa" in name or "LLVM" in name or name.startswith("libc.so")]
    moved = tmp_path / "elsewhere"
    shutil.move(pack, moved)  # nothing in it points back at the build
    resolved = subprocess.run(["ldd", str(moved / "prt-demo")], capture_output=True, text=True, check=True,
                              env={"PATH": "/usr/bin:/bin", "LD_LIBRARY_PATH": str(moved / "lib")}).stdout
    assert f"{moved / 'lib' / 'libglfw.so.3'}" in resolved and f"{moved / 'lib' / 'libEGL.so.1'}" in resolved
    command = ["bash", str(moved / "run.sh"), str(tmp_path / "out"), "--size", "64x36", "--frames", "1"]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=300,
                               env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})
    assert completed.returncode == 0, completed.stderr
    document = json.loads((tmp_path / "out" / "gpu-bench.json").read_text())
    assert "unshadowed" in document["methods"] and "| unshadowed |" in (tmp_path / "out" / "gpu-bench.md").read_text()
