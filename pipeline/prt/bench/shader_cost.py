"""prt-bench shader-cost: what each method should cost on a GPU, from the fragment shader's
own structure, before a GPU is measured (docs/runtime.md, "A GPU cost model").

Per pixel, each method of runtime/gl/shaders/prt.frag issues F texture fetches and A
arithmetic instructions (scalar, a fused multiply-add counting one, a transcendental
four, a vec4 read of a uniform or storage buffer one), counted from the shader's loops
(`shader_counts`; tests/test_shader_cost.py checks the per-layer fetch counts against the
shader source). A processor that overlaps fetches with arithmetic (a GPU) takes

    t ∝ max(A, R F) + fixed,      R = arithmetic rate / bilinear fetch rate

per pixel, so the ratio of two methods depends only on R (the "ALU:TEX" ratio). A
processor that does both on the same cores (llvmpipe) adds them instead:

    frame / unshadowed - 1 = x ΔF + y ΔA

fitted here by least squares to `prt-bench frame` figures (--frame JSON), which tests the
counts against measurement; x / y is then llvmpipe's own R. The bench prints the fit, its
residuals, and the predicted speed of every method relative to raw order 6 for a range of
R, beside the talk's measurement (PCA 12 at 3.5 times the speed of raw order 6)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from .common import write_json

# Counted from prt.frag (2026-12-17). Shared by every shading method: the normal map's
# fetch and tangent frame (about 52 operations), the albedo (a fetch, 3), the final scale (6).
COMMON = {"fetches": 2, "alu": 61}
LH_LOOKUP_ALU = 40          # dual-paraboloid coordinates: concentric map with one atan, clamps
RAW_PER_LAYER = {"fetches": 4, "alu": 19}   # visibility + 3 LH fetches, 3 colour dot4 + sun dot4 + index
COSINE_BASIS_ALU = 12       # h(n) of order 3
PCA_PER_VECTOR_ALU = 9 * 3 + 9 + 4          # c_m . h(n) in RGB, its 9 vec4 reads, w_m FMA + sun lane
SUN_TERM_ALU = 10
GATHER = 1                  # CPCA: the cluster numbers under the footprint

TALK_PCA12_OVER_RAW6 = 3.5  # Iwanicki & Sloan 2009: PCA 12 at 3.5 x the speed of raw order 6

METHODS = [("unshadowed", "unshadowed", 0, 0), ("raw order 3", "raw", 3, 0), ("raw order 4", "raw", 4, 0),
           ("raw order 6", "raw", 6, 0), ("raw order 8", "raw", 8, 0), ("PCA 4", "pca", 6, 4),
           ("PCA 12", "pca", 6, 12), ("PCA 16", "pca", 6, 16), ("PCA 24", "pca", 6, 24),
           ("CPCA 16 x 8 (inside a cluster)", "cpca", 6, 8), ("unoccluded (none)", "unoccluded", 0, 0)]


def layers(values: int) -> int:
    return math.ceil(values / 4)


def shader_counts(method: str, order: int = 0, components: int = 0, cosine_order: int = 3) -> dict:
    """Per-pixel texture fetches and arithmetic instructions of a method of prt.frag."""
    terms = cosine_order * cosine_order
    if method == "unshadowed":
        extra = {"fetches": 0, "alu": COSINE_BASIS_ALU + 9 * 3 + 3}
    elif method == "unoccluded":
        extra = {"fetches": 3, "alu": LH_LOOKUP_ALU + 6 + SUN_TERM_ALU}
    elif method == "raw":
        count = layers(order * order)
        extra = {"fetches": RAW_PER_LAYER["fetches"] * count,
                 "alu": LH_LOOKUP_ALU + SUN_TERM_ALU + RAW_PER_LAYER["alu"] * count}
    elif method in ("pca", "cpca"):
        per_vector = PCA_PER_VECTOR_ALU * terms // 9
        extra = {"fetches": layers(components) + (GATHER if method == "cpca" else 0),
                 "alu": COSINE_BASIS_ALU + SUN_TERM_ALU + per_vector * (components + 1)
                 + (4 if method == "cpca" else 0)}
    else:
        raise ValueError(f"no count for method {method!r}")
    return {"fetches": COMMON["fetches"] + extra["fetches"], "alu": COMMON["alu"] + extra["alu"]}


def fit_llvmpipe(rows: list[dict]) -> dict:
    """x, y of frame/unshadowed - 1 = x ΔF + y ΔA over `prt-bench frame` rows (method, order,
    components, ratio_to_unshadowed), with each row's modelled ratio and residual."""
    base = shader_counts("unshadowed")
    design, measured, used = [], [], []
    for row in rows:
        if row["method"] not in ("raw", "pca"):
            continue
        counts = shader_counts(row["method"], row["order"], row["components"])
        design.append([counts["fetches"] - base["fetches"], counts["alu"] - base["alu"]])
        measured.append(row["ratio_to_unshadowed"] - 1.0)
        used.append(row)
    if len(design) < 2:
        raise ValueError("the fit needs at least two raw or PCA rows of prt-bench frame")
    (x, y), *_ = np.linalg.lstsq(np.array(design, np.float64), np.array(measured), rcond=None)
    fitted = []
    for row, (fetches, alu) in zip(used, design):
        model = 1.0 + x * fetches + y * alu
        fitted.append({"variant": row["variant"], "measured": row["ratio_to_unshadowed"], "modelled": model,
                       "residual": row["ratio_to_unshadowed"] - model})
    return {"per_fetch": float(x), "per_alu": float(y), "alu_per_fetch": float(x / y) if y > 0 else math.inf,
            "rows": fitted, "rms_residual": float(np.sqrt(np.mean([r["residual"] ** 2 for r in fitted])))}


def overlapped_time(counts: dict, alu_per_fetch: float) -> float:
    """max(A, R F): a pixel's time in arithmetic issue slots where fetches and arithmetic overlap."""
    return max(counts["alu"], alu_per_fetch * counts["fetches"])


def predicted_speeds(alu_per_fetch: float, reference: str = "raw order 6") -> dict:
    """Each method's speed relative to `reference` (> 1: faster), pixel work only."""
    times = {name: overlapped_time(shader_counts(method, order, components), alu_per_fetch)
             for name, method, order, components in METHODS}
    return {name: times[reference] / time for name, time in times.items()}


def talk_ratio_threshold() -> float:
    """The R above which PCA 12 is modelled at least TALK_PCA12_OVER_RAW6 times faster than raw 6."""
    pca, raw = shader_counts("pca", 6, 12), shader_counts("raw", 6, 0)
    # raw fetch-bound (R F_raw) over PCA arithmetic-bound (A_pca): R = 3.5 A_pca / F_raw
    return TALK_PCA12_OVER_RAW6 * pca["alu"] / raw["fetches"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="prt-bench shader-cost", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frame", type=Path, help="prt-bench frame --json output to fit the llvmpipe model to")
    parser.add_argument("--ratios", type=float, nargs="+", default=[8.0, 16.0, 32.0, 64.0, 128.0],
                        help="ALU:TEX ratios R to predict at (arithmetic per bilinear fetch)")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    result: dict = {"counts": {name: shader_counts(method, order, components)
                               for name, method, order, components in METHODS}}
    print(f"  {'method':32s} {'fetches':>8s} {'ALU':>6s}")
    for name, counts in result["counts"].items():
        print(f"  {name:32s} {counts['fetches']:8d} {counts['alu']:6d}")
    if args.frame is not None:
        import json

        frame = json.loads(args.frame.read_text(encoding="utf-8"))
        fit = fit_llvmpipe(frame["rows"])
        fit["renderer"], fit["size"] = frame.get("renderer"), frame.get("size")
        result["llvmpipe_fit"] = fit
        print(f"\n  llvmpipe fit ({fit['renderer']}): frame/unshadowed - 1 = {fit['per_fetch']:.4g} dF + "
              f"{fit['per_alu']:.4g} dA  (R = {fit['alu_per_fetch']:.1f}; RMS residual {fit['rms_residual']:.3f})")
        for row in fit["rows"]:
            print(f"    {row['variant']:12s} measured {row['measured']:.3f}  modelled {row['modelled']:.3f}")
        args.ratios = sorted(set(args.ratios) | {round(fit["alu_per_fetch"], 1)})
    result["predictions"] = {str(r): predicted_speeds(r) for r in args.ratios}
    names = [name for name, *_ in METHODS]
    print("\n  speed relative to raw order 6 (pixel work; > 1 faster), by R = ALU per bilinear fetch")
    print(f"  {'method':32s}" + "".join(f"{'R=' + format(r, 'g'):>9s}" for r in args.ratios))
    for name in names:
        print(f"  {name:32s}" + "".join(f"{result['predictions'][str(r)][name]:9.2f}" for r in args.ratios))
    threshold = talk_ratio_threshold()
    result["talk"] = {"pca12_over_raw6": TALK_PCA12_OVER_RAW6, "alu_per_fetch_needed": threshold}
    print(f"\n  the talk's PCA 12 at {TALK_PCA12_OVER_RAW6}x raw order 6 needs R >= {threshold:.0f} in this model")
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
