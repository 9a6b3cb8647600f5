"""The seam system (C^T C + λ I) x = λ baked is solved per connected component by sparse
LDL^T (the default); the earlier whole-system conjugate gradients stay as the reference.
Both solve the same symmetric positive definite system, so their results differ only by
CG's stopping error (relative residual 1e-10, times the condition number, at most
(λ + 4) / λ ≈ 4,000 for λ = 1e-3 with bilinear weights of unit sum per side) plus the
float32 rounding of each (2 ulp): 5e-7 of the largest coefficient. The mismatch after
stitching agrees to the same precision, the direct solve is deterministic whatever the
thread count, and an unknown solver name is refused. Components above seam_direct_limit
unknowns go to preconditioned CG, which equals the direct solve within its stopping bound."""

import numpy as np
import pytest

from prt.baker import bake_visibility
from prt.bench.bake_scenes import scenes


def split_block():
    """The bake-scenes benchmark's block on the ground, split into charts (seams on every edge)."""
    builder, lightmap = next((b, size) for name, b, size in scenes() if name == "block on ground, split charts")
    assert lightmap == (96, 96)
    return builder.mesh(lightmap)


@pytest.mark.parametrize("order", [2, 4, 6])
def test_direct_solve_equals_the_conjugate_gradient_reference(order):
    positions, normals, uvs, indices = split_block()
    results = {solver: bake_visibility(positions, normals, uvs, indices, lightmap_size=(96, 96), order=order,
                                       rays_per_texel=64, seed=3, seam_solver=solver) for solver in ("direct", "cg")}
    direct, cg = results["direct"], results["cg"]
    assert direct["stats"]["seam_constraints"] > 100
    scale = float(np.abs(cg["coefficients"]).max())
    assert np.abs(direct["coefficients"] - cg["coefficients"]).max() <= 5e-7 * scale
    before = direct["stats"]["seam_mismatch_before"]
    assert direct["stats"]["seam_mismatch_after"] < 0.01 * before
    assert direct["stats"]["seam_mismatch_after"] == pytest.approx(cg["stats"]["seam_mismatch_after"], abs=5e-7 * scale)


def test_direct_solve_does_not_depend_on_the_thread_count():
    positions, normals, uvs, indices = split_block()
    one, two = (bake_visibility(positions, normals, uvs, indices, lightmap_size=(96, 96), order=4, rays_per_texel=64,
                                seed=3, threads=threads)["coefficients"] for threads in (1, 2))
    np.testing.assert_array_equal(one, two)


def test_unknown_solver_is_refused():
    positions, normals, uvs, indices = split_block()
    with pytest.raises(ValueError, match="seam_solver must be 'direct' or 'cg'"):
        bake_visibility(positions, normals, uvs, indices, lightmap_size=(96, 96), seam_solver="jacobi")


@pytest.mark.parametrize("order", [2, 4])
def test_large_components_by_preconditioned_cg_equal_the_direct_solve(order):
    """seam_direct_limit = seam_direct_work = 0 sends every component to incomplete-Cholesky
    CG (what a large component whose factor would cost too much gets: cuts through dense
    geometry joined 91,697 unknowns into one component of the 2CylinderEngine, whose LDL^T ran
    for over 10 minutes). Its stopping
    error, a 1e-8 relative residual times the condition number (<= (λ + 4) / λ ≈ 4,000),
    bounds the difference from the direct solve by 4e-5 of the largest coefficient, plus
    float32 rounding; and it does not depend on the thread count."""
    positions, normals, uvs, indices = split_block()
    settings = dict(lightmap_size=(96, 96), order=order, rays_per_texel=64, seed=3)
    direct = bake_visibility(positions, normals, uvs, indices, **settings)
    iterative = bake_visibility(positions, normals, uvs, indices, seam_direct_limit=0, seam_direct_work=0, threads=2,
                                **settings)
    single = bake_visibility(positions, normals, uvs, indices, seam_direct_limit=0, seam_direct_work=0, threads=1,
                             **settings)
    # with the work rule on, a component this cheap is factorised whatever its size
    by_work = bake_visibility(positions, normals, uvs, indices, seam_direct_limit=0, **settings)
    assert np.array_equal(by_work["coefficients"], direct["coefficients"])
    scale = float(np.abs(direct["coefficients"]).max())
    assert np.abs(direct["coefficients"] - iterative["coefficients"]).max() <= 4e-5 * scale + 5e-7 * scale
    assert np.array_equal(iterative["coefficients"], single["coefficients"])
    assert not np.array_equal(iterative["coefficients"], direct["coefficients"])  # it did take the other path
    assert iterative["stats"]["seam_mismatch_after"] < 0.01 * iterative["stats"]["seam_mismatch_before"]
