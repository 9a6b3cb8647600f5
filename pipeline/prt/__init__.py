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
runtime is the private extension prt._runtime. The public names of prt.sh, prt.lh,
prt.lighting and prt.render (and prt.bundle.BundleReader) are re-exported here flat, as
aliases kept for one release: new code should use the submodules.
"""

from . import bundle, lh, lighting, render, sh
from ._runtime import __version__
from .bundle import BundleReader

# The flat aliases: each submodule's __all__.
from .lh import *  # noqa: F403
from .lighting import *  # noqa: F403
from .render import *  # noqa: F403
from .sh import *  # noqa: F403

__all__ = ["BundleReader", "__version__", "bundle", "lh", "lighting", "render", "sh",
           *lh.__all__, *lighting.__all__, *render.__all__, *sh.__all__]
