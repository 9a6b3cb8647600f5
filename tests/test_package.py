"""The package's layout: each concept has its submodule (prt.sh, prt.lh, prt.lighting,
prt.render, prt.bundle, prt.cook), the flat names of the previous release stay importable
from prt as aliases of the submodules' objects, and no library module imports a CLI or a
benchmark module."""

import ast
from pathlib import Path

import pytest

import prt

# prt.__all__ of the release before the submodules (kept for one release).
PREVIOUS_FLAT_NAMES = {
    "sh": ["MAX_SH_ORDER", "apply_band_weights", "clamped_cosine_zonal", "gauss_legendre", "gaunt_entry_count",
           "gaunt_tensor", "latlong_directions", "latlong_row_solid_angles", "nonnegative_window", "project_latlong",
           "project_samples", "rotation_about_axis", "sh_coefficient_count", "sh_evaluate", "sh_index",
           "sh_minimum", "sh_product", "sh_product_matrix", "sh_rotate", "sh_rotation_bands", "sh_rotation_matrix",
           "sh_window_weights", "sphere_quadrature", "zonal_rotate"],
    "lh": ["LhTable", "lh_measure_fma_peak", "lh_path_available", "pca_lighting_vectors"],
    "lighting": ["SUN_SOLID_ANGLE", "azimuth_turn", "day_blend_weights", "load_probe", "probe_light_moment",
                 "sky_lighting", "sky_radiance", "sun_direction", "sun_radiance"],
    "render": ["Renderer", "bundle_view"],
    "bundle": ["BundleReader"],
}


@pytest.mark.parametrize("submodule", sorted(PREVIOUS_FLAT_NAMES))
def test_flat_names_alias_the_submodules(submodule):
    module = getattr(prt, submodule)
    for name in PREVIOUS_FLAT_NAMES[submodule]:
        assert getattr(prt, name) is getattr(module, name), name
        assert name in prt.__all__


def test_library_modules_import_no_cli_or_benchmark():
    package = Path(prt.__file__).parent
    for path in package.rglob("*.py"):
        relative = path.relative_to(package).parts
        if relative[0] in ("cli", "bench"):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                target = node.module.split(".")
                assert not ({"cli", "bench"} & set(target)), f"{path}: imports {node.module}"
