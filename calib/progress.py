"""How a run tells people what it is doing: a progress callback and the log notices.

Library modules log their notices (a plan that grows, an adaptive round, a re-read) on their
own loggers under ``calib`` and ``drivers``; the CLI shows the INFO ones on stderr through
:func:`notice_handler`. A trial run (``--dry-run`` on the simulator) is not the user's run:
inside :func:`quiet` the handler passes none of its notices on. The progress bar is the
caller's: :data:`Progress` is called with the number of patches to come and returns a
context manager that yields the callback each measured patch advances by one.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager
from contextvars import ContextVar
from typing import TextIO

__all__ = ["LOGGER_NAMES", "Progress", "notice_handler", "quiet"]

#: A progress bar: ``progress(total)`` opens it and yields ``update(count)``.
Progress = Callable[[int], AbstractContextManager[Callable[[int], None]]]

#: The parent loggers whose INFO notices people see.
LOGGER_NAMES = ("calib", "drivers")

_QUIET: ContextVar[bool] = ContextVar("tristim_quiet", default=False)


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Hold back the notices of what runs inside (in this thread or task only)."""
    token = _QUIET.set(True)
    try:
        yield
    finally:
        _QUIET.reset(token)


class _NotQuiet(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return not _QUIET.get()


@contextlib.contextmanager
def notice_handler(stream: TextIO, prefix: str = "calib") -> Iterator[None]:
    """Show the INFO notices of :data:`LOGGER_NAMES` on ``stream`` while inside."""
    handler = logging.StreamHandler(stream)
    handler.setFormatter(logging.Formatter(f"{prefix}: %(message)s"))
    handler.addFilter(_NotQuiet())
    saved = []
    for name in LOGGER_NAMES:
        logger = logging.getLogger(name)
        saved.append((logger, logger.level))
        logger.setLevel(logging.INFO)
        logger.addHandler(handler)
    try:
        yield
    finally:
        for logger, level in saved:
            logger.removeHandler(handler)
            logger.setLevel(level)
