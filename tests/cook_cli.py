"""Running prt-cook as a user does, for the cooker's tests: the CLI in a subprocess (a hang
is a TimeoutExpired, not a stuck test run), the one-line error every bad input must give,
and the temporary files a write may leave."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (8 << 30, 8 << 30))  # a regression reading /dev/zero stops here


def run_cook(*arguments, timeout: float = 60, limit_memory: bool = False) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "prt.cli.cook", *map(str, arguments)], capture_output=True,
                          text=True, timeout=timeout, preexec_fn=_limit_memory if limit_memory else None)


def assert_one_line_error(completed: subprocess.CompletedProcess, *fragments: str) -> str:
    """Exit status 1 and exactly one line on stderr, `prt-cook: ...`, holding every fragment."""
    assert completed.returncode == 1, completed.stdout + completed.stderr
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in completed.stderr, completed.stderr
    assert lines[0].startswith("prt-cook: "), lines[0]
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def temporaries(directory: Path) -> list[Path]:
    """Every temporary file below `directory` (prt.atomic names them .<name>.<pid>-<random>.tmp)."""
    return [p for p in directory.rglob("*") if p.name.endswith(".tmp")]
