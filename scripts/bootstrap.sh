#!/usr/bin/env bash
# Idempotent set-up on Debian 12: system packages (apt-get), a virtual environment in
# .venv, the Python tools, and an editable install of the project (which builds the
# C++ runtime, its Python extension and the C++ unit tests in build/python).
# A second run only rebuilds what changed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${PRT_VENV:-$root/.venv}"
python="${PYTHON:-python3}"

say() { printf '[bootstrap] %s\n' "$*"; }

# ---- system packages -------------------------------------------------------------
apt_packages=(
  build-essential pkg-config git
  libembree-dev libtbb-dev            # baker: Embree 3 and its task scheduler
  libeigen3-dev                       # baker: sparse LDL^T of the seam system (headers)
  libopenexr-dev                      # HDR probes
  libglfw3-dev                        # demo window
  libegl-dev libegl-mesa0 libgl1-mesa-dri libosmesa6-dev  # headless GL: EGL surfaceless, OSMesa
  zlib1g-dev                          # CRC-32 of bundle chunks
  libpng-dev                          # prt-demo screenshots
  nlohmann-json3-dev                  # prt-demo reads the bundle's camera hint (JSON metadata)
  xvfb xauth                          # the demo window test runs under xvfb-run
  libgtest-dev                        # C++ unit tests (ctest)
  libsimde-dev                        # C++ tests: the AVX-512 kernels run through SIMDe where the CPU lacks AVX-512
  assimp-testmodels gltfpack          # third-party mesh corpus (tests/corpus.toml): files; derived glTF cases
)
if ! command -v "$python" >/dev/null 2>&1; then
  apt_packages+=(python3 python3-dev python3-venv)
  python=python3
elif ! "$python" - <<'PY' >/dev/null 2>&1
import ensurepip, os, sysconfig, venv
assert os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h"))
PY
then
  apt_packages+=(python3-dev python3-venv)
fi

missing=()
for package in "${apt_packages[@]}"; do
  status="$(dpkg-query -W -f='${db:Status-Abbrev}' "$package" 2>/dev/null || true)"
  [[ "$status" == ii* ]] || missing+=("$package")
done
if ((${#missing[@]})); then
  say "installing Debian packages: ${missing[*]}"
  sudo=()
  if [[ $EUID -ne 0 ]]; then
    command -v sudo >/dev/null 2>&1 || { echo "bootstrap: need root (or sudo) to apt-get install: ${missing[*]}" >&2; exit 1; }
    sudo=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -qq
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# ---- virtual environment and Python tools ---------------------------------------------
if [[ ! -x "$venv/bin/python" ]]; then
  say "creating virtual environment $venv"
  "$python" -m venv "$venv"
fi
py="$venv/bin/python"

# Build tools, installed once per change of this list (the editable install below runs
# without build isolation, so they must be in the environment). Runtime and test
# dependencies come from pyproject.toml.
requirements=(
  "pip>=24" "scikit-build-core>=0.10" "pybind11>=2.12" "cmake>=3.25" "ninja" "glad2>=2.0"
)
stamp="$venv/.prt-requirements"
wanted="$(printf '%s\n' "${requirements[@]}")"
if [[ ! -f "$stamp" || "$(cat "$stamp")" != "$wanted" ]]; then
  say "installing Python build and test requirements"
  "$py" -m pip install -q --upgrade "${requirements[@]}"
  printf '%s' "$wanted" >"$stamp"
fi

# ---- editable install (incremental C++ build) --------------------------------------
# Dependencies from pyproject.toml are resolved when that file changes; otherwise only the
# project is rebuilt (incrementally) and reinstalled.
project_stamp="$venv/.prt-project"
project_hash="$(sha256sum "$root/pyproject.toml" | cut -d' ' -f1)"
dependencies=()
if [[ ! -f "$project_stamp" || "$(cat "$project_stamp")" != "$project_hash" ]]; then
  say "building and installing the project (editable) with its dependencies"
else
  say "building and installing the project (editable)"
  dependencies=(--no-deps)
fi
"$py" -m pip install -q --no-build-isolation "${dependencies[@]}" -e "$root[test]" \
  -Ccmake.define.PRT_BUILD_TESTS=ON
printf '%s' "$project_hash" >"$project_stamp"
say "ready: $venv"
