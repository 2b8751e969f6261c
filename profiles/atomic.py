"""Atomic file writes: a file is either the old one or the whole new one.

The new file gets the mode ``cp`` or ``install`` users expect, not the owner-only mode of
:func:`tempfile.mkstemp`: a file that did not exist gets ``0666 & ~umask`` (the kernel
applies the umask, and a default ACL, when the temporary file is created), and a file
that is replaced keeps its own permission bits. A write that fails removes its temporary
file, and its error names the file that was to be written.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from pathlib import Path

__all__ = ["write_atomic"]

#: Mode a new file is created with, before the umask (as ``open(path, "w")`` does).
NEW_FILE_MODE = 0o666
#: Attempts at a fresh temporary name before giving up (a clash is astronomically rare).
_NAME_ATTEMPTS = 100


def _create_temporary(path: Path) -> tuple[int, str]:
    """Create ``.<name>.<random>.tmp`` beside ``path``; return its fd and name."""
    directory = path.parent if str(path.parent) else Path(".")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for _ in range(_NAME_ATTEMPTS):
        name = str(directory / f".{path.name}.{secrets.token_hex(4)}.tmp")
        try:
            return os.open(name, flags, NEW_FILE_MODE), name
        except FileExistsError:
            continue
    raise FileExistsError(f"{path}: no free temporary name beside it")  # pragma: no cover


def _existing_mode(path: Path) -> int | None:
    """Return the permission bits of the regular file at ``path``, if there is one."""
    try:
        status = os.stat(path)
    except OSError:
        return None
    return stat.S_IMODE(status.st_mode) if stat.S_ISREG(status.st_mode) else None


def write_atomic(path: str | os.PathLike[str], data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    Text is written as UTF-8. A new file gets ``0666 & ~umask``; an existing one keeps
    its mode. Returns the path written.

    Raises
    ------
    OSError
        The write failed (no space, a read-only folder, ...); the message names ``path``,
        and no temporary file is left behind.
    """
    path = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    try:
        fd, tmp_name = _create_temporary(path)
    except OSError as exc:
        raise _naming(exc, path) from exc
    try:
        with os.fdopen(fd, "wb") as handle:
            mode = _existing_mode(path)
            if mode is not None:
                os.fchmod(handle.fileno(), mode)
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp_name, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        if isinstance(exc, OSError):
            raise _naming(exc, path) from exc
        raise
    return path


def _naming(exc: OSError, path: Path) -> OSError:
    """Return ``exc`` as the same kind of error about ``path`` (not the temporary name)."""
    if exc.errno is None:
        return exc
    return OSError(exc.errno, exc.strerror or os.strerror(exc.errno), str(path))
