"""The asset cooker: scene manifest -> PRT bundle (docs/cooker.md), and manifest variants
for sweeps (variants.py)."""

from .cooker import CookSummary, cook
from .errors import CookError
from .manifest import Manifest, load_manifest
from .variants import variant_data, variant_manifest

__all__ = ["CookError", "CookSummary", "Manifest", "cook", "load_manifest", "variant_data", "variant_manifest"]
