"""The Python tree (the package, the tests, the asset scripts) passes the one lint
configuration in pyproject.toml ([tool.ruff]): ruff reports nothing."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def ruff_command() -> list[str]:
    beside_python = Path(sys.executable).with_name("ruff")
    if beside_python.exists():
        return [str(beside_python)]
    found = shutil.which("ruff")
    if found is None:
        pytest.fail("ruff is not installed: it is a test dependency (pyproject.toml [project.optional-dependencies])")
    return [found]


def test_ruff_reports_nothing():
    completed = subprocess.run([*ruff_command(), "check", "--no-cache", "."], cwd=ROOT, capture_output=True,
                               text=True, timeout=120)
    assert completed.returncode == 0, completed.stdout + completed.stderr
