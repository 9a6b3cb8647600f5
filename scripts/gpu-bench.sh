#!/usr/bin/env bash
# The talk's table on whatever GPU this machine has (issue 17): prt-demo --bench over the
# house cooked at raw order 3, 4, 6 and PCA 12, 16, 24 (order 6), unshadowed once, with and
# without the LH update, at 1280 x 720 (the talk's own resolution is not in our brief: the
# Xbox 360's is assumed), 60 frames a figure. Builds nothing: it uses the prt-demo of an
# existing build ($PRT_BUILD_DIR, default build/python) and the project's Python only to
# cook the bundles, or the bundles already in --bundles DIR. Writes OUT/gpu-bench.json and
# OUT/gpu-bench.md (the Markdown table, the GL context and the clock it trusts: the GL timer
# query on a GPU, the wall clock on llvmpipe). Under five minutes on a GPU; on this 2-core
# VM's llvmpipe about as long at --size 640x360 --frames 10.
#
#   bash scripts/gpu-bench.sh OUT [--bundles DIR] [--size WxH] [--frames N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${PRT_BUILD_DIR:-$root/build/python}"
python="${PRT_PYTHON:-$root/.venv/bin/python}"
demo="$build/runtime/prt-demo"

out="${1:?usage: gpu-bench.sh OUT [--bundles DIR] [--size WxH] [--frames N]}"
shift
bundles="" size="1280x720" frames=60
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bundles) bundles="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    *) echo "gpu-bench.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ -x "$demo" ]] || { echo "gpu-bench.sh: no prt-demo at $demo (build first: bash scripts/bootstrap.sh)" >&2; exit 1; }
mkdir -p "$out"

if [[ -z "$bundles" ]]; then
  bundles="$out/bundles"
  mkdir -p "$bundles"
  echo "[gpu-bench] cooking the house's variants into $bundles"
  "$python" - "$root/assets/scenes/house.toml" "$bundles" <<'PY'
import sys
from pathlib import Path

from prt.cook import cook
from prt.cook.variants import variant_manifest

scene, folder = Path(sys.argv[1]), Path(sys.argv[2])
for order, components in ((3, 0), (4, 0), (6, 0), (6, 12), (6, 16), (6, 24)):
    manifest = variant_manifest(scene, folder, order, components)
    cook(manifest, manifest.with_suffix(".prtb"), quiet=True)
    print(f"  {manifest.with_suffix('.prtb').name}")
PY
fi

mapfile -t files < <(ls "$bundles"/*.prtb | sort)
[[ ${#files[@]} -gt 0 ]] || { echo "gpu-bench.sh: no .prtb bundles in $bundles" >&2; exit 1; }
echo "[gpu-bench] prt-demo --bench over ${#files[@]} bundles at $size, $frames frames a figure"
"$demo" "${files[@]}" --bench --size "$size" --frames "$frames" \
  --json "$out/gpu-bench.json" --markdown "$out/gpu-bench.md"
echo "[gpu-bench] wrote $out/gpu-bench.json and $out/gpu-bench.md"
