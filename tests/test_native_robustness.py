"""Hostile inputs to the native code end in clear errors, never in a crash, a hang or a huge
allocation (the reliability review's cases):
- a Renderer whose load_bundle refuses a bundle (65 PCA components, which both readers
  accept) raises BundleError and keeps drawing the bundle it had, bit for bit;
- the baker and the Monte Carlo reference refuse more than 1,024 threads;
- Ctrl-C stops the Monte Carlo reference (it runs off the Python thread);
- a FIFO given as a probe or a bundle (to either reader) is refused at once (it would block forever), as is
  an EXR whose header declares a 46,340 x 23,170 image, and a truncated EXR is called
  truncated;
- prt-demo refuses --probes with --headless (it used to be ignored silently)."""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

import prt
from bundle_samples import sample_bundle
from prt import baker, ground_truth
from prt.bench.analytic_scenes import MeshBuilder, floor
from prt.bundle import BundleError, write_bundle

DEMO = Path(__file__).resolve().parents[1] / "build" / "python" / "runtime" / "prt-demo"


def run_python(code: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=timeout)


def test_refused_bundle_leaves_the_renderer_as_it_was(make_renderer, sample_bundle_path, tmp_path):
    renderer = make_renderer(64, 48)
    renderer.load_bundle(str(sample_bundle_path))
    renderer.set_camera(eye=(0.5, 2.0, 2.0), target=(0.5, 0.0, 0.5))
    lighting = np.zeros((renderer.lighting_order ** 2, 3), np.float32)
    lighting[0] = 3.0
    renderer.set_lighting(lighting)
    before = {method: renderer.render_image(method) for method in ("raw", "pca", "uv1")}

    too_many = sample_bundle(order=8, pca_components=65)  # accepted by both readers, beyond the renderer
    write_bundle(tmp_path / "pca65.prtb", too_many)
    prt.bundle.read_bundle(tmp_path / "pca65.prtb")
    refusal = "pca65.prtb: the renderer draws at most 64 PCA components, this bundle has 65"
    with pytest.raises(BundleError, match=refusal):
        renderer.load_bundle(str(tmp_path / "pca65.prtb"))
    with pytest.raises(BundleError, match="missing.prtb"):
        renderer.load_bundle(str(tmp_path / "missing.prtb"))

    renderer.set_lighting(lighting)  # segfaulted after a refused load
    for method, image in before.items():
        np.testing.assert_array_equal(renderer.render_image(method), image, err_msg=method)


def plane_scene():
    return floor(MeshBuilder(), 1.0).mesh((8, 8))


@pytest.mark.parametrize("threads", [-1, 1025, 100000])
def test_baker_and_reference_refuse_absurd_thread_counts(threads):
    positions, normals, uvs, indices = plane_scene()
    with pytest.raises(ValueError, match="threads must be 0 .* to 1024"):
        baker.bake_visibility(positions, normals, uvs, indices, lightmap_size=(8, 8), rays_per_texel=16,
                                  threads=threads)
    with pytest.raises(ValueError, match="threads must be 0 .* to 1024"):
        ground_truth.shading(positions, indices, np.zeros((1, 3), np.float32), normals[:1], normals[:1],
                                 ground_truth.Lighting(np.ones((4, 8, 3), np.float32)), samples=4,
                                 threads=threads)


def test_ctrl_c_stops_the_reference():
    """A reference estimate far longer than the test is interrupted within a second."""
    code = """
        import sys, time, numpy as np
        import prt.ground_truth as gt
        positions = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], np.float32)
        indices = np.array([[0, 2, 1], [0, 3, 2]], np.uint32)
        points = np.zeros((200000, 3), np.float32)
        up = np.tile(np.array([[0, 1, 0]], np.float32), (len(points), 1))
        print("started", flush=True)
        try:
            gt.shading(positions, indices, points, up, up, gt.Lighting(np.ones((64, 128, 3), np.float32)),
                       samples=100000, threads=1)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(130)
        sys.exit(0)
    """
    # A shell that runs the suite in the background (`cmd &` without job control) starts it with
    # SIGINT ignored, and Python keeps an inherited SIG_IGN instead of installing its
    # KeyboardInterrupt handler: the child must start with the default disposition.
    with subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], stdout=subprocess.PIPE, text=True,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)) as process:
        try:
            assert process.stdout.readline().strip() == "started"
            time.sleep(0.5)
            sent = time.monotonic()
            process.send_signal(signal.SIGINT)
            assert process.wait(timeout=20) == 130
            assert time.monotonic() - sent < 5
            assert process.stdout.read().strip() == "interrupted"
        finally:
            process.kill()


def test_fifo_probe_and_bundle_are_refused_at_once(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    completed = run_python(f"""
        import prt
        import prt.bundle.summary
        for read in (prt.load_probe, prt.lighting.read_probe):
            try:
                read({str(fifo)!r})
            except ValueError as error:
                print(error)
        for read in (prt.bundle.BundleReader, prt.bundle.read_bundle, prt.bundle.summary.summarize):
            try:
                read({str(fifo)!r})
            except ValueError as error:
                print(error)
    """, timeout=30)
    assert completed.returncode == 0, completed.stderr
    lines = completed.stdout.splitlines()
    assert len(lines) == 5 and lines[:2] == [f"{fifo}: not a regular file"] * 2
    assert all(line.startswith(str(fifo)) and "not a regular file" in line for line in lines[2:]), lines


def write_probe(path, height=8):
    rgb = np.ones((height, 2 * height, 3), np.float32)
    header = {"compression": OpenEXR.NO_COMPRESSION, "type": OpenEXR.scanlineimage}
    channels = {name: np.ascontiguousarray(rgb[..., c]) for c, name in enumerate("RGB")}
    with OpenEXR.File(header, channels) as file:
        file.write(str(path))
    return path


def test_exr_declaring_a_huge_image_is_refused_from_its_header(tmp_path):
    data = bytearray(write_probe(tmp_path / "small.exr").read_bytes())
    key = b"dataWindow\x00box2i\x00" + struct.pack("<i", 16)
    at = data.index(key) + len(key)
    data[at:at + 16] = struct.pack("<4i", 0, 0, 46339, 23169)  # 46340 x 23170, 12 GiB as float RGB
    (tmp_path / "huge.exr").write_bytes(bytes(data))
    # an address-space limit turns any attempt at the 12 GiB allocation into a failure of its own
    completed = run_python(f"""
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
        import prt
        try:
            prt.load_probe({str(tmp_path / "huge.exr")!r})
        except ValueError as error:
            print(error)
    """)
    assert completed.returncode == 0, completed.stderr
    message = completed.stdout.strip()
    assert message.startswith(str(tmp_path / "huge.exr"))
    assert "46340x23170, wider than the 16384 texels a probe may have" in message or "truncated" in message


def test_truncated_exr_is_called_truncated(tmp_path):
    data = write_probe(tmp_path / "whole.exr", height=32).read_bytes()
    (tmp_path / "cut.exr").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="cut.exr: cannot decode the OpenEXR data, the file is truncated or corrupt"):
        prt.load_probe(str(tmp_path / "cut.exr"))


def test_demo_refuses_probes_with_headless(sample_bundle_path, tmp_path):
    assert DEMO.exists(), f"{DEMO} is missing: build with scripts/bootstrap.sh"
    completed = subprocess.run([str(DEMO), str(sample_bundle_path), "--headless", "--out", str(tmp_path / "x.png"),
                                "--probes", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert completed.returncode == 2 and "--headless renders the sky at --hour" in completed.stderr
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("jobs", ["-1", "1025", "100000"])
def test_cook_refuses_absurd_job_counts_at_the_command_line(jobs, tmp_path):
    manifest = tmp_path / "scene.toml"
    manifest.write_text('[[materials]]\nname = "m"\n'
                        '[[meshes]]\nprimitive = "plane"\nsize = [1.0, 1.0]\nmaterial = "m"\n')
    completed = subprocess.run([sys.executable, "-m", "prt.cli.cook", str(manifest), "-o", str(tmp_path / "x.prtb"),
                                "--jobs", jobs], capture_output=True, text=True, timeout=60)
    assert completed.returncode == 2 and f"--jobs must be 0 (every core) to {baker.MAX_THREADS}" in completed.stderr
    assert not (tmp_path / "x.prtb").exists()
