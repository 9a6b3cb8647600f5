"""Analytic test scenes for the baker, built from axis-aligned quads.

Each quad gets its own rectangle (chart) in the lightmap, packed on a grid with one
texel of padding, so every scene is ready to bake; `MeshBuilder.mesh()` returns the
arrays prt.baker.bake_visibility takes."""

from __future__ import annotations

import numpy as np


class MeshBuilder:
    def __init__(self):
        self.positions, self.normals, self.uvs, self.indices = [], [], [], []
        self.quads = []  # (corner, edge_u, edge_v) per quad, for chart packing

    def quad(self, corner, edge_u, edge_v, split_diagonal=False):
        """A parallelogram corner + s edge_u + t edge_v; front face along edge_u x edge_v."""
        self.quads.append((np.asarray(corner, float), np.asarray(edge_u, float), np.asarray(edge_v, float),
                           split_diagonal))
        return self

    def box(self, low, high, inward=False):
        """Closed box; outward-facing unless inward (a room seen from inside)."""
        (x0, y0, z0), (x1, y1, z1) = low, high
        dx, dy, dz = x1 - x0, y1 - y0, z1 - z0
        faces = [((x0, y0, z0), (dx, 0, 0), (0, 0, dz)),   # bottom, normal -Y
                 ((x0, y1, z0), (0, 0, dz), (dx, 0, 0)),   # top, +Y
                 ((x0, y0, z0), (0, dy, 0), (dx, 0, 0)),   # -Z
                 ((x0, y0, z1), (dx, 0, 0), (0, dy, 0)),   # +Z
                 ((x0, y0, z0), (0, 0, dz), (0, dy, 0)),   # -X
                 ((x1, y0, z0), (0, dy, 0), (0, 0, dz))]   # +X
        for corner, u, v in faces:
            if inward:
                self.quad(corner, v, u)
            else:
                self.quad(corner, u, v)
        return self

    def mesh(self, lightmap_size, padding=1):
        width, height = lightmap_size
        count = len(self.quads)
        columns = int(np.ceil(np.sqrt(count)))
        rows = int(np.ceil(count / columns))
        cell_w, cell_h = width // columns, height // rows
        positions, normals, uvs, indices = [], [], [], []
        for number, (corner, eu, ev, split) in enumerate(self.quads):
            cx, cy = number % columns, number // columns
            u0 = (cx * cell_w + padding) / width
            v0 = (cy * cell_h + padding) / height
            du = (cell_w - 2 * padding) / width
            dv = (cell_h - 2 * padding) / height
            normal = np.cross(eu, ev)
            normal /= np.linalg.norm(normal)
            corners = [corner, corner + eu, corner + eu + ev, corner + ev]
            corner_uv = [(u0, v0), (u0 + du, v0), (u0 + du, v0 + dv), (u0, v0 + dv)]
            if not split:
                base = len(positions)
                positions += corners
                uvs += corner_uv
                normals += [normal] * 4
                indices += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
            else:
                # Two charts: the triangles meet on the diagonal with separate vertices, the
                # second chart shifted right by half a cell and shrunk to fit.
                half = 0.5 * du
                base = len(positions)
                positions += [corners[0], corners[1], corners[2]]
                uvs += [(u0, v0), (u0 + half - 1.0 / width, v0), (u0 + half - 1.0 / width, v0 + dv)]
                normals += [normal] * 3
                indices += [(base, base + 1, base + 2)]
                base = len(positions)
                positions += [corners[0], corners[2], corners[3]]
                offset = half + 1.0 / width
                uvs += [(u0 + offset, v0 + 0.35 * dv), (u0 + offset + half - 2.0 / width, v0 + dv),
                        (u0 + offset, v0 + dv)]
                normals += [normal] * 3
                indices += [(base, base + 1, base + 2)]
        return (np.asarray(positions, np.float32), np.asarray(normals, np.float32), np.asarray(uvs, np.float32),
                np.asarray(indices, np.uint32))


def floor(builder, half_size, y=0.0):
    return builder.quad((-half_size, y, -half_size), (0, 0, 2 * half_size), (2 * half_size, 0, 0))
