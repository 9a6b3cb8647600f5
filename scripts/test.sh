#!/usr/bin/env bash
# Runs every test: set-up (idempotent), the C++ unit tests through ctest, a short fuzz
# session of the C++ bundle reader under AddressSanitizer and UBSan (its own build in
# build/sanitize, where the C++ unit tests run again), then pytest. Extra arguments go to
# pytest; PRT_SKIP_SANITIZE=1 skips the sanitizer build (a quick local run).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${PRT_VENV:-$root/.venv}"

bash "$root/scripts/bootstrap.sh"

echo "[test] C++ unit tests (ctest)"
"$venv/bin/ctest" --test-dir "$root/build/python" --output-on-failure -j 2

if [[ "${PRT_SKIP_SANITIZE:-0}" != 1 ]]; then
  echo "[test] bundle reader fuzz under ASan + UBSan"
  bash "$root/scripts/fuzz-bundle.sh" 100000 1
fi

echo "[test] Python tests (pytest)"
cd "$root"
set +e
"$venv/bin/python" -m pytest "$@"
status=$?
set -e
if [[ $status -eq 5 ]]; then
  # pytest's "no tests collected": the suite is never empty, so this is a failure.
  echo "[test] pytest collected no tests: check the selection or the tests/ folder" >&2
  exit 1
fi
exit $status
