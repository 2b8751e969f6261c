"""The journal's file handling: ``O_APPEND`` opens, directory fsync, and the one-writer lock.

The lock is an advisory ``flock`` (exclusive, not waiting) on the journal's own file; the
PID of its holder is written to ``<journal>.lock`` beside it, for messages only.
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import os
from pathlib import Path

from profiles.errors import FileInUseError

__all__ = ["lock_path"]


def _fsync_directory(path: Path) -> None:
    try:
        fd = os.open(path.parent, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def lock_path(path: str | os.PathLike[str]) -> Path:
    """Return the file beside a journal that names the PID holding it (``<journal>.lock``)."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


def _lock(handle: io.FileIO, path: Path) -> None:
    """Take the journal's advisory lock (``flock``, exclusive, not waiting) and record
    this process's PID beside it.

    Raises
    ------
    FileInUseError
        Another open of the journal holds the lock; the message names its PID.
    """
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _lock_holder(path)
        who = f"PID {holder}" if holder is not None else "another process"
        raise FileInUseError(
            f"{path} is in use by {who}: another run is writing this journal; wait for it "
            "to finish or stop it"
        ) from None
    with contextlib.suppress(OSError):  # the PID is for messages only; the flock is the lock
        lock_path(path).write_text(f"{os.getpid()}\n", encoding="ascii")


def _lock_holder(path: Path) -> int | None:
    try:
        text = lock_path(path).read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return None
    return int(text) if text.isdigit() else None


def _unlock(path: Path) -> None:
    """Remove the PID file if it is this process's (the flock goes with the handle)."""
    if _lock_holder(path) == os.getpid():
        with contextlib.suppress(OSError):
            lock_path(path).unlink()


def _open_appending(path: Path, flags: int) -> io.FileIO:
    """Open ``path`` unbuffered with ``O_APPEND`` added to ``flags`` (``os.open`` flags)."""
    fd = os.open(path, flags | os.O_APPEND | getattr(os, "O_CLOEXEC", 0), 0o666)
    try:
        return io.FileIO(fd, "r+" if flags & os.O_RDWR else "w", closefd=True)
    except BaseException:
        os.close(fd)
        raise
