"""The LH table (runtime/lh: lh_parameterization.h, lh_table.h): LH(n) = M_L h(n), the
per-frame product of the lighting and the clamped cosine over a parameterisation of
normals, updated by scalar, SSE, AVX2 or AVX-512 kernels; and the PCA path's per-frame
lighting vectors c_m = M_L^T b_m."""

from ._runtime import LhTable, lh_measure_fma_peak, lh_path_available, pca_lighting_vectors

# The update kernels, slowest first ("best" picks the fastest this CPU runs).
LH_PATHS = ("scalar", "sse", "avx2", "avx512")

__all__ = ["LH_PATHS", "LhTable", "lh_measure_fma_peak", "lh_path_available", "pca_lighting_vectors"]
