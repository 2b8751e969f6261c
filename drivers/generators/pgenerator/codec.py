"""PGenerator's command protocol, both ways: pure functions, no sockets.

Every command and every reply ends with the two bytes 0x02 0x0D; replies are ``OK``,
``OK:<data>``, ``ERR`` or ``ALIVE`` [protocols.md §7, G1][G3][G4]. A patch is
``RGB=RECTANGLE;<w>,<h>;<res>;<r>,<g>,<b>;<br>,<bg>,<bb>;<pos>`` with the size in pixels
and ``-1,-1`` for centred. :func:`parse_resolution` checks the ``CMD:GET_RESOLUTION``
reply; :func:`parse_rectangle` is the simulator's side.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

from drivers.generators.registry import GeneratorError, GeneratorOptionError

__all__ = [
    "END",
    "MAX_SCREEN_PX",
    "RESOLUTION_FIELD",
    "ImplausibleResolution",
    "PGeneratorCommandRejected",
    "PGeneratorError",
    "PGeneratorPatch",
    "ReplyReader",
    "encode_command",
    "parse_rectangle",
    "parse_resolution",
    "rectangle_command",
    "window_size_px",
]

#: What ends every command and reply [G1][G3].
END = b"\x02\r"
#: The ``res`` field: HCFR sends 100, pgen_client 0; its meaning is not documented.
RESOLUTION_FIELD = 100
#: Largest screen side a resolution may give, pixels (a 16K screen is 15360 x 8640).
MAX_SCREEN_PX = 16384
#: Longest reply quoted in a message, characters.
_QUOTE_CHARS = 80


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
