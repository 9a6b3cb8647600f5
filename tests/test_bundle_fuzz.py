"""A short session of the structure-aware fuzzer (tests/cpp/fuzz_bundle.cpp) on real
bundles: thousands of truncations, byte flips, and hostile header, table and record
fields (with CRCs fixed so that the deeper checks run). It must finish without a crash,
refuse the broken files (padding and reserved fields included) and still accept the
harmless ones (finite values changed with their CRC fixed)."""

import os
import re
import subprocess
from pathlib import Path

from bundle_samples import write_fuzz_seeds

BUILD = Path(os.environ.get("PRT_BUILD_DIR", Path(__file__).resolve().parents[1] / "build" / "python"))
FUZZER = BUILD / "tests" / "cpp" / "prt_bundle_fuzz"


def test_fuzz_session(tmp_path):
    assert FUZZER.exists(), f"{FUZZER} is missing: build with scripts/bootstrap.sh (PRT_BUILD_TESTS=ON)"
    seeds = write_fuzz_seeds(tmp_path)
    completed = subprocess.run([str(FUZZER), "--cases", "50000", "--seed", "20261213", *map(str, seeds)],
                               capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr + completed.stdout
    counts = dict(re.findall(r"^\s+(\w+)\s+(\d+)$", completed.stdout, flags=re.M))
    total = sum(int(v) for v in counts.values())
    assert total == 50000, completed.stdout
    refused = total - int(counts.get("ok", 0))
    assert refused > 40000, completed.stdout  # nearly every mutation breaks a rule
    assert int(counts.get("ok", 0)) > 0, completed.stdout  # and the harmless ones are read
    # every refusal family is exercised
    for status in ("not_a_bundle", "corrupt_header", "corrupt_table", "crc_mismatch", "invalid_contents"):
        assert int(counts.get(status, 0)) > 0, (status, completed.stdout)
