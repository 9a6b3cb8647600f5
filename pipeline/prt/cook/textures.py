"""Material textures: PNG files (Pillow), glTF images (files or bytes: PNG, JPEG), or
procedural height fields turned into tangent-space normal maps and matching albedo, all
with mip chains.

Normal maps follow glTF (+Y green, "OpenGL style"): for a height field h over an image
whose rows run down, n = normalise(-dh/dx, +dh/drow, 1/strength)... precisely
n = normalise(-s dh/dx, s dh/drow, 1) with s the relief scale, since +Y (up the image)
is -row. Generators tile seamlessly (periodic differences)."""

from __future__ import annotations

import contextlib
import hashlib
import io
import warnings

import numpy as np

from ..bundle import Texture, build_mip_chain
from ..bundle import format as fmt
from .errors import CookError
from .files import read_regular
from .manifest import TextureSource


def _smoothstep(edge0, edge1, x):
    t = np.clip((x - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def height_field(generator: str, size: int, seed: int) -> np.ndarray:
    """(size, size) heights in [0, 1], periodic; 1 on bricks/tiles/planks, 0 in the joints."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size] / size
    noise = rng.normal(size=(size, size))
    # Low-frequency roughness: a few random periodic waves.
    rough = np.zeros((size, size))
    for _ in range(6):
        fx, fy = rng.integers(1, 9, size=2)
        rough += np.sin(2 * np.pi * (fx * x + fy * y) + rng.uniform(0, 2 * np.pi)) / (fx + fy)
    if generator == "flat":
        return np.zeros((size, size))
    if generator == "plaster":
        # trowelled plaster: soft, low-frequency relief plus fine grain
        return np.clip(0.5 + 0.35 * rough / np.abs(rough).max() + 0.02 * noise, 0, 1)
    if generator == "stone":
        # irregular cobbles: distance to the nearest of random periodic cell centres
        cells = rng.random((24, 2))
        d = np.full((size, size), np.inf)
        second = np.full((size, size), np.inf)
        for cx, cy in cells:
            dx = np.minimum(np.abs(x - cx), 1 - np.abs(x - cx))
            dy = np.minimum(np.abs(y - cy), 1 - np.abs(y - cy))
            distance = np.hypot(dx, dy)
            second = np.minimum(second, np.maximum(d, distance))
            d = np.minimum(d, distance)
        edge = second - d  # small near the borders between cells
        return np.clip(_smoothstep(0.0, 0.05, edge) * (0.9 + 0.05 * rough) + 0.01 * noise, 0, 1)
    if generator == "bricks":
        rows = 8
        row = np.floor(y * rows)
        u = (x * 4 + 0.5 * (row % 2)) % 1.0
        v = (y * rows) % 1.0
        joint = np.minimum(_smoothstep(0.0, 0.06, np.minimum(u, 1 - u) * 2),
                           _smoothstep(0.0, 0.12, np.minimum(v, 1 - v) * 2))
        return np.clip(joint * (0.92 + 0.04 * rough) + 0.01 * noise, 0, 1)
    if generator == "tiles":
        u, v = (x * 4) % 1.0, (y * 4) % 1.0
        joint = np.minimum(_smoothstep(0.0, 0.08, np.minimum(u, 1 - u) * 2),
                           _smoothstep(0.0, 0.08, np.minimum(v, 1 - v) * 2))
        return np.clip(joint * (0.95 + 0.03 * rough) + 0.005 * noise, 0, 1)
    if generator == "planks":
        boards = 6
        board = np.floor(y * boards)
        v = (y * boards) % 1.0
        offsets = rng.uniform(0, 1, size=boards)
        u = (x + offsets[board.astype(int)]) % 1.0
        joint = np.minimum(_smoothstep(0.0, 0.08, np.minimum(v, 1 - v) * 2),
                           _smoothstep(0.0, 0.02, np.minimum(u, 1 - u) * 2))
        grain = 0.03 * np.sin(2 * np.pi * (40 * y + 3 * rough))
        return np.clip(joint * (0.94 + grain) + 0.005 * noise, 0, 1)
    raise CookError(f"unknown texture generator {generator!r}")


def normal_map_from_height(height: np.ndarray, scale: float) -> np.ndarray:
    """RGBA8 tangent-space normals (+Y green) from a periodic height field; `scale` is the
    relief in texels of height per unit of h."""
    size = height.shape[0]
    relief = scale * size / 32.0  # keep slopes comparable across texture sizes
    dx = (np.roll(height, -1, axis=1) - np.roll(height, 1, axis=1)) / 2 * relief
    drow = (np.roll(height, -1, axis=0) - np.roll(height, 1, axis=0)) / 2 * relief
    n = np.stack([-dx, drow, np.ones_like(height)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    rgba = np.empty(height.shape + (4,), np.uint8)
    rgba[..., :3] = np.round((n * 0.5 + 0.5) * 255)
    rgba[..., 3] = 255
    return rgba


def albedo_from_height(generator: str, height: np.ndarray, scale: float, seed: int) -> np.ndarray:
    """A plausible sRGB albedo for a generator: joints darker, per-element tint."""
    rng = np.random.default_rng(seed + 1)
    base = {"bricks": (0.55, 0.23, 0.16), "tiles": (0.75, 0.74, 0.70), "planks": (0.52, 0.36, 0.22),
            "flat": (0.8, 0.8, 0.8), "plaster": (0.82, 0.78, 0.70), "stone": (0.55, 0.53, 0.50)}[generator]
    joint = {"bricks": (0.65, 0.63, 0.60), "tiles": (0.35, 0.35, 0.33), "planks": (0.2, 0.14, 0.09),
             "flat": (0.8, 0.8, 0.8), "plaster": (0.75, 0.71, 0.64), "stone": (0.3, 0.29, 0.27)}[generator]
    t = np.clip(height, 0, 1)[..., None]
    tint = 1.0 + scale * 0.08 * rng.normal(size=height.shape)[..., None]
    linear = np.clip((t * np.array(base) * tint + (1 - t) * np.array(joint)), 0, 1)
    srgb = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    rgba = np.empty(height.shape + (4,), np.uint8)
    rgba[..., :3] = np.round(srgb * 255)
    rgba[..., 3] = 255
    return rgba


def _image_input(image) -> tuple[object, str]:
    """(what Pillow opens, what names it in errors) of a path or a TextureSource (a file or
    image bytes)."""
    if isinstance(image, TextureSource):
        if image.data is not None:
            return io.BytesIO(image.data), image.label or "an embedded image"
        image = image.path
    return image, str(image)


@contextlib.contextmanager
def _open_image(image):
    """The image (a path, or a TextureSource with a path or bytes), opened (header only)
    with Pillow's decompression-bomb limit set from MAX_TEXTURE_SIZE rather than Pillow's
    default (which refuses a 16384² texture, the documented maximum), and its size checked
    before anything is decoded."""
    from PIL import Image, UnidentifiedImageError

    stream, path = _image_input(image)
    limit = fmt.MAX_TEXTURE_SIZE * fmt.MAX_TEXTURE_SIZE
    previous = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = limit
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            try:
                image = Image.open(stream)
            except (Image.DecompressionBombError, Image.DecompressionBombWarning):
                raise CookError(f"{path}: image larger than {fmt.MAX_TEXTURE_SIZE}x{fmt.MAX_TEXTURE_SIZE}") from None
            except (OSError, UnidentifiedImageError, ValueError, SyntaxError) as error:
                detail = error
                if isinstance(stream, io.BytesIO) and isinstance(error, UnidentifiedImageError):
                    detail = "not an image format Pillow identifies (PNG, JPEG, ...)"  # its text has an address
                raise CookError(f"{path}: cannot read the image ({detail})") from None
            with image:
                width, height = image.size
                if width > fmt.MAX_TEXTURE_SIZE or height > fmt.MAX_TEXTURE_SIZE:
                    raise CookError(f"{path}: image {width}x{height} exceeds {fmt.MAX_TEXTURE_SIZE} per side")
                if width < 1 or height < 1:
                    raise CookError(f"{path}: image {width}x{height} is empty")
                yield image
    finally:
        Image.MAX_IMAGE_PIXELS = previous


def image_size(path) -> tuple[int, int]:
    """(width, height) from the image's header, nothing decoded (a path or a TextureSource)."""
    with _open_image(path) as image:
        return image.size


def load_png(path) -> np.ndarray:
    """RGBA8 pixels of an image file (PNG, or anything Pillow reads: glTF's JPEGs), given
    as a path or a TextureSource (a file or image bytes)."""
    from PIL import Image, UnidentifiedImageError

    _, where = _image_input(path)
    with _open_image(path) as image:
        try:
            rgba = np.asarray(image.convert("RGBA"), dtype=np.uint8)
        except (OSError, UnidentifiedImageError, ValueError, SyntaxError, EOFError, Image.DecompressionBombError,
                Image.DecompressionBombWarning) as error:
            raise CookError(f"{where}: cannot read the image ({error})") from None
    return np.ascontiguousarray(rgba)


def texture_bytes(source: TextureSource) -> int:
    """Memory of a decoded texture: RGBA8 and its mips, about 4/3 x 4 bytes per texel of
    the size its file's header declares (or the generator's size); nothing is decoded."""
    image = source.path is not None or source.data is not None
    width, height = image_size(source) if image else (source.size, source.size)
    return width * height * 4 * 4 // 3


def build_texture(source: TextureSource, kind: str) -> Texture:
    """kind 'albedo' or 'normal': a Texture with its full mip chain."""
    if source.path is not None or source.data is not None:
        level0 = load_png(source)
    else:
        height = height_field(source.generator, source.size, source.seed)
        level0 = (normal_map_from_height(height, source.scale) if kind == "normal"
                  else albedo_from_height(source.generator, height, source.scale, source.seed))
    texture_format = fmt.TEXTURE_FORMAT_NORMAL_RGBA8 if kind == "normal" else fmt.TEXTURE_FORMAT_ALBEDO_SRGB8
    return Texture(texture_format, build_mip_chain(level0, kind))


def source_key(source: TextureSource) -> dict:
    """What identifies a texture's content for the cache: the image's SHA-256, whether it
    comes from a file or from bytes (so identical images give one cache entry)."""
    if source.data is not None:
        return {"sha256": hashlib.sha256(source.data).hexdigest()}
    if source.path is not None:
        try:
            data = read_regular(source.path, str(source.path))
        except OSError as error:
            raise CookError(f"{source.path}: cannot read the image ({error.strerror or error})") from None
        return {"sha256": hashlib.sha256(data).hexdigest()}
    return {"generator": source.generator, "size": source.size, "seed": source.seed, "scale": source.scale}
