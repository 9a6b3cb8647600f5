"""Lat-long OpenEXR probes for the Python tools, read through the OpenEXR package.

The rules are the C++ loader's (runtime/lighting/include/prt/probe.h, prt.load_probe), so the tools
and the runtime see the same light: the R, G and B channels (half or float, any
compression, scanline or tiled) of the file's first part over its data window, row 0 at
the top, as float32; the image must be twice as wide as it is high. Texels that are not
light are repaired: NaN and negative values become 0, -Inf becomes 0 and +Inf the largest
finite value of its channel (at least 0), each counted and reported in one UserWarning.
tests/test_probe.py holds both readers to identical arrays and counts."""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass

import numpy as np
import OpenEXR


@dataclass(frozen=True)
class ProbeFile:
    """A probe as the tools see it: the repaired image and what the file held."""

    image: np.ndarray  # (height, width, 3) float32, repaired
    repairs: dict[str, int]  # {"nan", "infinite", "negative"}: texel values repaired
    pixel_type: str  # "half" or "float" (of the R channel; "mixed" when R, G, B differ)
    compression: str  # e.g. "ZIP_COMPRESSION"

    @property
    def height(self) -> int:
        return int(self.image.shape[0])

    @property
    def width(self) -> int:
        return int(self.image.shape[1])


def repair_probe(image: np.ndarray) -> dict[str, int]:
    """Repairs a (height, width, 3) float32 image in place; returns the counts."""
    finite = np.isfinite(image)
    # the largest finite value of each channel, at least 0 (what +Inf becomes)
    largest = np.where(finite, image, 0.0).max(axis=(0, 1)).clip(min=0.0).astype(np.float32)
    nan = np.isnan(image)
    infinite = np.isinf(image)
    negative = finite & (image < 0)
    positive_infinite = infinite & (image > 0)
    image[nan | negative | (infinite & ~positive_infinite)] = 0.0
    image[positive_infinite] = np.broadcast_to(largest, image.shape)[positive_infinite]
    return {"nan": int(nan.sum()), "infinite": int(infinite.sum()), "negative": int(negative.sum())}


def read_probe(path: str | os.PathLike, warn: bool = True) -> ProbeFile:
    """Reads and repairs the probe in `path`. ValueError names the file and the problem."""
    name = os.fspath(path)
    if not os.path.isfile(name):
        raise ValueError(f"{name}: probe file not found")
    with open(name, "rb") as file:
        magic = file.read(4)
    if magic != b"\x76\x2f\x31\x01":  # OpenEXR's magic number, as Imf::isOpenExrFile checks
        raise ValueError(f"{name}: not an OpenEXR file")
    try:
        exr = OpenEXR.File(name, separate_channels=True)
    except RuntimeError as error:
        raise ValueError(f"{name}: {error}") from None
    header = exr.header()
    channels = exr.channels()
    for channel in ("R", "G", "B"):
        if channel not in channels:
            raise ValueError(f"{name}: no {channel} channel")
    planes = [channels[c].pixels for c in ("R", "G", "B")]
    height, width = planes[0].shape
    if width != 2 * height:
        raise ValueError(f"{name}: image is {width}x{height}, a lat-long probe is twice as wide as it is high")
    image = np.stack([np.asarray(p, dtype=np.float32) for p in planes], axis=-1)  # half -> float is exact
    repairs = repair_probe(image)
    if warn and sum(repairs.values()) > 0:
        warnings.warn(f"{name}: repaired {repairs['nan']} NaN, {repairs['infinite']} infinite and "
                      f"{repairs['negative']} negative texel values", UserWarning, stacklevel=2)
    types = {p.dtype for p in planes}
    pixel_type = "mixed" if len(types) > 1 else {np.dtype(np.float16): "half", np.dtype(np.float32): "float"}.get(
        types.pop(), "other")
    compression = getattr(header.get("compression"), "name", str(header.get("compression")))
    return ProbeFile(image=image, repairs=repairs, pixel_type=pixel_type, compression=compression)
