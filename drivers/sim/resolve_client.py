"""A simulated Resolve-protocol client: connects to the calibration software, shows on a display.

It behaves as PGenerator's Resolve mode or dogegen do [protocols.md §6]: it connects to
the server (retrying until it listens), reads 4-byte big-endian length + XML messages and
shows each patch on a :class:`drivers.sim.SimulatedDisplay`. When the server closes the
connection (the calibration is over) the display goes back to what it showed before the
session (its first connection, or the first after the last such close), as a generator
leaving calibration mode does, and the client connects again. ``drop_after`` makes it
drop the connection itself (a TCP reset) after that many patches and come back
``drop_for_s`` later, keeping the last patch on the screen, as a network glitch would.
"""

from __future__ import annotations

import contextlib
import logging
import select
import socket
import struct
import threading
from typing import Any

from drivers.generators.registry import format_address, parse_address
from drivers.generators.resolve import (
    DEFAULT_PORT,
    MessageReader,
    ResolveError,
    ResolvePatch,
    decode_message,
)
from drivers.sim.endpoint import BackgroundEndpoint

__all__ = ["SimulatedResolveClient"]

log = logging.getLogger(__name__)


class SimulatedResolveClient(BackgroundEndpoint):
    """Connect to a Resolve-protocol server and show what it sends on a simulated display.

    Parameters
    ----------
    display
        Anything with ``show(RGB, *, bit_depth, window_percent, background)``,
        ``current_patch`` and ``show_patch(patch)`` (a :class:`drivers.sim.SimulatedDisplay`).
    server
        ``HOST:PORT`` or ``(host, port)`` of the calibration software.
    retry_interval_s
        Wait between connection attempts, wall-clock s.
    drop_after
        Drop the connection after this many patches of a connection (``None``: never).
    drop_for_s
        Stay away this long after a drop, wall-clock s.
    screen_size
        Pixels the simulated screen has (for messages whose geometry is in pixels).

    Attributes
    ----------
    patches
        Every patch received, in order.
    connections
        Connections made so far.
    drops
        Connections dropped on purpose so far.
    sessions_ended
        Connections the server closed (the display went back each time).
    connected
        Set while connected.
    error
        The exception that stopped the client thread, if any.
    """

    def __init__(
        self,
        display: Any,
        server: str | tuple[str, int] = ("127.0.0.1", DEFAULT_PORT),
        *,
        retry_interval_s: float = 0.05,
        drop_after: int | None = None,
        drop_for_s: float = 0.3,
        screen_size: tuple[int, int] = (1920, 1080),
    ) -> None:
        if drop_after is not None and drop_after < 1:
            raise ValueError(f"drop_after must be >= 1, got {drop_after}")
        self.display = display
        self.server = parse_address(server, default_port=DEFAULT_PORT)
        self.retry_interval_s = float(retry_interval_s)
        self.drop_after = drop_after
        self.drop_for_s = float(drop_for_s)
        self.screen_size = screen_size
        self.patches: list[ResolvePatch] = []
        self.connections = 0
        self.drops = 0
        self.sessions_ended = 0
        self.connected = threading.Event()
        self.error: BaseException | None = None
        self._before: Any = None
        self._init_background(f"SimulatedResolveClient({self.address})")

    @property
    def address(self) -> str:
        """Get ``HOST:PORT`` of the server it connects to."""
        return format_address(self.server)

    def __repr__(self) -> str:
        return f"SimulatedResolveClient(-> {self.address}, {self.connections} connections)"

    # -- the thread ------------------------------------------------------------------------

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                sock = self._connect()
                if sock is None:
                    continue
                dropped = self._serve(sock)
                self._stop.wait(self.drop_for_s if dropped else self.retry_interval_s)
        except Exception as exc:  # a bug must be visible, not a silent hang
            log.exception("%r failed", self)
            self.error = exc

    def _connect(self) -> socket.socket | None:
        try:
            sock = socket.create_connection(self.server, timeout=1.0)
        except OSError:
            self._stop.wait(self.retry_interval_s)
            return None
        sock.settimeout(None)
        self.connections += 1
        self.connected.set()
        self._notify()
        log.info("connected to the calibration software at %s", self.address)
        return sock

    def _serve(self, sock: socket.socket) -> bool:
        """Show what arrives until the server closes (False) or we drop on purpose (True)."""
        if self._before is None:  # a new session (a drop does not end one)
            self._before = self.display.current_patch
        reader = MessageReader()
        shown = 0
        dropped = False
        try:
            while not self._stop.is_set():
                watched: list[socket.socket | int] = [sock, self._wake_r]
                ready, _, _ = select.select(watched, [], [])
                if self._wake_r in ready:
                    break
                try:
                    data = sock.recv(65536)
                except OSError:
                    data = b""
                if not data:
                    log.info("the calibration software closed the connection")
                    self.display.show_patch(self._before)  # leave calibration mode
                    self._before = None
                    self.sessions_ended += 1
                    break
                try:
                    payloads = reader.feed(data)
                except ResolveError as exc:
                    log.warning("dropping the connection: %s", exc)
                    break
                for payload in payloads:
                    try:
                        patch = decode_message(payload, screen_size=self.screen_size)
                    except ResolveError as exc:
                        log.warning("ignoring a message: %s", exc)
                        continue
                    self.display.show(
                        patch.RGB,
                        bit_depth=patch.bits,
                        window_percent=patch.window_percent,
                        background=patch.background,
                    )
                    self.patches.append(patch)
                    self._notify()
                    shown += 1
                    if self.drop_after is not None and shown >= self.drop_after:
                        dropped = True
                        break
                if dropped:
                    self.drops += 1
                    log.info("dropping the connection after %d patches (as asked)", shown)
                    # a reset, as PGenerator+ closes (SO_LINGER 0) [G1]
                    sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
                    break
        finally:
            self.connected.clear()
            with contextlib.suppress(OSError):
                sock.close()
            self._notify()
        return dropped
