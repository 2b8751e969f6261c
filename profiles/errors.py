"""Errors raised when a file cannot be read or written."""

from __future__ import annotations

__all__ = ["FileFormatError", "FileInUseError"]


class FileFormatError(ValueError):
    """A file is not what it should be; the message names the file and the fault."""


class FileInUseError(OSError):
    """Another process (or another open in this one) holds the file's lock.

    ``str(error)`` is one line naming the file and, where known, the holder's PID:
    ``"run.ti3 is in use by PID 4242: ..."``. An :class:`OSError`, so callers that report
    file errors in one line report this one too.
    """
