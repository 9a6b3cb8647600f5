"""Scene manifests (TOML), documented in docs/cooker.md.

Every key is checked: unknown keys and bad values are CookError naming the key and the
file. Paths are relative to the manifest's folder."""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._runtime import MAX_TEXTURE_SIZE, MAX_VISIBILITY_ORDER, MIN_VISIBILITY_ORDER
from .errors import CookError
from .files import absolute, problem, read_regular, resolved

PRIMITIVES = {"box", "plane"}
GENERATORS = {"bricks", "tiles", "planks", "plaster", "stone", "flat"}
FLOAT32_MAX = 3.4028234663852886e38  # geometry goes to the baker and the bundle as float32
MAX_MANIFEST_BYTES = 16 << 20


@dataclass(frozen=True)
class TextureSource:
    """A texture file, image bytes (a glTF's embedded image), or a procedural generator
    with its parameters."""

    path: Path | None = None
    generator: str | None = None
    size: int = 256
    seed: int = 0
    scale: float = 1.0  # generator: height-field relief (normal maps), contrast (albedo)
    link: Path | None = field(default=None, compare=False)  # path as given, symlinks kept (for the depfile)
    data: bytes | None = field(default=None, repr=False)  # an encoded image (PNG, JPEG) held in memory
    label: str | None = field(default=None, compare=False)  # what names `data` in errors ("x.glb: image 0")


@dataclass(frozen=True)
class Material:
    name: str
    albedo: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    albedo_texture: TextureSource | None = None
    normal_texture: TextureSource | None = None
    normal_strength: float = 1.0
    uv_scale: tuple[float, float] = (1.0, 1.0)
    uv_offset: tuple[float, float] = (0.0, 0.0)  # glTF KHR_texture_transform offset (no manifest key)


GLTF_SUFFIXES = (".gltf", ".glb")


@dataclass(frozen=True)
class MeshEntry:
    file: Path | None
    primitive: str | None
    size: tuple[float, ...]
    material: str | None  # None: a glTF entry that uses the file's own materials
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)  # degrees about X, then Y, then Z
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    lightmap_scale: float = 1.0  # multiplies lightmap.texels_per_metre for this mesh
    # representation = "per_mesh": ("raw", N, 0), ("pca", N, M) or ("none", 0, 0) instead of the selection's
    visibility: tuple[str, int, int] | None = None
    # where the visibility is stored: "texels" (the lightmap), "vertices" (a vertex set, format
    # 1.5: no charts, for sub-texel geometry such as foliage) or "auto" (vertices where the
    # mesh's pieces average under a texel of surface; vertex_sets.py)
    visibility_at: str = "texels"
    link: Path | None = field(default=None, compare=False)  # file as given, symlinks kept (for the depfile)


@dataclass(frozen=True)
class Manifest:
    path: Path
    name: str
    materials: dict[str, Material]
    meshes: list[MeshEntry]
    texels_per_metre: float | None = 16.0
    resolution: tuple[int, int] | None = None
    padding: int = 0
    uv_source: str = "auto"            # auto | texcoord1 | unwrap
    max_page_size: int = 2048          # lightmap pages at most this many texels per side
    packing: str = "tight"             # tight (xatlas brute force) | fast
    visibility_order: int = 4
    pca_components: int = 0
    rays_per_texel: int = 256
    seed: int = 0
    storage: str = "float16"
    store_raw: bool = True
    baker: dict[str, Any] = field(default_factory=dict)
    camera: dict[str, Any] | None = None   # viewer hint stored in the bundle: eye, target, fov
    # order = "auto" / pca_components = "auto" (representation.py): the bake runs at
    # visibility_order (the reference order 8 when the order is chosen) and the cooker keeps
    # the cheapest representation within error_budget under the selection lightings
    order_auto: bool = False
    pca_auto: bool = False
    cpca_auto: bool = False            # pca_components = "cpca": clustered PCA among a mesh's stored choices
    rays_auto: bool = False            # rays_per_texel = "auto": up to AUTO_MAX_RAYS, adaptive per texel
    error_budget: float = 0.05
    selection: dict[str, Any] = field(default_factory=dict)  # latitude, day_of_year, turbidity, hours, probes
    per_mesh: bool = False             # representation = "per_mesh": each mesh its own choice (mesh_sets.py)
    # [indirect]: the bounced-light transfer (prt.baker.bake_indirect) stored as INDT; 0 bounces: none
    indirect_bounces: int = 0
    indirect_rays: int = 128
    indirect_components: int = 0       # > 0: the transfer PCA-compressed to that many components

    @property
    def selects(self) -> bool:
        return self.order_auto or self.pca_auto

    @property
    def noise_tolerance(self) -> float:
        """The baker's adaptive-ray tolerance: half the budget goes to the bake's noise."""
        return self.error_budget / 2 if self.rays_auto else 0.0

    def settings(self) -> dict[str, Any]:
        """Everything that changes the cooked result, as plain JSON values."""
        return {
            "texels_per_metre": self.texels_per_metre, "resolution": self.resolution, "padding": self.padding,
            "uv_source": self.uv_source, "max_page_size": self.max_page_size, "packing": self.packing,
            "lightmap_scales": [entry.lightmap_scale for entry in self.meshes],
            **({"visibility_at": [entry.visibility_at for entry in self.meshes]}
               if any(entry.visibility_at != "texels" for entry in self.meshes) else {}),
            "visibility_order": self.visibility_order,
            "pca_components": self.pca_components, "rays_per_texel": self.rays_per_texel, "seed": self.seed,
            "storage": self.storage, "store_raw": self.store_raw, "baker": dict(sorted(self.baker.items())),
        } | ({"rays_auto": True, "noise_tolerance": self.noise_tolerance} if self.rays_auto else {}) | (
            {"order_auto": self.order_auto, "pca_auto": self.pca_auto, "error_budget": self.error_budget,
             **({"representation": "per_mesh"} if self.per_mesh else {}),
             **({"cpca_auto": True} if self.cpca_auto else {}),
             **({"mesh_visibility": [entry.visibility for entry in self.meshes]}
                if any(entry.visibility for entry in self.meshes) else {}),
              "selection": {key: [os.path.relpath(v, self.path.parent) for v in value] if key == "probes"
                            else os.path.relpath(value, self.path.parent) if key == "frame_cost"
                            else value for key, value in self.selection.items()}} if self.selects else {}) | (
            {"indirect": {"bounces": self.indirect_bounces, "rays_per_texel": self.indirect_rays,
                          **({"pca_components": self.indirect_components} if self.indirect_components else {})}}
            if self.indirect_bounces else {})


BAKER_KEYS = {
    "supersamples": (int, 1, 8), "bias_scale": (float, 1e-3, 1e3), "classification_rays": (int, 0, 4096),
    "invalid_threshold": (float, 0.0, 1.0), "gutter": (int, 0, 64), "stitch_seams": (bool, None, None),
    "seam_regularization": (float, 1e-8, 1.0), "push_out": (bool, None, None),
}


def _show(value) -> str:
    """A value for an error message: its repr, cut short (one clear line)."""
    try:
        text = repr(value)
    except RecursionError:
        return "(a value nested too deeply)"
    text = " ".join(text.split())
    return text if len(text) <= 80 else text[:77] + "..."


class _Reader:
    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, message: str):
        raise CookError(f"{self.path}: {key}: {message}")

    def table(self, data, key: str, allowed: set[str]) -> dict:
        if not isinstance(data, dict):
            self.fail(key, "must be a table")
        for name in data:
            if name not in allowed:
                self.fail(f"{key}.{name}" if key else name, f"unknown key (allowed: {', '.join(sorted(allowed))})")
        return data

    def number(self, data: dict, key: str, where: str, default, kind, low=None, high=None):
        if key not in data:
            return default
        value = data[key]
        if kind is bool:
            if not isinstance(value, bool):
                self.fail(f"{where}.{key}", "must be true or false")
            return value
        wrong_kind = kind is int and not isinstance(value, int)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or wrong_kind:
            self.fail(f"{where}.{key}", f"must be {'an integer' if kind is int else 'a number'}, not {_show(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            self.fail(f"{where}.{key}", f"must be a finite number, not {_show(value)}")
        if (low is not None and value < low) or (high is not None and value > high):
            self.fail(f"{where}.{key}", f"{value} is outside {low}..{high}")
        return kind(value)

    def vector(self, data: dict, key: str, where: str, default, length: int, low=None):
        if key not in data:
            return default
        value = data[key]
        if (not isinstance(value, list) or len(value) != length
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            self.fail(f"{where}.{key}", f"must be a list of {length} numbers, not {_show(value)}")
        if any(isinstance(v, float) and not math.isfinite(v) for v in value):
            self.fail(f"{where}.{key}", f"values must be finite numbers, not {_show(value)}")
        if any(abs(v) > FLOAT32_MAX for v in value):
            self.fail(f"{where}.{key}", f"values must be within the float32 range (|v| <= {FLOAT32_MAX:.4g})")
        if low is not None and any(v < low for v in value):
            self.fail(f"{where}.{key}", f"values must be >= {low}")
        return tuple(float(v) for v in value)

    def choice(self, data: dict, key: str, where: str, default: str, choices: set[str]) -> str:
        value = data.get(key, default)
        if not isinstance(value, str) or value not in choices:
            self.fail(f"{where}.{key}", f"must be one of {', '.join(sorted(choices))}, not {_show(value)}")
        return value

    def file(self, value, where: str) -> tuple[Path, Path]:
        """(resolved path, path as given): a regular file, checked before anything reads it."""
        if not isinstance(value, str) or not value or "\0" in value:
            self.fail(where, "must be a file path (relative to the manifest)")
        given = absolute(self.path.parent / value)
        path = resolved(given, f"{self.path}: {where}")
        found = problem(path)
        if found == "file not found":
            self.fail(where, f"file not found: {value}")
        if found is not None:
            self.fail(where, f"{value}: {found}")
        return path, given

    def texture(self, value, where: str) -> TextureSource:
        if isinstance(value, str):
            path, given = self.file(value, where)
            return TextureSource(path=path, link=given)
        table = self.table(value, where, {"generator", "size", "seed", "scale"})
        generator = self.choice(table, "generator", where, "", GENERATORS)
        size = self.number(table, "size", where, 256, int, 4, 4096)
        if size & (size - 1):
            self.fail(f"{where}.size", f"must be a power of two, not {size}")
        return TextureSource(generator=generator, size=size, seed=self.number(table, "seed", where, 0, int, 0, 2**31),
                             scale=self.number(table, "scale", where, 1.0, float, 0.0, 100.0))


def _read_manifest(path: Path) -> dict:
    found = problem(path)
    if found == "file not found":
        raise CookError(f"{path}: manifest not found")
    if found is not None:
        raise CookError(f"{path}: cannot read the manifest: {found}")
    try:
        raw = read_regular(path, str(path), MAX_MANIFEST_BYTES)
        return tomllib.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise CookError(f"{path}: manifest not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise CookError(f"{path}: cannot read the manifest ({error})") from None
    except tomllib.TOMLDecodeError as error:
        raise CookError(f"{path}: not valid TOML ({error})") from None
    except RecursionError:
        raise CookError(f"{path}: not valid TOML (nested too deeply)") from None


def load_manifest(path: str | Path) -> Manifest:
    path = resolved(os.fspath(path), str(absolute(path)))
    data = _read_manifest(path)
    r = _Reader(path)
    r.table(data, "", {"scene", "lightmap", "visibility", "selection", "baker", "materials", "meshes", "camera",
                       "indirect"})

    scene = r.table(data.get("scene", {}), "scene", {"name"})
    name = scene.get("name", path.stem)
    if not isinstance(name, str) or not name:
        r.fail("scene.name", "must be a non-empty string")

    lightmap = r.table(data.get("lightmap", {}), "lightmap", {"texels_per_metre", "resolution", "padding", "uv_source",
                                                            "max_page_size", "packing"})
    resolution = None
    if "resolution" in lightmap:
        value = lightmap["resolution"]
        sides_ok = isinstance(value, list) and len(value) == 2 and all(
            isinstance(v, int) and 8 <= v <= MAX_TEXTURE_SIZE for v in value)
        if not sides_ok:
            r.fail("lightmap.resolution",
                   f"must be [width, height] with integers in 8..{MAX_TEXTURE_SIZE}, not {_show(value)}")
        resolution = (int(value[0]), int(value[1]))
    if "texels_per_metre" in lightmap and resolution is not None:
        r.fail("lightmap", "give texels_per_metre or resolution, not both")
    density = None if resolution else r.number(lightmap, "texels_per_metre", "lightmap", 16.0, float, 0.01, 4096)
    padding = r.number(lightmap, "padding", "lightmap", 0, int, 0, 32)
    uv_source = r.choice(lightmap, "uv_source", "lightmap", "auto", {"auto", "texcoord1", "unwrap"})
    max_page_size = r.number(lightmap, "max_page_size", "lightmap", 2048, int, 64, MAX_TEXTURE_SIZE)
    packing = r.choice(lightmap, "packing", "lightmap", "tight", {"tight", "fast"})
    if resolution is not None and "max_page_size" in lightmap:
        r.fail("lightmap.max_page_size", "applies to texels_per_metre (a given resolution is one page)")

    visibility = r.table(data.get("visibility", {}), "visibility",
                         {"order", "pca_components", "rays_per_texel", "seed", "storage", "raw", "error_budget",
                          "representation"})
    order_auto = visibility.get("order") == "auto"
    cpca_auto = visibility.get("pca_components") == "cpca"
    pca_auto = visibility.get("pca_components") == "auto" or cpca_auto
    rays_auto = visibility.get("rays_per_texel") == "auto"
    for key, kind in (("order", "an integer"), ("pca_components", "an integer"), ("rays_per_texel", "an integer")):
        if isinstance(visibility.get(key), str) and visibility[key] != "auto" and not (
                key == "pca_components" and visibility[key] == "cpca"):
            allowed = '"auto" or "cpca"' if key == "pca_components" else '"auto"'
            r.fail(f"visibility.{key}", f'must be {kind} or {allowed}, not {_show(visibility[key])}')
    order = MAX_VISIBILITY_ORDER if order_auto else r.number(visibility, "order", "visibility", 4, int,
                                                              MIN_VISIBILITY_ORDER, MAX_VISIBILITY_ORDER)
    pca = 0 if pca_auto else r.number(visibility, "pca_components", "visibility", 0, int, 0,
                                      MAX_VISIBILITY_ORDER ** 2 if order_auto else order * order)
    if order_auto and pca:
        r.fail("visibility.pca_components", 'with order = "auto" give 0 (raw) or "auto" (raw or PCA, the cheaper)')
    rays = AUTO_MAX_RAYS if rays_auto else r.number(visibility, "rays_per_texel", "visibility", 256, int, 1, 1 << 16)
    seed = r.number(visibility, "seed", "visibility", 0, int, 0, 2**32 - 1)
    storage = r.choice(visibility, "storage", "visibility", "float16", {"float16", "float32"})
    store_raw = r.number(visibility, "raw", "visibility", None, bool)
    if store_raw is False and pca == 0 and not pca_auto:
        r.fail("visibility.raw", "false needs pca_components > 0 (the bundle would have no visibility)")
    if store_raw is None:  # raw or PCA, not both, unless the manifest asks for both
        store_raw = pca == 0 and not pca_auto
    if store_raw and pca_auto:
        r.fail("visibility.raw", 'true does not combine with pca_components = "auto" (the choice is raw or PCA)')
    budget = r.number(visibility, "error_budget", "visibility", 0.05, float, 1e-4, 1.0)
    if "error_budget" in visibility and not (order_auto or pca_auto or rays_auto):
        r.fail("visibility.error_budget", 'applies to order, pca_components or rays_per_texel = "auto"')
    per_mesh = r.choice(visibility, "representation", "visibility", "scene", {"scene", "per_mesh"}) == "per_mesh"
    if per_mesh and not (order_auto or pca_auto):
        r.fail("visibility.representation", '"per_mesh" needs order or pca_components = "auto" (it stores each '
               "mesh's own choice)")
    if cpca_auto and not per_mesh:
        r.fail("visibility.pca_components", '"cpca" needs representation = "per_mesh" (clustered PCA is stored per '
               "mesh, not for the whole scene)")
    if per_mesh and "raw" in visibility:
        r.fail("visibility.raw", 'applies to one representation for the scene, not to representation = "per_mesh"')
    selection = _selection(r, data.get("selection"), order_auto or pca_auto)

    baker_table = r.table(data.get("baker", {}), "baker", set(BAKER_KEYS))
    baker = {key: r.number(baker_table, key, "baker", None, kind, low, high)
             for key, (kind, low, high) in BAKER_KEYS.items() if key in baker_table}
    if baker.get("classification_rays", 0) > rays:
        r.fail("baker.classification_rays", f"must not exceed visibility.rays_per_texel ({rays})")

    materials: dict[str, Material] = {}
    material_list = data.get("materials", [])
    if not isinstance(material_list, list) or ("materials" in data and not material_list):
        r.fail("materials", "needs at least one [[materials]] table")
    for number, entry in enumerate(material_list):
        where = f"materials[{number}]"
        entry = r.table(entry, where, {"name", "albedo", "albedo_texture", "normal_texture", "normal_strength",
                                       "uv_scale"})
        material_name = entry.get("name")
        if not isinstance(material_name, str) or not material_name:
            r.fail(f"{where}.name", "must be a non-empty string")
        if material_name in materials:
            r.fail(f"{where}.name", f"duplicate material {_show(material_name)}")
        albedo = r.vector(entry, "albedo", where, (0.8, 0.8, 0.8), 3, low=0.0)
        materials[material_name] = Material(
            name=material_name, albedo=(*albedo, 1.0),
            albedo_texture=(r.texture(entry["albedo_texture"], f"{where}.albedo_texture")
                            if "albedo_texture" in entry else None),
            normal_texture=(r.texture(entry["normal_texture"], f"{where}.normal_texture")
                            if "normal_texture" in entry else None),
            normal_strength=r.number(entry, "normal_strength", where, 1.0, float, 0.0, 10.0),
            uv_scale=r.vector(entry, "uv_scale", where, (1.0, 1.0), 2))

    meshes = []
    mesh_list = data.get("meshes", [])
    if not isinstance(mesh_list, list) or not mesh_list:
        r.fail("meshes", "needs at least one [[meshes]] table")
    for number, entry in enumerate(mesh_list):
        where = f"meshes[{number}]"
        entry = r.table(entry, where, {"file", "primitive", "size", "material", "translation", "rotation", "scale",
                                       "lightmap_scale", "visibility", "visibility_at"})
        if ("file" in entry) == ("primitive" in entry):
            r.fail(where, "needs exactly one of file or primitive")
        gltf = isinstance(entry.get("file"), str) and Path(entry["file"]).suffix.lower() in GLTF_SUFFIXES
        if "material" not in entry and gltf:
            material = None  # the file's own materials
        else:
            if not materials and "material" not in entry:
                r.fail("materials", f"needs at least one [[materials]] table ({where} has no material of its own)")
            material = entry.get("material", next(iter(materials), None))
            if not isinstance(material, str) or material not in materials:
                r.fail(f"{where}.material", f"no material named {_show(material)}")
        primitive = r.choice(entry, "primitive", where, "box", PRIMITIVES) if "primitive" in entry else None
        size = ()
        if primitive:
            size = r.vector(entry, "size", where, (1.0, 1.0, 1.0) if primitive == "box" else (1.0, 1.0),
                            3 if primitive == "box" else 2, low=1e-6)
        elif "size" in entry:
            r.fail(f"{where}.size", "only applies to primitives")
        file, link = r.file(entry["file"], f"{where}.file") if "file" in entry else (None, None)
        meshes.append(MeshEntry(
            file=file, primitive=primitive, size=size,
            material=material, translation=r.vector(entry, "translation", where, (0.0, 0.0, 0.0), 3),
            rotation=r.vector(entry, "rotation", where, (0.0, 0.0, 0.0), 3),
            scale=r.vector(entry, "scale", where, (1.0, 1.0, 1.0), 3, low=1e-6),
            lightmap_scale=r.number(entry, "lightmap_scale", where, 1.0, float, 0.01, 100.0),
            visibility=_mesh_visibility(r, entry, where, per_mesh),
            visibility_at=r.choice(entry, "visibility_at", where, "texels", {"texels", "vertices", "auto"}),
            link=link))

    camera = None
    if "camera" in data:
        table = r.table(data["camera"], "camera", {"eye", "target", "fov"})
        camera = {"eye": list(r.vector(table, "eye", "camera", (0.0, 1.5, 4.0), 3)),
                  "target": list(r.vector(table, "target", "camera", (0.0, 0.5, 0.0), 3)),
                  "fov": r.number(table, "fov", "camera", 50.0, float, 5.0, 170.0)}

    indirect = r.table(data.get("indirect", {}), "indirect", {"bounces", "rays_per_texel", "pca_components"})
    bounces = r.number(indirect, "bounces", "indirect", 1 if "indirect" in data else 0, int, 1, 64) \
        if "indirect" in data else 0
    indirect_rays = r.number(indirect, "rays_per_texel", "indirect", 128, int, 1, 1 << 16)
    indirect_components = r.number(indirect, "pca_components", "indirect", 0, int, 0, 27)
    if bounces and per_mesh:
        r.fail("indirect", 'needs one lightmap for the scene: not with visibility.representation = "per_mesh"')
    at_vertices = [number for number, entry in enumerate(meshes) if entry.visibility_at != "texels"]
    if at_vertices:
        where = f"meshes[{at_vertices[0]}].visibility_at"
        if per_mesh or order_auto or pca_auto:
            r.fail(where, 'stores a vertex set beside one chosen representation: not with visibility.order, '
                          'pca_components = "auto" or representation = "per_mesh" yet')
        if bounces:
            r.fail(where, "does not combine with [indirect] (the bounced light needs one lightmap for the scene)")
        if pca and store_raw:
            r.fail(where, "needs one representation for the lightmap: raw = false (PCA) or pca_components = 0 (raw)")
        if len(at_vertices) == len(meshes) and all(entry.visibility_at == "vertices" for entry in meshes):
            r.fail(where, 'leaves no mesh in the lightmap: keep at least one at "texels" (or "auto")')

    return Manifest(path=path, name=name, materials=materials, meshes=meshes, texels_per_metre=density,
                    resolution=resolution, padding=padding, uv_source=uv_source, max_page_size=max_page_size,
                    packing=packing, visibility_order=order,
                    pca_components=pca, rays_per_texel=rays, seed=seed, storage=storage, store_raw=store_raw,
                    baker=baker, camera=camera, order_auto=order_auto, pca_auto=pca_auto, cpca_auto=cpca_auto,
                    rays_auto=rays_auto,
                    error_budget=budget,
                    selection=selection, per_mesh=per_mesh, indirect_bounces=bounces, indirect_rays=indirect_rays,
                    indirect_components=indirect_components)


def _mesh_visibility(r, entry: dict, where: str, per_mesh: bool) -> tuple[str, int, int, int] | None:
    """A mesh's own representation, overriding the selection's, as (kind, order, components,
    clusters): "none", or a table {order = N} (raw), {order = N, pca_components = M} (PCA)
    or {order = N, pca_components = M, clusters = K} (CPCA)."""
    if "visibility" not in entry:
        return None
    if not per_mesh:
        r.fail(f"{where}.visibility", 'applies to [visibility] representation = "per_mesh"')
    value = entry["visibility"]
    if value == "none":
        return "none", 0, 0, 0
    if not isinstance(value, dict):
        r.fail(f"{where}.visibility", f'must be "none" or a table {{order = N[, pca_components = M[, clusters = K]]}}, '
               f"not {_show(value)}")
    table = r.table(value, f"{where}.visibility", {"order", "pca_components", "clusters"})
    if "order" not in table:
        r.fail(f"{where}.visibility.order", "is required")
    order = r.number(table, "order", f"{where}.visibility", 4, int, MIN_VISIBILITY_ORDER, MAX_VISIBILITY_ORDER)
    components = r.number(table, "pca_components", f"{where}.visibility", 0, int, 0, min(order * order, 64))
    clusters = r.number(table, "clusters", f"{where}.visibility", 0, int, 1, 256)
    if clusters and not components:
        r.fail(f"{where}.visibility.clusters", "needs pca_components (clustered PCA of M components)")
    if clusters:
        return "cpca", order, components, clusters
    return ("pca", order, components, 0) if components else ("raw", order, 0, 0)


SELECTION_HOURS = (7.0, 9.5, 12.0, 14.5, 17.0)
AUTO_MAX_RAYS = 1024  # rays_per_texel = "auto": the most a texel traces (baker.h: 256 at the least)


def _selection(r: _Reader, data, selects: bool) -> dict[str, Any]:
    """[selection]: the lightings the representation is validated under (representation.py):
    the Preetham sky at `hours` of `day_of_year` at `latitude` with `turbidity` (its dome;
    with `sun = true` its sun disc too), and the lat-long OpenEXR `probes` (paths relative
    to the manifest); `frame_cost`: the frame-cost model that breaks ties in bytes
    (frame_cost.py; default: the one that ships)."""
    if data is None:
        data = {}
    elif not selects:
        r.fail("selection", 'applies to visibility.order = "auto" or visibility.pca_components = "auto"')
    table = r.table(data, "selection", {"latitude", "day_of_year", "turbidity", "hours", "sun", "probes",
                                        "frame_cost"})
    hours = table.get("hours", list(SELECTION_HOURS))
    if (not isinstance(hours, list) or not hours or len(hours) > 48
            or not all(isinstance(h, (int, float)) and not isinstance(h, bool) and 0 <= h <= 24 for h in hours)):
        r.fail("selection.hours", f"must be a list of 1 to 48 hours in 0..24, not {_show(hours)}")
    probes = table.get("probes", [])
    if not isinstance(probes, list) or len(probes) > 64:
        r.fail("selection.probes", f"must be a list of at most 64 OpenEXR files, not {_show(probes)}")
    return {"latitude": r.number(table, "latitude", "selection", 45.0, float, -90.0, 90.0),
            "day_of_year": r.number(table, "day_of_year", "selection", 172.0, float, 1.0, 366.0),
            "turbidity": r.number(table, "turbidity", "selection", 3.0, float, 1.7, 10.0),
            "hours": [float(h) for h in hours],
            "sun": r.number(table, "sun", "selection", False, bool),
            "probes": [r.file(probe, f"selection.probes[{number}]")[0] for number, probe in enumerate(probes)],
            # a frame-cost model of the target (prt-bench frame --model), else the one that ships
            **({"frame_cost": r.file(table["frame_cost"], "selection.frame_cost")[0]} if "frame_cost" in table else {})}
