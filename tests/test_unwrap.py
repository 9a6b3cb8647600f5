"""xatlas runs once per cook, so its determinism is a test: the same mesh unwraps to the same
vertex map, indices, UVs, resolution and chart count in repeated runs, in this process and
in a fresh one (no state carried between atlases)."""

import subprocess
import sys

# The mesh (a noisy sphere: many charts) and the digest of its unwrap, run here and in a
# fresh interpreter.
SCRIPT = """
import hashlib, json
import numpy as np, trimesh
from prt.cook.unwrap import xatlas_unwrap
mesh = trimesh.creation.icosphere(subdivisions=3, radius=2.0)
rng = np.random.default_rng(7)
positions = mesh.vertices * (1 + 0.05 * rng.standard_normal((len(mesh.vertices), 1)))
normals = trimesh.Trimesh(positions, mesh.faces, process=False).vertex_normals

def unwrap_digest():
    unwrapped = xatlas_unwrap(positions, normals, mesh.faces, density=20.0, padding=2)
    h = hashlib.sha256()
    for array in (unwrapped.vertex_map, unwrapped.indices, unwrapped.uv1):
        h.update(np.ascontiguousarray(array).tobytes())
    h.update(json.dumps([list(unwrapped.resolution), unwrapped.charts]).encode())
    return h.hexdigest(), unwrapped.charts
"""


def test_xatlas_unwrap_is_deterministic():
    scope: dict = {}
    exec(SCRIPT, scope)
    (first, charts), (second, _) = scope["unwrap_digest"](), scope["unwrap_digest"]()
    assert charts > 10 and first == second
    completed = subprocess.run([sys.executable, "-c", SCRIPT + "\nprint(unwrap_digest()[0])"], capture_output=True,
                               text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == first
