"""The GPU cost model of prt.bench.shader_cost: its per-layer fetch counts are the shader's
(texture reads inside each method's per-layer loop of runtime/gl/shaders/prt.frag); the
llvmpipe fit recovers a known model exactly; predicted speeds follow max(A, R F): at R = 0
the arithmetic ratio, for large R the fetch ratio, raw never slower relative to PCA as R
falls; the bench writes its JSON."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from prt.bench import shader_cost

SHADER = Path(__file__).resolve().parents[1] / "runtime" / "gl" / "shaders" / "prt.frag"


def branch(source: str, start: str) -> str:
    """The text of the `if`/`else if` branch that begins with `start`, up to the next branch."""
    begin = source.index(start)
    end = source.index("} else", begin + len(start))
    return source[begin:end]


def loop_body(text: str, header: str) -> str:
    begin = text.index(header)
    depth, at = 0, text.index("{", begin)
    for position in range(at, len(text)):
        depth += {"{": 1, "}": -1}.get(text[position], 0)
        if depth == 0:
            return text[at:position]
    raise AssertionError("unbalanced loop")


def fetches(text: str) -> int:
    return len(re.findall(r"\b(texture|texelFetch|textureGather)\(", text))


def test_per_layer_fetches_are_the_shaders():
    source = SHADER.read_text()
    raw = branch(source, "if (method == METHOD_RAW || method == METHOD_CLASSIC_PRT)")
    # a layer's visibility comes from raw_visibility: one lightmap fetch (a vertex set's variant
    # reads its interpolated outputs instead)
    helper = source[source.index("vec4 raw_visibility("):source.index("// Percentage-closer")]
    lightmap_path = helper[helper.index("#else"):helper.index("#endif")]
    assert fetches(lightmap_path) == 1
    body = loop_body(raw, "for (int g = 0; g < visibility_layers; ++g)")
    assert fetches(body) + body.count("raw_visibility(") == shader_cost.RAW_PER_LAYER["fetches"]
    pca = branch(source, "} else if (method == METHOD_PCA && cosine_order == 3)")
    assert fetches(loop_body(pca, "for (int g = 0; 4 * g < pca_components; ++g)")) == 1
    unoccluded = branch(source, "} else if (method == METHOD_UNOCCLUDED)")
    assert fetches(unoccluded) == shader_cost.shader_counts("unoccluded")["fetches"] - shader_cost.COMMON["fetches"]
    lookup = source[source.index("vec4 cpca_lookup"):source.index("// Percentage-closer")]
    assert "textureGather" in lookup and shader_cost.GATHER == 1


@pytest.mark.parametrize("x, y", [(0.01, 0.001), (0.02, 0.0004)])
def test_llvmpipe_fit_recovers_a_known_model(x, y):
    base = shader_cost.shader_counts("unshadowed")
    rows = []
    for method, order, components in [("raw", 3, 0), ("raw", 6, 0), ("raw", 8, 0), ("pca", 6, 4), ("pca", 6, 16)]:
        counts = shader_cost.shader_counts(method, order, components)
        ratio = 1 + x * (counts["fetches"] - base["fetches"]) + y * (counts["alu"] - base["alu"])
        rows.append({"variant": f"{method} {order} {components}", "method": method, "order": order,
                     "components": components, "ratio_to_unshadowed": ratio})
    fit = shader_cost.fit_llvmpipe(rows)
    assert fit["per_fetch"] == pytest.approx(x, rel=1e-9) and fit["per_alu"] == pytest.approx(y, rel=1e-9)
    assert fit["rms_residual"] < 1e-9


def test_predictions_follow_max_of_fetch_and_arithmetic():
    raw6, pca12 = shader_cost.shader_counts("raw", 6), shader_cost.shader_counts("pca", 6, 12)
    assert shader_cost.predicted_speeds(0.0)["PCA 12"] == pytest.approx(raw6["alu"] / pca12["alu"])
    assert shader_cost.predicted_speeds(1e6)["PCA 12"] == pytest.approx(raw6["fetches"] / pca12["fetches"])
    speeds = [shader_cost.predicted_speeds(r)["PCA 12"] for r in (4, 8, 16, 32, 64, 128)]
    assert speeds == sorted(speeds)  # PCA gains on raw as fetches get dearer
    threshold = shader_cost.talk_ratio_threshold()
    assert shader_cost.predicted_speeds(threshold)["PCA 12"] == pytest.approx(shader_cost.TALK_PCA12_OVER_RAW6)


def test_bench_writes_its_json(tmp_path):
    frame = tmp_path / "frame.json"
    frame.write_text(json.dumps({"renderer": "test", "size": [8, 8], "rows": [
        {"variant": "raw order 3", "method": "raw", "order": 3, "components": 0, "ratio_to_unshadowed": 1.3},
        {"variant": "PCA 12", "method": "pca", "order": 6, "components": 12, "ratio_to_unshadowed": 1.7},
        {"variant": "raw order 6", "method": "raw", "order": 6, "components": 0, "ratio_to_unshadowed": 1.7}]}))
    assert shader_cost.main(["--frame", str(frame), "--json", str(tmp_path / "out.json")]) == 0
    result = json.loads((tmp_path / "out.json").read_text())
    assert result["llvmpipe_fit"]["renderer"] == "test" and "32.0" in result["predictions"]
    assert result["talk"]["pca12_over_raw6"] == 3.5
