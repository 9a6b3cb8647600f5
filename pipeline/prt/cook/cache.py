"""Content-addressed cache of cook stages.

A stage's key is the SHA-256 of its inputs' content hashes, its settings and the code
version of that stage, as canonical JSON; its output is a NumPy .npz (no pickles) written
atomically, with a SHA-256 digest of its arrays (names, dtypes, shapes, bytes) and of its
stage and key. An entry that cannot be read or whose digest does not match (truncated,
bit-flipped, edited, copied from another key) is a miss: recomputed and rewritten, with a
warning naming the file. `force` ignores what is cached (and overwrites it)."""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import json
import warnings
from pathlib import Path

import numpy as np

from .. import __version__
from ..atomic import atomic_write_stream
from .errors import CookError

DIGEST = "__digest__"  # the entry's own digest, stored beside its arrays

# Bump a stage's revision when its output for the same inputs changes on purpose; the
# code hash below also changes the keys whenever any of the package's code changes.
STAGE_REVISIONS = {"import": 2, "charts": 3, "unwrap": 3, "bake": 2, "cut": 1, "selection": 2, "pca": 2, "texture": 1,
                   "set_pca": 1, "set_cpca": 1, "subset": 1, "vertex_bake": 1,
                   "bake_page": 1}


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """SHA-256 of the prt package's Python sources and compiled extensions, so that a
    cached stage is never reused by different code."""
    package = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    extensions = []
    for module in ("_runtime", "_baker"):
        spec = importlib.util.find_spec(f"prt.{module}")
        if spec and spec.origin:
            extensions.append(Path(spec.origin))
    for path in sorted(package.rglob("*.py")) + sorted(extensions):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def arrays_digest(stage: str, key: str, arrays: dict) -> str:
    """SHA-256 of a stage entry: its stage and key, then each array (sorted by name) as
    name, dtype, shape and C-order bytes."""
    digest = hashlib.sha256(f"prt-cook-cache\0{stage}\0{key}\0".encode())
    for name in sorted(arrays):
        array = np.asarray(arrays[name])
        digest.update(f"{name}\0{array.dtype.str}\0{array.shape}\0".encode())
        digest.update(np.ascontiguousarray(array).reshape(-1).view(np.uint8))  # the bytes, without a copy
    return "sha256:" + digest.hexdigest()


def file_hash(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return "sha256:" + digest.hexdigest()


class StageCache:
    def __init__(self, directory: Path, force: bool = False):
        self.directory = Path(directory)
        self.force = force
        self.hits: list[str] = []
        self.misses: list[str] = []

    def key(self, stage: str, payload: dict) -> str:
        document = {"stage": stage, "revision": STAGE_REVISIONS[stage], "prt": __version__, "code": code_version(),
                    "inputs": payload}
        return hashlib.sha256(json.dumps(document, sort_keys=True, default=str).encode()).hexdigest()

    def _path(self, stage: str, key: str) -> Path:
        return self.directory / stage / f"{key}.npz"

    def load(self, stage: str, key: str, *, counted: bool = True) -> dict | None:
        """The entry's arrays (digest checked), or None when it is missing or damaged (and
        with `force`). `counted`: whether it counts among the cook's stages hit or missed (a
        lightmap page's entry is part of its bake's)."""
        path = self._path(stage, key)
        if self.force or not path.is_file():
            if counted:
                self.misses.append(stage)
            return None
        problem = None
        try:
            with np.load(path, allow_pickle=False) as archive:
                data = {name: archive[name] for name in archive.files}
            stored = data.pop(DIGEST, None)
            if stored is None or stored.shape != () or stored.dtype.kind != "U":
                problem = "no digest"
            elif str(stored) != arrays_digest(stage, key, data):
                problem = "digest mismatch"
        except Exception as error:  # zip, npy-header and decoding errors of every kind
            problem = f"unreadable: {type(error).__name__}: {error}"
        if problem is not None:
            # a damaged entry is recomputed and overwritten
            warnings.warn(f"{path}: damaged cache entry ({problem}); recomputing it", UserWarning, stacklevel=2)
            if counted:
                self.misses.append(stage)
            return None
        if counted:
            self.hits.append(stage)
        return data

    def reload(self, stage: str, key: str) -> dict:
        """An entry stored or loaded (and checked) earlier in this cook, read again without its
        digest (a page of a level's visibility, read once for each pass over the bundle)."""
        path = self._path(stage, key)
        try:
            with np.load(path, allow_pickle=False) as archive:
                return {name: archive[name] for name in archive.files if name != DIGEST}
        except Exception as error:
            raise CookError(f"{path}: cannot read back the cache entry stored by this cook "
                            f"({type(error).__name__}: {error})") from None

    def store(self, stage: str, key: str, arrays: dict) -> None:
        path = self._path(stage, key)
        digest = np.array(arrays_digest(stage, key, arrays))
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            # streamed to the file: a level's coefficients are not copied into memory first
            atomic_write_stream(path, lambda stream: np.savez(stream, **arrays, **{DIGEST: digest}))
        except OSError as error:
            raise CookError(f"{getattr(error, 'filename', None) or path}: cannot write the cache entry "
                            f"({error.strerror or error})") from None


def json_array(value) -> np.ndarray:
    """Small JSON documents travel in the .npz as a 0-d unicode array."""
    return np.array(json.dumps(value, sort_keys=True))


def from_json_array(array: np.ndarray):
    return json.loads(str(array))
