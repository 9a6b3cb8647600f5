"""glTF 2.0 import fidelity (docs/cooker.md, "glTF import"): every file here is written by
the test itself (JSON + buffers, or a GLB), so each case says exactly what the file holds.
- materials come from the file (base colour factor and texture, normal texture and scale,
  KHR_texture_transform) unless the manifest replaces them (by name, or `material =`);
- images read the same from a data URI, a GLB buffer view or an external file (a
  percent-encoded name with a space and a non-ASCII letter), which is a cook input;
- Draco, KHR_mesh_quantization and sparse accessors decode to the geometry of the plain file;
- unimplemented required extensions are refused before any work, ignored optional ones are
  listed in the summary;
- the scene graph instances meshes, refuses cycles and shared nodes, gives a camera hint;
- wrong attribute counts and component types are errors naming the accessor and the primitive.
Every bad input is one line `prt-cook: <file>: <problem>`."""

from __future__ import annotations

import base64
import copy
import io
import json
import math
import struct
import urllib.parse
from pathlib import Path

import numpy as np
import pytest
import cook_cli
from bundle_samples import assert_same
from cook_cli import assert_one_line_error
from PIL import Image

from prt.bundle import read_bundle
from prt.cook import CookError, cook
from prt.cook.geometry import load_entry, primitive_mesh
from prt.cook.manifest import MeshEntry

SETTINGS = '[lightmap]\nresolution = [64, 64]\n[visibility]\norder = 2\nrays_per_texel = 16\n'
_COMPONENT = {np.dtype(np.int8): 5120, np.dtype(np.uint8): 5121, np.dtype(np.int16): 5122,
              np.dtype(np.uint16): 5123, np.dtype(np.uint32): 5125, np.dtype(np.float32): 5126}


class Gltf:
    """A glTF document under construction, with one binary buffer and its images."""

    def __init__(self):
        self.doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [],
                    "accessors": [], "bufferViews": []}
        self.blob = bytearray()
        self.images: list[tuple[bytes, str]] = []  # (PNG bytes, file name when external)

    def view(self, data: bytes) -> int:
        self.blob += bytes(-len(self.blob) % 4)
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)})
        self.blob += data
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, array, normalized=False, view=True, **extra) -> int:
        array = np.ascontiguousarray(array)
        accessor = {"componentType": _COMPONENT[array.dtype], "count": len(array),
                    "type": "SCALAR" if array.ndim == 1 else f"VEC{array.shape[1]}"}
        if view:
            accessor["bufferView"] = self.view(array.tobytes())
        if normalized:
            accessor["normalized"] = True
        accessor.update(extra)
        self.doc["accessors"].append(accessor)
        return len(self.doc["accessors"]) - 1

    def primitive(self, positions, indices, normals=None, uv=None, material=None) -> dict:
        attributes = {"POSITION": self.accessor(np.asarray(positions, np.float32))}
        if normals is not None:
            attributes["NORMAL"] = self.accessor(np.asarray(normals, np.float32))
        if uv is not None:
            attributes["TEXCOORD_0"] = self.accessor(np.asarray(uv, np.float32))
        primitive = {"attributes": attributes, "indices": self.accessor(np.asarray(indices, np.uint32).reshape(-1))}
        if material is not None:
            primitive["material"] = material
        return primitive

    def mesh(self, *primitives) -> int:
        self.doc["meshes"].append({"primitives": list(primitives)})
        return len(self.doc["meshes"]) - 1

    def node(self, root=True, **fields) -> int:
        self.doc["nodes"].append(fields)
        if root:
            self.doc["scenes"][0]["nodes"].append(len(self.doc["nodes"]) - 1)
        return len(self.doc["nodes"]) - 1

    def texture(self, png: bytes, file_name: str = "image.png") -> int:
        self.images.append((png, file_name))
        self.doc.setdefault("textures", []).append({"source": len(self.images) - 1})
        return len(self.doc["textures"]) - 1

    def material(self, **fields) -> int:
        self.doc.setdefault("materials", []).append(fields)
        return len(self.doc["materials"]) - 1

    def write(self, path: Path, images: str = "view") -> Path:
        """container by suffix: .glb (buffer 0 = BIN chunk), .gltf (external .bin, or data: URIs
        with images="data"); images "view" (buffer views), "data" (data: URIs) or "file"
        (external files, URIs percent-encoded)."""
        doc, blob = copy.deepcopy(self.doc), bytearray(self.blob)
        saved = self.doc, self.blob
        self.doc, self.blob = doc, blob
        try:
            doc["images"] = []
            for png, name in self.images:
                if images == "view":
                    doc["images"].append({"bufferView": self.view(png), "mimeType": "image/png"})
                elif images == "data":
                    doc["images"].append({"uri": "data:image/png;base64," + base64.b64encode(png).decode()})
                else:
                    (path.parent / name).write_bytes(png)
                    doc["images"].append({"uri": urllib.parse.quote(name)})
            if not doc["images"]:
                del doc["images"]
            doc["buffers"] = [{"byteLength": len(blob)}]
            if path.suffix == ".glb":
                text = json.dumps(doc).encode()
                text += b" " * (-len(text) % 4)
                data = bytes(blob) + bytes(-len(blob) % 4)
                path.write_bytes(struct.pack("<4sII", b"glTF", 2, 28 + len(text) + len(data))
                                 + struct.pack("<II", len(text), 0x4E4F534A) + text
                                 + struct.pack("<II", len(data), 0x004E4942) + data)
            else:
                if images == "data":
                    doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                                + base64.b64encode(bytes(blob)).decode())
                else:
                    (path.parent / f"{path.stem}.bin").write_bytes(bytes(blob))
                    doc["buffers"][0]["uri"] = f"{path.stem}.bin"
                path.write_text(json.dumps(doc))
        finally:
            self.doc, self.blob = saved
        return path


def png(pixels) -> bytes:
    stream = io.BytesIO()
    Image.fromarray(np.asarray(pixels, np.uint8)).save(stream, format="PNG")
    return stream.getvalue()


def box():
    mesh = primitive_mesh("box", (1.0, 1.0, 1.0))
    return mesh.positions, mesh.indices, mesh.normals, mesh.uv0


def quad(x=0.0):
    positions = np.array([[-1 + x, 0, 1], [1 + x, 0, 1], [1 + x, 0, -1], [-1 + x, 0, -1]], float)
    uv = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    return positions, np.array([[0, 1, 2], [0, 2, 3]]), np.tile([0.0, 1.0, 0.0], (4, 1)), uv


ALBEDO = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]], np.uint8)
NORMAL = np.array([[[128, 128, 255], [200, 128, 200]], [[128, 60, 230], [128, 128, 255]]], np.uint8)


def textured_box(factor=(0.5, 0.25, 1.0, 1.0), strength=0.6, name="painted", image_name="albedo.png") -> Gltf:
    gltf = Gltf()
    material = gltf.material(name=name, pbrMetallicRoughness={
        "baseColorFactor": list(factor), "baseColorTexture": {"index": gltf.texture(png(ALBEDO), image_name)}},
        normalTexture={"index": gltf.texture(png(NORMAL), "normal.png"), "scale": strength})
    positions, indices, normals, uv = box()
    gltf.node(mesh=gltf.mesh(gltf.primitive(positions, indices, normals, uv, material)))
    return gltf


def write_manifest(directory: Path, mesh: str, before: str = "", name="scene.toml") -> Path:
    path = directory / name
    path.write_text(SETTINGS + before + mesh)
    return path


def run_cook(*arguments):
    return cook_cli.run_cook(*arguments, timeout=120)


def corners(bundle) -> np.ndarray:
    """Triangle corners (position, normal, uv0) in a canonical order: each triangle rotated to
    start at its smallest corner, triangles sorted (independent of vertex order and unwrap)."""
    values = np.concatenate([bundle.positions, bundle.normals, bundle.uv0], axis=1).astype(np.float64)
    triangles = values[bundle.indices]
    keys = np.round(triangles[:, :, :6], 3)
    canonical = []
    for triangle, key in zip(triangles, keys):
        start = min(range(3), key=lambda k: tuple(key[k]))
        canonical.append(np.roll(triangle, -start, axis=0))
    canonical = np.array(canonical)
    order = np.lexsort(np.round(canonical[:, :, :6], 3).reshape(len(canonical), -1).T[::-1])
    return canonical[order]


# ---- materials -------------------------------------------------------------------

def test_textured_material_reaches_the_bundle(tmp_path):
    """The file's material is the bundle's: albedo = baseColorFactor (which multiplies the
    texture at runtime), the base colour image as the sRGB albedo texture, the normal image
    as the normal map, normalTexture.scale as normal_strength; no [[materials]] is needed."""
    textured_box().write(tmp_path / "box.gltf", images="data")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "box.gltf"\n')
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    bundle = read_bundle(tmp_path / "out.prtb")
    assert len(bundle.materials) == 1 and list(bundle.submeshes["material"]) == [0]
    record = bundle.materials[0]
    np.testing.assert_allclose(record["albedo"], [0.5, 0.25, 1.0, 1.0])
    assert record["normal_strength"] == pytest.approx(0.6)
    np.testing.assert_array_equal(record["uv_scale"], [1, 1])
    np.testing.assert_array_equal(record["uv_offset"], [0, 0])
    albedo, normal = bundle.textures[record["albedo_texture"]], bundle.textures[record["normal_texture"]]
    assert (albedo.format, normal.format) == (1, 2)
    np.testing.assert_array_equal(albedo.levels[0][..., :3], ALBEDO)
    np.testing.assert_array_equal(normal.levels[0][..., :3], NORMAL)
    assert len(albedo.levels) == 2  # the mip chain down to 1x1
    assert bundle.metadata["gltf"] == {"ignored_extensions": [], "ignored_material_inputs": []}


def test_embedded_glb_and_external_images_give_the_same_bundle(tmp_path):
    """A data URI, a GLB buffer view and an external file (a space and a non-ASCII letter in
    its name, percent-encoded in the URI) give identical bundles except the provenance, which
    lists the external image (and the depfile names it)."""
    name = "albedo map é.png"
    bundles = {}
    for kind, file, images in (("embedded", "box.gltf", "data"), ("glb", "box.glb", "view"),
                               ("external", "box.gltf", "file")):
        directory = tmp_path / kind
        directory.mkdir()
        textured_box(image_name=name).write(directory / file, images=images)
        manifest = write_manifest(directory, f'[[meshes]]\nfile = "{file}"\n')
        cook(manifest, directory / "out.prtb", cache_dir=directory / "cache", depfile=directory / "out.d")
        bundles[kind] = read_bundle(directory / "out.prtb")
    document = json.loads((tmp_path / "external" / "box.gltf").read_text())
    assert document["images"][0]["uri"] == "albedo%20map%20%C3%A9.png"
    for kind in ("glb", "external"):
        assert_same(bundles["embedded"], bundles[kind])
        for key in set(bundles["embedded"].metadata) | set(bundles[kind].metadata):
            if key != "provenance":
                assert bundles["embedded"].metadata[key] == bundles[kind].metadata[key], key
    inputs = bundles["external"].metadata["provenance"]["inputs"]
    assert set(inputs) == {"scene.toml", "box.gltf", "box.bin", name, "normal.png"}
    assert set(bundles["glb"].metadata["provenance"]["inputs"]) == {"scene.toml", "box.glb"}
    assert str(tmp_path / "external" / name).replace(" ", "\\ ") in (tmp_path / "external" / "out.d").read_text()


def test_editing_an_external_image_recooks(tmp_path):
    """An external image is a cook input: editing it misses the texture stage's cache and
    changes the bundle's texture (the geometry stages still hit)."""
    textured_box().write(tmp_path / "box.gltf", images="file")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "box.gltf"\n')
    output, cache = tmp_path / "out.prtb", tmp_path / "cache"
    cook(manifest, output, cache_dir=cache)
    (tmp_path / "albedo.png").write_bytes(png(255 - ALBEDO))
    summary = cook(manifest, output, cache_dir=cache)
    assert summary.wrote and "texture" in summary.cache_misses and "import" in summary.cache_hits
    bundle = read_bundle(output)
    np.testing.assert_array_equal(bundle.textures[bundle.materials[0]["albedo_texture"]].levels[0][..., :3],
                                  255 - ALBEDO)


def test_manifest_materials_override_by_name_and_replace_with_material_key(tmp_path):
    """Precedence: a [[materials]] entry named like a glTF material replaces it wherever it is
    used (its textures are not read); other glTF materials stay, and a primitive without a
    material gets the default grey; `material = "name"` on the entry replaces them all."""
    gltf = textured_box(name="brick")
    glass = gltf.material(name="glass", pbrMetallicRoughness={"baseColorFactor": [0.1, 0.9, 0.1, 0.5]})
    for x, material in ((3.0, glass), (-3.0, None)):
        positions, indices, normals, uv = quad(x)
        gltf.node(mesh=gltf.mesh(gltf.primitive(positions, indices, normals, uv, material)))
    gltf.write(tmp_path / "scene.glb")
    brick = '[[materials]]\nname = "brick"\nalbedo = [0.7, 0.2, 0.1]\n'
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "scene.glb"\n', brick)
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    bundle = read_bundle(tmp_path / "out.prtb")
    albedo = bundle.materials["albedo"]
    np.testing.assert_allclose(albedo, [[0.7, 0.2, 0.1, 1.0], [0.1, 0.9, 0.1, 0.5], [0.8, 0.8, 0.8, 1.0]], rtol=1e-6)
    assert len(bundle.textures) == 0 and (bundle.materials["albedo_texture"] == -1).all()
    counts = {int(s["material"]): int(s["triangle_count"]) for s in bundle.submeshes}
    assert counts == {0: 12, 1: 2, 2: 2}
    for first, count, material in bundle.submeshes[["first_triangle", "triangle_count", "material"]].tolist():
        x = bundle.positions[bundle.indices[first:first + count]][..., 0]
        assert {0: abs(x).max() <= 0.5, 1: x.min() >= 2.0, 2: x.max() <= -2.0}[material]

    write_manifest(tmp_path, '[[meshes]]\nfile = "scene.glb"\nmaterial = "brick"\n', brick)
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    bundle = read_bundle(tmp_path / "out.prtb")
    assert len(bundle.materials) == 1 and bundle.submeshes.tolist() == [(0, 16, 0, 0)]
    assert "gltf" in bundle.metadata


def test_texture_transform_offset_scale_and_rotation(tmp_path):
    """KHR_texture_transform: offset and scale become the material's uv_offset / uv_scale;
    a rotation is baked into the UVs (uv' = T R S uv, the record then identity); base colour
    and normal textures with different transforms or different UV sets are refused."""
    gltf = Gltf()
    image = gltf.texture(png(ALBEDO))
    plain = {"extensions": {"KHR_texture_transform": {"offset": [0.25, 0.5], "scale": [2.0, 3.0]}}}
    rotated = {"extensions": {"KHR_texture_transform": {"offset": [0.1, 0.0], "scale": [2.0, 1.0],
                                                        "rotation": math.pi / 2}}}
    first = gltf.material(pbrMetallicRoughness={"baseColorTexture": {"index": image, **plain}},
                          normalTexture={"index": image, **plain})
    second = gltf.material(pbrMetallicRoughness={"baseColorTexture": {"index": image, **rotated}})
    for x, material in ((0.0, first), (3.0, second)):
        positions, indices, normals, uv = quad(x)
        gltf.node(mesh=gltf.mesh(gltf.primitive(positions, indices, normals, uv, material)))
    gltf.doc["extensionsUsed"] = ["KHR_texture_transform"]
    gltf.write(tmp_path / "quads.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "quads.glb"\n')
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    bundle = read_bundle(tmp_path / "out.prtb")
    np.testing.assert_allclose(bundle.materials["uv_offset"], [[0.25, 0.5], [0, 0]])
    np.testing.assert_allclose(bundle.materials["uv_scale"], [[2, 3], [1, 1]])
    _, _, _, uv = quad()
    expected = {}
    for position, (u, v) in zip(quad(3.0)[0], uv):  # R(90°) S(2, 1) then + offset: u' = v + 0.1, v' = -2u
        expected[tuple(position)] = (v + 0.1, -2.0 * u)
    for position, texcoord in zip(bundle.positions, bundle.uv0):
        if position[0] > 1.5:
            np.testing.assert_allclose(texcoord, expected[tuple(position.astype(float))], atol=1e-6)
        else:
            assert tuple(texcoord) in {tuple(t) for t in uv}

    gltf.doc["materials"][0]["normalTexture"] = {"index": image}
    gltf.write(tmp_path / "quads.glb")
    with pytest.raises(CookError, match=r"quads.glb: material 0: its base colour and normal textures have different "
                                        "KHR_texture_transform transforms"):
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    gltf.doc["materials"][0]["normalTexture"] = {"index": image, "texCoord": 1, **plain}
    gltf.write(tmp_path / "quads.glb")
    with pytest.raises(CookError, match=r"material 0: its base colour texture uses TEXCOORD_0 and its normal texture "
                                        "TEXCOORD_1; the bundle has one material UV set"):
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")


def test_material_uvs_are_the_set_its_textures_use(tmp_path):
    """A material whose textures use texCoord 1 gets TEXCOORD_1 as the bundle's material UVs
    (uv0); a manifest material replacing it by name uses TEXCOORD_0."""
    positions, indices, normals, uv = quad()
    gltf = Gltf()
    image = gltf.texture(png(ALBEDO))
    material = gltf.material(name="second set", pbrMetallicRoughness={"baseColorTexture": {"index": image,
                                                                                           "texCoord": 1}})
    primitive = gltf.primitive(positions, indices, normals, np.zeros((4, 2)), material)
    primitive["attributes"]["TEXCOORD_1"] = gltf.accessor(uv.astype(np.float32))
    gltf.node(mesh=gltf.mesh(primitive))
    gltf.write(tmp_path / "quad.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "quad.glb"\n')
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    bundle = read_bundle(tmp_path / "out.prtb")
    assert bundle.materials[0]["albedo_texture"] == 0 and bundle.uv0.any()
    for position, texcoord in zip(bundle.positions, bundle.uv0):
        np.testing.assert_array_equal(texcoord, uv[np.argmin(np.linalg.norm(positions - position, axis=1))])
    write_manifest(tmp_path, '[[meshes]]\nfile = "quad.glb"\n', '[[materials]]\nname = "second set"\n')
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    assert not read_bundle(tmp_path / "out.prtb").uv0.any()


def test_clamped_samplers_warn_once(tmp_path):
    """A sampler that clamps or mirrors is one warning for the cook (the runtime repeats)."""
    gltf = textured_box()
    gltf.doc["samplers"] = [{"wrapS": 33071, "wrapT": 33648}]
    for texture in gltf.doc["textures"]:
        texture["sampler"] = 0
    gltf.write(tmp_path / "box.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "box.glb"\n')
    with pytest.warns(UserWarning, match=r"box.glb sampler 0 \(wrapS CLAMP_TO_EDGE\), box.glb sampler 0 "
                                         r"\(wrapT MIRRORED_REPEAT\); the runtime repeats every texture") as caught:
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    assert len(caught) == 1


# ---- compression and quantisation --------------------------------------------------

def test_draco_box_cooks_to_the_uncompressed_geometry(tmp_path):
    """KHR_draco_mesh_compression (made with DracoPy.encode, 16-bit positions, lossless normals
    and UVs) cooks to the triangles of the uncompressed box, within the quantisation step."""
    import DracoPy

    positions, indices, normals, uv = box()
    plain = Gltf()
    plain.node(mesh=plain.mesh(plain.primitive(positions, indices, normals, uv)))
    plain.write(tmp_path / "plain.glb")

    encoded = DracoPy.encode(positions.astype(np.float32), indices.astype(np.uint32), quantization_bits=16,
                             preserve_order=True, tex_coord=uv.astype(np.float64), normals=normals.astype(np.float64))
    ids = {attribute["attribute_type"]: attribute["unique_id"] for attribute in DracoPy.decode(encoded).attributes}
    draco = Gltf()
    view = draco.view(encoded)
    attributes = {"POSITION": draco.accessor(positions.astype(np.float32), view=False),
                  "NORMAL": draco.accessor(normals.astype(np.float32), view=False),
                  "TEXCOORD_0": draco.accessor(uv.astype(np.float32), view=False)}
    primitive = {"attributes": attributes, "indices": draco.accessor(indices.reshape(-1).astype(np.uint32), view=False),
                 "extensions": {"KHR_draco_mesh_compression": {"bufferView": view, "attributes": {
                     "POSITION": ids[0], "NORMAL": ids[1], "TEXCOORD_0": ids[3]}}}}
    draco.node(mesh=draco.mesh(primitive))
    draco.doc["extensionsUsed"] = draco.doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    draco.write(tmp_path / "draco.glb")
    assert all("bufferView" not in accessor for accessor in draco.doc["accessors"])

    results = []
    for name in ("plain", "draco"):
        manifest = write_manifest(tmp_path, f'[[meshes]]\nfile = "{name}.glb"\nmaterial = "m"\n',
                                  '[[materials]]\nname = "m"\n', name=f"{name}.toml")
        cook(manifest, tmp_path / f"{name}.prtb", cache_dir=tmp_path / "cache")
        results.append(read_bundle(tmp_path / f"{name}.prtb"))
    assert len(results[0].indices) == len(results[1].indices) == 12
    np.testing.assert_allclose(corners(results[0]), corners(results[1]), atol=2e-5)


def test_quantized_attributes_match_the_float_file(tmp_path):
    """KHR_mesh_quantization: normalized SHORT positions under a node scale (and gltfpack's
    unnormalized 14-bit UNSIGNED_SHORT under a 1/16383 scale), normalized BYTE normals and
    normalized UNSIGNED_BYTE texcoords import as the float file does, within the
    quantisation step; the same integer types without the extension declared are refused."""
    positions, indices, normals, uv = box()
    positions = positions * [2.0, 1.0, 3.0]
    uv = uv / 3.0  # within [0, 1]
    extent = 1.5
    reference = Gltf()
    reference.node(mesh=reference.mesh(reference.primitive(positions, indices, normals, uv)))
    reference.write(tmp_path / "float.glb")
    quantized = Gltf()
    attributes = {
        "POSITION": quantized.accessor(np.round(positions / extent * 32767).astype(np.int16), normalized=True),
        "NORMAL": quantized.accessor(np.round(normals * 127).astype(np.int8), normalized=True),
        "TEXCOORD_0": quantized.accessor(np.round(uv * 255).astype(np.uint8), normalized=True)}
    quantized.node(mesh=quantized.mesh({"attributes": attributes, "indices": quantized.accessor(
        indices.reshape(-1).astype(np.uint8))}), scale=[extent] * 3)
    quantized.doc["extensionsUsed"] = quantized.doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    quantized.write(tmp_path / "quantized.glb")
    # as gltfpack writes it: 14-bit UNSIGNED_SHORT positions, not normalized, dequantised by the
    # node's scale (1/16383 of the extent: a determinant of 1e-12) and translation
    low, size = positions.min(axis=0), np.ptp(positions, axis=0).max()
    packed = Gltf()
    attributes_packed = {
        "POSITION": packed.accessor(np.round((positions - low) / size * 16383).astype(np.uint16)),
        "NORMAL": packed.accessor(np.round(normals * 127).astype(np.int8), normalized=True),
        "TEXCOORD_0": packed.accessor(np.round(uv * 255).astype(np.uint8), normalized=True)}
    packed.node(mesh=packed.mesh({"attributes": attributes_packed, "indices": packed.accessor(
        indices.reshape(-1).astype(np.uint16))}), scale=[size / 16383] * 3, translation=low.tolist())
    packed.doc["extensionsUsed"] = packed.doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    packed.write(tmp_path / "packed.glb")
    meshes = [load_entry(MeshEntry(file=tmp_path / f"{name}.glb", primitive=None, size=(), material=None))
              for name in ("float", "quantized", "packed")]
    (a,), (b,), (c,) = meshes
    for other, step in ((b, extent / 32767), (c, size / 16383)):
        np.testing.assert_array_equal(a.indices, other.indices)
        np.testing.assert_allclose(a.positions, other.positions, atol=step)
        np.testing.assert_allclose(a.normals, other.normals, atol=1e-12)
        np.testing.assert_allclose(a.uv0, other.uv0, atol=0.5 / 255 + 1e-6)
    assert np.abs(a.positions - b.positions).max() > 0  # really quantised (the box's corners lie on c's grid)

    del quantized.doc["extensionsUsed"], quantized.doc["extensionsRequired"]
    quantized.write(tmp_path / "quantized.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "quantized.glb"\n')
    assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb"), str(tmp_path / "quantized.glb"),
                   "mesh 0 primitive 0: accessor 0 (POSITION) has type VEC3 with component type 5122 (SHORT) "
                   "normalized, which glTF does not allow for POSITION without KHR_mesh_quantization")


def test_sparse_accessors_with_and_without_a_buffer_view(tmp_path):
    """Sparse accessors: values substituted into the bufferView's data; without a bufferView
    the base is zeros (glTF 2.0 §3.6.2.3). Indices out of order are refused."""
    positions, indices, normals, uv = quad()
    gltf = Gltf()
    wrong = positions.copy()
    wrong[[1, 3], 1] = 7.0
    position = gltf.accessor(wrong.astype(np.float32))
    texcoord = gltf.accessor(np.zeros((4, 2), np.float32), view=False)
    gltf.doc["accessors"][position]["sparse"] = {
        "count": 2, "indices": {"bufferView": gltf.view(np.array([1, 3], np.uint16).tobytes()), "componentType": 5123},
        "values": {"bufferView": gltf.view(positions[[1, 3]].astype(np.float32).tobytes())}}
    gltf.doc["accessors"][texcoord]["sparse"] = {
        "count": 3, "indices": {"bufferView": gltf.view(np.array([0, 1, 2], np.uint8).tobytes()),
                                "componentType": 5121},
        "values": {"bufferView": gltf.view(uv[:3].astype(np.float32).tobytes())}}
    gltf.node(mesh=gltf.mesh({"attributes": {"POSITION": position, "NORMAL": gltf.accessor(normals.astype(np.float32)),
                                             "TEXCOORD_0": texcoord},
                              "indices": gltf.accessor(indices.reshape(-1).astype(np.uint16))}))
    gltf.write(tmp_path / "sparse.gltf")
    entry = MeshEntry(file=tmp_path / "sparse.gltf", primitive=None, size=(), material=None)
    (mesh,) = load_entry(entry)
    np.testing.assert_allclose(mesh.positions, positions)
    np.testing.assert_allclose(mesh.uv0, np.concatenate([uv[:3], [[0.0, 0.0]]]))

    indices_view = gltf.doc["accessors"][position]["sparse"]["indices"]["bufferView"]
    start = gltf.doc["bufferViews"][indices_view]["byteOffset"]
    gltf.blob[start:start + 4] = np.array([3, 1], np.uint16).tobytes()
    gltf.write(tmp_path / "sparse.gltf")
    with pytest.raises(CookError, match=r"sparse.gltf: mesh 0 primitive 0: accessor 0: sparse indices must be strictly "
                                        "increasing"):
        load_entry(entry)


# ---- extensions --------------------------------------------------------------------

def test_unimplemented_required_extensions_are_refused_first(tmp_path):
    """A required extension the cooker does not implement is one line naming it and the file,
    before anything else is read (the missing .bin is never reported) or cached; meshopt
    says why. Meshopt only used, with its fallback buffer, cooks from the fallback."""
    gltf = textured_box()
    gltf.doc["extensionsUsed"] = gltf.doc["extensionsRequired"] = ["KHR_materials_volume", "KHR_texture_transform"]
    gltf.write(tmp_path / "box.gltf", images="file")
    (tmp_path / "box.bin").unlink()
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "box.gltf"\n')
    line = assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb", "--cache-dir", tmp_path / "cache"))
    assert line == (f"prt-cook: {tmp_path / 'box.gltf'}: requires glTF extension KHR_materials_volume, which the "
                    "cooker does not implement (it implements KHR_draco_mesh_compression, KHR_mesh_quantization, "
                    "KHR_texture_transform)")
    assert not (tmp_path / "cache").exists() and not (tmp_path / "out.prtb").exists()

    gltf.doc["extensionsUsed"] = gltf.doc["extensionsRequired"] = ["EXT_meshopt_compression"]
    gltf.write(tmp_path / "box.glb")
    write_manifest(tmp_path, '[[meshes]]\nfile = "box.glb"\n')
    assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb"), str(tmp_path / "box.glb"),
                   "requires glTF extension EXT_meshopt_compression, which the cooker does not implement",
                   "no maintained Python decoder")

    del gltf.doc["extensionsRequired"]  # used only: the bufferViews' own data is the fallback
    for view in gltf.doc["bufferViews"]:
        view["extensions"] = {"EXT_meshopt_compression": {"buffer": 0, "byteLength": 4, "byteStride": 4, "count": 1,
                                                          "mode": "ATTRIBUTES"}}
    gltf.write(tmp_path / "box.glb")
    summary = cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    assert "ignored glTF extensions: EXT_meshopt_compression" in summary.line()
    assert len(read_bundle(tmp_path / "out.prtb").indices) == 12


def test_ignored_optional_extensions_are_listed_in_the_summary(tmp_path):
    """Extensions only used and not implemented are listed once in the summary line and in
    the metadata, as are material inputs the bundle has no place for (occlusionTexture,
    emissive); a bundle of the same scene without them has no such text."""
    gltf = textured_box()
    material = gltf.doc["materials"][0]
    material["extensions"] = {"KHR_materials_clearcoat": {"clearcoatFactor": 1.0},
                              "KHR_materials_emissive_strength": {"emissiveStrength": 5.0}}
    material["occlusionTexture"] = {"index": 0}
    material["emissiveFactor"] = [1.0, 0.5, 0.0]
    gltf.doc["extensionsUsed"] = ["KHR_materials_emissive_strength", "KHR_materials_clearcoat",
                                  "KHR_materials_clearcoat"]
    gltf.write(tmp_path / "box.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "box.glb"\n')
    completed = run_cook(manifest, "-o", tmp_path / "out.prtb")
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip().endswith("; ignored glTF extensions: KHR_materials_clearcoat, "
                                             "KHR_materials_emissive_strength; ignored glTF material inputs: "
                                             "occlusionTexture, emissive"), completed.stdout
    assert read_bundle(tmp_path / "out.prtb").metadata["gltf"] == {
        "ignored_extensions": ["KHR_materials_clearcoat", "KHR_materials_emissive_strength"],
        "ignored_material_inputs": ["occlusionTexture", "emissive"]}
    plain = write_manifest(tmp_path, '[[meshes]]\nprimitive = "box"\n', '[[materials]]\nname = "m"\n', "plain.toml")
    summary = cook(plain, tmp_path / "plain.prtb", cache_dir=tmp_path / "cache")
    assert "glTF" not in summary.line() and "gltf" not in read_bundle(tmp_path / "plain.prtb").metadata


# ---- scene graph -------------------------------------------------------------------

def test_a_mesh_used_by_three_nodes_is_three_copies(tmp_path):
    """Instancing: one mesh under three nodes (one of them a child, with its parent's
    transform) gives three copies at the nodes' world transforms."""
    positions, indices, normals, uv = box()
    gltf = Gltf()
    mesh = gltf.mesh(gltf.primitive(positions, indices, normals, uv))
    child = gltf.node(root=False, mesh=mesh, translation=[0.0, 0.0, 2.0])
    gltf.node(mesh=mesh, translation=[3.0, 0.0, 0.0])
    gltf.node(mesh=mesh, translation=[-3.0, 0.0, 0.0], children=[child])
    gltf.node(mesh=mesh, scale=[1.0, 2.0, 1.0])
    gltf.doc["scenes"][0]["nodes"] = [1, 2]  # node 3 is in no scene
    gltf.write(tmp_path / "instances.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "instances.glb"\n')
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    bundle = read_bundle(tmp_path / "out.prtb")
    assert len(bundle.indices) == 36
    places = np.array([[3.0, 0.0, 0.0], [-3.0, 0.0, 0.0], [-3.0, 0.0, 2.0]])
    centroids = bundle.positions[bundle.indices].mean(axis=1)
    distance = np.linalg.norm(centroids[:, None] - places[None], axis=2)
    nearest = distance.argmin(axis=1)
    assert np.bincount(nearest, minlength=3).tolist() == [12, 12, 12]
    assert distance.min(axis=1).max() < 0.6  # every triangle of a unit box near its node's place (0.553)
    np.testing.assert_allclose(np.ptp(bundle.positions, axis=0), [7.0, 1.0, 3.0], atol=1e-6)  # no scaled 4th copy


@pytest.mark.parametrize("case", ["cycle", "shared child", "deep"])
def test_node_cycles_and_shared_nodes_are_refused(tmp_path, case):
    """Nodes form trees: a cycle, a node reached twice (whose expansion could be exponential)
    and a hierarchy deeper than the cap are one-line errors naming the nodes."""
    positions, indices, normals, uv = box()
    gltf = Gltf()
    mesh = gltf.mesh(gltf.primitive(positions, indices, normals, uv))
    if case == "cycle":
        gltf.node(mesh=mesh, children=[1])
        gltf.node(root=False, children=[0])
        expected = "node 0 is its own ancestor (a cycle in the node hierarchy: 0 -> 1 -> 0)"
    elif case == "shared child":
        gltf.node(children=[2])
        gltf.node(children=[2])
        gltf.node(root=False, mesh=mesh)
        expected = "node 2 is reached twice (a child of node 0 and a child of node 1)"
    else:
        for index in range(300):
            gltf.node(root=index == 0, mesh=mesh, children=[index + 1] if index < 299 else [])
        expected = "node hierarchy deeper than 256"
    gltf.write(tmp_path / "nodes.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "nodes.glb"\n')
    assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb"), f"{tmp_path / 'nodes.glb'}: {expected}")


def test_a_camera_node_becomes_the_camera_hint(tmp_path):
    """The scene's first perspective camera is the bundle's camera when the manifest has no
    [camera]: eye = the node's world position (the entry's transform applied), fov = yfov in
    degrees, target along the node's -Z at the distance of the scene's bounding-box centre;
    a manifest [camera] wins."""
    positions, indices, normals, uv = box()
    gltf = Gltf()
    gltf.node(mesh=gltf.mesh(gltf.primitive(positions, indices, normals, uv)))
    gltf.doc["cameras"] = [{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0, "zfar": 9}},
                           {"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}]
    half = math.sqrt(0.5)
    gltf.node(children=[2], translation=[0.0, 1.0, 0.0])
    gltf.node(root=False, camera=0)
    gltf.node(root=False, camera=1, translation=[4.0, 0.0, 0.0], rotation=[0.0, half, 0.0, half])  # looks down -X
    gltf.doc["nodes"][1]["children"] = [2, 3]
    gltf.write(tmp_path / "camera.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "camera.glb"\ntranslation = [0.0, 0.0, 1.0]\n')
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    camera = read_bundle(tmp_path / "out.prtb").metadata["camera"]
    eye = np.array([4.0, 1.0, 1.0])
    distance = np.linalg.norm(np.array([0.0, 0.0, 1.0]) - eye)
    np.testing.assert_allclose(camera["eye"], eye, atol=1e-9)
    np.testing.assert_allclose(camera["target"], eye + [-distance, 0, 0], atol=1e-9)
    assert camera["fov"] == pytest.approx(math.degrees(0.8))
    write_manifest(tmp_path, '[[meshes]]\nfile = "camera.glb"\n', '[camera]\neye = [1.0, 2.0, 3.0]\n')
    cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    assert read_bundle(tmp_path / "out.prtb").metadata["camera"]["eye"] == [1.0, 2.0, 3.0]


# ---- attribute checks --------------------------------------------------------------

@pytest.mark.parametrize("case", ["count", "component type", "uv type"])
def test_wrong_attribute_counts_and_types_name_the_accessor_and_primitive(tmp_path, case):
    """Every attribute has one value per POSITION vertex, in a type glTF allows; otherwise one
    line naming the file, the mesh and primitive, the accessor and the attribute."""
    positions, indices, normals, uv = quad()
    gltf = Gltf()
    other = gltf.mesh(gltf.primitive(positions, indices, normals, uv))
    primitive = gltf.primitive(positions, indices, normals, uv)
    gltf.node(mesh=gltf.mesh(gltf.primitive(*quad(3.0)), primitive))
    gltf.node(mesh=other)
    normal, texcoord = primitive["attributes"]["NORMAL"], primitive["attributes"]["TEXCOORD_0"]
    if case == "count":
        gltf.doc["accessors"][normal]["count"] = 3
        expected = (f"mesh 1 primitive 1: accessor {normal} (NORMAL) has 3 values for the 4 vertices of POSITION "
                    f"(accessor {primitive['attributes']['POSITION']})")
    elif case == "component type":
        gltf.doc["accessors"][normal]["componentType"] = 5121
        expected = (f"mesh 1 primitive 1: accessor {normal} (NORMAL) has type VEC3 with component type 5121 "
                    "(UNSIGNED_BYTE), which glTF does not allow for NORMAL")
    else:
        gltf.doc["accessors"][texcoord]["type"] = "VEC3"
        expected = f"mesh 1 primitive 1: accessor {texcoord} (TEXCOORD_0) has type VEC3 with component type 5126"
    gltf.write(tmp_path / "bad.gltf")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "bad.gltf"\n')
    assert_one_line_error(run_cook(manifest, "-o", tmp_path / "out.prtb"), f"{tmp_path / 'bad.gltf'}: {expected}")


def test_zero_length_normals_are_recomputed_with_one_warning(tmp_path):
    """Normals of length zero get the crease-angle normals (flat faces on a box), with one
    warning for the cook; the other normals stay as authored."""
    positions, indices, normals, uv = box()
    broken = normals.copy()
    broken[[0, 5, 9]] = 0.0
    gltf = Gltf()
    mesh = gltf.mesh(gltf.primitive(positions, indices, broken, uv))
    gltf.node(mesh=mesh)
    gltf.node(mesh=mesh, translation=[3.0, 0.0, 0.0])
    gltf.write(tmp_path / "box.glb")
    manifest = write_manifest(tmp_path, '[[meshes]]\nfile = "box.glb"\n')
    with pytest.warns(UserWarning, match=r"box.glb: 6 vertex normals of zero length .* recomputed") as caught:
        cook(manifest, tmp_path / "out.prtb", cache_dir=tmp_path / "cache")
    assert len(caught) == 1
    entry = MeshEntry(file=tmp_path / "box.glb", primitive=None, size=(), material=None)
    for part in load_entry(entry):
        assert part.repaired_normals == 3 and len(part.positions) == len(positions)
        np.testing.assert_allclose(part.normals, normals[:len(part.normals)], atol=1e-12)


def test_triangle_strips_and_fans_are_triangles(tmp_path):
    """Modes 5 (strip, every other triangle's winding kept) and 6 (fan) become triangles."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 0, -1], [1, 0, -1]], np.float32)
    gltf = Gltf()
    strip = {"attributes": {"POSITION": gltf.accessor(positions)}, "mode": 5}
    fan = {"attributes": {"POSITION": gltf.accessor(positions[[0, 1, 3, 2]])}, "mode": 6}
    gltf.node(mesh=gltf.mesh(strip, fan))
    gltf.write(tmp_path / "modes.glb")
    parts = load_entry(MeshEntry(file=tmp_path / "modes.glb", primitive=None, size=(), material=None))
    for part in parts:
        assert len(part.indices) == 2
        p = part.positions[part.indices]
        face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        assert (face[:, 1] > 0).all()  # both triangles face +Y (counter-clockwise seen from above)
