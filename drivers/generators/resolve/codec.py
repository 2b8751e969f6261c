"""The Resolve protocol's messages, both ways: pure functions, no sockets.

A message is a 4-byte big-endian length and that many bytes of UTF-8 XML, one per patch
[protocols.md §6]. :func:`encode_message` writes the CalMAN form DisplayCAL sends;
:func:`decode_message` (the simulator's side) reads it and the LightSpace form
tolerantly; :class:`MessageReader` splits a byte stream into messages.

Example of a message (the CalMAN form, on one line)::

    <?xml version="1.0" encoding="utf-8"?><calibration>
    <color red="512" green="512" blue="512" bits="10"/>
    <background red="0" green="0" blue="0" bits="10"/>
    <geometry x="0.4500" y="0.4500" cx="0.1000" cy="0.1000"/></calibration>

``geometry`` is the top-left corner and the size as fractions of the screen.
"""

from __future__ import annotations

import math
import re
import struct
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

from drivers.generators.registry import GeneratorError, GeneratorOptionError

__all__ = [
    "FULL_FIELD_FRACTION",
    "MAX_MESSAGE_BYTES",
    "MessageReader",
    "ResolveError",
    "ResolvePatch",
    "code_values",
    "decode_message",
    "encode_message",
    "frame",
    "geometry_for",
]

#: Longest message a generator accepts [G1 rejects length <= 0 or > 65536].
MAX_MESSAGE_BYTES = 65536
#: Generators that treat cx, cy >= this as full field [G1].
FULL_FIELD_FRACTION = 0.99


class ResolveError(GeneratorError):
    """A fault of the Resolve protocol link."""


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
