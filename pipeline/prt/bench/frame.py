"""Frame cost on the headless renderer (llvmpipe here): the shipped corner scene cooked at
raw order 4 and 6 and PCA 12/16/24 (order 6), each drawn at 1280x720 with its method and
with the unshadowed baseline in the same run; CPU wall clock around draw + glFinish
(GL timer queries are meaningless on llvmpipe), medians of --frames frames, reported as
ratios to unshadowed. The talk (Quadro 3600M) measured PCA 12 at 3.5x the speed of
uncompressed order 6. --model FILE fits the representation selection's frame-cost model
to the figures (prt/cook/frame_cost.py: the ratio to unshadowed as a line in texture layers
read, per kind) and writes it, for `[selection] frame_cost = FILE` or as the default that
ships in prt/cook/frame_cost.json."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from ..render import Renderer, frame_ms
from ..sh import sh_evaluate, sh_window_weights
from .common import REPOSITORY, write_json
from ..cook import cook
from ..cook.variants import variant_manifest

VARIANTS = [("raw order 3", 3, 0, "raw"), ("raw order 4", 4, 0, "raw"), ("raw order 6", 6, 0, "raw"),
            ("raw order 8", 8, 0, "raw"), ("PCA 4", 6, 4, "pca"), ("PCA 12", 6, 12, "pca"), ("PCA 16", 6, 16, "pca"),
            ("PCA 24", 6, 24, "pca")]


def lighting(order: int) -> np.ndarray:
    sun = np.array([0.5, 0.7, 0.5])
    sun /= np.linalg.norm(sun)
    window = np.repeat(sh_window_weights("hann", order), 2 * np.arange(order) + 1)
    coefficients = np.outer(window * sh_evaluate(order, sun[None])[0], [3.0, 2.8, 2.5])
    coefficients[0] += np.sqrt(4 * np.pi) * np.array([0.3, 0.35, 0.45])
    return coefficients.astype(np.float32)


def main(argv: list[str] | None = None) -> int:
    root = REPOSITORY
    parser = argparse.ArgumentParser(prog="prt-bench frame", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", type=Path, default=root / "assets" / "scenes" / "corner.toml")
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--model", type=Path, default=None,
                        help="write the selection's frame-cost model fitted to these figures (JSON)")
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.split("x"))
    renderer = Renderer(width=width, height=height)
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        for name, order, components, method in VARIANTS:
            manifest = variant_manifest(args.scene, scratch, order, components)
            bundle = scratch / f"{manifest.stem}.prtb"
            cook(manifest, bundle, cache_dir=scratch / "cache")
            renderer.load_bundle(str(bundle))
            renderer.set_camera(eye=(3.0, 2.0, 3.5), target=(-0.8, 0.8, -1.0))
            renderer.set_lighting(lighting(order + 2))
            medians = frame_ms(renderer, [method, "unshadowed"], args.frames)
            cost, baseline = medians[method], medians["unshadowed"]
            rows.append({"variant": name, "method": method, "frame_ms": cost, "unshadowed_ms": baseline,
                         "ratio_to_unshadowed": cost / baseline, "order": order, "components": components})
    print(f"frame cost at {width}x{height}, {renderer.context_description}, median of {args.frames} frames")
    print(f"  {'variant':12s} {'ms':>9s} {'unshadowed ms':>14s} {'ratio':>7s}")
    for row in rows:
        print(f"  {row['variant']:12s} {row['frame_ms']:9.1f} {row['unshadowed_ms']:14.1f} "
              f"{row['ratio_to_unshadowed']:7.2f}")
    order6 = next(r for r in rows if r["variant"] == "raw order 6")
    pca12 = next(r for r in rows if r["variant"] == "PCA 12")
    print(f"  PCA 12 vs raw order 6: {order6['frame_ms'] / pca12['frame_ms']:.2f}x faster (talk: 3.5x on a 2008 GPU)")
    if args.json:
        write_json(args.json, {"size": [width, height], "renderer": renderer.context_description, "rows": rows})
    if args.model:
        from ..cook.frame_cost import fit_model

        model = fit_model(rows, renderer.context_description, f"{width}x{height}")
        write_json(args.model, model)
        print(f"  frame-cost model: raw {model['raw']['intercept']:.2f} + {model['raw']['per_layer']:.3f}/layer, "
              f"PCA {model['pca']['intercept']:.2f} + {model['pca']['per_layer']:.3f}/layer -> {args.model}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
