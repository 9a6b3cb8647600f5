#!/usr/bin/env bash
# Long fuzz session of the C++ bundle reader under AddressSanitizer and UBSan.
#   bash scripts/fuzz-bundle.sh [CASES] [SEED]
# Builds build/sanitize (runtime + C++ tests + fuzzer, no Python module), runs the C++
# unit tests there, writes seed bundles with the Python writer, then fuzzes.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${PRT_VENV:-$root/.venv}"
cases="${1:-1000000}"
seed="${2:-1}"

bash "$root/scripts/bootstrap.sh"
build="$root/build/sanitize"
"$venv/bin/cmake" -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPRT_SANITIZE=ON -DPRT_BUILD_TESTS=ON -DPRT_BUILD_PYTHON=OFF -DCMAKE_MAKE_PROGRAM="$venv/bin/ninja" \
  -DPython_EXECUTABLE="$venv/bin/python" >/dev/null
"$venv/bin/cmake" --build "$build" --target prt_bundle_fuzz prt_runtime_tests prt_gl_tests prt_lh_emulated_avx512_tests
"$venv/bin/ctest" --test-dir "$build" --output-on-failure -j 2

seeds="$build/fuzz-seeds"
"$venv/bin/python" "$root/tests/bundle_samples.py" "$seeds" >/dev/null
echo "[fuzz] $cases cases under ASan+UBSan"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  "$build/tests/cpp/prt_bundle_fuzz" --cases "$cases" --seed "$seed" "$seeds"/*.prtb
