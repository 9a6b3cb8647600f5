"""Helpers shared by the benchmarks: the repository's assets, median timing and atomic JSON output."""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

from ..atomic import atomic_write_text

# The checkout the package runs from (editable install): the benchmarks default to its assets/.
REPOSITORY = Path(__file__).resolve().parents[3]


def median_seconds(function, repeats: int, warm_up: bool = True) -> float:
    """Median wall-clock seconds of `repeats` calls (after one untimed call if warm_up)."""
    return statistics.median(timed_seconds(function, repeats, warm_up))


def timed_seconds(function, repeats: int, warm_up: bool = True) -> list[float]:
    """Wall-clock seconds of each of `repeats` calls (after one untimed call if warm_up)."""
    if warm_up:
        function()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return samples


def write_json(path: Path, result: dict) -> None:
    """Write the figures atomically (temporary file + rename) and say where."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(result, indent=2) + "\n")
    print(f"wrote {path}")
