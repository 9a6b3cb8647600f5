"""The cooker turns manifests into bundles the way a build step must:
- the shipped scene cooks into a bundle both readers accept; a re-cook hits every cached
  stage and leaves the identical bytes; --force recomputes the identical bytes; --jobs 1
  and 2 give identical bundles; the depfile lists every input read;
- glTF TEXCOORD_1, TANGENT and node transforms are read and used; overlapping TEXCOORD_1
  falls back to xatlas with a warning, or is an error when the manifest forces it;
- PCA with M = N² reproduces raw visibility within float16 storage; captured variance
  grows and reconstruction error falls with M;
- computed tangents are unit, orthogonal to the normal, with glTF's handedness;
- generated normal maps are unit tangent-space normals, +Y green, tiling;
- every kind of bad input gives one line naming the file and the problem, exit 1, and
  no output file."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import trimesh
import pygltflib
import pytest

import cook_cli

from prt.bundle import read_bundle
from prt.bundle.native import read_bundle_native
from prt.cook import CookError, cook, load_manifest
from prt.cook.geometry import compute_tangents, primitive_mesh
from prt.cook.textures import height_field, normal_map_from_height

ROOT = Path(__file__).resolve().parents[1]
CORNER = ROOT / "assets" / "scenes" / "corner.toml"


def run_cook(*arguments):
    return cook_cli.run_cook(*arguments, timeout=600)


@pytest.mark.slow
def test_shipped_scene_cooks_and_recooks_from_cache(tmp_path):
    output = tmp_path / "corner.prtb"
    cold = run_cook(CORNER, "-o", output, "--depfile", tmp_path / "corner.d")
    assert cold.returncode == 0, cold.stderr
    first = output.read_bytes()
    bundle = read_bundle(output)
    # PCA 8 of order 4 and, by default, no raw visibility beside it (raw or PCA, not both)
    assert bundle.visibility is None and bundle.visibility_order == 4 and bundle.pca.components == 8
    assert len(bundle.textures) == 6
    native = read_bundle_native(output)
    np.testing.assert_array_equal(native.pca.weights, bundle.pca.weights)
    assert "cache 0/" in cold.stdout
    warm = run_cook(CORNER, "-o", output)
    # import, unwrap, bake, pca, 6 textures, write (the per-mesh chart stages are not read when the unwrap hits)
    assert warm.returncode == 0 and "cache 11/11 stages hit" in warm.stdout, warm.stdout
    assert output.read_bytes() == first
    forced = run_cook(CORNER, "-o", output, "--force", "--jobs", "1")
    assert forced.returncode == 0 and "cache 0/16" in forced.stdout  # and the charts of 5 meshes
    assert output.read_bytes() == first  # bit-identical, whatever the thread count
    depfile = (tmp_path / "corner.d").read_text()
    assert str(CORNER) in depfile and str(ROOT / "assets" / "meshes" / "pillar.obj") in depfile
    metadata = bundle.metadata
    assert set(metadata["provenance"]["inputs"]) == {"corner.toml", "../meshes/pillar.obj"}
    assert not any(str(ROOT) in json.dumps(value) for value in metadata.values())


def write_manifest(directory: Path, body: str, name="scene.toml") -> Path:
    path = directory / name
    path.write_text(body)
    return path


MATERIAL = '[[materials]]\nname = "m"\n'


def quad_gltf(path: Path, uv1, tangents=True, translation=(0.0, 0.0, 0.0), extra_triangles=None):
    """A 2 x 2 m quad facing +Y (plus optional triangles), with TEXCOORD_0/1 and TANGENT."""
    positions = np.array([[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]], np.float32)
    indices = np.array([0, 1, 2, 0, 2, 3], np.uint32)
    if extra_triangles is not None:
        positions = np.concatenate([positions, extra_triangles[0]]).astype(np.float32)
        indices = np.concatenate([indices, extra_triangles[1]]).astype(np.uint32)
        uv1 = np.concatenate([uv1, extra_triangles[2]])
    count = len(positions)
    normals = np.tile(np.float32([0, 1, 0]), (count, 1))
    uv0 = (positions[:, [0, 2]] * 0.5 + 0.5).astype(np.float32)
    tangent = np.tile(np.float32([1, 0, 0, -1]), (count, 1))
    arrays = [indices, positions, normals, uv0, np.asarray(uv1, np.float32)] + ([tangent] if tangents else [])
    blob, views, accessors = b"", [], []
    for number, array in enumerate(arrays):
        data = array.tobytes()
        views.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data)))
        kind = "SCALAR" if array.ndim == 1 else {2: "VEC2", 3: "VEC3", 4: "VEC4"}[array.shape[1]]
        accessors.append(pygltflib.Accessor(bufferView=number, componentType=5125 if number == 0 else 5126,
                                            count=len(array), type=kind,
                                            max=None if number else [int(array.max())], min=None if number else [0]))
        blob += data + bytes((-len(data)) % 4)
    attributes = pygltflib.Attributes(POSITION=1, NORMAL=2, TEXCOORD_0=3, TEXCOORD_1=4,
                                      TANGENT=5 if tangents else None)
    gltf = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0"), scene=0, scenes=[pygltflib.Scene(nodes=[0])],
        nodes=[pygltflib.Node(mesh=0, translation=list(translation))],
        meshes=[pygltflib.Mesh(primitives=[pygltflib.Primitive(attributes=attributes, indices=0)])],
        buffers=[pygltflib.Buffer(byteLength=len(blob))], bufferViews=views, accessors=accessors)
    gltf.set_binary_blob(blob)
    gltf.save(str(path))
    return path


def test_gltf_texcoord1_tangents_and_transforms_are_used(tmp_path):
    uv1 = np.array([[0.1, 0.9], [0.9, 0.9], [0.9, 0.1], [0.1, 0.1]])
    quad_gltf(tmp_path / "quad.glb", uv1, translation=(0.0, 2.0, 0.0))
    manifest = write_manifest(tmp_path, f'{MATERIAL}[lightmap]\nresolution = [32, 32]\nuv_source = "texcoord1"\n'
                                        '[visibility]\norder = 3\nrays_per_texel = 32\n'
                                        '[[meshes]]\nfile = "quad.glb"\ntranslation = [0.0, 1.0, 0.0]\n')
    cook(manifest, tmp_path / "out.prtb")
    bundle = read_bundle(tmp_path / "out.prtb")
    assert bundle.metadata["lightmap_uv_source"] == "texcoord1"
    np.testing.assert_allclose(np.sort(bundle.uv1, axis=0), np.sort(uv1, axis=0), atol=1e-7)
    np.testing.assert_allclose(bundle.positions[:, 1], 3.0)  # node (2) and manifest (1) translations
    np.testing.assert_allclose(bundle.tangents, np.tile([1, 0, 0, -1], (4, 1)))  # the file's, handedness kept
    assert bundle.lightmap_size == (32, 32)


def test_overlapping_texcoord1_warns_and_unwraps_or_fails_when_forced(tmp_path):
    overlapping = np.array([[0.1, 0.1], [0.9, 0.1], [0.9, 0.9], [0.1, 0.1]])  # both triangles on one half
    overlapping[3] = [0.9, 0.9]
    quad_gltf(tmp_path / "quad.glb", overlapping,
              extra_triangles=(np.array([[-1, 0.5, -1], [1, 0.5, -1], [1, 0.5, 1]]), np.array([4, 6, 5]),
                               np.array([[0.1, 0.1], [0.9, 0.1], [0.9, 0.9]])))
    body = f'{MATERIAL}[lightmap]\ntexels_per_metre = 8\n[visibility]\norder = 2\nrays_per_texel = 16\n' \
           '[[meshes]]\nfile = "quad.glb"\n'
    manifest = write_manifest(tmp_path, body)
    with pytest.warns(UserWarning, match="TEXCOORD_1 is overlapping"):
        cook(manifest, tmp_path / "auto.prtb")
    assert read_bundle(tmp_path / "auto.prtb").metadata["lightmap_uv_source"] == "xatlas"
    forced = write_manifest(tmp_path,
                            body.replace("texels_per_metre = 8", 'texels_per_metre = 8\nuv_source = "texcoord1"'),
                            "forced.toml")
    completed = run_cook(forced, "-o", tmp_path / "forced.prtb")
    assert completed.returncode == 1 and "TEXCOORD_1 is overlapping" in completed.stderr
    assert not (tmp_path / "forced.prtb").exists()


def test_texcoord1_charts_closer_than_their_footprints_warn(tmp_path):
    """Authored TEXCOORD_1 whose charts are a texel apart at the lightmap's resolution: the
    bilinear lookups along one chart's edge read the other's texels. The cook names the
    texels the bake counted in two charts' footprints and says what to change; the same
    quad alone (one chart) cooks without it (warnings are errors in these tests)."""
    quad = np.array([[0.1, 0.9], [0.5, 0.9], [0.5, 0.1], [0.1, 0.1]])
    neighbour = (np.array([[-1, 0.5, -3], [1, 0.5, -3], [1, 0.5, -5]]), np.array([4, 6, 5]),
                 np.array([[0.53, 0.1], [0.9, 0.1], [0.9, 0.9]]))  # 1 texel from the quad at 32²
    body = (f'{MATERIAL}[lightmap]\nresolution = [32, 32]\nuv_source = "texcoord1"\n'
            '[visibility]\norder = 2\nrays_per_texel = 16\n[[meshes]]\nfile = "quad.glb"\n')
    quad_gltf(tmp_path / "quad.glb", quad, extra_triangles=neighbour)
    with pytest.warns(UserWarning, match=r"lightmap texels lie in the bilinear footprints of two charts.*"
                                         r"TEXCOORD_1 needs gutters of 2 texels"):
        summary = cook(write_manifest(tmp_path, body), tmp_path / "close.prtb")
    assert summary.shared_footprint_texels > 0
    quad_gltf(tmp_path / "quad.glb", quad)
    assert cook(write_manifest(tmp_path, body), tmp_path / "alone.prtb").shared_footprint_texels == 0


def test_pca_with_all_components_reproduces_raw_visibility(tmp_path):
    manifest = write_manifest(tmp_path, f'{MATERIAL}[lightmap]\ntexels_per_metre = 6\n'
                                        '[visibility]\norder = 3\npca_components = 9\nraw = true\n'
                                        'rays_per_texel = 64\nstorage = "float32"\n'
                                        '[[meshes]]\nprimitive = "plane"\nsize = [4.0, 4.0]\n'
                                        '[[meshes]]\nprimitive = "box"\nsize = [1.0, 1.0, 1.0]\n'
                                        'translation = [0.0, 0.5, 0.0]\n')
    cook(manifest, tmp_path / "pca.prtb")
    bundle = read_bundle(tmp_path / "pca.prtb")
    reconstructed = bundle.pca.mean + bundle.pca.weights.astype(np.float64) @ bundle.pca.basis
    # float16 weights: relative step 2^-11 of |w| per component, summed over 9 components
    bound = 9 * 2.0 ** -11 * np.abs(bundle.pca.weights).max() * np.abs(bundle.pca.basis).max() + 1e-6
    assert np.abs(reconstructed - bundle.visibility).max() <= bound
    report = bundle.metadata["pca"]
    assert np.all(np.diff(report["captured_variance"]) >= -1e-12) and abs(report["captured_variance"][-1] - 1) < 1e-12
    assert np.all(np.diff(report["reconstruction_rmse"]) <= 1e-12) and report["reconstruction_rmse"][-1] < 1e-6
    basis = bundle.pca.basis.astype(np.float64)
    np.testing.assert_allclose(basis @ basis.T, np.eye(9), atol=1e-6)
    largest = np.abs(basis).argmax(axis=1)
    assert np.all(basis[np.arange(9), largest] > 0)  # deterministic signs


def test_computed_tangents_follow_gltf_handedness():
    plane = primitive_mesh("plane", (2.0, 2.0))
    tangents = compute_tangents(plane.positions, plane.normals, plane.uv0, plane.indices)
    np.testing.assert_allclose(np.linalg.norm(tangents[:, :3], axis=1), 1.0)
    np.testing.assert_allclose(np.sum(tangents[:, :3] * plane.normals, axis=1), 0.0, atol=1e-12)
    # u runs along +X; v runs down the image, which is +Z on this plane, so "up" (+Y green)
    # is -Z: bitangent = w (n x t) = w ((0,1,0) x (1,0,0)) = w (0,0,-1) must be -Z: w = +1.
    np.testing.assert_allclose(tangents, np.tile([1.0, 0, 0, 1.0], (4, 1)), atol=1e-12)
    mirrored = plane.uv0.copy()
    mirrored[:, 0] = -mirrored[:, 0]
    flipped = compute_tangents(plane.positions, plane.normals, mirrored, plane.indices)
    np.testing.assert_allclose(flipped, np.tile([-1.0, 0, 0, -1.0], (4, 1)), atol=1e-12)


@pytest.mark.parametrize("generator", ["bricks", "tiles", "planks"])
def test_generated_normal_maps(generator):
    height = height_field(generator, 64, seed=1)
    rgba = normal_map_from_height(height, 1.0)
    n = rgba[..., :3] / 255.0 * 2 - 1
    assert np.all(np.abs(np.linalg.norm(n, axis=-1) - 1) < 0.02)  # 8-bit quantisation
    assert n[..., 2].min() > 0 and n[..., 2].mean() > 0.8       # tangent space, mostly flat
    assert np.abs(n[..., :2]).max() > 0.2                        # real relief in the joints
    # +Y green: where the height rises towards the top of the image, the normal leans down (-Y)
    drow = (np.roll(height, -1, 0) - np.roll(height, 1, 0))
    assert np.corrcoef(drow.ravel(), n[..., 1].ravel())[0, 1] > 0.5


BAD_INPUTS = {
    "missing manifest": (None, "manifest not found"),
    "unknown key": (f'{MATERIAL}[visibility]\norder = 3\ncolour = 1\n[[meshes]]\nprimitive = "plane"\n',
                    "visibility.colour: unknown key"),
    "bad value": (f'{MATERIAL}[visibility]\norder = 11\n[[meshes]]\nprimitive = "plane"\n', "visibility.order: 11"),
    "missing mesh file": (f'{MATERIAL}[[meshes]]\nfile = "nope.obj"\n', "file not found: nope.obj"),
    "missing texture": ('[[materials]]\nname = "m"\nnormal_texture = "gone.png"\n[[meshes]]\nprimitive = "plane"\n',
                        "file not found: gone.png"),
    "unsupported format": (f'{MATERIAL}[[meshes]]\nfile = "mesh.fbx"\n', "unsupported mesh format '.fbx'"),
    "gltf version": (f'{MATERIAL}[[meshes]]\nfile = "old.glb"\n', "unsupported glTF version 1.0"),
    "no faces": (f'{MATERIAL}[[meshes]]\nfile = "empty.obj"\n', "no faces"),
    "point cloud": (f'{MATERIAL}[[meshes]]\nfile = "cloud.ply"\n', "point cloud"),
    "nan vertices": (f'{MATERIAL}[[meshes]]\nfile = "nan.obj"\n', "NaN or infinite"),
    "index out of range": (f'{MATERIAL}[[meshes]]\nfile = "bad_index.glb"\n', "out of range"),
    "all degenerate": (f'{MATERIAL}[[meshes]]\nfile = "flat.obj"\n', "every triangle is degenerate"),
    "lightmap too large": (f'{MATERIAL}[lightmap]\ntexels_per_metre = 4000\n[visibility]\norder = 8\n'
                           '[[meshes]]\nprimitive = "plane"\nsize = [20.0, 20.0]\n', "lower lightmap.texels_per_metre"),
    "more pages than a bundle holds": (f'{MATERIAL}[lightmap]\ntexels_per_metre = 150\nmax_page_size = 64\n'
                                       '[visibility]\norder = 2\n[[meshes]]\nprimitive = "plane"\n'
                                       'size = [20.0, 20.0]\n', "pages of 64x64, more than a bundle's 2,048"),
    "lightmap_scale zero": (f'{MATERIAL}[[meshes]]\nprimitive = "plane"\nlightmap_scale = 0\n',
                            "meshes[0].lightmap_scale: 0 is outside 0.01..100.0"),
    "page size with a resolution": (f'{MATERIAL}[lightmap]\nresolution = [64, 64]\nmax_page_size = 512\n'
                                    '[[meshes]]\nprimitive = "plane"\n', "lightmap.max_page_size: applies to"),
    "unknown packing": (f'{MATERIAL}[lightmap]\npacking = "best"\n[[meshes]]\nprimitive = "plane"\n',
                        "lightmap.packing"),
}


def make_bad_files(directory: Path):
    (directory / "mesh.fbx").write_text("not really")
    old = quad_gltf(directory / "old.glb", np.zeros((4, 2)))
    # pygltflib always writes 2.0; patch the JSON chunk (same length keeps the GLB valid)
    old.write_bytes(old.read_bytes().replace(b'"version":"2.0"', b'"version":"1.0"'))
    (directory / "empty.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 0 1\n")
    (directory / "cloud.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                         "property float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 0 1\n")
    (directory / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 0 1\nf 1 2 3\n")
    (directory / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")
    path = quad_gltf(directory / "bad_index.glb", np.zeros((4, 2)))
    gltf = pygltflib.GLTF2().load(str(path))
    blob = bytearray(gltf.binary_blob())
    blob[0:4] = np.uint32(99).tobytes()  # first index -> vertex 99 of 4
    gltf.set_binary_blob(bytes(blob))
    gltf.save(str(path))


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_fails_cleanly(tmp_path, case):
    make_bad_files(tmp_path)
    body, message = BAD_INPUTS[case]
    manifest = tmp_path / "scene.toml" if body is None else write_manifest(tmp_path, body)
    output = tmp_path / "out.prtb"
    completed = run_cook(manifest, "-o", output)
    assert completed.returncode == 1, completed.stdout + completed.stderr
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in completed.stderr, completed.stderr
    assert message in lines[0] and str(tmp_path) in lines[0], lines[0]
    assert not output.exists() and not list(tmp_path.glob(".out.prtb*"))


def test_manifest_errors_name_the_key_and_file(tmp_path):
    path = write_manifest(tmp_path, f'{MATERIAL}[[meshes]]\nprimitive = "plane"\nmaterial = "nope"\n')
    with pytest.raises(CookError, match=r"scene.toml: meshes\[0\].material: no material named 'nope'"):
        load_manifest(path)


def test_cook_assets_rebuilds_only_what_changed(tmp_path):
    """The CMake function behind `cook-assets`, in a scratch project with two scenes, one
    of them reading a texture file: touching that file re-cooks only its scene."""
    from PIL import Image

    scenes = tmp_path / "scenes"
    scenes.mkdir()
    Image.fromarray(np.full((8, 8, 4), 200, np.uint8)).save(scenes / "albedo.png")
    common = '[lightmap]\ntexels_per_metre = 4\n[visibility]\norder = 2\nrays_per_texel = 8\n' \
             '[[meshes]]\nprimitive = "plane"\nsize = [2.0, 2.0]\n'
    write_manifest(scenes, '[[materials]]\nname = "m"\nalbedo_texture = "albedo.png"\n' + common, "textured.toml")
    write_manifest(scenes, MATERIAL + common, "plain.toml")
    project = tmp_path / "project"
    project.mkdir()
    (project / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.20)\nproject(cook_test NONE)\n"
        f'include("{ROOT / "cmake" / "PrtCookAssets.cmake"}")\n'
        f'file(GLOB scenes "{scenes}/*.toml")\n'
        f'prt_cook_assets(TARGET cook-assets OUTPUT_DIR "${{CMAKE_BINARY_DIR}}/assets" '
        f'COOKER "{sys.executable}" -m prt.cli.cook SCENES ${{scenes}})\n')
    cmake = str(Path(sys.executable).parent / "cmake")
    build = tmp_path / "build"
    run = lambda *args: subprocess.run([cmake, *args], capture_output=True, text=True, timeout=600)  # noqa: E731
    configured = run("-S", project, "-B", build, "-G", "Ninja",
                     f"-DCMAKE_MAKE_PROGRAM={Path(sys.executable).parent / 'ninja'}")
    assert configured.returncode == 0, configured.stdout + configured.stderr
    first = run("--build", build, "--target", "cook-assets")
    assert first.returncode == 0 and first.stdout.count("Cooking") == 2, first.stdout + first.stderr
    assert run("--build", build, "--target", "cook-assets").stdout.count("Cooking") == 0
    Image.fromarray(np.full((8, 8, 4), 90, np.uint8)).save(scenes / "albedo.png")
    again = run("--build", build, "--target", "cook-assets")
    assert again.stdout.count("Cooking") == 1 and "Cooking textured" in again.stdout, again.stdout


def _write_obj(path, positions, faces, normals=None):
    lines = [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in positions]
    if normals is not None:
        lines += [f"vn {x:.9f} {y:.9f} {z:.9f}" for x, y, z in normals]
        lines += [f"f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}" for a, b, c in faces]
    else:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def _face_deviation_degrees(mesh):
    p, i, n = mesh.positions, mesh.indices, mesh.normals
    face = np.cross(p[i[:, 1]] - p[i[:, 0]], p[i[:, 2]] - p[i[:, 0]])
    face /= np.linalg.norm(face, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.einsum("tcd,td->tc", n[i], face), -1, 1)))


def test_mesh_files_without_normals_keep_hard_edges_and_smooth_curves(tmp_path):
    """No normals in the file: a cube with shared corners gets flat faces (vertices split
    at its 90-degree edges) while a finely tessellated sphere stays smooth (no split, normals
    radial); both were averaged across every shared vertex before."""
    import trimesh

    from prt.cook.geometry import CREASE_DEGREES, load_entry
    from prt.cook.manifest import MeshEntry

    cube = trimesh.creation.box()
    entry = MeshEntry(file=_write_obj(tmp_path / "cube.obj", cube.vertices, cube.faces), primitive=None, size=(),
                      material="m")
    mesh = load_entry(entry)[0]
    assert len(mesh.positions) == 24 and _face_deviation_degrees(mesh).max() < 1e-6
    sphere = trimesh.creation.icosphere(subdivisions=3)
    entry = MeshEntry(file=_write_obj(tmp_path / "sphere.obj", sphere.vertices, sphere.faces), primitive=None,
                      size=(), material="m")
    mesh = load_entry(entry)[0]
    radial = mesh.positions / np.linalg.norm(mesh.positions, axis=1, keepdims=True)
    assert len(mesh.positions) == len(sphere.vertices)  # every dihedral angle is far below the crease
    assert np.degrees(np.arccos(np.clip(np.sum(mesh.normals * radial, axis=1), -1, 1))).max() < 1.0
    assert CREASE_DEGREES < 60  # the default scenes' gable prism (60-degree corners) stays faceted


def test_authored_obj_normals_are_kept(tmp_path):
    """vn in the file are the normals the bundle gets (they differ from any computed ones)."""
    from prt.cook.geometry import load_entry
    from prt.cook.manifest import MeshEntry

    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 0, 1]], float)
    faces = np.array([[0, 2, 1], [0, 3, 2]])
    authored = np.array([[0.3, 0.9, 0.0], [0.0, 1.0, 0.0], [-0.3, 0.9, 0.1], [0.0, 0.8, 0.6]])
    authored /= np.linalg.norm(authored, axis=1, keepdims=True)
    entry = MeshEntry(file=_write_obj(tmp_path / "plane.obj", positions, faces, authored), primitive=None, size=(),
                      material="m")
    mesh = load_entry(entry)[0]
    for vertex, normal in zip(mesh.positions, mesh.normals):
        expected = authored[np.argmin(np.linalg.norm(positions - vertex, axis=1))]
        np.testing.assert_allclose(normal, expected, atol=1e-6)


@pytest.mark.parametrize("decimals", [1, 3, 7])
def test_unique_vertex_normals_is_numpys_unique_of_the_rows(decimals):
    """unique_vertex_normals (two integer sort keys) gives exactly what np.unique(axis=0)
    gives for the float rows [vertex, round(normal, 6)]: the same first rows in the same order
    and the same inverse, with repeated pairs, signed zeros and components of +-1."""
    from prt.cook.geometry import unique_vertex_normals

    rng = np.random.default_rng(decimals)
    count = 20000
    normals = rng.standard_normal((count, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.round(normals, decimals)  # coarse rounding: many repeated normals
    normals[rng.random(count) < 0.05] = [0.0, -0.0, 1.0]
    normals[rng.random(count) < 0.05] = [-0.0, 0.0, -1.0]
    vertex = rng.integers(0, 3000, count)
    rows = np.concatenate([vertex[:, None].astype(float), np.round(normals, 6)], axis=1)
    _, expected_first, expected_inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    first, inverse = unique_vertex_normals(vertex, normals)
    np.testing.assert_array_equal(first, expected_first)
    np.testing.assert_array_equal(inverse, expected_inverse.reshape(-1))


@pytest.mark.parametrize("shape", ["noisy sphere", "box", "cylinder", "folded strip"])
def test_crease_normals_match_a_corner_by_corner_sum(shape):
    """Each corner's normal is the area-weighted sum of the faces at its vertex within the
    crease angle of its own face: what a plain loop over corners and faces gives, to the 1e-6
    by which corners that agree are merged into one vertex, whether the vertex takes the
    smooth shortcut or the pair test."""
    from prt.cook import geometry

    rng = np.random.default_rng(7)
    if shape == "noisy sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2)
        positions = mesh.vertices * (1 + 0.15 * rng.standard_normal((len(mesh.vertices), 1)))
    elif shape == "box":
        mesh = trimesh.creation.box()
        positions = mesh.vertices
    elif shape == "cylinder":
        mesh = trimesh.creation.cylinder(radius=1.0, height=2.0, sections=24)
        positions = mesh.vertices
    else:  # a strip folded at 20-60 degrees per row: creases near the threshold
        rows, columns = 8, 6
        angles = np.cumsum(np.r_[0.0, np.radians(rng.uniform(20.0, 60.0, rows - 1))])
        heights = np.r_[0.0, np.cumsum(np.sin(angles[:-1]))]
        depth = np.r_[0.0, np.cumsum(np.cos(angles[:-1]))]
        positions = np.array([[x, depth[r], heights[r]] for r in range(rows) for x in range(columns)], float)
        faces = []
        for r in range(rows - 1):
            for c in range(columns - 1):
                a, b = r * columns + c, r * columns + c + 1
                faces += [[a, b, a + columns], [b, b + columns, a + columns]]
        mesh = trimesh.Trimesh(positions, np.array(faces), process=False)
    faces = np.asarray(mesh.faces)
    normals, indices, source = geometry.crease_normals(positions, faces)
    corners = positions[faces]
    weighted = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    unit = weighted / np.linalg.norm(weighted, axis=1, keepdims=True)
    threshold = np.cos(np.radians(geometry.CREASE_DEGREES))
    for face in range(len(faces)):
        for k in range(3):
            total = np.zeros(3)
            for other in range(len(faces)):  # faces in corner order: the order of the sum
                for j in range(3):
                    if faces[other, j] == faces[face, k] and unit[face] @ unit[other] >= threshold:
                        total = total + weighted[other]
            expected = total / np.linalg.norm(total)
            assert source[indices[face, k]] == faces[face, k]
            np.testing.assert_allclose(normals[indices[face, k]], expected, rtol=0, atol=1e-6)


def test_crease_normals_in_blocks_equal_one_pass(monkeypatch):
    """crease_normals bounds its memory by working through the corner pairs in blocks of
    whole corners: any block size gives the same bytes as one block holding every pair."""
    from prt.cook import geometry

    sphere = trimesh.creation.icosphere(subdivisions=4)
    positions = sphere.vertices * (1 + 0.1 * np.random.default_rng(1).standard_normal((len(sphere.vertices), 1)))
    monkeypatch.setattr(geometry, "PAIRS_PER_BLOCK", 1 << 40)
    whole = geometry.crease_normals(positions, sphere.faces)
    for block in (1, 997, 20000):
        monkeypatch.setattr(geometry, "PAIRS_PER_BLOCK", block)
        for a, b in zip(whole, geometry.crease_normals(positions, sphere.faces)):
            np.testing.assert_array_equal(a, b)
