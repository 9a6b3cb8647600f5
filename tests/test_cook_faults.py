"""Fault injection on whole cooks, kept so the guarantees stay true:
- a cook killed (SIGKILL) at any moment, from the import to the write, leaves either no
  bundle or the complete one, and the next cook, reusing whatever the cache holds, writes
  the same bytes as a clean cook and leaves no temporary file behind;
- cooks of the same scene running at the same time, sharing the output and the cache,
  all succeed and write the clean cook's bytes;
- a full disk (a tmpfs of half the bundle's size, where this machine lets the test mount one) ends the cook
  with a one-line error naming the file and no partial bundle, and prt-contact-sheet and
  prt-probe report an output they cannot write the same way."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cook_cli import temporaries

SCENE = """
[lightmap]
texels_per_metre = 12
[visibility]
order = 4
pca_components = 4
rays_per_texel = 64
[[materials]]
name = "stone"
albedo_texture = { generator = "tiles", size = 128, seed = 3 }
normal_texture = { generator = "tiles", size = 128, seed = 3 }
[[meshes]]
primitive = "plane"
size = [6.0, 6.0]
material = "stone"
[[meshes]]
primitive = "box"
size = [1.0, 2.0, 1.0]
translation = [0.0, 1.0, 0.0]
material = "stone"
"""


def cook_command(manifest: Path, output: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "prt.cli.cook", str(manifest), "-o", str(output), "--quiet", *extra]


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The scene and the bytes of its clean cook."""
    directory = tmp_path_factory.mktemp("clean")
    manifest = directory / "scene.toml"
    manifest.write_text(SCENE)
    completed = subprocess.run(cook_command(manifest, directory / "scene.prtb"), capture_output=True, text=True,
                               timeout=300)
    assert completed.returncode == 0, completed.stderr
    return manifest, (directory / "scene.prtb").read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.05, 0.3, 0.6, 0.9, 1.2, 1.6, 2.2])
def test_a_killed_cook_leaves_nothing_half_written(clean, tmp_path, delay):
    manifest, expected = clean
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(manifest, work / "scene.toml")
    output = work / "scene.prtb"
    with subprocess.Popen(cook_command(work / "scene.toml", output), stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL) as process:
        time.sleep(delay)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=60)
    if output.exists():
        assert output.read_bytes() == expected  # the rename is the last step: all or nothing
    completed = subprocess.run(cook_command(work / "scene.toml", output), capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert output.read_bytes() == expected
    assert temporaries(work) == []


@pytest.mark.slow
def test_concurrent_cooks_of_one_scene_agree(clean, tmp_path):
    manifest, expected = clean
    shutil.copy(manifest, tmp_path / "scene.toml")
    output = tmp_path / "scene.prtb"
    processes = [subprocess.Popen(cook_command(tmp_path / "scene.toml", output), stdout=subprocess.DEVNULL,
                                  stderr=subprocess.PIPE, text=True) for _ in range(3)]
    for process in processes:
        _, error = process.communicate(timeout=300)
        assert process.returncode == 0, error
    assert output.read_bytes() == expected
    assert temporaries(tmp_path) == []


def mount_tmpfs(directory: Path, size: str) -> bool:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    completed = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(directory)],
                               capture_output=True, text=True)
    return completed.returncode == 0


def test_a_full_disk_is_a_clear_error(clean, tmp_path):
    manifest, expected = clean
    disk = tmp_path / "disk"
    disk.mkdir()
    if not mount_tmpfs(disk, f"{len(expected) // 2 // 4096 * 4096}"):  # half the bundle
        pytest.skip("cannot mount a small tmpfs here (needs root and mount rights)")
    try:
        completed = subprocess.run(cook_command(manifest, disk / "scene.prtb", "--cache-dir", str(tmp_path / "cache")),
                                   capture_output=True, text=True, timeout=300)
        assert completed.returncode == 1, completed.stdout + completed.stderr
        lines = completed.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in completed.stderr, completed.stderr
        assert str(disk / "scene.prtb") in lines[0] and "No space left on device" in lines[0], lines[0]
        assert not (disk / "scene.prtb").exists()
        assert temporaries(disk) == []
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)


@pytest.mark.parametrize("tool", ["prt-contact-sheet", "prt-probe"])
def test_other_tools_report_an_unwritable_output_in_one_line(tool, clean, tmp_path):
    """A write that fails (here a read-only folder: a full disk fails the same way) is one
    line naming the file, exit status 1, no traceback."""
    if os.geteuid() == 0:
        # root ignores permissions: use a path under a regular file instead
        blocked = tmp_path / "file"
        blocked.write_text("")
        target = blocked / "out"
    else:
        folder = tmp_path / "read-only"
        folder.mkdir(mode=0o500)
        target = folder / "out"
    if tool == "prt-contact-sheet":
        manifest, expected = clean
        bundle = tmp_path / "scene.prtb"
        bundle.write_bytes(expected)
        # the sun-window sheet needs no fetched probes
        arguments = ["-m", "prt.cli.contact_sheet", str(bundle), "-o", str(target) + ".png", "--size", "64x36",
                     "--lighting", "windows"]
    else:
        import numpy as np
        import OpenEXR

        probe = tmp_path / "probe.exr"
        rgb = np.ones((8, 16), np.float32)
        with OpenEXR.File({"type": OpenEXR.scanlineimage}, {"R": rgb, "G": rgb, "B": rgb}) as file:
            file.write(str(probe))
        arguments = ["-m", "prt.cli.probe", str(probe), "--json", str(target) + ".json"]
    completed = subprocess.run([sys.executable, *arguments], capture_output=True, text=True, timeout=300)
    assert completed.returncode == 1, completed.stdout + completed.stderr
    assert "Traceback" not in completed.stderr and str(target) in completed.stderr, completed.stderr
    assert len(completed.stderr.strip().splitlines()) == 1, completed.stderr
