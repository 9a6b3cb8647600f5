"""Input files as the cooker sees them: absolute paths (symlinks resolved, or kept as
given for the depfile) and the check, before anything is opened, that an input is a
regular file: a FIFO would block the reader forever, a device (/dev/zero) never ends."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from .errors import CookError

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def kind_of(mode: int) -> str:
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a regular file"


def absolute(path: str | os.PathLike) -> Path:
    """The path made absolute and normalised, symlinks kept (the path as given)."""
    return Path(os.path.abspath(os.fspath(path)))


def resolved(path: str | os.PathLike, where: str) -> Path:
    """The path with every symlink resolved (as Path.resolve()); a symlink loop is a CookError."""
    try:
        os.stat(path)
    except OSError as error:
        if error.errno == errno.ELOOP:
            raise CookError(f"{where}: {path} is a symlink loop") from None
    try:
        return Path(os.path.realpath(os.fspath(path)))
    except (OSError, ValueError) as error:
        raise CookError(f"{where}: cannot resolve {path} ({error})") from None


def problem(path: str | os.PathLike) -> str | None:
    """Why `path` cannot be read as an input file, or None when it is a regular file."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return "file not found"
    except OSError as error:
        if error.errno == errno.ELOOP:
            return "a symlink loop"
        return f"cannot read ({error.strerror or error})"
    if not stat.S_ISREG(mode):
        return f"not a regular file ({kind_of(mode)})"
    return None


def require_regular(path: str | os.PathLike, where: str) -> None:
    found = problem(path)
    if found is not None:
        raise CookError(f"{where}: {found}")


def read_regular(path: str | os.PathLike, where: str, limit: int | None = None) -> bytes:
    """The bytes of a regular file. Opened non-blocking and checked on the open descriptor,
    so a FIFO swapped in after a check cannot block the read; more than `limit` bytes is a
    CookError."""
    descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(descriptor, "rb") as stream:
        require_regular(descriptor, where)
        data = stream.read() if limit is None else stream.read(limit + 1)
    if limit is not None and len(data) > limit:
        raise CookError(f"{where}: larger than {limit:,} bytes")
    return data


def link_chain(path: str | os.PathLike) -> list[Path]:
    """The path as given (absolute) and every symlink it goes through to its target, the
    target last: a depfile lists them all, so repointing a link rebuilds (CMake DEPFILE)."""
    chain = [absolute(path)]
    current = chain[0]
    for _ in range(40):
        try:
            if not current.is_symlink():
                break
            target = os.readlink(current)
        except OSError:
            break
        current = absolute(current.parent / target)
        chain.append(current)
    try:
        final = Path(os.path.realpath(chain[0]))
    except (OSError, ValueError):
        final = chain[-1]
    chain.append(final)
    seen, result = set(), []
    for item in chain:
        if item not in seen:
            seen.add(item)
            result.append(item)
    return result
