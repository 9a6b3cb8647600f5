"""prt-bench NAME: one entry point for every benchmark. Its help lists exactly the
benchmarks it dispatches to, each benchmark answers --help under its `prt-bench NAME`
name, an unknown name fails with the list, and a benchmark writes its figures as JSON."""

import importlib
import json

import pytest

from prt.bench import main as bench


def test_help_lists_every_benchmark(capsys):
    assert bench.main(["--help"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()[2:] if line.strip()]
    assert listed == list(bench.BENCHMARKS)


def test_no_name_or_an_unknown_name_fails(capsys):
    assert bench.main([]) == 2
    assert bench.main(["nope"]) == 2
    assert "unknown benchmark 'nope'" in capsys.readouterr().err


@pytest.mark.parametrize("name", list(bench.BENCHMARKS))
def test_every_benchmark_answers_help_under_its_name(name, capsys):
    module = importlib.import_module(f"prt.bench.{bench.BENCHMARKS[name]}")
    assert callable(module.main)
    with pytest.raises(SystemExit) as exit_info:
        bench.main([name, "--help"])
    assert exit_info.value.code == 0
    assert f"prt-bench {name}" in capsys.readouterr().out


def test_bake_scenes_writes_its_table_as_json(tmp_path, capsys):
    assert bench.main(["bake-scenes", "--json", str(tmp_path / "scenes.json")]) == 0
    rows = json.loads((tmp_path / "scenes.json").read_text())["rows"]
    printed = capsys.readouterr().out
    assert len(rows) == 4 and all(row["scene"] in printed for row in rows)
    assert all(row["covered_texels"] > 0 and row["unfilled_texels"] == 0 for row in rows)


def test_selection_writes_its_rows_as_json(tmp_path, capsys):
    """The corner, one held-out hour and no probes: the row has the choice, its bytes against
    raw order 6, and errors on the selection lightings and the held-out ones."""
    from prt.bench.selection import SCENES

    corner = next(scene for scene in SCENES if scene.stem == "corner")
    arguments = ["selection", "--scenes", str(corner), "--held-out-hours", "9", "--held-out-probes", "--rays", "32",
                 "--stored-points", "128", "--json", str(tmp_path / "selection.json")]
    assert bench.main(arguments) == 0
    (row,) = json.loads((tmp_path / "selection.json").read_text())["rows"]
    assert row["scene"] == "corner" and row["raw_order_6_bytes_per_texel"] == 72
    assert 0 < row["bytes_per_texel"] <= 128 and row["held_out_lightings"] == ["sky 9 h"]
    assert row["error"] >= 0 and row["held_out_error"] >= 0 and "corner:" in capsys.readouterr().out
    # the written bundles judged at the same points: the floor adds nothing to itself, and the
    # per-mesh bundle stores less than raw order 6
    stored = {entry["bundle"]: entry for entry in row["stored"]["bundles"]}
    assert set(stored) == {"per mesh", "per mesh, CPCA", "scene's choice", "raw order 6", "raw order 8",
                           "the manifest's"}
    # CPCA among the candidates can only make each mesh cheaper (the same lightmaps, more choices)
    assert stored["per mesh, CPCA"]["visibility_bytes"] <= stored["per mesh"]["visibility_bytes"]
    assert stored["raw order 8"]["added"] == 0 and stored["raw order 8"]["held_out_added"] == 0
    assert stored["per mesh"]["visibility_bytes"] < stored["raw order 6"]["visibility_bytes"]
    assert all(entry["error"] > 0 and entry["held_out_error"] > 0 for entry in stored.values())


def test_layouts_writes_its_rows_as_json(tmp_path, capsys):
    """Each layout at each resolution and order: texels as the layout defines them, the bytes
    of its RGBA32F layers, and lookup errors that shrink with the resolution."""
    arguments = ["layouts", "--resolutions", "cube_map:6,12 latitude_longitude:8", "--orders", "3",
                 "--samples", "2000", "--repeats", "3", "--json", str(tmp_path / "layouts.json")]
    assert bench.main(arguments) == 0
    rows = json.loads((tmp_path / "layouts.json").read_text())["rows"]
    assert [(row["layout"], row["resolution"]) for row in rows] == [("cube_map", 6), ("cube_map", 12),
                                                                    ("latitude_longitude", 8)]
    assert [row["texels"] for row in rows] == [6 * 36, 6 * 144, 2 * 64]
    assert all(row["table_bytes"] == row["texels"] * 3 * 3 * 16 for row in rows)  # 9 coefficients: 3 layers a colour
    assert rows[1]["rms_relative_error"] < rows[0]["rms_relative_error"] / 3
    assert all(0 < row["rms_relative_error"] <= row["max_relative_error"] < 1 for row in rows)
    assert "latitude_longitude" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        bench.main(["layouts", "--resolutions", "sphere:8"])


def test_scaling_repeats_each_cook_and_keeps_the_median(tmp_path, capsys):
    """prt-bench scaling --repeat 3 on a small level: each configuration is cooked three
    times, the row is the run of median efficiency, and the JSON has every run's figures."""
    arguments = ["scaling", "--triangles", "2000", "--texels", "20000", "--fixed-texels", "20000",
                 "--fixed-triangles", "2000", "--rays", "16", "--repeat", "3", "--json", str(tmp_path / "s.json")]
    assert bench.main(arguments) == 0
    document = json.loads((tmp_path / "s.json").read_text())
    (row,) = document["by_triangles"]
    efficiencies = sorted(run["efficiency"] for run in row["runs"])
    assert len(efficiencies) == 3 and row["efficiency"] == efficiencies[1]
    assert all(run["seconds"] > 0 and run["raw_embree_rays_per_second"] > 0 for run in row["runs"])
    assert "efficiency of each cook" in capsys.readouterr().out


def test_scaling_cooks_a_given_manifest(tmp_path, capsys):
    """prt-bench scaling --manifest: a scene of one's own cooked --repeat times in fresh
    processes, its row (triangles from the bundle, stages, efficiency against raw Embree at
    the manifest's rays per texel) printed and every run in the JSON; a bad manifest is a
    one-line error naming it."""
    from prt.bench.level import write_level

    manifest = write_level(tmp_path / "scene", 2000, 20000, rays_per_texel=16)
    output = tmp_path / "m.json"
    assert bench.main(["scaling", "--manifest", str(manifest), "--repeat", "2", "--json", str(output)]) == 0
    document = json.loads(output.read_text())
    assert document["rays_per_texel"] == 16 and len(document["runs"]) == 2
    row = document["median"]
    assert row["triangles"] > 1000 and row["efficiency"] in [run["efficiency"] for run in document["runs"]]
    assert 0 < row["efficiency"] < 1.5 and row["stage_seconds"]["unwrap"] > 0
    assert str(manifest) in capsys.readouterr().out
    (tmp_path / "bad.toml").write_text("[scene\n")
    with pytest.raises(SystemExit, match="bad.toml"):
        bench.main(["scaling", "--manifest", str(tmp_path / "bad.toml")])


def test_lh_times_the_product_matrix_apart(tmp_path):
    """prt-bench lh: every path's update with M_L's build inside it, that build timed on its
    own, and each path's fraction of its roofline with and without it (without is higher, as
    the build's work is not counted in the update's flops); also against the two probes
    taken beside its timing, and its fastest update against the fastest probe."""
    assert bench.main(["lh", "--repeats", "5", "--peak-runs", "1", "--json", str(tmp_path / "lh.json")]) == 0
    document = json.loads((tmp_path / "lh.json").read_text())
    rows = document["rows"]
    assert [row["order"] for row in rows] == [3, 4, 6, 8]
    for row in rows:
        assert 0 < row["product_matrix_us"]
        for path, figure in row["paths"].items():
            if figure["roofline_gflops"] is None:
                continue
            assert figure["kernel_fraction_of_roofline"] is None or \
                figure["kernel_fraction_of_roofline"] > figure["fraction_of_roofline"] > 0, path
            assert 0 < figure["peak_beside_gflops"] <= document["peaks_gflops"][path]  # two of the probes
            assert figure["fastest_us"] <= figure["us"] and figure["fastest_fraction_of_roofline"] >= \
                figure["fraction_of_roofline"] and figure["fraction_of_roofline_beside"] > 0, path
