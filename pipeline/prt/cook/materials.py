"""The cook's material list and what each glTF entry contributes (docs/cooker.md,
"Materials from glTF files"), decided before any stage runs.

The list is the manifest's materials, in manifest order (all of them, used or not, as
always), then the glTF materials the scene uses, once per (file, material index), in the
order the mesh entries and their scenes first use them. Precedence, per glTF entry:
1. `material = "name"` on the [[meshes]] entry: that manifest material replaces every
   material of the file (uv0 = TEXCOORD_0);
2. else a manifest [[materials]] entry whose name equals a glTF material's name replaces
   that glTF material wherever it is used (uv0 = TEXCOORD_0);
3. else the file's own material (uv0 = the TEXCOORD_n its textures use); a primitive
   without a material gets one shared default grey material."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import CookError
from .geometry import _MALFORMED, entry_matrix
from .gltf import DEFAULT_ALBEDO, MAX_TRIANGLES, GltfReader
from .manifest import GLTF_SUFFIXES, Manifest, Material
from .meshdata import MeshData

DEFAULT_MATERIAL = Material(name="glTF default material", albedo=DEFAULT_ALBEDO)


@dataclass
class GltfEntry:
    """What one glTF [[meshes]] entry needs from the plan: the opened file, and per glTF
    material index (None: a primitive without one) the cooker's material index, the TEXCOORD
    set of uv0 and the texture transform baked into it (a rotation), or None."""

    reader: GltfReader
    materials: dict = field(default_factory=dict)   # glTF index -> cooker index
    texcoords: dict = field(default_factory=dict)   # glTF index -> TEXCOORD_n
    uv_matrices: dict = field(default_factory=dict)  # glTF index -> 2x3 affine or None

    def uv_set(self, material) -> int:
        return self.texcoords.get(material, 0)

    def bake_uvs(self, mesh: MeshData) -> MeshData:
        """The mesh with its material's rotated texture transform applied to uv0 (and its
        authored tangents dropped: they are recomputed from the transformed UVs)."""
        matrix = self.uv_matrices.get(mesh.material)
        if matrix is None or mesh.uv0 is None:
            return mesh
        affine = np.array(matrix, float)
        return MeshData(mesh.positions, mesh.normals, mesh.indices, mesh.uv0 @ affine[:, :2].T + affine[:, 2],
                        mesh.uv1, None, mesh.degenerate_triangles, mesh.material, mesh.repaired_normals)

    def key(self) -> list:
        """The import stage's cache key part: everything above that changes the geometry."""
        return [[None if m is None else int(m), self.materials[m], self.texcoords.get(m, 0),
                 self.uv_matrices.get(m)] for m in sorted(self.materials, key=lambda m: -1 if m is None else m)]


@dataclass
class ScenePlan:
    materials: list[Material]                 # the cooker's (and the bundle's) material list
    manifest_count: int                       # the first this many are the manifest's
    index: dict[str, int]                     # manifest material name -> index
    entries: list[GltfEntry | None]           # per [[meshes]] entry
    ignored_extensions: list[str] = field(default_factory=list)
    ignored_inputs: list[str] = field(default_factory=list)  # occlusionTexture, emissive
    wrap_notes: list[str] = field(default_factory=list)      # samplers that do not repeat
    camera: dict | None = None                # first glTF perspective camera: eye, forward, fov (world)

    @property
    def has_gltf(self) -> bool:
        return any(entry is not None for entry in self.entries)

    def imported(self, index: int) -> bool:
        return index >= self.manifest_count


def plan_scene(manifest: Manifest) -> ScenePlan:
    """Open every glTF entry's file (refusing unimplemented required extensions first),
    walk its default scene, and decide the material list (see the module docstring)."""
    materials = list(manifest.materials.values())
    index = {name: number for number, name in enumerate(manifest.materials)}
    plan = ScenePlan(materials=materials, manifest_count=len(materials), index=index, entries=[])
    readers: dict[Path, GltfReader] = {}
    imported: dict[tuple, tuple[int, object]] = {}
    ignored, notes, wrap = {}, {}, {}
    triangles = 0
    for entry in manifest.meshes:
        if entry.file is None or entry.file.suffix.lower() not in GLTF_SUFFIXES:
            plan.entries.append(None)
            continue
        path = entry.file
        try:
            if path not in readers:
                readers[path] = GltfReader(path)
                readers[path].check_materials()
            reader = readers[path]
            scene = reader.scene()
            if not scene.instances:
                reader.fail("the scene has no meshes")
            triangles += scene.triangles
            if triangles > MAX_TRIANGLES:
                reader.fail(f"the glTF scenes have {triangles:,} triangles after instancing, more than the "
                            f"{MAX_TRIANGLES:,} the cooker accepts")
            ignored.update(dict.fromkeys(reader.ignored_extensions))
            if plan.camera is None and manifest.camera is None and scene.camera is not None:
                world = entry_matrix(entry)
                forward = world[:3, :3] @ np.array(scene.camera.forward)
                if np.linalg.norm(forward) > 0:
                    plan.camera = {"eye": (world @ np.array([*scene.camera.eye, 1.0]))[:3].tolist(),
                                   "forward": (forward / np.linalg.norm(forward)).tolist(),
                                   "fov": float(np.clip(scene.camera.fov, 5.0, 170.0))}
            gltf = GltfEntry(reader)
            for material in scene.materials:
                if entry.material is not None:
                    gltf.materials[material] = index[entry.material]
                    continue
                if material is None:
                    if DEFAULT_MATERIAL not in materials[plan.manifest_count:]:
                        materials.append(DEFAULT_MATERIAL)
                    gltf.materials[None] = plan.manifest_count + materials[plan.manifest_count:].index(
                        DEFAULT_MATERIAL)
                    continue
                name = reader.material_name(material)
                if name is not None and name in index:
                    gltf.materials[material] = index[name]
                    continue
                if (path, material) not in imported:
                    info = reader.material(material)
                    materials.append(info.material)
                    imported[(path, material)] = (len(materials) - 1, info)
                    notes.update(dict.fromkeys(info.ignored))
                    wrap.update(dict.fromkeys(f"{path.name} {note}" for note in info.wrap))
                number, info = imported[(path, material)]
                gltf.materials[material] = number
                gltf.texcoords[material] = info.texcoord
                gltf.uv_matrices[material] = info.uv_matrix
        except _MALFORMED as error:  # a value of a type no check foresaw
            raise CookError(f"{path}: malformed glTF ({type(error).__name__}: {error})") from None
        plan.entries.append(gltf)
    if not materials:
        raise CookError(f"{manifest.path}: materials: needs at least one [[materials]] table (no mesh has a material)")
    plan.ignored_extensions = sorted(ignored)
    plan.ignored_inputs = list(notes)
    plan.wrap_notes = list(wrap)
    return plan
