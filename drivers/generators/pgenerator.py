"""PGenerator's own protocol, host side: this machine is the TCP client of a PGenerator.

PGenerator (a Raspberry Pi pattern generator; dogegen and others emulate it) listens on
TCP port 85. Every command and every reply ends with the two bytes 0x02 0x0D; replies
are ``OK``, ``OK:<data>``, ``ERR`` or ``ALIVE`` [protocols.md §7, G1][G3][G4]. A patch
is ``RGB=RECTANGLE;<w>,<h>;<res>;<r>,<g>,<b>;<br>,<bg>,<bb>;<pos>`` with the size in
pixels and ``-1,-1`` for centred. PGenerators on the network answer a UDP broadcast of
``Who is a PGenerator`` on port 1977 [G1 discovery.pm].

Example exchange (a 10 % window of mid grey on 1920×1080)::

    host -> "CMD:GET_RESOLUTION" 02 0D
    PG   -> "OK:1920x1080" 02 0D
    host -> "RGB=RECTANGLE;607,342;100;128,128,128;0,0,0;-1,-1" 02 0D
    PG   -> "OK" 02 0D
"""

from __future__ import annotations

import contextlib
import errno
import logging
import math
import re
import select
import socket
import time
from collections.abc import Sequence
from dataclasses import dataclass

from drivers.base import Closing
from drivers.generators.registry import (
    GeneratorDisconnected,
    GeneratorError,
    GeneratorOptionError,
    GeneratorTimeout,
    format_address,
    parse_address,
)
from drivers.generators.resolve import code_values

__all__ = [
    "DEFAULT_PORT",
    "DISCOVERY_PORT",
    "DISCOVERY_REQUEST",
    "END",
    "MAX_SCREEN_PX",
    "DiscoveredPGenerator",
    "ImplausibleResolution",
    "PGeneratorCommandRejected",
    "PGeneratorError",
    "PGeneratorPatch",
    "PGeneratorPatternGenerator",
    "ReplyReader",
    "discover_pgenerators",
    "encode_command",
    "parse_rectangle",
    "parse_resolution",
    "rectangle_command",
    "window_size_px",
]

log = logging.getLogger(__name__)

#: TCP port of the command protocol [G1 ``port_pattern=85``].
DEFAULT_PORT = 85
#: UDP port of discovery [G1 discovery.pm].
DISCOVERY_PORT = 1977
#: The discovery datagram [G1].
DISCOVERY_REQUEST = b"Who is a PGenerator"
#: What ends every command and reply [G1][G3].
END = b"\x02\r"
#: The ``res`` field: HCFR sends 100, pgen_client 0; its meaning is not documented.
RESOLUTION_FIELD = 100
#: Reply timeout, s [G3 uses 10 s].
REPLY_TIMEOUT_S = 10.0
#: Largest screen side a resolution may give, pixels (a 16K screen is 15360 x 8640).
MAX_SCREEN_PX = 16384
#: Longest reply quoted in a message, characters.
_QUOTE_CHARS = 80
#: What to check when something accepts the connection and then drops it.
_LISTENING_HINT = "is a PGenerator listening there, and no other program connected to it?"
#: The reason of the ``ConnectionResetError`` raised on EOF (the peer closed).
_CLOSED_BY_PEER = "closed by the PGenerator"


class PGeneratorError(GeneratorError):
    """A fault of the link to a PGenerator."""


class PGeneratorCommandRejected(PGeneratorError):
    """The PGenerator answered ``ERR`` (or something unexpected) to a command."""


class ImplausibleResolution(PGeneratorError):
    """A resolution reply parses but names no real screen (0, or above
    :data:`MAX_SCREEN_PX` pixels a side)."""


def _quote(reply: str) -> str:
    """Return ``repr(reply)``, cut to :data:`_QUOTE_CHARS` characters."""
    if len(reply) <= _QUOTE_CHARS:
        return repr(reply)
    return f"{reply[:_QUOTE_CHARS]!r}... ({len(reply)} characters)"


# -- codec -------------------------------------------------------------------------------


def encode_command(command: str) -> bytes:
    """Return the bytes of ``command`` with its 0x02 0x0D end.

    Examples
    --------
    >>> encode_command("IS_ALIVE")
    b'IS_ALIVE\\x02\\r'
    """
    data = command.encode("ascii")
    if b"\x02" in data or b"\x00" in data:
        raise GeneratorOptionError(f"a PGenerator command cannot contain 0x02 or NUL: {command!r}")
    return data + END


class ReplyReader:
    """Split a byte stream into messages ending 0x02 0x0D (or NUL, as dogegen ends replies).

    Examples
    --------
    >>> reader = ReplyReader()
    >>> reader.feed(b"OK:1920x1080\\x02"), reader.feed(b"\\rALIVE\\x00")
    ([], ['OK:1920x1080', 'ALIVE'])
    """

    def __init__(self, *, max_bytes: int = 65536) -> None:
        self._buffer = b""
        self._max_bytes = max_bytes

    def feed(self, data: bytes) -> list[str]:
        """Return the complete messages now available, without their ends."""
        self._buffer += data
        messages = []
        while True:
            cut = _first_end(self._buffer)
            if cut is None:
                break
            index, size = cut
            messages.append(self._buffer[:index].decode("latin-1").strip("\r\n"))
            self._buffer = self._buffer[index + size :]
        if len(self._buffer) > self._max_bytes:
            raise PGeneratorError(f"no message end in {len(self._buffer)} bytes")
        return messages


def _first_end(buffer: bytes) -> tuple[int, int] | None:
    ends = [(buffer.find(END), len(END)), (buffer.find(b"\x00"), 1)]
    found = [(i, n) for i, n in ends if i >= 0]
    return min(found) if found else None


def parse_resolution(reply: str) -> tuple[int, int]:
    """Return ``(width, height)`` from a ``CMD:GET_RESOLUTION`` reply such as ``OK:1920x1080``.

    Raises
    ------
    ImplausibleResolution
        For a reply of that form whose sides are 0 or above :data:`MAX_SCREEN_PX`.
    PGeneratorError
        For any other reply.

    Examples
    --------
    >>> parse_resolution("OK:3840x2160")
    (3840, 2160)
    """
    match = re.fullmatch(r"\s*OK:\s*(\d+)\s*[xX]\s*(\d+)\s*", reply)
    if match is None:
        raise PGeneratorError(
            f"expected OK:<width>x<height> to CMD:GET_RESOLUTION, got {_quote(reply)}"
        )
    sides = (match[1].lstrip("0"), match[2].lstrip("0"))
    if any(len(side) > len(str(MAX_SCREEN_PX)) for side in sides):  # no int() of 5000 digits
        width = height = 0
    else:
        width, height = int(match[1]), int(match[2])
    if not (1 <= width <= MAX_SCREEN_PX and 1 <= height <= MAX_SCREEN_PX):
        raise ImplausibleResolution(
            f"{_quote(reply)} to CMD:GET_RESOLUTION, which is not a real screen size: each "
            f"side must be 1..{MAX_SCREEN_PX} pixels"
        )
    return width, height


def window_size_px(window_percent: float, resolution: tuple[int, int]) -> tuple[int, int]:
    """Return the patch's ``(width, height)`` in pixels: ``sqrt(area) ×`` the screen [G4].

    Examples
    --------
    >>> window_size_px(10.0, (1920, 1080))
    (607, 342)
    >>> window_size_px(100.0, (1920, 1080))
    (1920, 1080)
    """
    window_percent = float(window_percent)
    if not (math.isfinite(window_percent) and 0.0 < window_percent <= 100.0):
        raise GeneratorOptionError(f"window size must be in (0, 100] %, got {window_percent}")
    side = math.sqrt(window_percent / 100.0)
    width, height = resolution
    return (max(1, round(side * width)), max(1, round(side * height)))


def rectangle_command(
    RGB_codes: Sequence[int],
    size_px: tuple[int, int],
    *,
    background_codes: Sequence[int] = (0, 0, 0),
    bits: int = 8,
    position: tuple[int, int] = (-1, -1),
) -> str:
    """Return the ``RGB=RECTANGLE;...`` command of one patch (``RECTANGLE10bit`` at 10 bits).

    Examples
    --------
    >>> rectangle_command((128, 128, 128), (607, 342))
    'RGB=RECTANGLE;607,342;100;128,128,128;0,0,0;-1,-1'
    """
    if bits not in (8, 10):
        raise GeneratorOptionError(f"PGenerator takes 8- or 10-bit code values, not {bits}-bit")
    draw = "RECTANGLE" if bits == 8 else "RECTANGLE10bit"
    r, g, b = (int(v) for v in RGB_codes)
    br, bg, bb = (int(v) for v in background_codes)
    w, h = size_px
    x, y = position
    return f"RGB={draw};{w},{h};{RESOLUTION_FIELD};{r},{g},{b};{br},{bg},{bb};{x},{y}"


@dataclass(frozen=True)
class PGeneratorPatch:
    """A parsed ``RGB=RECTANGLE`` command.

    Attributes
    ----------
    RGB_codes, background_codes
        Integer code values of the patch and of the surround.
    bits
        8, or 10 for ``RECTANGLE10bit``.
    size_px
        Patch ``(width, height)``, pixels.
    position
        ``(x, y)`` of the patch, ``(-1, -1)`` for centred.
    """

    RGB_codes: tuple[int, int, int]
    background_codes: tuple[int, int, int]
    bits: int
    size_px: tuple[int, int]
    position: tuple[int, int]

    def window_percent(self, resolution: tuple[int, int]) -> float:
        """Return the patch area, percent of a screen of ``resolution`` pixels."""
        width, height = resolution
        area = min(self.size_px[0], width) * min(self.size_px[1], height)
        return float(min(max(100.0 * area / (width * height), 1e-6), 100.0))

    @property
    def RGB(self) -> tuple[float, float, float]:
        """Get the patch's normalised code values in [0, 1]."""
        top = float(2**self.bits - 1)
        return (self.RGB_codes[0] / top, self.RGB_codes[1] / top, self.RGB_codes[2] / top)

    @property
    def background(self) -> tuple[float, float, float]:
        """Get the surround's normalised code values in [0, 1]."""
        top = float(2**self.bits - 1)
        c = self.background_codes
        return (c[0] / top, c[1] / top, c[2] / top)


def parse_rectangle(command: str) -> PGeneratorPatch:
    """Parse ``RGB=RECTANGLE;w,h;res;r,g,b;br,bg,bb;pos[;text]`` (the simulator's side).

    Raises
    ------
    PGeneratorCommandRejected
        For anything else, or values out of range.

    Examples
    --------
    >>> parse_rectangle("RGB=RECTANGLE;607,342;100;128,128,128;0,0,0;-1,-1").size_px
    (607, 342)
    """
    if not command.startswith("RGB="):
        raise PGeneratorCommandRejected(f"not an RGB= command: {command!r}")
    fields = command[4:].split(";")
    if len(fields) < 6 or fields[0].upper() not in ("RECTANGLE", "RECTANGLE10BIT"):
        raise PGeneratorCommandRejected(
            f"expected RGB=RECTANGLE;w,h;res;r,g,b;br,bg,bb;pos: {command!r}"
        )
    bits = 10 if fields[0].upper() == "RECTANGLE10BIT" else 8
    try:
        size = _integers(fields[1], 2)
        RGB = _integers(fields[3], 3)
        background = _integers(fields[4], 3)
        position = _integers(fields[5], None)
    except ValueError:
        raise PGeneratorCommandRejected(f"bad numbers in {command!r}") from None
    top = 2**bits - 1
    if not all(0 <= v <= top for v in (*RGB, *background)) or min(size) < 1:
        raise PGeneratorCommandRejected(f"values out of range in {command!r}")
    return PGeneratorPatch(
        (RGB[0], RGB[1], RGB[2]),
        (background[0], background[1], background[2]),
        bits,
        (size[0], size[1]),
        (position[0], position[1]) if len(position) >= 2 else (-1, -1),
    )


def _integers(text: str, count: int | None) -> list[int]:
    values = [int(v) for v in text.split(",")]
    if count is not None and len(values) != count:
        raise ValueError(text)
    return values


# -- discovery ---------------------------------------------------------------------------


@dataclass(frozen=True)
class DiscoveredPGenerator:
    """A PGenerator that answered discovery: its address and what it said."""

    host: str
    reply: str


def discover_pgenerators(
    *,
    timeout_s: float = 1.0,
    address: str = "255.255.255.255",
    port: int = DISCOVERY_PORT,
) -> list[DiscoveredPGenerator]:
    """Broadcast ``Who is a PGenerator`` and collect the answers for ``timeout_s``.

    Any reply counts: emulators answer with free text [G2]. ``address`` may be a unicast
    address (the tests use 127.0.0.1).

    Returns
    -------
    list of DiscoveredPGenerator
        One per answering host, in the order they answered.
    """
    found: dict[str, DiscoveredPGenerator] = {}
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        try:
            sock.sendto(DISCOVERY_REQUEST, (address, port))
        except OSError as exc:
            raise PGeneratorError(
                f"cannot send PGenerator discovery to {address}:{port}: {exc.strerror or exc}"
            ) from None
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            ready, _, _ = select.select([sock], [], [], remaining)
            if not ready:
                break
            with contextlib.suppress(OSError):
                data, peer = sock.recvfrom(1024)
                host = str(peer[0])
                if host not in found:
                    reply = data.decode("latin-1").strip("\x00\x02\r\n ")
                    found[host] = DiscoveredPGenerator(host, reply)
    return list(found.values())


# -- the client --------------------------------------------------------------------------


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
