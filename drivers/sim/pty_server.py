"""A simulated instrument behind a real pseudo-terminal.

:class:`PtyServer` opens a pty pair in raw mode, keeps the slave open (so a driver may open
and close ``path`` as often as it likes), and serves a wire protocol
(:mod:`drivers.sim.wire_k10`, :mod:`~drivers.sim.wire_cr`, :mod:`~drivers.sim.wire_specbos`)
on the master in a background thread: each request's replies are sent after their
instrument delay divided by ``speed``, with the faults of a
:class:`~drivers.sim.faults.FaultPlan` applied. Drivers open ``path`` through real termios,
exactly as they open ``/dev/ttyUSB0``.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import pty
import select
import threading
import tty
from collections.abc import Iterable

from drivers.base import Closing
from drivers.sim.faults import Fault, FaultPlan
from drivers.sim.wire_base import Reply, Request, WireProtocol

__all__ = ["PtyServer"]

log = logging.getLogger(__name__)


class PtyServer(Closing):
    """Serve a wire protocol on a pseudo-terminal until closed.

    Parameters
    ----------
    wire
        The instrument side of the protocol.
    speed
        Time scale: replies come ``speed`` times sooner than the real instrument's.
    faults
        Faults (or fault specs) to inject, see :mod:`drivers.sim.faults`.

    Attributes
    ----------
    path
        The device path to open (``/dev/pts/N``).
    requests
        Every command received, in order.
    plan
        The fault plan (its ``applied`` lists the faults injected).
    disconnected
        Set when a ``disconnect`` fault has closed the pty, or the server has stopped.

    Examples
    --------
    >>> from drivers.base import Reading
    >>> from drivers.sim.wire_k10 import K10Wire
    >>> class Steady:
    ...     def measure(self):
    ...         return Reading((46.676, 51.338, 38.582), 0.0, 0.125, "steady")
    >>> from drivers.colorimeters.klein.k10 import K10
    >>> with PtyServer(K10Wire(Steady()), speed=100.0) as server:
    ...     with K10(server.path) as k10:
    ...         print(k10.identity, [round(v, 2) for v in k10.measure().XYZ_cd_m2])
    Klein K-10-A S/N 10001234 [46.68, 51.34, 38.58]
    """

    def __init__(
        self,
        wire: WireProtocol,
        *,
        speed: float = 1.0,
        faults: Iterable[Fault | str] = (),
    ) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed!r}")
        self.wire = wire
        self.speed = float(speed)
        self.plan = FaultPlan(faults, wire.measure_commands)
        self.requests: list[str] = []
        self.disconnected = threading.Event()
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self._hung = False
        self._master, self._slave = pty.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.path = os.ttyname(self._slave)
        self._wake_r, self._wake_w = os.pipe()
        self._thread = threading.Thread(
            target=self._run, name=f"PtyServer({wire.meter} on {self.path})", daemon=True
        )
        self._started = False
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return f"PtyServer({self.wire.meter!r} on {self.path!r})"

    # -- lifetime -----------------------------------------------------------------------------

    def start(self) -> PtyServer:
        """Start serving in a background thread; return ``self``."""
        if not self._started:
            self._started = True
            self._thread.start()
        return self

    def __enter__(self) -> PtyServer:
        return self.start()

    def close(self, timeout_s: float = 5.0) -> None:
        """Stop serving and close the pty (idempotent)."""
        self._stop.set()
        with contextlib.suppress(OSError):
            os.write(self._wake_w, b"x")
        if self._started and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        self._close_fds()
        for fd in (self._wake_r, self._wake_w):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._wake_r = self._wake_w = -1

    def wait(self, timeout_s: float | None = None) -> bool:
        """Wait until the server stops or disconnects; return whether it did."""
        return self.disconnected.wait(timeout_s)

    def _close_fds(self) -> None:
        with self._lock:
            for name in ("_master", "_slave"):
                fd = getattr(self, name)
                if fd >= 0:
                    with contextlib.suppress(OSError):
                        os.close(fd)
                    setattr(self, name, -1)
        self.disconnected.set()

    # -- serving ------------------------------------------------------------------------------

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                ready, _, _ = select.select([self._master, self._wake_r], [], [])
                if self._wake_r in ready or self._stop.is_set():
                    break
                try:
                    data = os.read(self._master, 4096)
                except BlockingIOError:
                    continue
                except OSError as exc:
                    if exc.errno == errno.EIO:  # no slave open: wait for one
                        self._stop.wait(0.05)
                        continue
                    raise
                if not data:
                    continue
                for request in self.wire.feed(data):
                    if not self._handle(request):
                        return
        except Exception as exc:  # a server bug must be visible, not a silent hang
            log.exception("%r failed", self)
            self.error = exc
        finally:
            self.disconnected.set()

    def _handle(self, request: Request) -> bool:
        """Answer one request; return ``False`` when the server must stop."""
        self.requests.append(request.command)
        log.debug("%s < %r", self.path, request.raw)
        if self._hung:
            return True
        fault = self.plan.fault_for(request.command)
        if fault is None:
            return self._send(self.wire.respond(request))
        log.debug("%s: fault %s on %r", self.path, fault.kind, request.command)
        if fault.kind == "drop":
            self.wire.respond(request)  # the instrument acts, the reply is lost
            return True
        if fault.kind == "disconnect":
            self._close_fds()
            return False
        if fault.kind == "stall":
            replies = self.wire.respond(request)
            if fault.stall_s is None:
                self._hung = True
                return True
            if self._stop.wait(fault.stall_s):
                return False
            return self._send(replies)
        if fault.kind == "error":
            code = fault.arg if fault.arg is not None else self.wire.default_error
            return self._send(self.wire.error_replies(request, code))
        replies = self.wire.respond(request)
        if fault.kind == "garbage":
            replies = [Reply(fault.garbage), *replies]
        elif fault.kind == "truncate":
            replies = _truncate(replies, None if fault.arg is None else int(fault.arg))
        return self._send(replies)

    def _send(self, replies: list[Reply]) -> bool:
        for reply in replies:
            if reply.delay_s > 0 and self._stop.wait(reply.delay_s / self.speed):
                return False
            if not self._write(reply.data):
                return False
        return True

    def _write(self, data: bytes) -> bool:
        log.debug("%s > %r", self.path, data)
        view = memoryview(data)
        while view:
            if self._stop.is_set():
                return False
            try:
                with self._lock:
                    if self._master < 0:
                        return False
                    written = os.write(self._master, view)
                view = view[written:]
            except BlockingIOError:
                self._stop.wait(0.01)  # the slave's input buffer is full
        return True


def _truncate(replies: list[Reply], keep: int | None) -> list[Reply]:
    """Keep the first ``keep`` bytes of the replies (default: half, at least one byte)."""
    total = sum(len(r.data) for r in replies)
    if total == 0:
        return replies
    keep = max(1, total // 2) if keep is None else keep
    keep = min(keep, total - 1) if total > 1 else keep
    out = []
    for reply in replies:
        if keep <= 0:
            break
        out.append(Reply(reply.data[:keep], reply.delay_s))
        keep -= len(reply.data)
    return out
