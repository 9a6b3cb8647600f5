"""`prt-cook info BUNDLE` validates a bundle and summarises it (text or --json); a
truncated, corrupted, missing or newer-version bundle gives one line on stderr naming
the file and the problem, exit code 1, and no traceback."""

import json
import subprocess
import sys

import pytest

from prt.bundle import encode_bundle, write_bundle
from bundle_samples import rewrite_header, sample_bundle


def run_info(*arguments):
    return subprocess.run([sys.executable, "-m", "prt.cli.cook", "info", *map(str, arguments)],
                          capture_output=True, text=True, timeout=60)


def test_text_summary(tmp_path):
    path = tmp_path / "scene.prtb"
    write_bundle(path, sample_bundle(order=6, pca_components=12))
    completed = run_info(path)
    assert completed.returncode == 0, completed.stderr
    assert "PRT bundle 1.0" in completed.stdout
    assert "visibility order 6 (36 coefficients), raw float16, PCA 12" in completed.stdout
    assert "lightmap   8x6" in completed.stdout


def test_json_summary(tmp_path):
    path = tmp_path / "scene.prtb"
    bundle = sample_bundle(order=3, pca_components=0)
    write_bundle(path, bundle)
    completed = run_info(path, "--json")
    assert completed.returncode == 0, completed.stderr
    summary = json.loads(completed.stdout)
    assert summary["visibility"]["order"] == 3 and summary["visibility"]["pca_components"] is None
    assert summary["triangles"] == len(bundle.indices)
    assert summary["lightmap"]["valid_texels"] == int(bundle.validity.sum())
    # 9 float16 coefficients in 3 RGBA layers (24 bytes) + 1 mask byte per texel
    assert summary["visibility"]["bytes_per_texel"] == pytest.approx(3 * 4 * 2 + 1)
    assert {chunk["fourcc"] for chunk in summary["chunks"]} >= {"META", "VISR", "VMSK"}


@pytest.mark.parametrize("damage", ["truncate", "flip", "future", "missing", "empty"])
def test_bad_bundles_give_one_line_and_exit_1(tmp_path, damage):
    path = tmp_path / "bad.prtb"
    data = bytearray(encode_bundle(sample_bundle()))
    if damage == "truncate":
        path.write_bytes(bytes(data[: len(data) // 2]))
    elif damage == "flip":
        data[len(data) - 100] ^= 0x55
        path.write_bytes(bytes(data))
    elif damage == "future":
        path.write_bytes(bytes(rewrite_header(data, major=2)))
    elif damage == "empty":
        path.write_bytes(b"")
    completed = run_info(path)
    assert completed.returncode == 1
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in completed.stderr, completed.stderr
    assert lines[0].startswith("prt-cook info: ") and "bad.prtb" in lines[0]
    assert completed.stdout == ""


def test_usage_error_without_command():
    completed = subprocess.run([sys.executable, "-m", "prt.cli.cook"], capture_output=True, text=True, timeout=60)
    assert completed.returncode == 2 and "usage: prt-cook" in completed.stderr


def test_output_cut_short_by_its_reader_is_not_a_traceback(tmp_path):
    """`prt-cook info B | head -1`: the tool stops quietly when its reader has gone (here `true`,
    which reads nothing)."""
    path = tmp_path / "sample.prtb"
    write_bundle(path, sample_bundle())
    script = (f"{sys.executable} -m prt.cli.cook info {path} | true; "
              f"{sys.executable} -m prt.bench.main | true")
    completed = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=120)
    assert "Traceback" not in completed.stderr and "BrokenPipeError" not in completed.stderr, completed.stderr
