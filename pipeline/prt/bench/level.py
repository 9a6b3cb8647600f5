"""A generated game level of any size, for the scaling benchmark (`prt-bench scaling`).

Three kinds of geometry, in three glTF files so that the level has several meshes (each
charted and cached on its own) and per-mesh texel densities:

- terrain: one connected heightfield (sums of sines), half the triangles;
- buildings: boxes on the terrain, every face subdivided into a grid (walls of many
  triangles, as a modelled facade has), a quarter of the triangles;
- vegetation: thin, curved blades (two-sided ribbons of quads, eight segments each)
  in clumps, a quarter of the triangles, at a quarter of the texel density (as a level
  artist sets foliage) and by default with its visibility a vertex (`visibility_at =
  "vertices"`, prt/cook/vertex_sets.py: a blade is a tenth of a texel wide); `foliage_at =
  "texels"` puts it in the lightmap instead.

The same (triangles, seed) always gives the same files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

TERRAIN_SIZE = 200.0  # metres per side


def _height(x, z):
    return (4.0 * np.sin(x / 23.0) * np.cos(z / 31.0) + 1.5 * np.sin(x / 7.3 + z / 9.1)
            + 0.4 * np.sin(x / 1.9 - z / 2.3))


def terrain(triangles: int) -> tuple[np.ndarray, np.ndarray]:
    cells = max(int(math.sqrt(triangles / 2)), 2)
    xs = np.linspace(-TERRAIN_SIZE / 2, TERRAIN_SIZE / 2, cells + 1)
    x, z = np.meshgrid(xs, xs)
    positions = np.stack([x, _height(x, z), z], axis=-1).reshape(-1, 3)
    cell = np.arange(cells * cells)
    a = (cell // cells) * (cells + 1) + cell % cells
    faces = np.concatenate([np.stack([a, a + cells + 1, a + 1], 1), np.stack([a + 1, a + cells + 1, a + cells + 2], 1)])
    return positions, faces


def _grid(corner, edge_u, edge_v, steps):
    """A parallelogram cut into steps x steps quads, front face along edge_u x edge_v."""
    s = np.linspace(0.0, 1.0, steps + 1)
    u, v = np.meshgrid(s, s)
    positions = corner + u.reshape(-1, 1) * edge_u + v.reshape(-1, 1) * edge_v
    cell = np.arange(steps * steps)
    a = (cell // steps) * (steps + 1) + cell % steps
    faces = np.concatenate([np.stack([a, a + 1, a + steps + 1], 1), np.stack([a + 1, a + steps + 2, a + steps + 1], 1)])
    return positions, faces


def buildings(triangles: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Boxes of 8-20 m footprint and 6-30 m height, 5 faces (no floor) of steps x steps quads."""
    count = max(int(round(math.sqrt(triangles) / 8)), 1)
    steps = max(int(math.sqrt(triangles / count / 10)), 1)
    parts, offset = [], 0
    for _ in range(count):
        cx, cz = rng.uniform(-0.4, 0.4, 2) * TERRAIN_SIZE
        wx, wz = rng.uniform(8, 20, 2)
        height = rng.uniform(6, 30)
        base = float(_height(cx, cz)) - 2.0
        x0, x1, z0, z1, y0, y1 = cx - wx / 2, cx + wx / 2, cz - wz / 2, cz + wz / 2, base, base + height
        faces = [((x0, y1, z0), (0, 0, wz), (wx, 0, 0)),   # roof, +Y
                 ((x0, y0, z0), (0, height, 0), (wx, 0, 0)),   # -Z
                 ((x0, y0, z1), (wx, 0, 0), (0, height, 0)),   # +Z
                 ((x0, y0, z0), (0, 0, wz), (0, height, 0)),   # -X
                 ((x1, y0, z0), (0, height, 0), (0, 0, wz))]   # +X
        for corner, eu, ev in faces:
            p, f = _grid(np.array(corner, float), np.array(eu, float), np.array(ev, float), steps)
            parts.append((p, f + offset))
            offset += len(p)
    return np.concatenate([p for p, _ in parts]), np.concatenate([f for _, f in parts])


def vegetation(triangles: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Blades 0.4-1.2 m tall, 4 cm wide, bent by their own curve, both sides modelled (two
    ribbons, back to back 2 mm apart: thin geometry the baker must not leak through)."""
    segments = 8
    blades = max(triangles // (4 * segments), 1)
    clumps = max(blades // 40, 1)
    centres = rng.uniform(-0.45, 0.45, (clumps, 2)) * TERRAIN_SIZE
    owner = rng.integers(0, clumps, blades)
    base = centres[owner] + rng.normal(0.0, 1.5, (blades, 2))
    heights = rng.uniform(0.4, 1.2, blades)
    angle = rng.uniform(0, 2 * math.pi, blades)
    bend = rng.uniform(0.1, 0.5, blades)
    t = np.linspace(0.0, 1.0, segments + 1)
    across = np.stack([np.cos(angle), np.zeros(blades), np.sin(angle)], 1)          # blade width direction
    facing = np.stack([-np.sin(angle), np.zeros(blades), np.cos(angle)], 1)         # its normal
    ground = np.stack([base[:, 0], _height(base[:, 0], base[:, 1]), base[:, 1]], 1)
    spine = (ground[:, None, :] + t[None, :, None] * heights[:, None, None] * np.array([0, 1, 0])
             + (bend[:, None] * t[None, :] ** 2)[..., None] * facing[:, None, :])  # (B, S+1, 3)
    width = 0.04 * (1.0 - 0.8 * t)[None, :, None]
    positions, faces = [], []
    vertices = 2 * (segments + 1)
    column = np.arange(segments)
    ribbon = np.concatenate([np.stack([2 * column, 2 * column + 1, 2 * column + 2], 1),
                             np.stack([2 * column + 1, 2 * column + 3, 2 * column + 2], 1)])
    for side, shift in ((1, 0.001), (-1, -0.001)):
        offset = spine + shift * facing[:, None, :]
        left, right = offset - width * across[:, None, :], offset + width * across[:, None, :]
        ring = np.stack([left, right], axis=2).reshape(blades, vertices, 3)
        local = ribbon if side > 0 else ribbon[:, ::-1]
        first = len(positions) * blades * vertices
        positions.append(ring.reshape(-1, 3))
        faces.append((local[None, :, :] + (np.arange(blades) * vertices)[:, None, None]).reshape(-1, 3) + first)
    return np.concatenate(positions), np.concatenate(faces)


def write_level(folder: Path, triangles: int, texels: float, *, seed: int = 0, order: int = 4,
                rays_per_texel: int = 128, max_page_size: int = 2048, foliage_at: str = "vertices") -> Path:
    """The level's glTF files and manifest in `folder`; the texel density is set so that
    the level's surface area gives about `texels` lightmap texels (before packing
    overhead). Returns the manifest's path."""
    import trimesh

    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    pieces = {"terrain": (terrain(triangles // 2), 1.0), "buildings": (buildings(triangles // 4, rng), 1.0),
              "vegetation": (vegetation(triangles // 4, rng), 0.25)}
    weighted_area = 0.0
    for name, ((positions, faces), scale) in pieces.items():
        mesh = trimesh.Trimesh(positions, faces, process=False)
        weighted_area += float(mesh.area) * scale * scale
        mesh.export(folder / f"{name}.glb")
    density = math.sqrt(texels / weighted_area)
    entries = "".join(f'\n[[meshes]]\nfile = "{name}.glb"\nlightmap_scale = {scale}\n'
                      + (f'visibility_at = "{foliage_at}"\n' if name == "vegetation" else "")
                      for name, (_, scale) in pieces.items())
    manifest = folder / "level.toml"
    manifest.write_text(
        f'# Generated by prt.bench.level: {triangles:,} triangles, about {texels:,.0f} texels.\n'
        f'[scene]\nname = "level-{triangles}"\n\n'
        f'[lightmap]\ntexels_per_metre = {density:.6g}\nmax_page_size = {max_page_size}\n\n'
        f'[visibility]\norder = {order}\nrays_per_texel = {rays_per_texel}\nseed = {seed}\n{entries}')
    return manifest
