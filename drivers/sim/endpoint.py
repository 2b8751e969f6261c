"""A simulated network peer run in a background thread, with waits for tests.

Shared by the simulated Resolve client and the simulated PGenerator: the
thread, its stop event and wake-up pipe, and the ``wait_*`` methods tests use
instead of sleeping.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable
from typing import Any, Self

from drivers.base import Closing

__all__ = ["BackgroundEndpoint"]


class BackgroundEndpoint(Closing):
    """Base of simulated peers; subclasses define ``_run`` and call ``_init_background``."""

    patches: list[Any]
    connections: int

    def _init_background(self, thread_name: str) -> None:
        self._changed = threading.Condition()
        self._stop = threading.Event()
        self._wake_r, self._wake_w = os.pipe()
        self._thread = threading.Thread(target=self._run, name=thread_name, daemon=True)

    def _run(self) -> None:  # pragma: no cover - always overridden
        raise NotImplementedError

    def wait_for_patches(self, count: int, timeout_s: float) -> bool:
        """Wait until ``count`` patches have been shown in all; return whether they were."""
        return self.wait_until(lambda: len(self.patches) >= count, timeout_s)

    def wait_for_connections(self, count: int, timeout_s: float) -> bool:
        """Wait until ``count`` connections have been made in all; return whether they were."""
        return self.wait_until(lambda: self.connections >= count, timeout_s)

    def wait_until(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        """Wait until ``predicate()`` holds (checked at each change); return whether it did."""
        with self._changed:
            return self._changed.wait_for(predicate, timeout_s)

    def _notify(self) -> None:
        with self._changed:
            self._changed.notify_all()

    def start(self) -> Self:
        """Start the background thread; return ``self``."""
        if not self._thread.is_alive():
            self._thread.start()
        return self

    def __enter__(self) -> Self:
        return self.start()

    def close(self, timeout_s: float = 5.0) -> None:
        """Stop the thread and release what it holds (idempotent)."""
        self._stop.set()
        with contextlib.suppress(OSError):
            os.write(self._wake_w, b"x")
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        self._release()
        for fd in (self._wake_r, self._wake_w):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._wake_r = self._wake_w = -1

    def _release(self) -> None:
        """Close the subclass's own sockets; called by :meth:`close`."""
