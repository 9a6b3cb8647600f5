"""The representation selection's frame-cost model: what a candidate costs to draw, as the
ratio of its frame time to the unshadowed baseline's, so that among candidates of equal
bytes the cheaper to draw wins (representation.Candidate.cost).

    ratio(raw order N)  = a_raw + b_raw ⌈N²/4⌉      (layers of the lightmap read per pixel)
    ratio(PCA M)        = a_pca + b_pca ⌈M/4⌉
    ratio(none)         = a_raw                      (the unoccluded shading: no visibility read)

fitted by least squares to `prt-bench frame` figures (fit_model). The model that ships,
frame_cost.json beside this file, was measured on this project's 2-core VM with llvmpipe,
where PCA costs more per layer than raw (it evaluates the cosine per component); on a GPU
the talk found the opposite, so calibrate on the target (`prt-bench frame --model FILE`,
then `[selection] frame_cost = FILE`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

DEFAULT = Path(__file__).with_name("frame_cost.json")


def layers(values: int) -> int:
    return math.ceil(values / 4)


def fit_model(rows: list[dict], renderer: str, size: str) -> dict:
    """The model from prt-bench frame's rows (variant, method, order, components, ratio)."""
    model = {"renderer": renderer, "size": size, "source": "prt-bench frame --model"}
    for kind in ("raw", "pca"):
        points = [(layers(r["order"] ** 2 if kind == "raw" else r["components"]), r["ratio_to_unshadowed"])
                  for r in rows if r["method"] == kind]
        x = np.array([p[0] for p in points], np.float64)
        y = np.array([p[1] for p in points], np.float64)
        slope, intercept = np.polyfit(x, y, 1) if len(points) > 1 else (0.0, float(y.mean()))
        model[kind] = {"intercept": float(intercept), "per_layer": float(slope), "points": len(points)}
    return model


def load_model(path: str | Path | None = None) -> dict:
    """The model in `path` (default: the shipped one). ValueError names the file and the problem."""
    path = Path(path) if path is not None else DEFAULT
    try:
        model = json.loads(path.read_text(encoding="utf-8"))
        for kind in ("raw", "pca"):
            for key in ("intercept", "per_layer"):
                if not math.isfinite(float(model[kind][key])):
                    raise ValueError(f"{kind}.{key} is not finite")
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path}: not a frame-cost model ({error})") from None
    return model


def frame_ratio(model: dict, kind: str, order: int, components: int) -> float:
    """The modelled frame time over unshadowed's of a candidate."""
    if kind == "none":
        return model["raw"]["intercept"]
    if kind == "raw":
        return model["raw"]["intercept"] + model["raw"]["per_layer"] * layers(order * order)
    # PCA and CPCA read their weights' layers (CPCA's cluster number rides along)
    return model["pca"]["intercept"] + model["pca"]["per_layer"] * layers(components)
