"""The cook: manifest -> import -> unwrap -> bake -> PCA -> textures -> bundle, each stage
cached by its inputs (cache.py). Stages hand typed records (ImportedMesh, UnwrappedMesh,
BakedLightmap, CompressedVisibility) forward, never back; assemble_bundle builds the
Bundle from them. See docs/cooker.md."""

from __future__ import annotations

import dataclasses
import hashlib
import os
import resource
import shutil
import stat
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..atomic import atomic_write_stream, atomic_write_text
from ..bundle import (Bundle, ClusteredPcaVisibility, EncodedBundle, PagedArray, PcaVisibility, RepresentationSet,
                      material_record, submesh_records)
from ..bundle import format as fmt
from ..bundle.model import BundleError
from .cache import StageCache, arrays_digest, file_hash, from_json_array, json_array
from .distributed import SAMPLE_ARRAYS
from .errors import CookError
from .files import absolute, kind_of, link_chain, resolved
from .geometry import check_extent, compute_tangents, gltf_external_files, load_entry
from .manifest import Manifest, Material, load_manifest
from .materials import ScenePlan, plan_scene
from .pca import visibility_cpca, visibility_pca
from .textures import build_texture, source_key, texture_bytes
from . import atlas_process, unwrap, vertex_sets


@dataclass
class CookSummary:
    output: Path
    texels: int = 0
    invalid_texels: int = 0
    rays_per_second: float = 0.0
    bundle_bytes: int = 0
    cache_hits: list = field(default_factory=list)
    cache_misses: list = field(default_factory=list)
    seconds: float = 0.0
    lightmap: tuple = (0, 0)
    degenerate_triangles: int = 0
    wrote: bool = True
    ignored_gltf_extensions: list = field(default_factory=list)  # used (not required) and not implemented
    ignored_gltf_inputs: list = field(default_factory=list)  # material inputs the bundle has no place for
    pages: int = 1
    page_texels: list | None = None  # covered texels of each page, when there are several
    rays_traced: int = 0  # every ray of the bake: placement, classification, occlusion (0 when cached)
    stage_seconds: dict = field(default_factory=dict)  # wall time per stage, in cook order
    stage_peak_rss: dict = field(default_factory=dict)  # the process's peak resident bytes by the end of each stage
    xatlas_peak_rss: int = 0  # the xatlas child's peak resident bytes (atlas_process.py), beside the cooker's
    selection: dict | None = None  # the representation chosen against the budget (selection.py), if asked
    adaptive_rays: tuple | None = None  # rays_per_texel = "auto": (occlusion rays traced, covered texels x the most)
    representation_sets: list | None = None  # representation = "per_mesh": each set's META record (mesh_sets.py)
    set_rays: int = 0  # rays the sets' own bakes (and a vertex set's) traced (included in rays_traced)
    raw_order_6_bytes: int = 0  # the reference lightmap's visibility at raw order 6, to compare the sets with
    # seconds this cook's unwrap spent on brute-force packings that fitted nothing more than the
    # fast placement (packing = "fast" gives the same lightmap without them); 0 when they gained
    brute_force_unused_seconds: float = 0.0
    shared_footprint_texels: int = 0  # texels in two charts' bilinear footprints (_warn_shared_footprints)
    # padding = 0, packed with a gutter texel instead: the texels xatlas' unpadded packing let two footprints share
    unpadded_shared: int = 0

    @property
    def utilisation(self) -> float:
        """Covered texels / lightmap texels, over every page."""
        return self.texels / max(self.lightmap[0] * self.lightmap[1] * self.pages, 1)

    @property
    def page_utilisation(self) -> list | None:
        """Covered texels / page texels, page by page (several pages only)."""
        if not self.page_texels:
            return None
        return [texels / max(self.lightmap[0] * self.lightmap[1], 1) for texels in self.page_texels]

    @property
    def cook_rays_per_second(self) -> float:
        """Rays traced / the whole cook's wall time (the efficiency figure's numerator)."""
        return self.rays_traced / self.seconds if self.seconds > 0 else 0.0

    def line(self) -> str:
        invalid = 100.0 * self.invalid_texels / max(self.texels, 1)
        stages = len(self.cache_hits) + len(self.cache_misses)
        rate = (f"{self.rays_per_second / 1e6:.2f} M rays/s ({self.cook_rays_per_second / 1e6:.2f} M over the "
                f"whole cook)" if self.rays_per_second else "bake cached")
        ignored = "".join(f"; ignored glTF {what}: {', '.join(names)}" for what, names in (
            ("extensions", self.ignored_gltf_extensions), ("material inputs", self.ignored_gltf_inputs)) if names)
        pages = f" x {self.pages} pages" if self.pages > 1 else ""
        per_page = ("; pages " + ", ".join(f"{100 * share:.0f}%" for share in self.page_utilisation)
                    if self.page_utilisation else "")
        chosen = ""
        if self.selection is not None:
            scene = self.selection["scene"]
            chosen = (f", {scene['choice']} chosen ({100 * scene['error']:.1f}% "
                      f"{'within' if self.selection['met'] else 'ABOVE'} the {100 * self.selection['budget']:g}% "
                      f"budget; {scene['bytes_per_texel']} bytes/texel, raw order 6: "
                      f"{self.selection['raw_order_6_bytes_per_texel']})")
        if self.representation_sets is not None:
            stored = sum(item["visibility_bytes"] for item in self.representation_sets)
            chosen += (f", {len(self.representation_sets)} representation sets ("
                       + "; ".join(f"{item['representation']}: {len(item['meshes'])} mesh"
                                   f"{'es' if len(item['meshes']) > 1 else ''}"
                                   + (f", {item['lightmap'][0]}x{item['lightmap'][1]}"
                                      f"{' x ' + str(item['pages']) if item['pages'] > 1 else ''}"
                                      if item.get("pages") else "")
                                   + (f", {item['vertices']:,} vertices" if item["kind"] == "vertex" else "")
                                   for item in self.representation_sets)
                       + f"), {stored:,} bytes of visibility (raw order 6 in the scene's lightmap: "
                       f"{self.raw_order_6_bytes:,}); the sets' bakes traced {self.set_rays:,} rays")
        if self.adaptive_rays is not None:
            traced, most = self.adaptive_rays
            chosen += (f", adaptive rays: {traced / max(self.texels, 1):.0f} per texel on average, "
                       f"{100 * (1 - traced / max(most, 1)):.0f}% fewer than {most // max(self.texels, 1)} each")
        if self.unpadded_shared:
            chosen += (f"; packed with a gutter texel: at lightmap.padding = 0 xatlas' packing let "
                       f"{self.unpadded_shared:,} texels lie in two charts' bilinear footprints")
        if self.brute_force_unused_seconds:
            chosen += (f"; the brute-force packing ({self.brute_force_unused_seconds:.1f} s) fitted nothing more "
                       'than the fast one: lightmap.packing = "fast" gives this lightmap without it')
        return (f"{self.output}: {self.lightmap[0]}x{self.lightmap[1]} lightmap{pages}, {self.texels:,} texels "
                f"({100 * self.utilisation:.0f}% of the lightmap{per_page}), {invalid:.1f}% invalid{chosen}, {rate}, "
                f"{self.bundle_bytes:,} bytes, "
                f"cache {len(self.cache_hits)}/{stages} stages hit, {self.seconds:.1f} s{ignored}")


def _relative(path: Path, root: Path) -> str:
    try:
        return path.relative_to(root).as_posix()
    except ValueError:
        return Path(os.path.relpath(path, root)).as_posix()


MEMINFO = Path("/proc/meminfo")
CGROUP_ROOT = Path("/sys/fs/cgroup")  # module constants, so that tests can point them at fake trees
PROC_SELF_CGROUP = Path("/proc/self/cgroup")
_UNLIMITED = 1 << 60  # cgroup v1 writes "no limit" as a huge number (PAGE_COUNTER_MAX pages)


def _read_number(path: Path) -> int | None:
    """An integer file of the cgroup tree; None when missing, unreadable or "max"."""
    try:
        text = path.read_text().strip()
        return None if text == "max" else int(text)
    except (OSError, ValueError):
        return None


def _stat_value(path: Path, name: str) -> int:
    try:
        for line in path.read_text().splitlines():
            key, _, value = line.partition(" ")
            if key == name:
                return int(value)
    except (OSError, ValueError):
        pass
    return 0


def _own_groups(proc_cgroup: Path) -> tuple[str | None, str | None]:
    """(cgroup v2 path, cgroup v1 memory-controller path) of this process, from /proc/self/cgroup."""
    v2 = v1 = None
    try:
        lines = proc_cgroup.read_text().splitlines()
    except OSError:
        return None, None
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        if parts[0] == "0" and parts[1] == "":
            v2 = parts[2]
        elif "memory" in parts[1].split(","):
            v1 = parts[2]
    return v2, v1


def _with_ancestors(base: Path, relative: str | None) -> list[Path]:
    """base and base/relative with every folder between (a limit anywhere above applies)."""
    groups = [base]
    if relative:
        current = base
        for part in Path(relative).parts:
            if part in ("/", "", ".", ".."):
                continue
            current = current / part
            groups.append(current)
    return [group for group in groups if group.is_dir()]


def cgroup_available_memory(root: Path | None = None, proc_cgroup: Path | None = None) -> int | None:
    """Bytes the cgroup limits leave this process, or None without a limit: for each group
    of the process and its ancestors, the limit less the usage (less the reclaimable
    inactive page cache): cgroup v2 memory.max - memory.current, cgroup v1
    memory/memory.limit_in_bytes - memory.usage_in_bytes; the minimum of those that apply."""
    root = Path(CGROUP_ROOT if root is None else root)
    v2_path, v1_path = _own_groups(Path(PROC_SELF_CGROUP if proc_cgroup is None else proc_cgroup))
    room = []
    for group in _with_ancestors(root, v2_path):
        limit = _read_number(group / "memory.max")
        if limit is None or limit >= _UNLIMITED:
            continue
        used = (_read_number(group / "memory.current") or 0) - _stat_value(group / "memory.stat", "inactive_file")
        room.append(max(limit - max(used, 0), 0))
    for group in _with_ancestors(root / "memory", v1_path):
        limit = _read_number(group / "memory.limit_in_bytes")
        if limit is None or limit >= _UNLIMITED:
            continue
        used = ((_read_number(group / "memory.usage_in_bytes") or 0)
                - _stat_value(group / "memory.stat", "total_inactive_file"))
        room.append(max(limit - max(used, 0), 0))
    return min(room) if room else None


def available_memory() -> int:
    """The smaller of the machine's MemAvailable and what the cgroup limits leave (8 GiB
    when neither can be read)."""
    candidates = []
    try:
        with open(MEMINFO) as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    candidates.append(int(line.split()[1]) * 1024)
                    break
    except (OSError, ValueError, IndexError):
        pass
    cgroup = cgroup_available_memory()
    if cgroup is not None:
        candidates.append(cgroup)
    return min(candidates) if candidates else 8 << 30


# A triangle's share of a cook's peak beside the lightmap: the mesh as imported and as
# unwrapped (float64), the bake's float32 copy and Embree's scene, a second scene with a
# vertex set. The generated 1M-triangle level (docs/cooker.md, Memory) needs about 870 bytes.
TRIANGLE_BYTES = 1024


def estimated_bake_bytes(width: int, height: int, order: int, supersamples: int, pages: int = 1,
                         components: int = 0, triangles: int = 0) -> int:
    """Peak memory of a bake of `pages` pages of width x height over `triangles` triangles.
    One page's bake adds about 4 N² + 45 s² + 25 bytes a texel with s x s sub-samples, and
    once in a while about 90 more (measured: docs/cooker.md, Memory); the estimate allows
    the coefficients twice over and that too, 8 N² + 64 s² + 128. Pages are baked and read
    back one at a time (each goes to the stage cache as its bake ends), so the other pages
    count only for what is held for every page: validity (a byte a texel) and PCA weights
    (`components` float16 a texel)."""
    texels = width * height
    page = texels * (8 * order * order + 64 * supersamples * supersamples + 128)
    return page + (pages - 1) * texels * (1 + 2 * components) + triangles * TRIANGLE_BYTES


@dataclass(frozen=True)
class ImportedMesh:
    """Stage 1: every mesh entry loaded, transformed and concatenated, in manifest order."""

    key: str  # the stage's cache key, part of the next stage's
    positions: np.ndarray  # (V, 3)
    normals: np.ndarray  # (V, 3)
    uv0: np.ndarray  # (V, 2) material UVs (zeros where a mesh has none)
    uv1: np.ndarray | None  # (V, 2) authored lightmap UVs, when every mesh has them
    tangents: np.ndarray  # (V, 4)
    indices: np.ndarray  # (T, 3)
    material: np.ndarray  # (T,) material index of each triangle
    entry: np.ndarray  # (T,) manifest mesh entry of each triangle
    degenerate_triangles: int

    @classmethod
    def from_arrays(cls, key: str, data: dict) -> ImportedMesh:
        return cls(key=key, positions=data["positions"], normals=data["normals"], uv0=data["uv0"],
                   uv1=data["uv1"] if len(data["uv1"]) else None, tangents=data["tangents"],
                   indices=data["indices"], material=data["material"], entry=data["entry"],
                   degenerate_triangles=int(data["degenerate"]))


@dataclass(frozen=True)
class UnwrappedMesh:
    """Stage 2: the mesh with its lightmap UVs, vertices split where the charts need it and
    triangles sorted by material (stable) so that each material is one submesh range."""

    key: str
    positions: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    uv0: np.ndarray
    uv1: np.ndarray  # (V, 2) lightmap UVs in [0, 1]
    indices: np.ndarray  # (T, 3), material-sorted
    triangle_material: np.ndarray  # (T,)
    resolution: tuple[int, int]  # lightmap (width, height) of every page
    uv_source: str  # where uv1 came from (docs/cooker.md)
    page: np.ndarray  # (V,) lightmap page of each vertex
    triangle_entry: np.ndarray  # (T,) manifest mesh entry of each (material-sorted) triangle
    # a fixed resolution's brute-force packings: (seconds, density reached over the fast placement's best)
    brute_force: tuple = (0.0, 1.0)
    # (the packing's padding, texels that footprints shared at padding 0 when that made it 1)
    padding: tuple = (0, 0)

    @property
    def pages(self) -> int:
        return int(self.page.max(initial=0)) + 1


@dataclass(frozen=True)
class BakedLightmap:
    """Stage 3: SH visibility per lightmap texel."""

    key: str
    coefficients: np.ndarray  # (H, W, N^2) float32
    validity: np.ndarray  # (H, W)
    stats: dict  # BAKE_STATS and the seam mismatches
    rays_per_second: float  # 0 when the stage came from the cache
    sample_positions: np.ndarray | None = None  # (H, W, 3), kept for the indirect bake (unpaged only)
    sample_normals: np.ndarray | None = None
    charts: np.ndarray | None = None  # (H, W) the bake's chart of each texel, -1 beyond its gutters (unpaged only)


@dataclass(frozen=True)
class CompressedVisibility:
    """Stage 4 (optional): the PCA of the baked visibility."""

    mean: np.ndarray
    basis: np.ndarray
    weights: np.ndarray
    report: dict  # captured variance and reconstruction RMSE


def _import_stage(manifest: Manifest, cache: StageCache, hashes: dict, external: dict,
                  plan: ScenePlan | None = None) -> ImportedMesh:
    """`external`: the files each mesh file reads besides itself (glTF buffers), whose
    content hashes are part of the key; `plan`: the material list and what each glTF entry
    uses (materials.py)."""
    plan = plan_scene(manifest) if plan is None else plan
    meshes = []
    for entry, gltf in zip(manifest.meshes, plan.entries):
        record = {"file": hashes.get(str(entry.file)) if entry.file else None, "primitive": entry.primitive,
                  "size": entry.size, "material": gltf.key() if gltf is not None and entry.material is None
                  else plan.index[entry.material], "translation": entry.translation,
                  "rotation": entry.rotation, "scale": entry.scale}
        if external.get(entry.file):
            record["external"] = [hashes[str(path)] for path in external[entry.file]]
        meshes.append(record)
    key = cache.key("import", {"meshes": meshes})
    cached = cache.load("import", key)
    if cached is not None:
        return ImportedMesh.from_arrays(key, cached)
    parts, material_ids, entry_ids, repaired = [], [], [], {}
    for number, loaded in enumerate(_loaded_entries(manifest, plan)):
        entry, gltf = manifest.meshes[number], plan.entries[number]
        for mesh, uv0, tangents in loaded:
            parts.append((mesh, uv0, tangents))
            entry_ids.append(number)
            material_ids.append(gltf.materials[mesh.material] if gltf is not None else plan.index[entry.material])
            if mesh.repaired_normals:
                repaired[entry.file] = repaired.get(entry.file, 0) + mesh.repaired_normals
    if repaired:
        warnings.warn(f"{next(iter(repaired))}: {sum(repaired.values()):,} vertex normals of zero length "
                      f"(in {', '.join(Path(str(f)).name for f in repaired)}) were recomputed as crease-angle "
                      "normals", UserWarning, stacklevel=2)
    check_extent(np.concatenate([m.positions for m, _, _ in parts]), str(manifest.path))
    offsets = np.cumsum([0] + [len(m.positions) for m, _, _ in parts])
    have_uv1 = all(m.uv1 is not None for m, _, _ in parts)
    data = {
        "positions": np.concatenate([m.positions for m, _, _ in parts]),
        "normals": np.concatenate([m.normals for m, _, _ in parts]),
        "uv0": np.concatenate([uv0 for _, uv0, _ in parts]),
        "uv1": np.concatenate([m.uv1 for m, _, _ in parts]) if have_uv1 else np.zeros((0, 2)),
        "tangents": np.concatenate([t for _, _, t in parts]),
        "indices": np.concatenate([m.indices + o for (m, _, _), o in zip(parts, offsets)]),
        "material": np.concatenate([np.full(len(m.indices), i) for (m, _, _), i in zip(parts, material_ids)]),
        "entry": np.concatenate([np.full(len(m.indices), e) for (m, _, _), e in zip(parts, entry_ids)]),
        "degenerate": np.array(sum(m.degenerate_triangles for m, _, _ in parts)),
    }
    cache.store("import", key, data)
    return ImportedMesh.from_arrays(key, data)


def _loaded_entries(manifest: Manifest, plan: ScenePlan) -> list[list]:
    """Every manifest mesh loaded (world space, crease normals where it has none, tangents
    where it has none): per entry, its meshes as (MeshData, uv0, tangents). Entries load on
    threads, one group per glTF file (entries of one file share its reader) and one per
    primitive; most of the work is numpy over whole arrays, which lets other threads run
    (the generated 1M-triangle level's three files: 2.6 -> 1.4 s on 2 cores). The result
    does not depend on the threads, and the error raised is that of the first group, in
    entry order, that failed."""
    from concurrent.futures import ThreadPoolExecutor

    def load(number: int) -> list:
        entry, gltf = manifest.meshes[number], plan.entries[number]
        loaded = []
        for mesh in load_entry(entry, f"{manifest.path}: meshes[{number}] ({entry.primitive} primitive)", gltf):
            uv0 = mesh.uv0 if mesh.uv0 is not None else np.zeros((len(mesh.positions), 2))
            tangents = mesh.tangents if mesh.tangents is not None else compute_tangents(
                mesh.positions, mesh.normals, uv0, mesh.indices)
            loaded.append((mesh, uv0, tangents))
        return loaded

    groups: dict = {}
    for number, gltf in enumerate(plan.entries):
        groups.setdefault(id(gltf.reader) if gltf is not None else ("primitive", number), []).append(number)
    results: list = [None] * len(plan.entries)
    with ThreadPoolExecutor(max_workers=max(1, min(len(groups), os.cpu_count() or 1))) as pool:
        futures = [(numbers, pool.submit(lambda numbers: [load(n) for n in numbers], numbers))
                   for numbers in groups.values()]
        for numbers, future in futures:
            for number, loaded in zip(numbers, future.result()):
                results[number] = loaded
    _release_free_heap()
    return results


def _release_free_heap() -> None:
    """Give the C heap's free memory back to the system (glibc's malloc_trim). Each loading
    thread allocates from a malloc arena of its own, and glibc keeps what an arena frees:
    without this the 1M-triangle level's import left some 270 MiB resident that no later
    stage reused (peak RSS 1.09 -> 1.36 GiB). Elsewhere than glibc there is nothing to call."""
    import ctypes

    try:
        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):
        pass


def _texture_list(materials: list[Material], shared_from: int) -> tuple[list, dict]:
    """([(source, kind)] in bundle order, {(material index, slot): texture index}): every
    texture of every material, in material order; from material `shared_from` on (the glTF
    materials) an image used again with the same kind is one texture."""
    textures, slots, seen = [], {}, {}
    for number, material in enumerate(materials):
        for slot, source in (("albedo", material.albedo_texture), ("normal", material.normal_texture)):
            if source is None:
                continue
            if number >= shared_from and (source, slot) in seen:
                slots[(number, slot)] = seen[(source, slot)]
                continue
            slots[(number, slot)] = len(textures)
            if number >= shared_from:
                seen[(source, slot)] = len(textures)
            textures.append((source, slot))
    return textures, slots


def estimated_texture_bytes(manifest: Manifest, plan: ScenePlan | None = None) -> int:
    """Decoded RGBA8 plus mips of every material texture (the manifest's, and the glTF
    files' when `plan` is given), at the size its image's header declares (nothing is
    decoded) or its generator's size."""
    materials = list(manifest.materials.values()) if plan is None else plan.materials
    shared_from = len(materials) if plan is None else plan.manifest_count
    return sum(texture_bytes(source) for source, _ in _texture_list(materials, shared_from)[0])


def _check_pages_and_disk(width: int, height: int, pages: int, manifest: Manifest, cache: StageCache, where: str):
    """A lightmap of `pages` pages of width x height against the bundle's page limit, and its
    bake's stage-cache entries (float32 coefficients and validity, page by page) against the
    free space of the cache's disk: both refused before anything is baked."""
    if pages > fmt.MAX_LIGHTMAP_PAGES:
        raise CookError(f"{where}: the lightmap needs about {pages:,} pages of {width}x{height}, more than a "
                        f"bundle's {fmt.MAX_LIGHTMAP_PAGES:,}; lower lightmap.texels_per_metre")
    needed = pages * width * height * (4 * manifest.visibility_order ** 2 + 1)
    folder = cache.directory
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    free = shutil.disk_usage(folder).free
    if needed > free:
        raise CookError(f"{where}: the bake's stage-cache entries need about {needed / 2**30:.1f} GiB, more than "
                        f"the {free / 2**30:.1f} GiB free in {folder}; lower lightmap.texels_per_metre or "
                        "lightmap.resolution, or give --cache-dir on a larger disk")


def _check_memory(width, height, manifest: Manifest, where: str, textures: int = 0, pages: int = 1,
                  triangles: int = 0):
    """The bake (when width x height > 0; `pages` pages of that size, over `triangles`) and
    the textures, which are built while the baked visibility is still held, against the
    available memory."""
    bake = estimated_bake_bytes(width, height, manifest.visibility_order, manifest.baker.get("supersamples", 1),
                                pages, manifest.pca_components, triangles) if width * height else 0
    needed = bake + textures
    available = available_memory()
    if needed > 0.8 * available:
        also = f" (with {textures / 2**30:.1f} GiB of textures)" if textures else ""
        if bake:
            size = f"{width}x{height}" if pages == 1 else f"{pages}-page {width}x{height}"
            raise CookError(f"{where}: a {size} lightmap at order {manifest.visibility_order} needs about "
                            f"{needed / 2**30:.1f} GiB{also}, more than the {available / 2**30:.1f} GiB available; "
                            "lower lightmap.texels_per_metre or lightmap.resolution")
        raise CookError(f"{where}: the textures need about {needed / 2**30:.1f} GiB, more than the "
                        f"{available / 2**30:.1f} GiB available; use smaller textures")


def _unwrap_stage(manifest: Manifest, cache: StageCache, imported: ImportedMesh, quiet: bool,
                  textures: int = 0, workers: int = 1) -> UnwrappedMesh:
    """Lightmap UVs (unwrap.py): charts per mesh entry, each cached by the entry's own
    vertices and triangles (stage "charts"), then one packing of them all (stage "unwrap"),
    whose density search for a fixed resolution packs `workers` densities at once."""
    from tqdm import tqdm

    scales = [entry.lightmap_scale for entry in manifest.meshes]
    key = cache.key("unwrap", {"import": imported.key, "density": manifest.texels_per_metre,
                               "resolution": manifest.resolution, "padding": manifest.padding,
                               "uv_source": manifest.uv_source, "scales": scales, "packing": manifest.packing,
                               "max_page_size": manifest.max_page_size, "part_triangles": unwrap.PART_TRIANGLES})
    data = cache.load("unwrap", key)
    if data is None:
        positions, indices = imported.positions, imported.indices
        if manifest.texels_per_metre is not None:
            p = positions[indices]
            area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
            side = int(np.sqrt(area / 0.5) * manifest.texels_per_metre) + 1  # xatlas packs ~50% or better
            page_side = min(side, manifest.max_page_size)
            # the pages and the cache's bytes are refused only when even a full packing needs them,
            # the memory when a packing of half the page might (running out of it is not a clean error)
            least_pages = max(1, -(-int(area * manifest.texels_per_metre ** 2) // (page_side * page_side)))
            _check_pages_and_disk(page_side, page_side, least_pages, manifest, cache, str(manifest.path))
            _check_memory(page_side, page_side, manifest, str(manifest.path), textures,
                          pages=-(-side * side // (page_side * page_side)), triangles=len(indices))
        with tqdm(total=len(indices), unit="tri", desc="unwrap", disable=quiet, leave=False) as bar:
            def chart_cache(vertices, triangles, texels_per_unit, max_chart_texels, compute):
                chart_key = cache.key("charts", {
                    "mesh": arrays_digest("charts", "mesh", {"positions": positions[vertices],
                                                             "normals": imported.normals[vertices],
                                                             "triangles": triangles}),
                    "texels_per_unit": texels_per_unit, "padding": manifest.padding,
                    "part_triangles": unwrap.PART_TRIANGLES, "planar_part_triangles": unwrap.PLANAR_PART_TRIANGLES,
                    "max_chart_texels": max_chart_texels})
                cached = cache.load("charts", chart_key)
                if cached is not None:
                    charts = unwrap.Charts(cached["vertex_map"], cached["indices"], cached["layout"],
                                           int(cached["charts"]))
                else:
                    charts = compute()
                    cache.store("charts", chart_key, {"vertex_map": charts.vertex_map, "indices": charts.indices,
                                                      "layout": charts.layout, "charts": np.array(charts.charts)})
                bar.update(len(triangles))
                return charts

            unwrapped = unwrap.lightmap_uvs(
                positions, imported.normals, indices, imported.uv1, uv_source=manifest.uv_source,
                density=manifest.texels_per_metre, resolution=manifest.resolution, padding=manifest.padding,
                where=str(manifest.path), entries=imported.entry, scales=scales,
                tight=manifest.packing == "tight", max_page_size=manifest.max_page_size, chart_cache=chart_cache,
                workers=workers)
            bar.update(len(indices) - bar.n)
        pages = unwrapped.page if unwrapped.page is not None else np.zeros(len(unwrapped.uv1), np.int64)
        data = {"vertex_map": unwrapped.vertex_map, "indices": unwrapped.indices, "uv1": unwrapped.uv1,
                "page": pages, "resolution": np.array(unwrapped.resolution), "source": np.array(unwrapped.source),
                "brute_force": np.array([unwrapped.brute_force_seconds, unwrapped.brute_force_gain]),
                "padding": np.array([unwrapped.padding if unwrapped.source == "xatlas" else manifest.padding,
                                     unwrapped.shared_unpadded])}
        cache.store("unwrap", key, data)
    vertex_map = data["vertex_map"]
    order = np.argsort(imported.material, kind="stable")
    return UnwrappedMesh(key=key, positions=imported.positions[vertex_map], normals=imported.normals[vertex_map],
                         tangents=imported.tangents[vertex_map], uv0=imported.uv0[vertex_map], uv1=data["uv1"],
                         indices=data["indices"][order], triangle_material=imported.material[order],
                         resolution=tuple(int(v) for v in data["resolution"]), uv_source=str(data["source"]),
                         page=data["page"], triangle_entry=imported.entry[order],
                         brute_force=tuple(float(v) for v in data.get("brute_force", (0.0, 1.0))),
                         padding=tuple(int(v) for v in data.get("padding", (manifest.padding, 0))))


BAKE_STATS = ("covered_texels", "valid_texels", "invalid_texels", "unfilled_texels", "samples", "pushed_samples",
              "occlusion_rays", "classification_rays", "placement_rays", "degenerate_uv_triangles", "nan_triangles",
              "seam_edges", "seam_constraints", "shared_footprint_texels")


class _PageResults:
    """Per-page bake results gathered into one: validity (P, H, W), counts summed, seam
    mismatch the worst page's, the occlusion rate over every page. One page's coefficients
    are the baker's own array; a paged lightmap's go to the stage cache as each page's bake
    ends (stage "bake_page", with the page's validity and statistics) and come back as a
    PagedArray that reads them a page at a time, so the level's pages are never in memory
    together, and an interrupted cook bakes only the pages it had not finished. Pages may
    come in any order (a cluster's workers finish as they do): each is kept at its number."""

    def __init__(self, pages: int, cache: StageCache | None = None, key: str = ""):
        self.pages, self.cache, self.key = pages, cache, key
        self.coefficients, self.validity, self.page_shape, self.dtype = None, None, None, None
        self.stats = [None] * pages
        self.samples = {}

    def cached(self, page: int) -> dict | None:
        """A page stored by an earlier cook of the same bake (one that was interrupted)."""
        if self.pages == 1:
            return None
        data = self.cache.load("bake_page", _page_key(self.cache, self.key, page), counted=False)
        if data is not None:
            data["stats"] = from_json_array(data["stats"])
        return data

    def resume(self, page: int) -> bool:
        """Whether the page was baked by an earlier cook that stopped before the last page
        (and is added from the cache): if not, it is still to bake."""
        stored = self.cached(page)
        if stored is not None:
            self.add(page, stored, stored=True)
        return stored is not None

    def add(self, page: int, result: dict, stored: bool = False) -> None:
        coefficients, validity = result.pop("coefficients"), result.pop("validity")
        self.stats[page] = result["stats"]
        if self.pages == 1:  # the baker's own array (it hands it over without a copy): keep it
            self.coefficients, self.validity = coefficients[None], validity[None]
            self.samples = {name: result[name] for name in SAMPLE_ARRAYS if name in result}
            return
        if not stored:
            stats = {name: result["stats"][name] for name in
                     (*BAKE_STATS, "seam_mismatch_before", "seam_mismatch_after", "occlusion_seconds")}
            self.cache.store("bake_page", _page_key(self.cache, self.key, page),
                             {"coefficients": coefficients, "validity": validity, "stats": json_array(stats)})
        if self.validity is None:
            self.validity = np.empty((self.pages, *validity.shape), bool)
            self.page_shape, self.dtype = coefficients.shape, coefficients.dtype
        self.validity[page] = validity

    def merged(self) -> dict:
        if self.pages == 1:
            return {"coefficients": self.coefficients[0], "validity": self.validity[0], "stats": self.stats[0],
                    **self.samples}
        stats = {name: sum(int(s[name]) for s in self.stats) for name in BAKE_STATS}
        stats["page_covered_texels"] = [int(s["covered_texels"]) for s in self.stats]
        for name in ("seam_mismatch_before", "seam_mismatch_after"):
            stats[name] = max(float(s[name]) for s in self.stats)
        seconds = sum(float(s["occlusion_seconds"]) for s in self.stats)
        stats["occlusion_rays_per_second"] = stats["occlusion_rays"] / seconds if seconds > 0 else 0.0
        return {"coefficients": _cached_pages(self.cache, self.key, self.pages, self.page_shape, self.dtype),
                "validity": self.validity, "stats": stats}


def _page_key(cache: StageCache, key: str, page: int) -> str:
    """The cache key of page `page` of the bake `key`."""
    return cache.key("bake_page", {"bake": key, "page": page})


def _cached_pages(cache: StageCache, key: str, pages: int, page_shape: tuple, dtype) -> PagedArray:
    """A paged bake's coefficients as stored page by page in the cache."""
    keys = [_page_key(cache, key, page) for page in range(pages)]
    return PagedArray(pages, page_shape, dtype, lambda page: cache.reload("bake_page", keys[page])["coefficients"])


def _bake_stage(manifest: Manifest, cache: StageCache, unwrapped: UnwrappedMesh, jobs: int,
                quiet: bool, textures: int = 0, cancel=None, scheduler: str | None = None,
                pages: int | None = None) -> BakedLightmap:
    """One bake per lightmap page (its triangles rasterised and stitched, every triangle
    occluding), here or, with `scheduler`, as one task per page on a Dask cluster
    (distributed.py): the same calls, so the same bytes. `pages`: bake only the first so
    many (a representation set's, the rest of the scene on a page of its own that only
    occludes)."""
    from tqdm import tqdm

    from .distributed import bake_page, prebuilt_scene

    samples = manifest.indirect_bounces > 0 and pages is None and unwrapped.pages == 1
    key = cache.key("bake", {"unwrap": unwrapped.key, "order": manifest.visibility_order,
                             "rays": manifest.rays_per_texel, "seed": manifest.seed, "baker": manifest.baker,
                             "noise_tolerance": manifest.noise_tolerance, "pages": pages,
                             **({"samples": True} if samples else {})})
    cached = cache.load("bake", key)
    if cached is not None and "coefficients" not in cached:  # paged: every page's entry must be there too
        pages_held, layout = _PageResults(len(cached["validity"]), cache, key), None
        for page in range(pages_held.pages):
            stored = pages_held.cached(page)  # read (and checked) one at a time
            if stored is None:
                layout = None
                break
            layout = stored["coefficients"].shape, stored["coefficients"].dtype
            del stored
        if layout is None:  # a page's entry is missing or damaged: bake again (reusing the pages that are there)
            cache.hits.remove("bake")
            cache.misses.append("bake")
            cached = None
        else:
            cached["coefficients"] = _cached_pages(cache, key, pages_held.pages, *layout)
    if cached is not None:
        return BakedLightmap(key=key, coefficients=cached["coefficients"], validity=cached["validity"],
                             stats=from_json_array(cached["stats"]), rays_per_second=0.0,
                             sample_positions=cached.get("sample_positions"),
                             sample_normals=cached.get("sample_normals"), charts=cached.get("charts"))
    width, height = unwrapped.resolution
    paged = unwrapped.pages > 1
    pages = unwrapped.pages if pages is None else pages
    _check_pages_and_disk(width, height, pages, manifest, cache, str(manifest.path))
    _check_memory(width, height, manifest, str(manifest.path), textures, pages=pages,
                  triangles=len(unwrapped.indices))
    scene = {"positions": unwrapped.positions.astype(np.float32), "normals": unwrapped.normals.astype(np.float32),
             "uv1": unwrapped.uv1.astype(np.float32), "indices": unwrapped.indices.astype(np.uint32),
             "triangle_pages": unwrapped.page[unwrapped.indices[:, 0]].astype(np.uint32) if paged else None}
    settings = dict(lightmap_size=(width, height), order=manifest.visibility_order,
                    rays_per_texel=manifest.rays_per_texel, seed=manifest.seed, threads=jobs, **manifest.baker)
    if manifest.rays_auto:
        settings["noise_tolerance"] = manifest.noise_tolerance
    if scheduler is not None:
        from .distributed import bake_pages

        gathered = _PageResults(pages, cache, key)
        wanted = [page for page in range(pages) if not gathered.resume(page)]
        with tqdm(total=pages, initial=pages - len(wanted), unit="page", desc=f"bake on {scheduler}", disable=quiet,
                  leave=False) as bar:
            def arrived(page: int, result: dict) -> None:
                gathered.add(page, result)  # to the cache now: the client holds one page at a time
                bar.update(1)

            if wanted:  # (every page cached: no cluster to start)
                bake_pages(scheduler, scene, settings, wanted, arrived, cancel=cancel, samples=samples)
        return _stored_bake(cache, key, gathered.merged())
    gathered = _PageResults(pages, cache, key)
    prebuilt = None  # with several pages, the Embree scene every page traces, built once
    with tqdm(total=2 * width * height * pages, unit="texel", unit_scale=True, desc="bake", disable=quiet,
              leave=False) as bar:
        for page in range(pages):
            def progress(done, total, phase, first=2 * width * height * page):
                if cancel is not None:
                    cancel()  # raising here cancels the bake (prt.baker)
                bar.set_postfix_str(phase if pages == 1 else f"page {page + 1}/{pages}: {phase}", refresh=False)
                bar.update(first + done - bar.n)

            if gathered.resume(page):
                bar.update(2 * width * height * (page + 1) - bar.n)
                continue
            if prebuilt is None and pages > 1:
                prebuilt = prebuilt_scene(scene, settings)
            # a Dask worker's call, here
            gathered.add(page, bake_page(scene, settings, page, progress, samples, prebuilt=prebuilt))
    return _stored_bake(cache, key, gathered.merged())


def _warn_shared_footprints(manifest: Manifest, unwrapped: UnwrappedMesh, baked: BakedLightmap) -> None:
    """A texel in the bilinear footprints of two charts (the texels lookups inside a chart's
    triangles read) gives lookups near one chart's edge the other chart's visibility: a
    shadow edge or a light leak along the chart's border. The unwrap keeps footprints apart
    (it checks its padding-0 packings: unwrap.shared_footprint_texels); authored TEXCOORD_1
    may not, and an atlas scaled into a fixed resolution may not either."""
    shared = int(baked.stats.get("shared_footprint_texels", 0))
    if not shared:
        return
    if unwrapped.uv_source == "texcoord1":
        advice = ("TEXCOORD_1 needs gutters of 2 texels between its charts at this resolution: use "
                  "lightmap.uv_source = \"unwrap\", or a lower texel density")
    else:
        advice = "raise lightmap.padding, or the lightmap's resolution"
    warnings.warn(f"{manifest.path}: {shared:,} lightmap texels lie in the bilinear footprints of two charts, so "
                  f"lookups near those charts' edges read each other's visibility; {advice}", UserWarning, stacklevel=3)


def _stored_bake(cache: StageCache, key: str, result: dict) -> BakedLightmap:
    """The bake's record, cached: its coefficients, validity and the statistics kept."""
    stats = {name: int(result["stats"][name]) for name in BAKE_STATS}
    stats["seam_mismatch_before"] = float(result["stats"]["seam_mismatch_before"])
    stats["seam_mismatch_after"] = float(result["stats"]["seam_mismatch_after"])
    if "page_covered_texels" in result["stats"]:
        stats["page_covered_texels"] = [int(texels) for texels in result["stats"]["page_covered_texels"]]
    samples = {name: result[name] for name in SAMPLE_ARRAYS if name in result}
    # a paged bake's coefficients are in its pages' entries already
    coefficients = {} if isinstance(result["coefficients"], PagedArray) else {"coefficients": result["coefficients"]}
    cache.store("bake", key, {**coefficients, "validity": result["validity"], "stats": json_array(stats), **samples})
    return BakedLightmap(key=key, coefficients=result["coefficients"], validity=result["validity"],
                         stats=from_json_array(json_array(stats)),
                         rays_per_second=result["stats"]["occlusion_rays_per_second"], **samples)


def _pca_stage(manifest: Manifest, cache: StageCache, baked: BakedLightmap) -> CompressedVisibility | None:
    if manifest.pca_components == 0:
        return None
    key = cache.key("pca", {"bake": baked.key, "order": manifest.visibility_order,
                            "components": manifest.pca_components})
    data = cache.load("pca", key)
    if data is None:
        result = visibility_pca(baked.coefficients, baked.validity, manifest.pca_components,
                                weights_dtype=np.float16)  # the bundle's precision: no float64 copy of the level
        data = {"mean": result.mean, "basis": result.basis, "weights": result.weights,
                "report": json_array({"captured_variance": result.captured_variance,
                                      "reconstruction_rmse": result.reconstruction_rmse})}
        cache.store("pca", key, data)
    return CompressedVisibility(mean=data["mean"], basis=data["basis"], weights=data["weights"],
                                report=from_json_array(data["report"]))


def _selection_stage(manifest: Manifest, cache: StageCache, unwrapped: UnwrappedMesh, baked: BakedLightmap,
                     hashes: dict) -> tuple[Manifest, BakedLightmap, dict | None]:
    """With `order = "auto"` or `pca_components = "auto"`: the representation chosen on the
    reference bake (selection.py), the manifest with that order and PCA size, and the bake
    cut to that order (the SH projection of each coefficient does not depend on the others,
    so the cut is the bake at the lower order from the same rays)."""
    if not manifest.selects:
        return manifest, baked, None
    from . import selection

    probes = {str(probe): hashes.get(str(probe)) for probe in manifest.selection["probes"]}
    from .frame_cost import load_model

    key = cache.key("selection", {"bake": baked.key, "unwrap": unwrapped.key, "settings": manifest.settings(),
                                  "probes": probes, "frame_cost": load_model(manifest.selection.get("frame_cost"))})
    cached = cache.load("selection", key)
    if cached is not None:
        report = from_json_array(cached["report"])
        order, components = int(cached["order"]), int(cached["components"])
    else:
        width, height = unwrapped.resolution
        count = baked.coefficients.shape[-1]
        scales = [entry.lightmap_scale for entry in manifest.meshes]
        coefficients = baked.coefficients  # a PagedArray is (P, H, W, C) already, and read a page at a time
        if not isinstance(coefficients, PagedArray):
            coefficients = coefficients.reshape(-1, height, width, count)
        choice = selection.select(
            coefficients=coefficients,
            validity=baked.validity.reshape(-1, height, width), positions=unwrapped.positions,
            normals=unwrapped.normals, uv1=unwrapped.uv1, page=unwrapped.page, indices=unwrapped.indices,
            triangle_entry=unwrapped.triangle_entry, entries=manifest.meshes,
            texel_weights=selection.texel_weights(unwrapped.positions, unwrapped.indices, unwrapped.triangle_entry,
                                                  scales),
            order_auto=manifest.order_auto, pca_auto=manifest.pca_auto, fixed_order=manifest.visibility_order,
            budget=manifest.error_budget, storage_dtype=np.float16 if manifest.storage == "float16" else np.float32,
            selection=manifest.selection, seed=manifest.seed, cpca_auto=manifest.cpca_auto)
        report, order, components = choice.report, choice.order, choice.pca_components
        cache.store("selection", key, {"report": json_array(report), "order": np.array(order),
                                       "components": np.array(components)})
    chosen = dataclasses.replace(manifest, visibility_order=order, pca_components=components,
                                 store_raw=components == 0)
    if order * order != baked.coefficients.shape[-1]:
        baked = dataclasses.replace(baked, coefficients=_cut(baked.coefficients, order),
                                    key=cache.key("cut", {"bake": baked.key, "order": order}))
    return chosen, baked, report


def _cut(coefficients, order: int):
    """A bake's coefficients cut to `order` (its first order² of each texel; a PagedArray's
    pages cut as each is read)."""
    count = order * order
    if isinstance(coefficients, PagedArray):
        return coefficients.map(lambda page: np.ascontiguousarray(page[..., :count]),
                                (*coefficients.page_shape[:-1], count), coefficients.dtype)
    return np.ascontiguousarray(coefficients[..., :count])


@dataclass
class CookedSets:
    """The representation sets of a per-mesh cook (mesh_sets.py), with their geometry."""

    sets: list            # RepresentationSet per set
    summaries: list       # mesh_sets.set_summary per set
    geometry: object      # mesh_sets.SetGeometry of every set, set after set
    submeshes: list       # (first triangle, count, material, set)
    bakes: list           # each set bake's statistics
    rays_traced: int      # by the sets' bakes (beside the reference bake's)


def _sets_stage(manifest: Manifest, cache: StageCache, imported: ImportedMesh, scene: UnwrappedMesh,
                reference: BakedLightmap, selected: dict, jobs: int, quiet: bool, textures: int, cancel,
                scheduler) -> CookedSets:
    """Each set of mesh_sets.plan_sets cooked as a lightmap of its own: its meshes' charts
    packed at the scene's density, baked at its order with the whole scene occluding, and
    PCA-compressed when it is a PCA set. A lone set of every mesh keeps the scene's lightmap
    and its reference bake (cut to the set's order), as a one-representation cook would."""
    from . import mesh_sets
    from .selection import mesh_label

    dtype = np.float16 if manifest.storage == "float16" else np.float32
    density = manifest.texels_per_metre
    if density is None:  # an explicit resolution or authored UVs: the density the scene's lightmap has
        density = unwrap.achieved_density(scene.positions, scene.indices, scene.uv1, scene.resolution,
                                          scene.triangle_entry, [entry.lightmap_scale for entry in manifest.meshes])
    present = set(int(n) for n in np.unique(imported.entry))
    overrides = {number: entry.visibility for number, entry in enumerate(manifest.meshes) if entry.visibility}
    plans = mesh_sets.plan_sets(selected, len(manifest.meshes), present, overrides)
    sets, summaries, pieces, bakes, rays = [], [], [], [], 0
    for plan in plans:
        triangles = np.flatnonzero(np.isin(imported.entry, plan.entries))
        if plan.kind == "none":
            representation = RepresentationSet("none")
            pieces.append(mesh_sets.unlit_geometry(imported, triangles))
        elif len(plans) == 1 and plan.order ** 2 <= reference.coefficients.shape[-1]:
            width, height = scene.resolution
            cut = BakedLightmap(key=cache.key("cut", {"bake": reference.key, "order": plan.order}),
                                coefficients=_cut(reference.coefficients, plan.order), validity=reference.validity,
                                stats=reference.stats, rays_per_second=0.0)
            representation = _set_representation(cache, plan, cut, width, height, dtype)
            pieces.append(mesh_sets.SetGeometry(
                positions=scene.positions, normals=scene.normals, tangents=scene.tangents, uv0=scene.uv0,
                uv1=scene.uv1, page=scene.page, indices=scene.indices, triangle_material=scene.triangle_material))
            bakes.append(reference.stats)
        else:
            own = dataclasses.replace(
                imported, key=cache.key("subset", {"import": imported.key, "entries": plan.entries}),
                indices=imported.indices[triangles], material=imported.material[triangles],
                entry=imported.entry[triangles], uv1=None)
            set_manifest = dataclasses.replace(manifest, uv_source="unwrap", texels_per_metre=density,
                                               resolution=None, visibility_order=plan.order,
                                               pca_components=plan.components)
            unwrapped = _unwrap_stage(set_manifest, cache, own, quiet, textures)
            baked = _bake_stage(set_manifest, cache, _with_occluders(cache, unwrapped, imported, triangles), jobs,
                                quiet, textures, cancel, scheduler, pages=unwrapped.pages)
            width, height = unwrapped.resolution
            representation = _set_representation(cache, plan, baked, width, height, dtype)
            pieces.append(mesh_sets.SetGeometry(
                positions=unwrapped.positions, normals=unwrapped.normals, tangents=unwrapped.tangents,
                uv0=unwrapped.uv0, uv1=unwrapped.uv1, page=unwrapped.page, indices=unwrapped.indices,
                triangle_material=unwrapped.triangle_material))
            bakes.append(baked.stats)
            if baked.rays_per_second:
                rays += sum(int(baked.stats.get(k, 0)) for k in ("occlusion_rays", "classification_rays",
                                                                  "placement_rays"))
        sets.append(representation)
        summaries.append(mesh_sets.set_summary(plan, representation, manifest.meshes, mesh_label,
                                               np.dtype(dtype).itemsize))
    geometry, submeshes = mesh_sets.merged_geometry(pieces)
    return CookedSets(sets, summaries, geometry, submeshes, bakes, rays)


def _vertex_sets_stage(manifest: Manifest, cache: StageCache, imported: ImportedMesh, unwrapped: UnwrappedMesh,
                       baked: BakedLightmap, vertex_triangles: np.ndarray, vertex_bake) -> CookedSets:
    """The lightmap (raw or PCA, as the manifest stores it) and the vertex set of the
    triangles stored at their vertices (vertex_sets.py): two representation sets, lightmap
    first; a mesh split between them is named by both. `vertex_bake()` gives the vertex
    bake (vertex_sets.bake_vertices' result, baked in the background since the import), so
    this stage's time is what that bake adds to the cook, not its own."""
    from . import mesh_sets
    from .selection import mesh_label

    dtype = np.float16 if manifest.storage == "float16" else np.float32
    lightmap_entries = tuple(sorted(set(int(n) for n in np.unique(unwrapped.triangle_entry))))
    vertex_entries = tuple(sorted(set(int(n) for n in np.unique(imported.entry[vertex_triangles]))))
    kind = "pca" if manifest.pca_components else "raw"
    plans = [mesh_sets.SetPlan(kind, manifest.visibility_order, manifest.pca_components, lightmap_entries),
             mesh_sets.SetPlan("vertex", vertex_sets.vertex_order(manifest), 0, vertex_entries)]
    width, height = unwrapped.resolution
    pieces = [mesh_sets.SetGeometry(
        positions=unwrapped.positions, normals=unwrapped.normals, tangents=unwrapped.tangents, uv0=unwrapped.uv0,
        uv1=unwrapped.uv1, page=unwrapped.page, indices=unwrapped.indices,
        triangle_material=unwrapped.triangle_material), mesh_sets.unlit_geometry(imported, vertex_triangles)]
    lightmap = _set_representation(cache, plans[0], baked, width, height, dtype)
    vertices, vertex_stats = vertex_bake()
    vertices.first_vertex = len(pieces[0].positions)  # the vertex set's vertices follow the lightmap's
    sets = [lightmap, vertices]
    summaries = [mesh_sets.set_summary(plan, item, manifest.meshes, mesh_label, np.dtype(dtype).itemsize)
                 for plan, item in zip(plans, sets)]
    geometry, submeshes = mesh_sets.merged_geometry(pieces)
    return CookedSets(sets, summaries, geometry, submeshes, [baked.stats, vertex_stats],
                      vertex_stats["occlusion_rays"])


def _set_representation(cache: StageCache, plan, baked: BakedLightmap, width: int, height: int,
                        dtype) -> RepresentationSet:
    """A set's bake as stored: raw in the storage precision, or its own PCA or CPCA (cached).
    A paged bake's pages are read one at a time: as the bundle is written, or by each pass
    of the compression."""
    validity = baked.validity.reshape(-1, height, width).astype(bool)
    coefficients = baked.coefficients
    if not isinstance(coefficients, PagedArray):
        coefficients = coefficients.reshape(-1, height, width, plan.order ** 2)
    elif coefficients.shape != (*validity.shape, plan.order ** 2):
        raise CookError(f"a paged bake of {coefficients.shape} for a set of order {plan.order} over "
                        f"{validity.shape}")
    if plan.kind == "raw":
        return RepresentationSet("raw", plan.order, validity, visibility=coefficients.astype(dtype))
    if plan.kind == "cpca":
        return _set_cpca(cache, plan, baked, coefficients, validity)
    key = cache.key("set_pca", {"bake": baked.key, "components": plan.components})
    data = cache.load("set_pca", key)
    if data is None:
        result = visibility_pca(coefficients, validity, plan.components, weights_dtype=np.float16)
        data = {"mean": result.mean, "basis": result.basis, "weights": result.weights}
        cache.store("set_pca", key, data)
    return RepresentationSet("pca", plan.order, validity, pca=PcaVisibility(
        data["mean"].astype(np.float32), data["basis"].astype(np.float32),
        data["weights"].astype(np.float16).reshape(validity.shape + (plan.components,))))


def _set_cpca(cache: StageCache, plan, baked: BakedLightmap, coefficients: np.ndarray,
              validity: np.ndarray) -> RepresentationSet:
    """A CPCA set's bake clustered and compressed (pca.visibility_cpca, cached)."""
    key = cache.key("set_cpca", {"bake": baked.key, "components": plan.components, "clusters": plan.clusters})
    data = cache.load("set_cpca", key)
    if data is None:
        result = visibility_cpca(coefficients, validity, plan.clusters, plan.components, weights_dtype=np.float16)
        data = {"means": result.means, "bases": result.bases, "weights": result.weights, "clusters": result.clusters}
        cache.store("set_cpca", key, data)
    return RepresentationSet("cpca", plan.order, validity, pca=ClusteredPcaVisibility(
        data["means"].astype(np.float32), data["bases"].astype(np.float32),
        data["weights"].astype(np.float16).reshape(validity.shape + (plan.components,)),
        data["clusters"].astype(np.uint8).reshape(validity.shape)))


def _with_occluders(cache: StageCache, unwrapped: UnwrappedMesh, imported: ImportedMesh,
                    triangles: np.ndarray) -> UnwrappedMesh:
    """A set's unwrapped triangles plus every other triangle of the scene on page P (the
    set's pages are 0..P-1), which the bake never rasterises but traces against."""
    others = np.ones(len(imported.indices), bool)
    others[triangles] = False
    others = np.flatnonzero(others)
    count = len(unwrapped.positions)
    occluder_page = np.full(len(imported.positions), unwrapped.pages, np.int64)
    return dataclasses.replace(
        unwrapped, key=cache.key("subset", {"unwrap": unwrapped.key, "occluders": imported.key,
                                            "triangles": int(len(triangles))}),
        positions=np.concatenate([unwrapped.positions, imported.positions]),
        normals=np.concatenate([unwrapped.normals, imported.normals]),
        uv1=np.concatenate([unwrapped.uv1, np.zeros((len(imported.positions), 2))]),
        page=np.concatenate([unwrapped.page, occluder_page]),
        indices=np.concatenate([unwrapped.indices, imported.indices[others] + count]))


def _textures_stage(plan: ScenePlan, cache, cancel=None) -> tuple[list, dict]:
    """Textures in material order; returns (textures, {(material index, slot): index})."""
    from ..bundle import Texture

    sources, slots = _texture_list(plan.materials, plan.manifest_count)
    textures = []
    for source, kind in sources:
        if cancel is not None:
            cancel()
        key = cache.key("texture", {"source": source_key(source), "kind": kind})
        cached = cache.load("texture", key)
        if cached is None:
            texture = build_texture(source, kind)
            cache.store("texture", key, {f"level{i}": level for i, level in enumerate(texture.levels)}
                        | {"format": np.array(texture.format)})
        else:
            levels = [cached[f"level{i}"] for i in range(len(cached) - 1)]
            texture = Texture(int(cached["format"]), levels)
        textures.append(texture)
    return textures, slots


def gltf_camera(plan: ScenePlan, positions: np.ndarray) -> dict | None:
    """The bundle's camera hint from the first glTF perspective camera: its eye, fov, and a
    target along its view direction at the distance of the scene's bounding-box centre."""
    if plan.camera is None:
        return None
    eye, forward = np.array(plan.camera["eye"]), np.array(plan.camera["forward"])
    low, high = positions.min(axis=0), positions.max(axis=0)
    distance = float(np.linalg.norm((low + high) / 2 - eye))
    if not distance > 1e-6:
        distance = max(float(np.linalg.norm(high - low)) / 2, 1.0)
    return {"eye": [float(v) for v in eye], "target": [float(v) for v in eye + forward * distance],
            "fov": float(plan.camera["fov"])}


def _indirect_stage(manifest: Manifest, unwrapped: UnwrappedMesh, baked: BakedLightmap, bundle: Bundle, jobs: int,
                    quiet: bool, cancel=None) -> tuple[np.ndarray | None, PcaVisibility | None, dict]:
    """[indirect]: the bounced-light transfer of the scene's one lightmap (prt.baker.bake_indirect)
    over the bundle's own materials: as float16 (H, W, 3, 9) for INDT, or PCA-compressed for
    INDM/INDB/INDW (indirect.pca_components), and its statistics."""
    from tqdm import tqdm

    from ..albedo import bundle_albedo
    from ..baker import bake_indirect

    if unwrapped.pages > 1:
        raise CookError(f"{manifest.path}: indirect: needs the scene on one lightmap page, and its charts fill "
                        f"{unwrapped.pages} pages of lightmap.max_page_size {manifest.max_page_size}: raise that, or "
                        f"lower the texel density")
    samples = {"sample_positions": baked.sample_positions, "sample_normals": baked.sample_normals,
               "validity": baked.validity.reshape(baked.sample_positions.shape[:2])}
    width, height = unwrapped.resolution
    with tqdm(total=(manifest.indirect_bounces + 1) * width * height, unit="texel", unit_scale=True, desc="indirect",
              disable=quiet, leave=False) as bar:
        def progress(done, total, phase):
            if cancel is not None:
                cancel()
            bar.update(done - bar.n)

        try:
            result = bake_indirect(bundle.positions, bundle.normals, bundle.uv1, bundle.indices, samples,
                                   bundle_albedo(bundle), rays_per_texel=manifest.indirect_rays,
                                   bounces=manifest.indirect_bounces, seed=manifest.seed, threads=jobs,
                                   progress=progress)
        except ValueError as error:
            raise CookError(f"{manifest.path}: indirect: {error}") from None
    stats = {"bounces": manifest.indirect_bounces, "rays_per_texel": manifest.indirect_rays,
             "rays": int(result["rays"]), "hits": int(result["hits"]), "unlit_hits": int(result["unlit_hits"])}
    transfer = dilated(result["transfer"].reshape(height, width, 27), samples["validity"], manifest.padding + 2,
                       None if baked.charts is None else baked.charts.reshape(height, width))
    if not manifest.indirect_components:
        return transfer.reshape(height, width, 3, 9).astype(np.float16), None, stats
    compressed = visibility_pca(transfer, samples["validity"], manifest.indirect_components, weights_dtype=np.float16)
    stats["pca"] = {"components": manifest.indirect_components,
                    "captured_variance": compressed.captured_variance[manifest.indirect_components - 1],
                    "rmse": compressed.reconstruction_rmse[manifest.indirect_components - 1]}
    return None, PcaVisibility(compressed.mean.astype(np.float32), compressed.basis.astype(np.float32),
                               compressed.weights.astype(np.float16, copy=False)), stats


def dilated(values: np.ndarray, valid: np.ndarray, rings: int, charts: np.ndarray | None = None) -> np.ndarray:
    """`values` (H, W, C) with each invalid texel within `rings` texels of a valid one set to
    the mean of its already-set 8-neighbours, ring by ring (so the renderer's bilinear lookup
    at a chart's edge does not fetch zeros from the gutter); the rest stay as they are. With
    `charts` (H, W: the bake's chart of each texel, its gutters included, -1 beyond), a texel
    of a chart takes only its chart's neighbours: charts whose footprints touch (padding 0)
    do not take each other's values."""
    values = values.astype(np.float64, copy=True)
    filled = valid.astype(bool).copy()
    height, width = filled.shape
    charts = np.full(filled.shape, -1) if charts is None else np.asarray(charts)
    padded_charts = np.pad(charts, 1, constant_values=-1)
    for _ in range(rings):
        total = np.zeros_like(values)
        count = np.zeros(filled.shape, np.int32)
        padded_values = np.pad(values * filled[..., None], ((1, 1), (1, 1), (0, 0)))
        padded_filled = np.pad(filled, 1)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                if dy or dx:
                    neighbour = padded_filled[1 + dy:1 + dy + height, 1 + dx:1 + dx + width] & (
                        (charts < 0) | (padded_charts[1 + dy:1 + dy + height, 1 + dx:1 + dx + width] == charts))
                    total += padded_values[1 + dy:1 + dy + height, 1 + dx:1 + dx + width] * neighbour[..., None]
                    count += neighbour
        ring = ~filled & (count > 0)
        if not ring.any():
            break
        values[ring] = total[ring] / count[ring][:, None]
        filled |= ring
    return values


def assemble_bundle(manifest: Manifest, unwrapped: UnwrappedMesh, baked: BakedLightmap,
                    compressed: CompressedVisibility | None, textures: list, slots: dict,
                    provenance: dict, plan: ScenePlan | None = None, camera: dict | None = None,
                    selected: dict | None = None) -> Bundle:
    """The Bundle of the cooked stages: materials and submeshes in the plan's order (the
    manifest's, then the glTF files'), visibility raw and/or PCA as the manifest stores it,
    and the metadata (settings, bake statistics, PCA report, camera hint: the manifest's, or
    `camera` from a glTF file, provenance; with glTF entries, the ignored glTF extensions
    and material inputs)."""
    plan = plan_scene(manifest) if plan is None else plan
    submeshes = []
    for index in range(len(plan.materials)):
        hits = np.flatnonzero(unwrapped.triangle_material == index)
        if len(hits):
            submeshes.append((int(hits[0]), int(len(hits)), index))
    dtype = np.float16 if manifest.storage == "float16" else np.float32
    metadata = _metadata(manifest, plan, unwrapped.uv_source, baked.stats, provenance, camera, selected)
    if compressed is not None:
        metadata["pca"] = compressed.report
    pca = None
    if compressed is not None:
        pca = PcaVisibility(compressed.mean.astype(np.float32), compressed.basis.astype(np.float32),
                            compressed.weights.astype(np.float16, copy=False))
    return Bundle(
        metadata=metadata,
        positions=unwrapped.positions.astype(np.float32), normals=unwrapped.normals.astype(np.float32),
        tangents=unwrapped.tangents.astype(np.float32), uv0=unwrapped.uv0.astype(np.float32),
        uv1=unwrapped.uv1.astype(np.float32), indices=unwrapped.indices.astype(np.uint32),
        submeshes=submesh_records(submeshes), materials=_materials(plan, slots),
        visibility_order=manifest.visibility_order, validity=baked.validity.astype(bool),
        visibility=baked.coefficients.astype(dtype) if manifest.store_raw else None, pca=pca, textures=textures,
        page=unwrapped.page.astype(np.uint16) if unwrapped.pages > 1 else None)


def assemble_sets_bundle(manifest: Manifest, cooked: CookedSets, reference: BakedLightmap, textures: list,
                         slots: dict, provenance: dict, plan: ScenePlan, camera: dict | None,
                         selected: dict) -> Bundle:
    """A per-mesh cook's bundle (format 1.2): the sets' geometry and lightmaps, submeshes by
    set and material; META as assemble_bundle's, the reference bake's statistics under
    "bake", and each set's under "representation_sets"."""
    metadata = _metadata(manifest, plan, "xatlas", reference.stats, provenance, camera, selected)
    metadata["representation_sets"] = [summary | {"bake": bake} for summary, bake in
                                       zip(cooked.summaries, _bakes_by_set(cooked))]
    geometry = cooked.geometry
    orders = [item.visibility_order for item in cooked.sets if item.kind != "none"]
    return Bundle(
        metadata=metadata,
        positions=geometry.positions.astype(np.float32), normals=geometry.normals.astype(np.float32),
        tangents=geometry.tangents.astype(np.float32), uv0=geometry.uv0.astype(np.float32),
        uv1=geometry.uv1.astype(np.float32), indices=geometry.indices.astype(np.uint32),
        submeshes=submesh_records(cooked.submeshes), materials=_materials(plan, slots),
        visibility_order=max(orders, default=0), validity=None, textures=textures,
        page=geometry.page.astype(np.uint16), representation_sets=cooked.sets)


def _bakes_by_set(cooked: CookedSets) -> list:
    """Each set's bake statistics, None for a set without texels."""
    bakes = iter(cooked.bakes)
    return [None if item.kind == "none" else next(bakes) for item in cooked.sets]


def _materials(plan: ScenePlan, slots: dict) -> np.ndarray:
    """The material records in the plan's order, with their texture slots."""
    materials = []
    for index, material in enumerate(plan.materials):
        materials.append(material_record(albedo=material.albedo, uv_scale=material.uv_scale,
                                         uv_offset=material.uv_offset,
                                         albedo_texture=slots.get((index, "albedo"), -1),
                                         normal_texture=slots.get((index, "normal"), -1),
                                         normal_strength=material.normal_strength))
    return np.array(materials, dtype=fmt.MATERIAL_RECORD)


def _metadata(manifest: Manifest, plan: ScenePlan, uv_source: str, bake_stats: dict, provenance: dict,
              camera: dict | None, selected: dict | None) -> dict:
    metadata = {
        "scene": manifest.name,
        "settings": manifest.settings(),
        "lightmap_uv_source": uv_source,
        "bake": bake_stats,
        "provenance": provenance,
    }
    if selected is not None:
        metadata["selection"] = selected
    if manifest.camera is not None:
        metadata["camera"] = manifest.camera
    elif camera is not None:
        metadata["camera"] = camera
    if plan.has_gltf:
        metadata["gltf"] = {"ignored_extensions": plan.ignored_extensions,
                            "ignored_material_inputs": plan.ignored_inputs}
    return metadata


def write_depfile(depfile: Path, output: Path, inputs: list[Path]) -> None:
    def escape(path: Path) -> str:
        return str(path).replace("\\", "\\\\").replace(" ", "\\ ").replace("#", "\\#").replace("$", "$$")

    text = f"{escape(output)}: " + " \\\n  ".join(escape(p) for p in inputs) + "\n"
    try:
        depfile.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(depfile, text)
    except OSError as error:
        raise CookError(f"{getattr(error, 'filename', None) or depfile}: cannot write the depfile "
                        f"({error.strerror or error})") from None


def _inputs(manifest: Manifest, manifest_path,
            plan: ScenePlan | None = None) -> tuple[dict[Path, str], dict[Path, list[Path]], list[Path]]:
    """({resolved input: what it is}, {mesh file: the external files it reads},
    [every path the depfile names: each input as given, the symlinks it goes through, and
    its target]). The texture files are those of the plan's materials: the manifest's and
    the external images of the glTF materials used."""
    roles = {manifest.path: "the manifest"}
    named = link_chain(manifest_path)
    external: dict[Path, list[Path]] = {}
    for entry in manifest.meshes:
        if not entry.file:
            continue
        roles.setdefault(entry.file, "a mesh file")
        named += link_chain(entry.link or entry.file)
        if entry.file not in external:
            files = gltf_external_files(entry.file)
            external[entry.file] = [file for file, _ in files]
            for file, given in files:
                roles.setdefault(file, "a glTF buffer file")
                named += link_chain(given)
    plan = plan_scene(manifest) if plan is None else plan
    for number, material in enumerate(plan.materials):
        for source in (material.albedo_texture, material.normal_texture):
            if source is not None and source.path:
                roles.setdefault(source.path, "a glTF image" if plan.imported(number) else "a texture")
                named += link_chain(source.link or source.path)
    for probe in manifest.selection.get("probes", []):
        roles.setdefault(probe, "a selection probe")
        named += link_chain(probe)
    return roles, external, sorted(set(named) | set(roles))


def _check_target(target: Path, option: str, roles: dict[Path, str], identities: dict) -> None:
    """Refuse to write `target` where that would destroy an input or something that is not
    a regular file (/dev/null, a directory, a FIFO), before anything is cooked."""
    if target in roles:
        raise CookError(f"{target}: {option} is {roles[target]} of this cook; refusing to overwrite it")
    try:
        info = os.stat(target)
    except (FileNotFoundError, NotADirectoryError):
        return
    except OSError as error:
        raise CookError(f"{target}: cannot use as {option} ({error.strerror or error})") from None
    if not stat.S_ISREG(info.st_mode):
        raise CookError(f"{target}: {option} exists and is not a regular file ({kind_of(info.st_mode)}); "
                        "refusing to replace it")
    same = identities.get((info.st_dev, info.st_ino))
    if same is not None:
        raise CookError(f"{target}: {option} is the same file as {roles[same]} of this cook ({same}); "
                        "refusing to overwrite it")


def _cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _peak_rss() -> int:
    """This process's peak resident bytes so far (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def cook(manifest_path, output, *, jobs: int = 0, force: bool = False, quiet: bool = True,
         cache_dir=None, depfile=None, cancel=None, scheduler: str | None = None) -> CookSummary:
    """`cancel`, when given, is called between stages and during the bake; it raises (for
    instance KeyboardInterrupt) to stop the cook, which then writes nothing. `scheduler`:
    bake the lightmap pages on that Dask cluster ("tcp://HOST:PORT", or "local:N" for a
    LocalCluster of N workers) instead of this process (distributed.py)."""
    start = time.perf_counter()
    check = cancel if cancel is not None else (lambda: None)
    manifest = load_manifest(manifest_path)
    output = resolved(output, str(absolute(output)))
    if not output.parent.is_dir():
        raise CookError(f"{output}: the output folder does not exist")
    plan = plan_scene(manifest)  # opens the glTF files: unimplemented required extensions are refused here
    if plan.wrap_notes:
        warnings.warn(f"glTF samplers that do not repeat: {', '.join(plan.wrap_notes)}; the runtime repeats every "
                      "texture, so these tile where their UVs leave [0, 1]", UserWarning, stacklevel=2)
    roles, external, named = _inputs(manifest, manifest_path, plan)
    identities = {}
    for path in roles:
        try:
            info = os.stat(path)
            identities[(info.st_dev, info.st_ino)] = path
        except OSError:
            pass
    _check_target(output, "the output (-o)", roles, identities)
    if depfile:
        depfile = resolved(depfile, str(absolute(depfile)))
        _check_target(depfile, "the depfile", roles | {output: "the output"}, identities)
    if scheduler is not None:
        from .distributed import check_scheduler

        check_scheduler(scheduler)  # an unreachable cluster fails now, not after the unwrap
    if manifest.selects:
        from .selection import check_probes

        check_probes(manifest)
    cache = StageCache(absolute(cache_dir) if cache_dir else output.parent / ".prt-cook-cache", force=force)
    root = manifest.path.parent
    inputs = sorted(roles)
    try:
        hashes = {str(path): file_hash(path) for path in inputs}
    except OSError as error:
        raise CookError(f"{error.filename}: cannot read ({error.strerror or error})") from None
    texture_memory = estimated_texture_bytes(manifest, plan)
    if texture_memory:
        _check_memory(0, 0, manifest, str(manifest.path), texture_memory)

    stage_seconds, stage_peak_rss = {}, {}

    def timed(stage, function, *args):
        check()
        begin = time.perf_counter()
        result = function(*args)
        stage_seconds[stage] = time.perf_counter() - begin
        stage_peak_rss[stage] = _peak_rss()
        return result

    if manifest.uv_source != "texcoord1":
        # the xatlas children import while the meshes load (a fixed resolution's search packs in two)
        atlas_process.prewarm(unwrap.FIT_CANDIDATES if manifest.resolution is not None else 1)
    imported = timed("import", _import_stage, manifest, cache, hashes, external, plan)
    at_vertices = vertex_sets.triangles_at_vertices(manifest, imported)
    if at_vertices.any():  # the lightmap holds the other triangles; the vertex triangles occlude its bake
        vertex_triangles, lightmap_triangles = np.flatnonzero(at_vertices), np.flatnonzero(~at_vertices)
        lightmapped = vertex_sets.lightmap_subset(imported, lightmap_triangles, cache.key(
            "subset", {"import": imported.key,
                       "at_vertices": hashlib.sha256(np.packbits(at_vertices).tobytes()).hexdigest()}))
        # the vertex bake needs only the imported scene: it runs beside the unwrap
        with vertex_sets.BackgroundVertexBake(manifest, cache, imported, vertex_triangles, jobs, quiet,
                                              check) as vertex_bake:
            # one xatlas child: the vertex bake has the other cores
            unwrapped = timed("unwrap", _unwrap_stage, manifest, cache, lightmapped, quiet, texture_memory)
            baked = timed("bake", _bake_stage, manifest, cache,
                          _with_occluders(cache, unwrapped, imported, lightmap_triangles), jobs, quiet,
                          texture_memory, check, scheduler, unwrapped.pages)
            _warn_shared_footprints(manifest, unwrapped, baked)
            manifest, baked, selected = timed("selection", _selection_stage, manifest, cache, unwrapped, baked,
                                              hashes)
            cooked_sets = timed("vertices", _vertex_sets_stage, manifest, cache, imported, unwrapped, baked,
                                vertex_triangles, vertex_bake.result)
        compressed = None
    else:
        unwrapped = timed("unwrap", _unwrap_stage, manifest, cache, imported, quiet, texture_memory,
                          min(unwrap.FIT_CANDIDATES, jobs or _cores()))
        baked = timed("bake", _bake_stage, manifest, cache, unwrapped, jobs, quiet, texture_memory, check, scheduler)
        _warn_shared_footprints(manifest, unwrapped, baked)
        manifest, baked, selected = timed("selection", _selection_stage, manifest, cache, unwrapped, baked, hashes)
        cooked_sets = compressed = None
        if manifest.per_mesh:
            cooked_sets = timed("sets", _sets_stage, manifest, cache, imported, unwrapped, baked, selected, jobs,
                                quiet, texture_memory, check, scheduler)
        else:
            compressed = timed("pca", _pca_stage, manifest, cache, baked)
    textures, slots = timed("textures", _textures_stage, plan, cache, check)
    begin = time.perf_counter()
    provenance = {"inputs": {_relative(Path(p), root): h for p, h in hashes.items()},
                  "tools": {"prt": __version__, "numpy": np.__version__}}
    camera = gltf_camera(plan, imported.positions) if manifest.camera is None else None
    if cooked_sets is not None:
        bundle = assemble_sets_bundle(manifest, cooked_sets, baked, textures, slots, provenance, plan, camera,
                                      selected)
    else:
        bundle = assemble_bundle(manifest, unwrapped, baked, compressed, textures, slots, provenance, plan, camera,
                                 selected)
        if manifest.indirect_bounces:
            bundle.indirect, bundle.indirect_pca, bundle.metadata["indirect"] = timed(
                "indirect", _indirect_stage, manifest, unwrapped, baked, bundle, jobs, quiet, check)
            begin += stage_seconds["indirect"]  # the bundle stage's time without it
    # the bundle holds what is stored (float16): drop the float32 bake before encoding the file
    baked = dataclasses.replace(baked, coefficients=None)
    try:
        contents = EncodedBundle(bundle)  # the file's pieces, written (or hashed) in order, never joined
    except BundleError as error:
        raise CookError(f"{output}: {error}") from None

    summary = CookSummary(output=output, texels=baked.stats["covered_texels"],
                          invalid_texels=baked.stats["invalid_texels"], rays_per_second=baked.rays_per_second,
                          bundle_bytes=contents.size, lightmap=unwrapped.resolution,
                          degenerate_triangles=imported.degenerate_triangles,
                          shared_footprint_texels=int(baked.stats.get("shared_footprint_texels", 0)),
                          unpadded_shared=unwrapped.padding[1],
                          ignored_gltf_extensions=plan.ignored_extensions, ignored_gltf_inputs=plan.ignored_inputs,
                          pages=unwrapped.pages, page_texels=baked.stats.get("page_covered_texels"),
                          stage_seconds=stage_seconds, stage_peak_rss=stage_peak_rss,
                          xatlas_peak_rss=atlas_process.peak_rss_bytes(), selection=selected,
                          adaptive_rays=(int(baked.stats["occlusion_rays"]),
                                         int(baked.stats["covered_texels"]) * manifest.rays_per_texel)
                          if manifest.rays_auto else None,
                          rays_traced=0 if not baked.rays_per_second else sum(
                              int(baked.stats.get(kind, 0)) for kind in
                              ("occlusion_rays", "classification_rays", "placement_rays")),
                          brute_force_unused_seconds=unwrapped.brute_force[0]
                          if "unwrap" in cache.misses and unwrapped.brute_force[1] <= 1.0 else 0.0)
    if cooked_sets is not None:
        summary.representation_sets = [dict(item) for item in bundle.metadata["representation_sets"]]
        summary.set_rays = cooked_sets.rays_traced
        summary.rays_traced += cooked_sets.rays_traced
        summary.raw_order_6_bytes = unwrapped.resolution[0] * unwrapped.resolution[1] * unwrapped.pages * (
            4 * 9 * np.dtype(np.float16 if manifest.storage == "float16" else np.float32).itemsize)
    check()
    # an identical bundle already there is left alone (and its timestamp): compared by hash
    # before writing, or, for a paged lightmap streamed from the cache, after writing it once
    # (its pages converted once, their CRCs taken on the way) instead of hashing it first
    digest = None if contents.streamed else "sha256:" + contents.sha256()

    def identical(written: Path | None = None) -> bool:
        return output.is_file() and not force and file_hash(output) == (digest or file_hash(written))

    try:
        if digest is not None and identical():
            summary.wrote = False
        else:
            summary.wrote = atomic_write_stream(output, contents.write, keep=None if digest else identical)
    except OSError as error:
        raise CookError(f"{getattr(error, 'filename', None) or output}: cannot write the bundle "
                        f"({error.strerror or error})") from None
    except BundleError as error:
        raise CookError(f"{output}: {error}") from None
    (cache.misses if summary.wrote else cache.hits).append("write")
    if depfile:
        write_depfile(Path(depfile), output, named)
    summary.cache_hits, summary.cache_misses = cache.hits, cache.misses
    stage_seconds["bundle"] = time.perf_counter() - begin  # assemble, encode, write
    stage_peak_rss["bundle"] = _peak_rss()
    summary.seconds = time.perf_counter() - start
    return summary
