"""The registry of 3-D LUT file formats and the two dispatchers that use it."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from profiles.atomic import write_atomic
from profiles.lut3d.cube import format_cube, parse_cube
from profiles.lut3d.eecolor import EECOLOR_SIZES, format_eecolor, parse_eecolor
from profiles.lut3d.lut import LUT3D, LUT3DError
from profiles.lut3d.threedl import THREEDL_BITS, THREEDL_SIZES, format_3dl, parse_3dl

__all__ = ["LUT_FORMATS", "LUTFormat", "format_for", "read_lut3d", "write_lut3d"]


@dataclass(frozen=True)
class LUTFormat:
    """One 3-D LUT file format.

    Attributes
    ----------
    name
        The registry key (``--format`` value).
    description
        One line for help texts.
    extensions
        File name endings, lower case with the dot; the first is the usual one.
    sizes
        Grid sizes the format can hold, or ``None`` for any size from 2 to 129.
    bit_depths
        Output bit depths the writer offers; empty for a float format.
    default_bits
        The bit depth written when none is asked for (``None`` for a float format).
    format
        ``format(lut, bits) -> str | bytes``: the file's content.
    parse
        ``parse(data, path) -> LUT3D``: the table of a file's content.
    """

    name: str
    description: str
    extensions: tuple[str, ...]
    sizes: tuple[int, ...] | None
    bit_depths: tuple[int, ...]
    default_bits: int | None
    format: Callable[[LUT3D, int | None], str | bytes]
    parse: Callable[[bytes, str], LUT3D]


#: The formats by name.
LUT_FORMATS: dict[str, LUTFormat] = {
    "cube": LUTFormat(
        name="cube",
        description="Resolve / Adobe .cube (floats, red fastest)",
        extensions=(".cube",),
        sizes=None,
        bit_depths=(),
        default_bits=None,
        format=format_cube,
        parse=parse_cube,
    ),
    "3dl": LUTFormat(
        name="3dl",
        description="Autodesk Lustre / Flame .3dl (integers, blue fastest)",
        extensions=(".3dl",),
        sizes=THREEDL_SIZES,
        bit_depths=THREEDL_BITS,
        default_bits=THREEDL_BITS[0],
        format=format_3dl,
        parse=parse_3dl,
    ),
    "eecolor": LUTFormat(
        name="eecolor",
        description="eeColor LUT box .txt (65-point grid, floats)",
        extensions=(".txt",),
        sizes=EECOLOR_SIZES,
        bit_depths=(),
        default_bits=None,
        format=format_eecolor,
        parse=parse_eecolor,
    ),
}


def format_for(path: str | os.PathLike[str], format: str | None = None) -> LUTFormat:
    """Return the format named ``format``, or the one ``path``'s extension stands for."""
    if format is not None:
        key = format.lower()
        if key not in LUT_FORMATS:
            names = ", ".join(LUT_FORMATS)
            raise LUT3DError(f"unknown 3-D LUT format {format!r}; use one of {names}", path=path)
        return LUT_FORMATS[key]
    name = Path(path).name.lower()
    for entry in LUT_FORMATS.values():
        if any(name.endswith(extension) for extension in entry.extensions):
            return entry
    known = ", ".join(f"{e.extensions[0]} ({e.name})" for e in LUT_FORMATS.values())
    raise LUT3DError(f"no 3-D LUT format has this extension; name one ({known})", path=path)


def write_lut3d(
    path: str | os.PathLike[str],
    lut: LUT3D,
    format: str | None = None,
    bits: int | None = None,
) -> None:
    """Write ``lut`` to ``path`` atomically in ``format`` (by default from the extension).

    ``bits`` selects the output bit depth of an integer format (``None``: its default).

    Raises
    ------
    LUT3DError
        The format is unknown, cannot hold the table's size, or has no such bit depth.
    OSError
        The file could not be written (the message names it).
    """
    entry = format_for(path, format)
    if entry.sizes is not None and lut.size not in entry.sizes:
        sizes = ", ".join(str(size) for size in entry.sizes)
        reason = f"{entry.name} holds grid sizes {sizes} only, not {lut.size}"
        raise LUT3DError(reason, path=path)
    if not entry.bit_depths and bits is not None:
        raise LUT3DError(
            f"{entry.name} stores floats; a bit depth ({bits}) does not apply", path=path
        )
    if entry.bit_depths and bits is None:
        bits = entry.default_bits
    if entry.bit_depths and bits not in entry.bit_depths:
        depths = ", ".join(str(depth) for depth in entry.bit_depths)
        raise LUT3DError(f"{entry.name} is written at {depths} bits, not {bits}", path=path)
    try:
        content = entry.format(lut, bits)
    except LUT3DError as exc:
        raise LUT3DError(exc.reason, path=path) from None
    write_atomic(path, content)


def read_lut3d(path: str | os.PathLike[str], format: str | None = None) -> LUT3D:
    """Read the 3-D LUT file ``path`` (its format by default from the extension).

    Raises
    ------
    LUT3DError
        The file is malformed; ``str(error)`` is one line ``"<path>:<line>: <reason>"``.
    OSError
        The file could not be read.
    """
    entry = format_for(path, format)
    with open(path, "rb") as handle:
        data = handle.read()
    return entry.parse(data, os.fspath(path))
