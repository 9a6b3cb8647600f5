"""The cooker under bad conditions, each a defect once:
1. a glTF's external .bin is an input (cache key, depfile, provenance); a symlinked input
   puts the link and its target in the depfile;
2. a damaged stage-cache entry (truncated, empty, bit-flipped, edited) is a miss with one
   warning, recomputed into the bundle a clean cook gives;
3. manifest numbers are finite and within float32 where they are geometry; wrong shapes
   and 2,000-deep TOML are clean errors (1e39 used to hang the unwrap);
4. a FIFO or a device as the manifest, a mesh, a texture or a buffer (or for `info`) is
   refused before anything reads it;
5. `-o` naming an input or something that is not a regular file is refused untouched;
6. malformed meshes, glTFs, images and symlink loops are clean errors;
7. write errors name the file being written; a killed cook's temporary files are removed;
8. the memory estimate reads cgroup limits, counts the textures and bounds what a bake
   really adds (measured in a fresh process);
9. SIGINT and SIGTERM stop a cook with status 130 / 143, leaving nothing behind.
Every bad input is one line `prt-cook: <file>: <problem>`, exit status 1."""

import errno
import json
import os
import shutil
import signal
import stat
import struct
import subprocess
import sys
import time
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

import prt.atomic
from prt.bundle import read_bundle
from prt.cook import CookError, cook, cooker, load_manifest
from prt.cook.cache import file_hash
import cook_cli
from cook_cli import assert_one_line_error, temporaries

ROOT = Path(__file__).resolve().parents[1]
SMALL = '[[materials]]\nname = "m"\n[lightmap]\ntexels_per_metre = 4\n[visibility]\norder = 2\nrays_per_texel = 8\n'
PLANE = '[[meshes]]\nprimitive = "plane"\nsize = [2.0, 2.0]\n'


def write_manifest(directory: Path, body: str, name="scene.toml") -> Path:
    path = directory / name
    path.write_text(body)
    return path


def run_cook(*arguments, timeout=60):
    return cook_cli.run_cook(*arguments, timeout=timeout, limit_memory=True)


def gltf_document(uri="quad.bin", y=0.0):
    """A 2 x 2 m quad facing +Y at height y: (JSON document, buffer bytes)."""
    positions = np.array([[-1, y, 1], [1, y, 1], [1, y, -1], [-1, y, -1]], np.float32)
    normals = np.tile(np.float32([0, 1, 0]), (4, 1))
    indices = np.array([0, 1, 2, 0, 2, 3], np.uint32)
    blob = indices.tobytes() + positions.tobytes() + normals.tobytes()
    document = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 1, "NORMAL": 2}, "indices": 0}]}],
        "buffers": [{"uri": uri, "byteLength": len(blob)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 24},
                        {"buffer": 0, "byteOffset": 24, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 72, "byteLength": 48}],
        "accessors": [{"bufferView": 0, "componentType": 5125, "count": 6, "type": "SCALAR"},
                      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                      {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3"}],
    }
    return document, blob


def write_gltf(directory: Path, name="quad", y=0.0, document=None) -> Path:
    default, blob = gltf_document(f"{name}.bin", y)
    (directory / f"{name}.bin").write_bytes(blob)
    path = directory / f"{name}.gltf"
    path.write_text(json.dumps(default if document is None else document))
    return path


def png_header(path: Path, width: int, height: int) -> Path:
    """A PNG whose header declares width x height, with (almost) no pixel data."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b""))
    return path


def triangle_obj(path: Path, size=1.0) -> Path:
    path.write_text(f"v 0 0 0\nv {size} 0 0\nv 0 0 {size}\nvn 0 1 0\nf 1//1 3//1 2//1\n")
    return path


# ---- 1. external buffers and symlinks are inputs --------------------------------------

def test_external_gltf_buffer_is_part_of_key_depfile_and_provenance(tmp_path):
    write_gltf(tmp_path, y=0.0)
    manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "quad.gltf"\n')
    output, depfile, cache = tmp_path / "out.prtb", tmp_path / "out.d", tmp_path / "cache"
    cook(manifest, output, cache_dir=cache, depfile=depfile)
    assert str(tmp_path / "quad.bin") in depfile.read_text()
    inputs = read_bundle(output).metadata["provenance"]["inputs"]
    assert inputs["quad.bin"] == file_hash(tmp_path / "quad.bin") and "quad.gltf" in inputs
    gltf_text = (tmp_path / "quad.gltf").read_text()
    write_gltf(tmp_path, y=1.0)  # only the .bin changes
    assert (tmp_path / "quad.gltf").read_text() == gltf_text
    summary = cook(manifest, output, cache_dir=cache, depfile=depfile)
    assert "import" in summary.cache_misses and summary.wrote
    np.testing.assert_allclose(read_bundle(output).positions[:, 1], 1.0)


def test_depfile_names_symlinks_and_their_targets(tmp_path):
    triangle_obj(tmp_path / "small.obj", 1.0)
    triangle_obj(tmp_path / "large.obj", 2.0)
    (tmp_path / "mesh.obj").symlink_to("small.obj")
    write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "mesh.obj"\n', "real.toml")
    (tmp_path / "scene.toml").symlink_to("real.toml")
    output, depfile = tmp_path / "out.prtb", tmp_path / "out.d"
    cook(tmp_path / "scene.toml", output, cache_dir=tmp_path / "cache", depfile=depfile)
    text = depfile.read_text()
    for name in ("scene.toml", "real.toml", "mesh.obj", "small.obj"):
        assert str(tmp_path / name) in text, (name, text)
    first = output.read_bytes()
    (tmp_path / "mesh.obj").unlink()
    (tmp_path / "mesh.obj").symlink_to("large.obj")  # repointing the link re-cooks
    cook(tmp_path / "scene.toml", output, cache_dir=tmp_path / "cache", depfile=depfile)
    assert output.read_bytes() != first and str(tmp_path / "large.obj") in depfile.read_text()


# ---- 2. poisoned cache --------------------------------------------------------------

def _corrupt(path: Path, how: str):
    data = bytearray(path.read_bytes())
    if how == "truncated":
        path.write_bytes(bytes(data[: len(data) // 2]))
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "bit-flipped":
        # a bit in the middle of the largest array's bytes (a flip in zip metadata that no
        # reader checks, such as a timestamp, leaves the entry intact)
        with zipfile.ZipFile(path) as archive:
            largest = max(archive.infolist(), key=lambda info: info.file_size)
        name_length, extra_length = struct.unpack_from("<HH", data, largest.header_offset + 26)
        start = largest.header_offset + 30 + name_length + extra_length
        data[start + largest.file_size // 2] ^= 0x10
        path.write_bytes(bytes(data))
    else:  # edited: a valid archive whose arrays differ from what its digest says
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name].copy() for name in archive.files}
        name = next(n for n in sorted(arrays) if arrays[n].dtype.kind in "fiub" and arrays[n].size)
        flat = arrays[name].reshape(-1)
        flat[0] = not flat[0] if flat.dtype.kind == "b" else flat[0] + 1
        with open(path, "wb") as stream:
            np.savez(stream, **arrays)


@pytest.mark.parametrize("how", ["truncated", "empty", "bit-flipped", "edited"])
def test_damaged_cache_entries_are_recomputed_with_one_warning(tmp_path, how):
    manifest = write_manifest(tmp_path, SMALL.replace('name = "m"\n', 'name = "m"\nnormal_texture = '
                                                      '{ generator = "tiles", size = 8 }\n') + PLANE)
    cache = tmp_path / "cache"
    cook(manifest, tmp_path / "clean.prtb", cache_dir=cache)
    entries = sorted(cache.rglob("*.npz"))
    assert {p.parent.name for p in entries} == {"import", "charts", "unwrap", "bake", "texture"}
    for entry in entries:
        _corrupt(entry, how)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        summary = cook(manifest, tmp_path / "again.prtb", cache_dir=cache)
    messages = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    for entry in entries:
        assert sum(str(entry) in m for m in messages) == 1, messages
    assert all("damaged cache entry" in m for m in messages) and len(messages) == len(entries)
    assert summary.cache_hits == []
    assert (tmp_path / "again.prtb").read_bytes() == (tmp_path / "clean.prtb").read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # rewritten: the next cook hits every entry silently
        hits = cook(manifest, tmp_path / "third.prtb", cache_dir=cache).cache_hits
        # (a hit of the unwrap needs no per-mesh charts)
        assert sorted(hits) == sorted(p.parent.name for p in entries if p.parent.name != "charts")


# ---- 3. numbers in manifests --------------------------------------------------------

BAD_NUMBERS = {
    "translation beyond float32": ('[[meshes]]\nprimitive = "box"\ntranslation = [1e39, 0, 0]\n',
                                   "meshes[0].translation"),
    "translation inf": ('[[meshes]]\nprimitive = "box"\ntranslation = [inf, 0, 0]\n', "meshes[0].translation"),
    "huge integer": ('[[meshes]]\nprimitive = "box"\ntranslation = [' + "9" * 400 + ', 0, 0]\n',
                     "meshes[0].translation"),
    "rotation = inf": ('[[meshes]]\nprimitive = "box"\nrotation = inf\n', "meshes[0].rotation"),
    "rotation nan": ('[[meshes]]\nprimitive = "box"\nrotation = [0, nan, 0]\n', "meshes[0].rotation"),
    "scale nan": ('[[meshes]]\nprimitive = "box"\nscale = [nan, 1, 1]\n', "meshes[0].scale"),
    "size inf": ('[[meshes]]\nprimitive = "box"\nsize = [1, inf, 1]\n', "meshes[0].size"),
    "camera nan": (PLANE + '[camera]\neye = [0, nan, 1]\n', "camera.eye"),
    "fov nan": (PLANE + '[camera]\nfov = nan\n', "camera.fov"),
    "bias inf": (PLANE + '[baker]\nbias_scale = inf\n', "baker.bias_scale"),
    "threshold nan": (PLANE + '[baker]\ninvalid_threshold = nan\n', "baker.invalid_threshold"),
    "list for scalar": (PLANE + '[baker]\ngutter = [2]\n', "baker.gutter"),
    "padding -1": (PLANE + '[lightmap]\npadding = -1\n', "lightmap.padding"),
    "scalar for list": ('[[meshes]]\nprimitive = "box"\nsize = 2.0\n', "meshes[0].size"),
    "list for choice": ('[[meshes]]\nprimitive = ["box"]\n', "meshes[0].primitive"),
    "list for material": ('[[meshes]]\nprimitive = "box"\nmaterial = ["m"]\n', "meshes[0].material"),
    "table for uv_source": (PLANE.replace("[[meshes]]", "[lightmap.uv_source]\na = 1\n[[meshes]]"),
                            "lightmap.uv_source"),
}


@pytest.mark.parametrize("case", list(BAD_NUMBERS))
def test_bad_manifest_numbers_name_the_key(tmp_path, case):
    body, key = BAD_NUMBERS[case]
    manifest = write_manifest(tmp_path, SMALL.replace("[lightmap]\ntexels_per_metre = 4\n", "") + body)
    with pytest.raises(CookError) as raised:
        load_manifest(manifest)
    message = str(raised.value)
    assert message.startswith(f"{manifest}: {key}:") and "\n" not in message and len(message) < 300, message


def test_translation_beyond_float32_fails_instead_of_hanging(tmp_path):
    manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nprimitive = "box"\ntranslation = [1e39, 0, 0]\n')
    assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb", timeout=30),
                          str(manifest), "meshes[0].translation", "float32")
    assert not (tmp_path / "out.prtb").exists()


def test_vertices_beyond_float32_after_the_transform(tmp_path):
    (tmp_path / "far.obj").write_text("v 3e38 0 0\nv 3e38 1 0\nv 3e38 0 1\nf 1 2 3\n")
    manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "far.obj"\nscale = [2, 1, 1]\n')
    assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb", timeout=30),  # it hung the unwrap
                          "far.obj: vertex positions after the transform are outside the float32 range")


def test_scene_too_large_for_the_float32_unwrap(tmp_path):
    """A 1e12 m box hung xatlas (its float32 e^4 overflows); the scene's extent is checked."""
    manifest = write_manifest(tmp_path, SMALL.replace("texels_per_metre = 4", "resolution = [64, 64]")
                              + '[[meshes]]\nprimitive = "box"\nscale = [1e12, 1e12, 1e12]\n')
    assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb", timeout=30), str(manifest),
                          "the scene spans 1e+12 m")


def test_mesh_that_collapses_in_float32_is_refused(tmp_path):
    manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nprimitive = "box"\ntranslation = [1e10, -1e10, 1e10]\n')
    with pytest.raises(CookError, match=r"scene.toml: meshes\[0\].*zero area in float32"):
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")


def test_deeply_nested_toml_is_a_clean_error(tmp_path):
    manifest = write_manifest(tmp_path, "a = " + "[" * 2000 + "]" * 2000 + "\n")
    with pytest.raises(CookError, match="nested too deeply"):
        load_manifest(manifest)


# ---- 4. FIFOs and devices -----------------------------------------------------------

def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("case", ["fifo manifest", "device manifest", "fifo mesh", "device texture",
                                  "fifo buffer"])
def test_non_regular_inputs_are_refused_before_reading(tmp_path, case):
    if case == "fifo manifest":
        manifest = _fifo(tmp_path / "scene.toml")
    elif case == "device manifest":
        manifest = Path("/dev/zero")
    elif case == "fifo mesh":
        _fifo(tmp_path / "mesh.obj")
        manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "mesh.obj"\n')
    elif case == "device texture":
        manifest = write_manifest(tmp_path, SMALL.replace('name = "m"\n', 'name = "m"\nalbedo_texture = '
                                                          '"/dev/zero"\n') + PLANE)
    else:
        write_gltf(tmp_path)
        (tmp_path / "quad.bin").unlink()
        _fifo(tmp_path / "quad.bin")
        manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "quad.gltf"\n')
    completed = run_cook(manifest, "-o", tmp_path / "out.prtb", "--cache-dir", tmp_path / "cache", timeout=30)
    assert_one_line_error(completed, "not a regular file")
    assert not (tmp_path / "out.prtb").exists()


def test_info_refuses_a_fifo(tmp_path):
    fifo = _fifo(tmp_path / "bundle.prtb")
    completed = subprocess.run([sys.executable, "-m", "prt.cli.cook", "info", str(fifo)], capture_output=True,
                               text=True, timeout=30)
    assert completed.returncode == 1 and "Traceback" not in completed.stderr
    assert completed.stderr.strip() == f"prt-cook info: {fifo}: not a regular file (a FIFO)"


# ---- 5. -o that would destroy something ---------------------------------------------

@pytest.mark.parametrize("target", ["manifest", "mesh", "mesh link", "mesh hardlink", "texture", "buffer",
                                    "directory", "fifo"])
def test_output_that_is_an_input_or_not_a_file_is_refused_untouched(tmp_path, target):
    shutil.copy(ROOT / "assets" / "meshes" / "gable.obj", tmp_path / "gable.obj")
    write_gltf(tmp_path)
    from PIL import Image

    Image.fromarray(np.full((4, 4, 4), 200, np.uint8)).save(tmp_path / "albedo.png")
    manifest = write_manifest(tmp_path, SMALL.replace('name = "m"\n', 'name = "m"\nalbedo_texture = "albedo.png"\n')
                              + '[[meshes]]\nfile = "gable.obj"\n[[meshes]]\nfile = "quad.gltf"\n')
    paths = {"manifest": manifest, "mesh": tmp_path / "gable.obj", "texture": tmp_path / "albedo.png",
             "buffer": tmp_path / "quad.bin", "directory": tmp_path / "folder", "fifo": tmp_path / "pipe",
             "mesh link": tmp_path / "link.prtb", "mesh hardlink": tmp_path / "hard.prtb"}
    (tmp_path / "folder").mkdir()
    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "link.prtb").symlink_to("gable.obj")
    os.link(tmp_path / "gable.obj", tmp_path / "hard.prtb")
    output = paths[target]
    before = {p: (p.lstat().st_mode, p.read_bytes() if p.is_file() else None) for p in tmp_path.iterdir()}
    with pytest.raises(CookError) as raised:
        cook(manifest, output, cache_dir=tmp_path / "cache")
    assert "refusing" in str(raised.value) and str(output.parent) in str(raised.value)
    after = {p: (p.lstat().st_mode, p.read_bytes() if p.is_file() else None) for p in tmp_path.iterdir()}
    assert after == before and not (tmp_path / "cache").exists()


def test_output_dev_null_is_refused(tmp_path):
    manifest = write_manifest(tmp_path, SMALL + PLANE)
    line = assert_one_line_error(run_cook(manifest, "-o", "/dev/null", "--cache-dir", tmp_path / "cache"),
                                 "/dev/null", "not a regular file (a character device)")
    assert line.startswith("prt-cook: /dev/null: ")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert not (tmp_path / "cache").exists()


# ---- 6. malformed inputs ------------------------------------------------------------

def _gltf_case(tmp_path, change):
    document, _ = gltf_document()
    change(document)
    return write_gltf(tmp_path, document=document)


MALFORMED_GLTF = {
    "bad JSON": '{"asset": {"version": "2.0"}, "meshes": [',
    "JSON not an object": "[1, 2]",
    "deeply nested JSON": '{"asset": {"version": "2.0"}, "x": ' + "[" * 100000 + "]" * 100000 + "}",
    "no accessors": lambda d: d.pop("accessors"),
    "accessor index out of range": lambda d: d["meshes"][0]["primitives"][0]["attributes"].update(POSITION=7),
    "bufferView out of range": lambda d: d["accessors"][1].update(bufferView=9),
    "buffer out of range": lambda d: d["bufferViews"][1].update(buffer=3),
    "POSITION as bytes": lambda d: d["accessors"][1].update(componentType=5121),
    "POSITION as VEC2": lambda d: d["accessors"][1].update(type="VEC2"),
    "float indices": lambda d: d["accessors"][0].update(componentType=5126),
    "NORMAL count": lambda d: d["accessors"][2].update(count=3),
    "negative count": lambda d: d["accessors"][1].update(count=-1),
    "node mesh out of range": lambda d: d["nodes"][0].update(mesh=5),
    "node out of range": lambda d: d["scenes"][0].update(nodes=[4]),
    "bad matrix": lambda d: d["nodes"][0].update(matrix=[1, 0, 0]),
    "scene out of range": lambda d: d.update(scene=3),
    "bad data uri": lambda d: d["buffers"][0].update(uri="data:application/octet-stream;base64"),
}


@pytest.mark.parametrize("case", list(MALFORMED_GLTF))
def test_malformed_gltf_is_a_clean_error(tmp_path, case):
    if isinstance(MALFORMED_GLTF[case], str):
        (tmp_path / "quad.gltf").write_text(MALFORMED_GLTF[case])
    else:
        _gltf_case(tmp_path, MALFORMED_GLTF[case])
    manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "quad.gltf"\n')
    with pytest.raises(CookError) as raised:
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    assert str(tmp_path) in str(raised.value) and "\n" not in str(raised.value)
    assert not (tmp_path / "out.prtb").exists()


@pytest.mark.parametrize("content", ["", "   \n# nothing\n", "garbage line\n"])
def test_empty_obj_is_a_clean_error(tmp_path, content):
    (tmp_path / "empty.obj").write_text(content)
    manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "empty.obj"\n')
    with pytest.raises(CookError, match=r"empty.obj: .*(no mesh|no faces)"):
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")


def test_empty_obj_through_the_cli(tmp_path):
    (tmp_path / "empty.obj").write_text("")
    manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "empty.obj"\n')
    assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb"), str(tmp_path / "empty.obj"))


def test_symlink_loops_are_clean_errors(tmp_path):
    (tmp_path / "a.obj").symlink_to("b.obj")
    (tmp_path / "b.obj").symlink_to("a.obj")
    manifest = write_manifest(tmp_path, SMALL + '[[meshes]]\nfile = "a.obj"\n')
    with pytest.raises(CookError, match="symlink loop"):
        cook(manifest, tmp_path / "out.prtb")
    (tmp_path / "x.toml").symlink_to("y.toml")
    (tmp_path / "y.toml").symlink_to("x.toml")
    assert_one_line_error(run_cook(tmp_path / "x.toml", "-o", tmp_path / "out.prtb"), "symlink loop")


def test_texture_at_the_documented_maximum_is_not_a_decompression_bomb(tmp_path):
    from prt.cook import textures

    load_png = textures.load_png
    big = png_header(tmp_path / "big.png", 16384, 16384)
    with pytest.raises(CookError, match="cannot read the image"):  # PIL's default limit refused it before decoding
        load_png(big)  # the header is all there is
    assert textures.image_size(big) == (16384, 16384)
    with pytest.raises(CookError, match="exceeds 16384 per side"):
        load_png(png_header(tmp_path / "wide.png", 16385, 16))
    with pytest.raises(CookError, match="larger than 16384x16384"):
        load_png(png_header(tmp_path / "bomb.png", 100000, 100000))
    manifest = write_manifest(tmp_path, SMALL.replace('name = "m"\n', 'name = "m"\nalbedo_texture = "big.png"\n')
                              + PLANE)
    with pytest.raises(CookError, match="big.png: cannot read the image"):
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")


# ---- 7. write errors and stale temporary files --------------------------------------

@pytest.mark.parametrize("which", ["bundle", "cache", "depfile"])
def test_write_errors_name_the_file(tmp_path, monkeypatch, capsys, which):
    from prt.cli.cook import main

    manifest = write_manifest(tmp_path, SMALL + PLANE)
    real_replace = os.replace
    marker = {"bundle": ".prtb", "cache": ".npz", "depfile": ".d"}[which]

    def replace(source, destination):
        if str(destination).endswith(marker):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_replace(source, destination)

    monkeypatch.setattr(prt.atomic.os, "replace", replace)
    status = main([str(manifest), "-o", str(tmp_path / "out.prtb"), "--quiet", "--cache-dir", str(tmp_path / "cache"),
                   "--depfile", str(tmp_path / "out.d")])
    line = capsys.readouterr().err.strip()
    assert status == 1 and "\n" not in line
    assert line.startswith(f"prt-cook: {tmp_path}") and line.endswith("(No space left on device)"), line
    assert marker in line.split(":")[1]
    assert not temporaries(tmp_path)


def test_atomic_write_error_names_the_target(tmp_path, monkeypatch):
    def fail(*arguments):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(prt.atomic.os, "fsync", fail)
    with pytest.raises(OSError) as raised:
        prt.atomic.atomic_write_bytes(tmp_path / "out.bin", b"data")
    assert raised.value.filename == str(tmp_path / "out.bin") and raised.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []


def test_stale_temporary_files_of_a_killed_cook_are_removed(tmp_path):
    manifest = write_manifest(tmp_path, SMALL + PLANE)
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    living = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        stale = tmp_path / f".out.prtb.{gone.pid}-abcd_123.tmp"
        legacy = tmp_path / ".out.prtb.k3j4h5g6.tmp"  # the older naming (mkstemp's random part only)
        alive = tmp_path / f".out.prtb.{living.pid}-zzzzzzzz.tmp"
        other = tmp_path / f".other.prtb.{gone.pid}-abcd_123.tmp"
        for path in (stale, legacy, alive, other):
            path.write_bytes(b"half a bundle")
            os.utime(path, (time.time() - 3600, time.time() - 3600))
        completed = run_cook(manifest, "-o", tmp_path / "out.prtb", "--quiet", "--cache-dir", tmp_path / "cache")
        assert completed.returncode == 0, completed.stderr
        assert not stale.exists() and not legacy.exists()
        assert alive.exists() and other.exists()  # a live writer's, another output's
    finally:
        living.kill()
        living.wait()


def test_temporary_names_carry_the_process_id(tmp_path, monkeypatch):
    seen = []
    real_replace = os.replace
    monkeypatch.setattr(prt.atomic.os, "replace", lambda a, b: (seen.append(Path(a).name), real_replace(a, b)))
    prt.atomic.atomic_write_bytes(tmp_path / "x.prtb", b"1")
    assert seen[0].startswith(f".x.prtb.{os.getpid()}-") and seen[0].endswith(".tmp")


# ---- 8. memory estimate -------------------------------------------------------------

def _tree(root: Path, files: dict):
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)


def _point_at(monkeypatch, tmp_path, cgroup: dict, proc: str, available_kib=16 << 20):
    root = tmp_path / "cgroup"
    root.mkdir()
    _tree(root, cgroup)
    (tmp_path / "proc_cgroup").write_text(proc)
    (tmp_path / "meminfo").write_text(f"MemTotal: {32 << 20} kB\nMemAvailable: {available_kib} kB\n")
    monkeypatch.setattr(cooker, "CGROUP_ROOT", root)
    monkeypatch.setattr(cooker, "PROC_SELF_CGROUP", tmp_path / "proc_cgroup")
    monkeypatch.setattr(cooker, "MEMINFO", tmp_path / "meminfo")


GIB = 1 << 30


def test_cgroup_v2_limits(tmp_path, monkeypatch):
    _point_at(monkeypatch, tmp_path, {
        "memory.max": "max", "memory.current": str(5 * GIB),
        "job/memory.max": str(4 * GIB), "job/memory.current": str(2 * GIB),
        "job/memory.stat": f"anon 1\ninactive_file {GIB // 2}\nactive_file 7\n",
        "job/task/memory.max": "max", "job/task/memory.current": str(GIB),
    }, "0::/job/task\n")
    assert cooker.cgroup_available_memory() == 4 * GIB - (2 * GIB - GIB // 2)
    assert cooker.available_memory() == 4 * GIB - (2 * GIB - GIB // 2)  # below MemAvailable (16 GiB)


def test_cgroup_v1_limits_and_the_minimum(tmp_path, monkeypatch):
    _point_at(monkeypatch, tmp_path, {
        "memory/memory.limit_in_bytes": "9223372036854771712", "memory/memory.usage_in_bytes": str(GIB),
        "memory/box/memory.limit_in_bytes": str(3 * GIB), "memory/box/memory.usage_in_bytes": str(GIB),
        "memory/box/memory.stat": "cache 5\ntotal_inactive_file 0\n",
    }, "4:memory:/box\n0::/\n", available_kib=1 << 20)
    assert cooker.cgroup_available_memory() == 2 * GIB
    assert cooker.available_memory() == GIB  # MemAvailable is the smaller here


def test_no_cgroup_limit_leaves_meminfo(tmp_path, monkeypatch):
    _point_at(monkeypatch, tmp_path, {"memory.max": "max", "memory.current": "123"}, "0::/\n", available_kib=5 << 20)
    assert cooker.cgroup_available_memory() is None
    assert cooker.available_memory() == 5 * GIB


BAKE_MEMORY = """
import sys
import numpy as np
from prt.baker import bake_visibility
side, order, supersamples = (int(a) for a in sys.argv[1:])
steps = 32  # a rippled grid over the whole page: every texel covered
x, z = np.meshgrid(np.linspace(-8, 8, steps + 1), np.linspace(-8, 8, steps + 1))
positions = np.stack([x, 0.3 * np.sin(x) * np.cos(z), z], -1).reshape(-1, 3).astype(np.float32)
uvs = (np.stack([x, z], -1).reshape(-1, 2) / 16 + 0.5).astype(np.float32) * 0.98 + 0.01
i = (np.arange(steps)[:, None] * (steps + 1) + np.arange(steps)[None, :]).reshape(-1)
faces = np.stack([i, i + steps + 1, i + 1, i + 1, i + steps + 1, i + steps + 2], -1).reshape(-1, 3).astype(np.uint32)
normals = np.tile(np.float32([0, 1, 0]), (len(positions), 1))


def status(field):
    return next(int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith(field))


with open("/proc/self/clear_refs", "w") as clear:
    clear.write("5")  # the peak resident size (VmHWM) starts again from the size now
before = status("VmRSS:")
bake_visibility(positions, normals, uvs, faces, lightmap_size=(side, side), order=order, rays_per_texel=4,
                classification_rays=4, supersamples=supersamples)
print(status("VmHWM:") - before)
"""


@pytest.mark.slow
@pytest.mark.parametrize("order, supersamples", [(2, 1), (8, 1), (6, 2)])
def test_the_bake_memory_estimate_bounds_a_bake(order, supersamples):
    """What a 1024² bake adds to a fresh process's resident size at its peak (VmHWM, reset
    just before it, against VmRSS then) stays below the estimate the cooker checks against
    the available memory, and above a quarter of it (the estimate is not a guess so loose
    that it refuses cooks that fit)."""
    added = int(subprocess.run([sys.executable, "-c", BAKE_MEMORY, "1024", str(order), str(supersamples)],
                               capture_output=True, text=True, check=True, timeout=120).stdout)
    estimate = cooker.estimated_bake_bytes(1024, 1024, order, supersamples)
    assert estimate / 4 < added <= estimate


def test_a_bake_the_cache_disk_cannot_hold_is_refused(tmp_path, monkeypatch):
    """The bake's stage-cache entries (float32 coefficients and validity, page by page) are
    checked against the free space of the cache's disk before anything is baked."""
    manifest = write_manifest(tmp_path, SMALL + PLANE)
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(cooker.shutil, "disk_usage", lambda path: usage._replace(free=1000))
    with pytest.raises(CookError, match=r"scene.toml: the bake's stage-cache entries need about .* GiB, more than "
                                        r"the 0\.0 GiB free in .*; lower lightmap"):
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    assert not (tmp_path / "out.prtb").exists()


def test_textures_count_in_the_memory_estimate(tmp_path, monkeypatch):
    png_header(tmp_path / "huge.png", 8192, 4096)  # only the header is read
    body = SMALL.replace('name = "m"\n', 'name = "m"\nalbedo_texture = "huge.png"\n'
                         'normal_texture = { generator = "tiles", size = 4096 }\n') + PLANE
    manifest = write_manifest(tmp_path, body)
    monkeypatch.setattr(cooker, "available_memory", lambda: 100 << 20)  # the 8x8 lightmap alone fits
    with pytest.raises(CookError, match=r"scene.toml: the textures need about 0\.\d GiB"):
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    assert not (tmp_path / "cache").exists()  # refused before any stage ran
    expected = 8192 * 4096 * 16 // 3 + 4096 * 4096 * 16 // 3
    assert cooker.estimated_texture_bytes(load_manifest(manifest)) == expected


# ---- 9. signals ---------------------------------------------------------------------

def _wait_for_handlers(pid: int, timeout=30.0):
    """Until the process catches SIGTERM (the CLI installs its SIGINT and SIGTERM handlers together)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            status = Path(f"/proc/{pid}/status").read_text()
        except OSError:
            return
        caught = next((int(line.split()[1], 16) for line in status.splitlines() if line.startswith("SigCgt:")), 0)
        if caught & (1 << (signal.SIGTERM - 1)):
            return
        time.sleep(0.01)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signals_stop_the_cook(tmp_path, signum):
    """A scene that takes seconds (an OBJ, so that trimesh's import, which swallows
    KeyboardInterrupt, runs early), signalled early: status 128 + signal, one line, no
    bundle and no temporary file."""
    triangle_obj(tmp_path / "tri.obj")
    manifest = write_manifest(tmp_path, '[[materials]]\nname = "m"\n[lightmap]\ntexels_per_metre = 60\n'
                                        '[visibility]\norder = 4\nrays_per_texel = 1024\n'
                                        '[[meshes]]\nfile = "tri.obj"\n[[meshes]]\nprimitive = "plane"\n'
                                        'size = [8.0, 8.0]\n[[meshes]]\nprimitive = "box"\n'
                                        'translation = [0.0, 0.5, 0.0]\n')
    output = tmp_path / "out.prtb"
    process = subprocess.Popen([sys.executable, "-m", "prt.cli.cook", str(manifest), "-o", str(output), "--quiet",
                                "--cache-dir", str(tmp_path / "cache"), "--depfile", str(tmp_path / "out.d")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    _wait_for_handlers(process.pid)  # not before the CLI runs (a loaded machine starts Python slowly)
    time.sleep(0.3)
    process.send_signal(signum)
    try:
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 128 + signum, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"prt-cook: {manifest}: interrupted ({signal.Signals(signum).name})")
    assert not output.exists() and not (tmp_path / "out.d").exists() and not temporaries(tmp_path)
