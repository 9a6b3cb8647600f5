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
#
# For a GPU machine without this project's build or its Debian packages:
#
#   bash scripts/gpu-bench.sh --pack DIR [--bundles DIR]
#
# writes DIR with prt-demo, the shared libraries it loads (all but the C library's own:
# GLFW, libpng, OpenEXR, X11's client libraries, glvnd's libEGL; OSMesa is not among them,
# it is loaded only for its own backend), the bundles, and DIR/run.sh, which runs the same
# table there with nothing installed but a GPU driver whose EGL vendor library glvnd finds
# (point __EGL_VENDOR_LIBRARY_FILENAMES at its JSON where it is not in the usual place):
#
#   bash DIR/run.sh OUT [--size WxH] [--frames N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${PRT_BUILD_DIR:-$root/build/python}"
python="${PRT_PYTHON:-$root/.venv/bin/python}"
demo="$build/runtime/prt-demo"

pack=""
if [[ "${1:-}" == "--pack" ]]; then
  pack="${2:?usage: gpu-bench.sh --pack DIR [--bundles DIR]}"
  shift 2
  out="$pack"
else
  out="${1:?usage: gpu-bench.sh OUT [--bundles DIR] [--size WxH] [--frames N] | --pack DIR [--bundles DIR]}"
  shift
fi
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
  # (a pack takes the bundles only: its cook's manifests and cache stay behind)
  if [[ -n "$pack" ]]; then bundles="${TMPDIR:-/tmp}/prt-gpu-bench-cook"; else bundles="$out/bundles"; fi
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

mapfile -t files < <(ls "$bundles"/*.prtb 2>/dev/null | sort)
[[ ${#files[@]} -gt 0 ]] || { echo "gpu-bench.sh: no .prtb bundles in $bundles" >&2; exit 1; }

if [[ -n "$pack" ]]; then
  mkdir -p "$pack/lib" "$pack/bundles"
  cp "$demo" "$pack/prt-demo"
  [[ "$bundles" -ef "$pack/bundles" ]] || cp "${files[@]}" "$pack/bundles/"
  # every library the loader resolves, but the C library's own (the machine's must be used)
  ldd "$demo" | awk '$2 == "=>" && $3 ~ /^\// {print $3}' | while read -r library; do
    case "$(basename "$library")" in
      libc.so.*|libm.so.*|libdl.so.*|libpthread.so.*|librt.so.*|ld-linux*) ;;
      *) cp -L "$library" "$pack/lib/" ;;
    esac
  done
  cat > "$pack/run.sh" <<'RUN'
#!/usr/bin/env bash
# The talk's table from this folder (made by scripts/gpu-bench.sh --pack): prt-demo --bench
# over bundles/*.prtb with the libraries in lib/, at 1280 x 720, 60 frames a figure.
#   bash run.sh OUT [--size WxH] [--frames N]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
out="${1:?usage: run.sh OUT [--size WxH] [--frames N]}"
shift
size="1280x720" frames=60
while [[ $# -gt 0 ]]; do
  case "$1" in
    --size) size="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    *) echo "run.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
LD_LIBRARY_PATH="$here/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" "$here/prt-demo" "$here"/bundles/*.prtb --bench \
  --size "$size" --frames "$frames" --json "$out/gpu-bench.json" --markdown "$out/gpu-bench.md"
echo "[gpu-bench] wrote $out/gpu-bench.json and $out/gpu-bench.md"
RUN
  echo "[gpu-bench] packed prt-demo, $(ls "$pack/lib" | wc -l) libraries and ${#files[@]} bundles into $pack" \
       "($(du -sh "$pack" | cut -f1)); run there: bash $pack/run.sh OUT"
  exit 0
fi
echo "[gpu-bench] prt-demo --bench over ${#files[@]} bundles at $size, $frames frames a figure"
"$demo" "${files[@]}" --bench --size "$size" --frames "$frames" \
  --json "$out/gpu-bench.json" --markdown "$out/gpu-bench.md"
echo "[gpu-bench] wrote $out/gpu-bench.json and $out/gpu-bench.md"
