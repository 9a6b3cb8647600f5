"""prt-bench NAME [OPTIONS]: run one benchmark; `prt-bench NAME --help` lists its options.

  sh           SH core: evaluation, projection, Gaunt and product matrices vs SciPy and NumPy (docs/performance-sh.md)
  bundle       load of a 256 MiB bundle vs the CRC floor (docs/bundle-format.md)
  bake         the baker vs raw Embree vs trimesh (docs/baker.md)
  bake-scenes  invalid-texel and seam figures on the analytic scenes (docs/baker.md)
  seams        seam stitching at scale: direct per-component solve vs conjugate gradients (docs/baker.md)
  lh           LH-table update per SIMD path vs FMA peak and NumPy (docs/runtime.md)
  layouts      the LH table's parameterisations: texels, bytes, lookup error, update time (docs/runtime.md)
  frame        frame cost of every method vs unshadowed (docs/runtime.md)
  shader-cost  a GPU cost model from the shader's fetches and arithmetic, fitted on llvmpipe (docs/runtime.md)
  accuracy     error vs the Monte Carlo ground truth, frame cost, memory (docs/accuracy.md)
  selection    representation chosen against an error budget, checked on held-out lightings (docs/accuracy.md)
  cook         cook times and bundle sizes per visibility representation (docs/cooker.md)
  scaling      cook time per stage, peak memory and efficiency against triangles and texels (docs/baker.md)
  distributed  bake throughput on a Dask LocalCluster of 1 and 2 workers vs local threads (docs/distributed.md)
"""

from __future__ import annotations

import importlib
import sys
from ..cli import quiet_broken_pipe

# name -> module of prt.bench with a main(argv) -> int
BENCHMARKS = {"sh": "sh", "bundle": "bundle", "bake": "bake", "bake-scenes": "bake_scenes", "seams": "seams",
              "lh": "lh", "layouts": "layouts", "frame": "frame", "shader-cost": "shader_cost", "accuracy": "accuracy",
              "selection": "selection",
              "cook": "cook", "scaling": "scaling", "distributed": "distributed"}


@quiet_broken_pipe
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in BENCHMARKS:
        print(f"prt-bench: unknown benchmark '{name}'; choose one of {', '.join(BENCHMARKS)}", file=sys.stderr)
        return 2
    module = importlib.import_module(f"{__package__}.{BENCHMARKS[name]}")
    return module.main(rest)


if __name__ == "__main__":
    raise SystemExit(main())
