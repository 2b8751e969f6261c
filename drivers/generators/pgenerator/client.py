"""The PGenerator TCP client: this machine connects to a PGenerator and sends it patches.

:class:`PGeneratorPatternGenerator` puts the codec
(:mod:`drivers.generators.pgenerator.codec`) and a TCP connection in order: connect,
``IS_ALIVE``, ``CMD:GET_RESOLUTION``, then one ``RGB=RECTANGLE`` per patch, connecting
again once when the connection drops.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import math
import select
import socket
import time
from collections.abc import Sequence

from drivers.base import Closing
from drivers.generators.pgenerator.codec import (
    MAX_SCREEN_PX,
    ImplausibleResolution,
    PGeneratorCommandRejected,
    PGeneratorError,
    ReplyReader,
    _quote,
    encode_command,
    parse_resolution,
    rectangle_command,
    window_size_px,
)
from drivers.generators.registry import (
    GeneratorDisconnected,
    GeneratorError,
    GeneratorOptionError,
    GeneratorTimeout,
    format_address,
    parse_address,
)
from drivers.generators.resolve.codec import code_values

__all__ = ["DEFAULT_PORT", "REPLY_TIMEOUT_S", "PGeneratorPatternGenerator"]

log = logging.getLogger(__name__)

#: TCP port of the command protocol [G1 ``port_pattern=85``].
DEFAULT_PORT = 85
#: Reply timeout, s [G3 uses 10 s].
REPLY_TIMEOUT_S = 10.0
#: What to check when something accepts the connection and then drops it.
_LISTENING_HINT = "is a PGenerator listening there, and no other program connected to it?"
#: The reason of the ``ConnectionResetError`` raised on EOF (the peer closed).
_CLOSED_BY_PEER = "closed by the PGenerator"


class PGeneratorPatternGenerator(Closing):
    """Show patches on a PGenerator; meets :class:`drivers.base.PatternGenerator`.

    Construction connects, checks ``IS_ALIVE`` and asks the resolution. :meth:`show` sends
    one ``RGB=RECTANGLE`` and waits for ``OK``. A connection that drops is made again once
    (within ``reconnect_timeout_s``) and the command sent again.

    Parameters
    ----------
    host
        ``HOST`` or ``HOST:PORT`` of the PGenerator (port :data:`DEFAULT_PORT`), or
        ``(host, port)``.
    timeout_s
        Reply timeout, s.
    connect_timeout_s
        Connection timeout, s.
    reconnect_timeout_s
        How long to keep trying to connect again after a drop, s.
    resolution
        Screen size in pixels; ``None`` asks the PGenerator (``CMD:GET_RESOLUTION``).

    Attributes
    ----------
    address
        ``(host, port)`` connected to.
    resolution
        ``(width, height)`` of its screen, pixels.
    replies
        Every reply received, in order.

    Raises
    ------
    PGeneratorError
        If it cannot connect or the PGenerator does not answer as one.
    """

    def __init__(
        self,
        host: str | tuple[str, int],
        *,
        timeout_s: float = REPLY_TIMEOUT_S,
        connect_timeout_s: float = 5.0,
        reconnect_timeout_s: float = 10.0,
        resolution: tuple[int, int] | None = None,
    ) -> None:
        for name, value in (
            ("timeout_s", timeout_s),
            ("connect_timeout_s", connect_timeout_s),
            ("reconnect_timeout_s", reconnect_timeout_s),
        ):
            if not (math.isfinite(value) and value > 0):
                raise GeneratorOptionError(f"{name} must be > 0, got {value!r}")
        if resolution is not None and not (
            len(resolution) == 2
            and all(isinstance(v, int) and 1 <= v <= MAX_SCREEN_PX for v in resolution)
        ):
            raise GeneratorOptionError(
                f"resolution must be (width, height), each 1..{MAX_SCREEN_PX} pixels, "
                f"got {resolution!r}"
            )
        self.address = parse_address(host, default_port=DEFAULT_PORT)
        self.timeout_s = float(timeout_s)
        self.connect_timeout_s = float(connect_timeout_s)
        self.reconnect_timeout_s = float(reconnect_timeout_s)
        self.replies: list[str] = []
        self._sock: socket.socket | None = None
        self._reader = ReplyReader()
        self._closed = False
        self.sent = 0
        try:
            self._connect()
            reply = self._handshake("IS_ALIVE")
            if reply.strip().upper() not in ("ALIVE", "OK", "OK:ALIVE"):
                raise PGeneratorError(
                    f"{self._where()} answered {_quote(reply)} to IS_ALIVE, not ALIVE: "
                    "is that a PGenerator?"
                )
            if resolution is None:
                resolution = self._ask_resolution()
            self.resolution = (int(resolution[0]), int(resolution[1]))
        except BaseException:
            self.close()
            raise
        log.info("PGenerator at %s, %dx%d", self._where(), *self.resolution)

    def __repr__(self) -> str:
        return f"PGeneratorPatternGenerator({self._where()})"

    @property
    def identity(self) -> str:
        """Get ``PGenerator HOST:PORT (WxH)``."""
        return f"PGenerator {self._where()} ({self.resolution[0]}x{self.resolution[1]})"

    def _where(self) -> str:
        return format_address(self.address)

    def _handshake(self, command: str) -> str:
        """Exchange a session-start command; a connection lost there is a clear error."""
        try:
            return self._exchange(command)
        except OSError as exc:
            if isinstance(exc, GeneratorError):
                raise
            self._disconnect()
            raise PGeneratorError(
                f"the PGenerator at {self._where()} {_lost(exc)} before answering {command!r}: "
                f"{_LISTENING_HINT}"
            ) from None

    def _ask_resolution(self) -> tuple[int, int]:
        reply = self._handshake("CMD:GET_RESOLUTION")
        try:
            return parse_resolution(reply)
        except ImplausibleResolution as exc:
            raise ImplausibleResolution(
                f"the PGenerator at {self._where()} answered {exc}; check its output settings"
            ) from None
        except PGeneratorError:
            log.warning(
                "%s answered %s to CMD:GET_RESOLUTION; assuming 1920x1080",
                self._where(),
                _quote(reply),
            )
            return (1920, 1080)

    # -- the connection --------------------------------------------------------------------

    def _connect(self) -> None:
        try:
            sock = socket.create_connection(self.address, timeout=self.connect_timeout_s)
        except TimeoutError:
            raise GeneratorTimeout(
                f"no answer from a PGenerator at {self._where()} within "
                f"{self.connect_timeout_s:g} s: check its address (PGenerator shows it on its "
                "screen) and that it is on this network"
            ) from None
        except OSError as exc:
            raise PGeneratorError(
                f"cannot connect to a PGenerator at {self._where()}: {_connect_reason(exc)}"
            ) from None
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.settimeout(None)
        self._sock = sock
        self._reader = ReplyReader()

    def _disconnect(self) -> None:
        if self._sock is not None:
            with contextlib.suppress(OSError):
                self._sock.close()
        self._sock = None

    def _exchange(self, command: str) -> str:
        """Send ``command`` and return its reply (without the end bytes)."""
        if self._sock is None:
            raise GeneratorDisconnected(f"not connected to the PGenerator at {self._where()}")
        data = encode_command(command)
        log.debug("PGenerator %s < %r", self._where(), data)
        self._sock.sendall(data)
        deadline = time.monotonic() + self.timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise GeneratorTimeout(
                    f"the PGenerator at {self._where()} did not answer {command!r} within "
                    f"{self.timeout_s:g} s"
                )
            ready, _, _ = select.select([self._sock], [], [], remaining)
            if not ready:
                continue
            chunk = self._sock.recv(4096)
            if not chunk:
                raise ConnectionResetError(errno.ECONNRESET, _CLOSED_BY_PEER)
            log.debug("PGenerator %s > %r", self._where(), chunk)
            messages = self._reader.feed(chunk)
            if messages:
                self.replies.extend(messages)
                return messages[0]

    def _command(self, command: str) -> str:
        """Exchange ``command``, connecting again once if the connection has dropped."""
        try:
            return self._exchange(command)
        except (ConnectionError, OSError) as exc:
            if isinstance(exc, GeneratorError):
                raise
            log.info("the PGenerator at %s %s; connecting again", self._where(), _lost(exc))
            self._disconnect()
        deadline = time.monotonic() + self.reconnect_timeout_s
        while True:
            try:
                self._connect()
                break
            except GeneratorError:
                if time.monotonic() >= deadline:
                    raise GeneratorDisconnected(
                        f"lost the connection to the PGenerator at {self._where()} and could "
                        f"not connect again within {self.reconnect_timeout_s:g} s: check that "
                        "it is still on and on the network"
                    ) from None
                time.sleep(0.2)
        log.info("connected to the PGenerator at %s again", self._where())
        try:
            return self._exchange(command)
        except (ConnectionError, OSError) as exc:
            if isinstance(exc, GeneratorError):
                raise
            self._disconnect()
            raise GeneratorDisconnected(
                f"the PGenerator at {self._where()} {_lost(exc)} again right after connecting "
                f"again, at {command[:40]!r}: check that no other program is connected to it"
            ) from None

    # -- the contract ----------------------------------------------------------------------

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Draw one patch and wait for the PGenerator's ``OK``.

        Parameters
        ----------
        RGB, background
            Normalised code values ``(3,)`` in [0, 1] of the patch and of its surround.
        bit_depth
            8 (``RECTANGLE``) or 10 (``RECTANGLE10bit``).
        window_percent
            Patch area, percent of the screen (100 = full field).

        Raises
        ------
        PGeneratorCommandRejected
            If the PGenerator answers ``ERR``.
        GeneratorTimeout, GeneratorDisconnected
            If it does not answer, or the connection cannot be made again.
        """
        if self._closed:
            raise GeneratorDisconnected("the PGenerator pattern generator is closed")
        command = rectangle_command(
            code_values(RGB, bit_depth),
            window_size_px(window_percent, self.resolution),
            background_codes=code_values(background, bit_depth),
            bits=bit_depth,
        )
        reply = self._command(command)
        if reply.strip().upper() != "OK" and not reply.upper().startswith("OK:"):
            hint = ": it may not take 10-bit patches; try --bit-depth 8" if bit_depth == 10 else ""
            raise PGeneratorCommandRejected(
                f"the PGenerator at {self._where()} answered {reply!r} to {command!r}{hint}"
            )
        self.sent += 1

    def close(self) -> None:
        """Say ``QUIT`` and disconnect; PGenerator goes back to its own idle screen.

        PGenerator cannot report what it showed before, so nothing else is restored.
        """
        if self._closed:
            return
        self._closed = True
        if self._sock is not None:
            with contextlib.suppress(OSError):
                self._sock.sendall(encode_command("QUIT"))
        self._disconnect()


def _lost(exc: OSError) -> str:
    """Say what the peer did to the connection, for ``the PGenerator at H:P <this>``."""
    if isinstance(exc, ConnectionResetError) and exc.strerror == _CLOSED_BY_PEER:
        return "closed the connection"
    if exc.errno == errno.ECONNRESET:
        return "reset the connection"
    if exc.errno == errno.EPIPE:
        return "closed the connection"
    if isinstance(exc, TimeoutError):
        return "stopped reading"
    return f"broke the connection ({exc.strerror or exc})"


def _connect_reason(exc: OSError) -> str:
    if exc.errno in (errno.ECONNRESET, errno.ECONNABORTED, errno.EPIPE):
        return f"it accepted the connection and {_lost(exc)} at once: {_LISTENING_HINT}"
    if exc.errno == errno.ECONNREFUSED:
        return (
            "connection refused (is PGenerator running? its command port is 85; "
            "give --connect HOST:PORT for another)"
        )
    if exc.errno in (errno.EHOSTUNREACH, errno.ENETUNREACH):
        return "no route to it (is it on this network?)"
    if isinstance(exc, socket.gaierror):
        return f"unknown host ({exc.strerror})"
    return exc.strerror or str(exc)
