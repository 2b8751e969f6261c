"""The DaVinci Resolve calibration protocol, calibration-software side (a TCP server).

The pattern generator (DaVinci Resolve, PGenerator's Resolve mode, dogegen, pgen_client)
connects to this machine, by default on port 20002, and shows each patch it is sent. A
message is a 4-byte big-endian length and that many bytes of UTF-8 XML, one per patch;
the generator sends nothing back [protocols.md §6, D1][G1][G2][G3]. This module holds
the codec (pure functions both ways, the simulator uses the decoder) and
:class:`ResolvePatternGenerator`.

Example of a message (the CalMAN form DisplayCAL sends, on one line)::

    <?xml version="1.0" encoding="utf-8"?><calibration>
    <color red="512" green="512" blue="512" bits="10"/>
    <background red="0" green="0" blue="0" bits="10"/>
    <geometry x="0.4500" y="0.4500" cx="0.1000" cy="0.1000"/></calibration>

``geometry`` is the top-left corner and the size as fractions of the screen. The window
size of :meth:`ResolvePatternGenerator.show` is an *area* percentage, so a 10 % window is
``cx = cy = sqrt(0.1) = 0.3162``.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import math
import re
import select
import socket
import struct
import time
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from drivers.base import Closing
from drivers.generators.registry import (
    GeneratorDisconnected,
    GeneratorError,
    GeneratorOptionError,
    GeneratorTimeout,
    format_address,
    parse_address,
)

__all__ = [
    "DEFAULT_PORT",
    "MAX_MESSAGE_BYTES",
    "MessageReader",
    "NoClientError",
    "ResolveError",
    "ResolvePatch",
    "ResolvePatternGenerator",
    "code_values",
    "decode_message",
    "encode_message",
    "frame",
    "geometry_for",
]

log = logging.getLogger(__name__)

#: Port the calibration software listens on [D1 config.py][G1][G2].
DEFAULT_PORT = 20002
#: Longest message a generator accepts [G1 rejects length <= 0 or > 65536].
MAX_MESSAGE_BYTES = 65536
#: Generators that treat cx, cy >= this as full field [G1].
FULL_FIELD_FRACTION = 0.99

_HINT = (
    "start PGenerator's Resolve mode (or Resolve's Monitor calibration > CalMAN, or dogegen) "
    "and point it at this machine"
)


class ResolveError(GeneratorError):
    """A fault of the Resolve protocol link."""


class NoClientError(ResolveError, GeneratorTimeout):
    """No Resolve client connected (or came back) within the timeout."""


# -- codec -------------------------------------------------------------------------------


def code_values(RGB: Sequence[float], bits: int) -> tuple[int, int, int]:
    """Return ``round(RGB * (2**bits - 1))`` for normalised values in [0, 1].

    Raises
    ------
    GeneratorOptionError
        For a bit depth outside 1..16, values outside [0, 1], NaN, or not 3 values.
    """
    if isinstance(bits, bool) or not isinstance(bits, int) or not 1 <= bits <= 16:
        raise GeneratorOptionError(f"bit depth must be an integer in 1..16, got {bits!r}")
    values = [float(v) for v in RGB]
    if len(values) != 3 or not all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in values):
        raise GeneratorOptionError(f"RGB must be 3 values in [0, 1], got {tuple(RGB)!r}")
    top = 2**bits - 1
    return (round(values[0] * top), round(values[1] * top), round(values[2] * top))


def geometry_for(window_percent: float) -> tuple[float, float, float, float]:
    """Return ``(x, y, cx, cy)``, fractions of the screen, of a centred window.

    Parameters
    ----------
    window_percent
        Patch area, percent of the screen, in (0, 100]; the window has the screen's shape.

    Examples
    --------
    >>> geometry_for(100.0)
    (0.0, 0.0, 1.0, 1.0)
    >>> [round(v, 4) for v in geometry_for(10.0)]
    [0.3419, 0.3419, 0.3162, 0.3162]
    """
    window_percent = float(window_percent)
    if not (math.isfinite(window_percent) and 0.0 < window_percent <= 100.0):
        raise GeneratorOptionError(f"window size must be in (0, 100] %, got {window_percent}")
    side = math.sqrt(window_percent / 100.0)
    corner = (1.0 - side) / 2.0
    return (corner, corner, side, side)


def encode_message(
    RGB_codes: Sequence[int],
    *,
    bits: int = 8,
    background_codes: Sequence[int] = (0, 0, 0),
    geometry: Sequence[float] = (0.0, 0.0, 1.0, 1.0),
) -> bytes:
    """Return one framed message: the 4-byte big-endian length and the CalMAN-form XML.

    Parameters
    ----------
    RGB_codes, background_codes
        Integer code values of the patch and of its surround, each in ``0..2**bits - 1``.
    bits
        Code value depth written in both ``bits`` attributes.
    geometry
        ``(x, y, cx, cy)``: top-left corner and size, fractions of the screen (4 decimals).

    Examples
    --------
    >>> message = encode_message((512, 512, 512), bits=10, geometry=(0.45, 0.45, 0.1, 0.1))
    >>> message[:4].hex(), len(message) - 4
    ('000000df', 223)
    """
    top = 2**bits - 1
    for name, codes in (("RGB", RGB_codes), ("background", background_codes)):
        if len(codes) != 3 or not all(isinstance(c, int) and 0 <= c <= top for c in codes):
            raise GeneratorOptionError(f"{name} codes must be 3 integers in 0..{top}: {codes!r}")
    x, y, cx, cy = (float(v) for v in geometry)
    r, g, b = RGB_codes
    br, bg, bb = background_codes
    text = (
        '<?xml version="1.0" encoding="utf-8"?><calibration>'
        f'<color red="{r}" green="{g}" blue="{b}" bits="{bits}"/>'
        f'<background red="{br}" green="{bg}" blue="{bb}" bits="{bits}"/>'
        f'<geometry x="{x:.4f}" y="{y:.4f}" cx="{cx:.4f}" cy="{cy:.4f}"/>'
        "</calibration>"
    )
    return frame(text.encode("utf-8"))


def frame(payload: bytes) -> bytes:
    """Return ``payload`` behind its 4-byte big-endian length."""
    if not 0 < len(payload) <= MAX_MESSAGE_BYTES:
        raise ResolveError(f"a Resolve message must be 1..{MAX_MESSAGE_BYTES} bytes long")
    return struct.pack(">I", len(payload)) + payload


@dataclass(frozen=True)
class ResolvePatch:
    """One decoded message: what the generator is asked to show.

    Attributes
    ----------
    RGB_codes, background_codes
        Integer code values of the patch and of the surround.
    bits
        Their depth (8 when the message names none [G1]).
    geometry
        ``(x, y, cx, cy)`` as fractions of the screen (pixel values already divided by the
        screen size).
    """

    RGB_codes: tuple[int, int, int]
    background_codes: tuple[int, int, int]
    bits: int
    geometry: tuple[float, float, float, float]

    @property
    def RGB(self) -> tuple[float, float, float]:
        """Get the patch's normalised code values in [0, 1]."""
        return _normalised(self.RGB_codes, self.bits)

    @property
    def background(self) -> tuple[float, float, float]:
        """Get the surround's normalised code values in [0, 1]."""
        return _normalised(self.background_codes, self.bits)

    @property
    def window_percent(self) -> float:
        """Get the patch area, percent of the screen (100 when it is full field)."""
        cx, cy = self.geometry[2], self.geometry[3]
        if cx >= FULL_FIELD_FRACTION and cy >= FULL_FIELD_FRACTION:
            return 100.0
        return float(min(max(cx * cy * 100.0, 1e-6), 100.0))


def _normalised(codes: tuple[int, int, int], bits: int) -> tuple[float, float, float]:
    top = float(2**bits - 1)
    return (min(codes[0] / top, 1.0), min(codes[1] / top, 1.0), min(codes[2] / top, 1.0))


_NUMBER = re.compile(r"^\s*[-+]?(\d+([.,]\d*)?|[.,]\d+)([eE][-+]?\d+)?\s*$")


def _number(element: ET.Element, name: str, default: float | None = None) -> float:
    text = element.get(name)
    if text is None:
        if default is None:
            raise ResolveError(f"<{element.tag}> has no {name!r} attribute")
        return default
    if not _NUMBER.match(text):
        raise ResolveError(f"<{element.tag} {name}={text!r}> is not a number")
    return float(text.replace(",", "."))


def decode_message(payload: bytes, *, screen_size: tuple[int, int] = (1920, 1080)) -> ResolvePatch:
    """Decode the XML of one message (without its length), tolerantly.

    Accepts the CalMAN form (``color``, ``background``, ``geometry``) and the LightSpace
    form (``shapes/rectangle``: one rectangle is the patch; with two, the first is the
    background and the second the patch, ``colex`` carrying deeper values) [protocols.md
    §6]. Attribute order, self-closing tags with or without a space, decimal commas and
    pixel geometry (values > 1, divided by ``screen_size``) are all accepted.

    Raises
    ------
    ResolveError
        For XML that does not parse or has no colour.
    """
    try:
        root = ET.fromstring(payload.decode("utf-8-sig"))
    except (UnicodeDecodeError, ET.ParseError) as exc:
        raise ResolveError(f"not a Resolve message ({exc}): {payload[:80]!r}") from None
    if root.tag != "calibration":
        raise ResolveError(f"not a Resolve message: root <{root.tag}>, expected <calibration>")
    rectangles = root.findall("./shapes/rectangle")
    background = root.find("background")
    if rectangles:
        patch = rectangles[-1]
        colour = patch.find("colex")
        if colour is None:
            colour = patch.find("color")
        geometry = patch.find("geometry")
        if len(rectangles) > 1:
            background = rectangles[0].find("colex")
            if background is None:
                background = rectangles[0].find("color")
    else:
        colour = root.find("color")
        geometry = root.find("geometry")
    if colour is None:
        raise ResolveError("the Resolve message has no <color> element")
    bits = int(_number(colour, "bits", 8.0))
    if not 1 <= bits <= 16:
        raise ResolveError(f"the Resolve message has bits={bits}, expected 8 or 10")
    RGB = _codes(colour, bits)
    if background is not None:
        background_bits = int(_number(background, "bits", float(bits)))
        codes = _codes(background, background_bits)
        if background_bits != bits:
            scale = (2**bits - 1) / (2**background_bits - 1)
            codes = (round(codes[0] * scale), round(codes[1] * scale), round(codes[2] * scale))
        background_codes = codes
    else:
        background_codes = (0, 0, 0)
    if geometry is None:
        place = (0.0, 0.0, 1.0, 1.0)
    else:
        x, y = _number(geometry, "x", 0.0), _number(geometry, "y", 0.0)
        cx, cy = _number(geometry, "cx", 1.0), _number(geometry, "cy", 1.0)
        if max(x, y, cx, cy) > 1.0:  # pixels (as pgen_client's test sends)
            width, height = screen_size
            x, cx, y, cy = x / width, cx / width, y / height, cy / height
        place = (x, y, cx, cy)
    return ResolvePatch(RGB, background_codes, bits, place)


def _codes(element: ET.Element, bits: int) -> tuple[int, int, int]:
    top = 2**bits - 1
    values = []
    for name in ("red", "green", "blue"):
        value = _number(element, name)
        values.append(min(max(round(value), 0), top))
    return (values[0], values[1], values[2])


class MessageReader:
    """Split a byte stream into message payloads (4-byte big-endian length + XML).

    Examples
    --------
    >>> reader = MessageReader()
    >>> wire = encode_message((255, 0, 0))
    >>> reader.feed(wire[:10]), len(reader.feed(wire[10:])[0]) == len(wire) - 4
    ([], True)
    """

    def __init__(self) -> None:
        self._buffer = b""

    def feed(self, data: bytes) -> list[bytes]:
        """Return the complete payloads now available.

        Raises
        ------
        ResolveError
            For a length of 0 or above :data:`MAX_MESSAGE_BYTES` (the stream is lost).
        """
        self._buffer += data
        payloads = []
        while len(self._buffer) >= 4:
            (length,) = struct.unpack(">I", self._buffer[:4])
            if not 0 < length <= MAX_MESSAGE_BYTES:
                self._buffer = b""
                raise ResolveError(f"bad Resolve message length {length}")
            if len(self._buffer) < 4 + length:
                break
            payloads.append(self._buffer[4 : 4 + length])
            self._buffer = self._buffer[4 + length :]
        return payloads


# -- the server --------------------------------------------------------------------------


class ResolvePatternGenerator(Closing):
    """Show patches through a Resolve client; meets :class:`drivers.base.PatternGenerator`.

    Construction listens on ``listen`` and waits for the first client. :meth:`show` sends
    one message; before each it checks the connection, and a client that has gone (closed,
    reset) is noticed there: the generator waits up to ``reconnect_timeout_s`` for it to
    come back and sends the patch to it.

    **One generator per session.** While a client is connected, every other connection is
    accepted and closed at once, and logged at WARNING naming the peer: a port scan, a
    second generator or a stray connect cannot take the run over. After the client
    drops, only a connection from the same host (its IP address) is taken as its
    reconnect; others are refused the same way while the generator keeps waiting.

    Parameters
    ----------
    listen
        ``HOST:PORT`` or ``(host, port)`` to listen on; 127.0.0.1 (this machine only) unless
        told otherwise, port :data:`DEFAULT_PORT`; port 0 picks a free one
        (:attr:`address`).
    wait_timeout_s
        How long to wait for the first client, s.
    reconnect_timeout_s
        How long to wait for a dropped client to come back, s (default: ``wait_timeout_s``).
    send_timeout_s
        A client that stops reading for this long is an error, s.
    drop_check_s
        After each send, watch the connection this long, s: a client that drops on
        receiving the patch (so may not have shown it) gets it again when it is back.
    bits
        Code value depth to send; ``None`` sends each patch at the depth :meth:`show` is
        given (dogegen shows only 10-bit messages).

    Attributes
    ----------
    address
        The ``(host, port)`` listened on.
    client_address
        The connected client's ``(host, port)``, or ``None``.
    connections
        How many clients have connected so far (the first and its reconnects).
    refused
        How many other connections were refused.
    sent
        Messages sent so far.

    Raises
    ------
    ResolveError
        If the address cannot be listened on (in use, not this machine's, privileged).
    NoClientError
        If no client connects within ``wait_timeout_s``.

    Notes
    -----
    Progress for people ("waiting for a Resolve client on ...", "client connected",
    "client dropped") goes to the module's logger at INFO; the CLI shows it.
    """

    def __init__(
        self,
        listen: str | tuple[str, int] = ("127.0.0.1", DEFAULT_PORT),
        *,
        wait_timeout_s: float = 30.0,
        reconnect_timeout_s: float | None = None,
        send_timeout_s: float = 5.0,
        drop_check_s: float = 0.01,
        bits: int | None = None,
    ) -> None:
        for name, value in (("wait_timeout_s", wait_timeout_s), ("send_timeout_s", send_timeout_s)):
            if not (math.isfinite(value) and value > 0):
                raise GeneratorOptionError(f"{name} must be > 0, got {value!r}")
        if reconnect_timeout_s is not None and not reconnect_timeout_s > 0:
            raise GeneratorOptionError(
                f"reconnect_timeout_s must be > 0, got {reconnect_timeout_s!r}"
            )
        if bits is not None:
            code_values((0.0, 0.0, 0.0), bits)  # validates
        self.wait_timeout_s = float(wait_timeout_s)
        self.reconnect_timeout_s = float(
            wait_timeout_s if reconnect_timeout_s is None else reconnect_timeout_s
        )
        self.send_timeout_s = float(send_timeout_s)
        if not (math.isfinite(drop_check_s) and drop_check_s >= 0):
            raise GeneratorOptionError(f"drop_check_s must be >= 0, got {drop_check_s!r}")
        self.drop_check_s = float(drop_check_s)
        self.bits = bits
        self.client_address: tuple[str, int] | None = None
        self.connections = 0
        self.refused = 0
        self.sent = 0
        self._generator_host: str | None = None  # the first client's IP: its reconnects
        self._refused_hosts: set[str] = set()
        self._client: socket.socket | None = None
        self._closed = False
        host, port = parse_address(listen, default_port=DEFAULT_PORT)
        self._listener = _listen(host, port)
        self.address: tuple[str, int] = self._listener.getsockname()[:2]
        try:
            self._wait_for_client(self.wait_timeout_s, first=True)
        except BaseException:
            self.close()
            raise

    def __repr__(self) -> str:
        client = "no client" if self.client_address is None else format_address(self.client_address)
        return f"ResolvePatternGenerator({format_address(self.address)}, {client})"

    @property
    def identity(self) -> str:
        """Get a description of the link: ``Resolve client HOST:PORT on HOST:PORT``."""
        client = "none" if self.client_address is None else format_address(self.client_address)
        return f"Resolve client {client} on {format_address(self.address)}"

    # -- the connection ------------------------------------------------------------------

    def _wait_for_client(self, timeout_s: float, *, first: bool) -> None:
        where = format_address(self.address)
        if first:
            log.info("waiting up to %g s for a Resolve client on %s: %s", timeout_s, where, _HINT)
        else:
            log.info("waiting up to %g s for the Resolve client to return to %s", timeout_s, where)
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise NoClientError(self._no_client_message(timeout_s, first))
            ready, _, _ = select.select([self._listener], [], [], min(remaining, 0.5))
            if ready and self._accept(first=first):
                return

    def _no_client_message(self, timeout_s: float, first: bool) -> str:
        where = format_address(self.address)
        if first:
            text = f"no Resolve client connected to {where} within {timeout_s:g} s: {_HINT}"
        else:
            text = (
                f"the Resolve client dropped and did not come back to {where} within "
                f"{timeout_s:g} s: restart the generator's Resolve mode"
            )
        if self.address[0] in ("127.0.0.1", "::1", "localhost"):
            text += (
                " (listening on this machine only: a generator elsewhere needs "
                f"--listen 0.0.0.0:{self.address[1]})"
            )
        return text

    def _accept(self, *, first: bool) -> bool:
        """Take a waiting connection as the client; return whether one was taken.

        The first client may come from anywhere; after it, only its host reconnects.
        """
        try:
            client, peer = self._listener.accept()
        except (BlockingIOError, InterruptedError):
            return False
        host = _host_of(peer)
        if not first and self._generator_host is not None and host != self._generator_host:
            self._refuse(
                client,
                peer,
                f"the generator {self._generator_host} dropped and only it may reconnect",
            )
            return False
        self._drop_client()
        if first:
            self._generator_host = host
        client.setblocking(True)
        client.settimeout(self.send_timeout_s)
        with contextlib.suppress(OSError):
            client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._client = client
        self.client_address = (str(peer[0]), int(peer[1]))
        self.connections += 1
        log.info("Resolve client %s connected", format_address(self.client_address))
        return True

    def _drop_client(self) -> None:
        if self._client is not None:
            with contextlib.suppress(OSError):
                self._client.close()
        self._client = None
        self.client_address = None

    def _client_alive(self) -> bool:
        """Return whether the client is still there (reading whatever it sent, if anything)."""
        client = self._client
        if client is None:
            return False
        while True:
            try:
                readable, _, _ = select.select([client], [], [], 0)
            except (OSError, ValueError):
                return False
            if not readable:
                return True
            try:
                data = client.recv(4096)
            except (BlockingIOError, InterruptedError):
                return True
            except OSError:  # reset
                return False
            if not data:
                return False
            log.debug("Resolve client sent %r (ignored)", data[:80])

    def _still_there(self, timeout_s: float) -> bool:
        """Return whether the client is still connected ``timeout_s`` after a send."""
        client = self._client
        if client is None:
            return False
        try:
            readable, _, _ = select.select([client], [], [], timeout_s)
        except (OSError, ValueError):
            return False
        return not readable or self._client_alive()

    def _refuse(self, connection: socket.socket, peer: tuple[Any, ...], why: str) -> None:
        """Close a connection that is not the generator's at once, and say so."""
        with contextlib.suppress(OSError):
            connection.close()
        self.refused += 1
        host = _host_of(peer)
        where = format_address((host, int(peer[1])))
        if host in self._refused_hosts:  # a client that keeps connecting: say it once
            log.debug("refused another Resolve connection from %s (%d so far)", where, self.refused)
            return
        self._refused_hosts.add(host)
        log.warning(
            "refused a Resolve connection from %s: %s (one generator per run; "
            "further connections from %s are refused quietly)",
            where,
            why,
            host,
        )

    def _refuse_newcomers(self) -> None:
        """Refuse every connection waiting while the client is connected."""
        current = format_address(self.client_address or ("?", 0))
        while True:
            readable, _, _ = select.select([self._listener], [], [], 0)
            if not readable:
                return
            try:
                connection, peer = self._listener.accept()
            except (BlockingIOError, InterruptedError):
                return
            self._refuse(connection, peer, f"the generator {current} is connected")

    # -- the contract ----------------------------------------------------------------------

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Send one patch to the client (waiting for it to come back if it dropped).

        Parameters
        ----------
        RGB, background
            Normalised code values ``(3,)`` in [0, 1] of the patch and of its surround.
        bit_depth
            Depth of the code values sent (unless the generator was given ``bits``).
        window_percent
            Patch area, percent of the screen (100 = full field).

        Raises
        ------
        GeneratorOptionError
            For values outside [0, 1], a bad bit depth or window size.
        NoClientError
            If a dropped client does not come back within ``reconnect_timeout_s``.
        GeneratorDisconnected
            If the client stops reading, or the generator was closed.
        """
        if self._closed:
            raise GeneratorDisconnected("the Resolve pattern generator is closed")
        bits = bit_depth if self.bits is None else self.bits
        message = encode_message(
            code_values(RGB, bits),
            bits=bits,
            background_codes=code_values(background, bits),
            geometry=geometry_for(window_percent),
        )
        for _attempt in range(8):
            if not self._client_alive():
                if self.client_address is not None:
                    log.info("the Resolve client %s dropped", format_address(self.client_address))
                self._drop_client()
                self._wait_for_client(self.reconnect_timeout_s, first=False)
            self._refuse_newcomers()
            assert self._client is not None
            try:
                self._client.sendall(message)
            except TimeoutError:
                where = format_address(self.client_address or ("?", 0))
                self._drop_client()
                raise GeneratorDisconnected(
                    f"the Resolve client {where} stopped reading patches for "
                    f"{self.send_timeout_s:g} s: restart it"
                ) from None
            except OSError as exc:
                log.info("sending to the Resolve client failed (%s)", exc.strerror or exc)
                self._drop_client()
                continue
            self.sent += 1
            log.debug("Resolve > %r", message)
            if self.drop_check_s > 0 and not self._still_there(self.drop_check_s):
                log.info("the Resolve client dropped on receiving the patch; resending it")
                self._drop_client()
                continue
            return
        raise GeneratorDisconnected(
            f"the Resolve client on {format_address(self.address)} keeps dropping the "
            "connection: check the generator and the network"
        )

    def close(self) -> None:
        """Disconnect the client and stop listening.

        The generator (Resolve, PGenerator) leaves calibration mode when the connection
        closes and shows what it showed before; nothing is sent.
        """
        self._closed = True
        self._drop_client()
        listener = getattr(self, "_listener", None)
        if listener is not None:
            with contextlib.suppress(OSError):
                listener.close()


def _host_of(peer: tuple[Any, ...]) -> str:
    """Return a peer's IP address, an IPv4-mapped IPv6 one as plain IPv4."""
    host = str(peer[0])
    return host[7:] if host.lower().startswith("::ffff:") and "." in host else host


def _listen(host: str, port: int) -> socket.socket:
    where = format_address((host, port))
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        raise ResolveError(f"cannot listen on {where}: unknown host ({exc.strerror})") from None
    family, kind, proto, _, sockaddr = infos[0]
    listener = socket.socket(family, kind, proto)
    try:
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind(sockaddr)
        listener.listen(4)
        listener.setblocking(False)
    except OSError as exc:
        listener.close()
        raise ResolveError(f"cannot listen on {where}: {_bind_reason(exc, port)}") from None
    return listener


def _bind_reason(exc: OSError, port: int) -> str:
    if exc.errno == errno.EADDRINUSE:
        return (
            "the port is in use (is another calibration program running?); "
            "choose another with --listen HOST:PORT and point the generator at it"
        )
    if exc.errno in (errno.EACCES, errno.EPERM):
        return f"permission denied (ports below 1024 need privileges; {port} is one)"
    if exc.errno == errno.EADDRNOTAVAIL:
        return "that is not an address of this machine (use 0.0.0.0 for all of them)"
    return exc.strerror or str(exc)
