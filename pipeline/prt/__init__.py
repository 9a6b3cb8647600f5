"""PRT normal mapping toolkit: normal mapping with low-frequency precomputed visibility.

Library submodules, one per concept (docs/design.md):

    prt.sh            SH core: evaluation, quadrature, projection, products, rotation, windows, limits
    prt.lh            the LH table and the PCA lighting vectors
    prt.lighting      the Preetham sky, light probes, the probe day cycle
    prt.render        the headless renderer, cameras, tone mapping, frame timing
    prt.bundle        the .prtb bundle: model, writer, readers
    prt.cook          the asset cooker (manifest -> bundle) and manifest variants
    prt.baker         the Embree visibility baker
    prt.ground_truth  the Monte Carlo reference

prt.cli holds the command-line tools and prt.bench the benchmarks (prt-bench NAME). The C++
runtime is the private extension prt._runtime; the names below are re-exported flat for
one release, as aliases of the submodules' names.
"""

from . import bundle, lh, lighting, render, sh
from ._runtime import __version__
from .lh import LhTable, lh_measure_fma_peak, lh_path_available, pca_lighting_vectors
from .lighting import (
    SUN_SOLID_ANGLE,
    azimuth_turn,
    day_blend_weights,
    load_probe,
    probe_light_moment,
    sky_lighting,
    sky_radiance,
    sun_direction,
    sun_radiance,
)
from .render import Renderer, bundle_view
from .bundle import BundleReader
from .sh import (
    MAX_SH_ORDER,
    apply_band_weights,
    clamped_cosine_zonal,
    gauss_legendre,
    gaunt_entry_count,
    gaunt_tensor,
    latlong_directions,
    latlong_row_solid_angles,
    nonnegative_window,
    project_latlong,
    project_samples,
    rotation_about_axis,
    sh_coefficient_count,
    sh_evaluate,
    sh_index,
    sh_minimum,
    sh_product,
    sh_product_matrix,
    sh_rotate,
    sh_rotation_bands,
    sh_rotation_matrix,
    sh_window_weights,
    sphere_quadrature,
    zonal_rotate,
)

__all__ = [
    "MAX_SH_ORDER",
    "SUN_SOLID_ANGLE",
    "BundleReader",
    "LhTable",
    "Renderer",
    "__version__",
    "apply_band_weights",
    "azimuth_turn",
    "bundle",
    "bundle_view",
    "clamped_cosine_zonal",
    "day_blend_weights",
    "gauss_legendre",
    "gaunt_entry_count",
    "gaunt_tensor",
    "latlong_directions",
    "latlong_row_solid_angles",
    "lh",
    "lh_measure_fma_peak",
    "lh_path_available",
    "lighting",
    "load_probe",
    "nonnegative_window",
    "pca_lighting_vectors",
    "probe_light_moment",
    "project_latlong",
    "project_samples",
    "render",
    "rotation_about_axis",
    "sh",
    "sh_coefficient_count",
    "sh_evaluate",
    "sh_index",
    "sh_minimum",
    "sh_product",
    "sh_product_matrix",
    "sh_rotate",
    "sh_rotation_bands",
    "sh_rotation_matrix",
    "sh_window_weights",
    "sky_lighting",
    "sky_radiance",
    "sphere_quadrature",
    "sun_direction",
    "sun_radiance",
    "zonal_rotate",
]
