"""Atomic file writes: a temporary file beside the target, fsync, rename. A reader sees the
old file or the new one, never half of one; on error nothing is left behind, and the
error (an OSError) names the target path.

The temporary file is `.<name>.<pid>-<random>.tmp`. A process killed while writing
(SIGKILL, power loss) cannot remove its own; the next write of the same target removes
every such file whose process is gone and that is older than the current process (and
`.<name>.<random>.tmp` files of the older naming, by age alone)."""

from __future__ import annotations

import os
import re
import stat
import tempfile
import time
from pathlib import Path

PROCESS_START = time.time()  # when this module was imported: about when the process started
_OURS = re.compile(r"(\d+)-[a-z0-9_]{8}")
_LEGACY = re.compile(r"[a-z0-9_]{8}")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # exists, owned by someone else
    return True


def stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Temporary files of `path` left by writers that are gone: named by this module, of a
    process that no longer runs (or of the older naming), and modified before the current
    process started."""
    path = Path(path)
    prefix, stale = f".{path.name}.", []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return []
    for entry in entries:
        name = entry.name
        if not (name.startswith(prefix) and name.endswith(".tmp")):
            continue
        middle = name[len(prefix):-len(".tmp")]
        ours = _OURS.fullmatch(middle)
        if ours is not None:
            if _alive(int(ours.group(1))):
                continue
        elif _LEGACY.fullmatch(middle) is None:
            continue
        try:
            info = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        if stat.S_ISREG(info.st_mode) and info.st_mtime < PROCESS_START:
            stale.append(Path(entry.path))
    return stale


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    removed = []
    for stale in stale_temporaries(path):
        try:
            stale.unlink()
            removed.append(stale)
        except OSError:
            pass
    return removed


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    atomic_write_stream(path, lambda stream: stream.write(data))


def atomic_write_stream(path: str | os.PathLike, write, keep=None) -> bool:
    """`write(stream)` fills the temporary file (a large output streams to disk instead of
    being built in memory first); then fsync and rename, as atomic_write_bytes. `keep`:
    called with the finished temporary file's path; when it returns True the temporary file
    is removed and `path` left as it is (an identical output already there). Returns whether
    `path` was replaced."""
    path = Path(path)
    remove_stale_temporaries(path)
    temporary = None
    try:
        descriptor, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}-",
                                                 suffix=".tmp")
        with os.fdopen(descriptor, "wb") as stream:
            write(stream)
            stream.flush()
            if keep is not None and keep(Path(temporary)):  # read back from the page cache: no fsync needed
                stream.close()
                Path(temporary).unlink()
                return False
            os.fsync(stream.fileno())
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual permissions
        os.replace(temporary, path)
        return True
    except BaseException as error:
        if temporary is not None:
            try:
                Path(temporary).unlink(missing_ok=True)
            except OSError:
                pass
        if isinstance(error, OSError):
            # name the file being written, not the temporary one (or none)
            raise OSError(error.errno, error.strerror or str(error), str(path)) from error
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))
