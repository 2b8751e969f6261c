"""Resolve / Adobe ``.cube`` files (Adobe "Cube LUT Specification", version 1.0, 2013).

A text file: optional ``#`` comment lines, then keywords, one a line, then the table.

- ``TITLE "text"``: optional.
- ``LUT_3D_SIZE N``: required, the grid points along each axis (the specification allows
  2..256; we hold 2..:data:`~profiles.lut3d.lut.MAX_LUT3D_SIZE`).
- ``DOMAIN_MIN r g b`` / ``DOMAIN_MAX r g b``: optional, the input values at the first
  and last grid point (default ``0 0 0`` / ``1 1 1``), ``DOMAIN_MIN`` below ``DOMAIN_MAX``
  on every axis. ``LUT_3D_INPUT_RANGE min max`` (the older Resolve form) is read as the
  same domain on all three axes.
- N³ data lines of three floats, output R G B, **red changing fastest**, then green, then
  blue: line ``k`` holds ``table[r, g, b]`` with ``k = r + N g + N² b``.

A ``LUT_1D_SIZE`` (a 1-D table, or a 1-D shaper before the 3-D table as Resolve allows)
is refused: only 3-D tables are read. Values are written with seven decimals (the
resolution 1e-7 is finer than 16-bit video), as colour-science writes them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from profiles.lut3d.lut import LUT3D, LUT3DError
from profiles.lut3d.text import (
    bulk_rows,
    check_count,
    data_rows,
    decode_lines,
    is_number_token,
    parse_rows,
    parse_size,
)

__all__ = ["CUBE_DECIMALS", "format_cube", "parse_cube"]

#: Decimals written for each value.
CUBE_DECIMALS = 7
_TITLE = re.compile(r'TITLE\s+"([^"]*)"\s*\Z|TITLE\s+([^"\s][^"]*?)\s*\Z')
_KEYWORDS = ("TITLE", "LUT_3D_SIZE", "DOMAIN_MIN", "DOMAIN_MAX", "LUT_3D_INPUT_RANGE")
_ONE_D = ("LUT_1D_SIZE", "LUT_1D_INPUT_RANGE")


def format_cube(lut: LUT3D, bits: int | None = None) -> str:
    """Return the ``.cube`` text of ``lut`` (``bits`` must be ``None``: values are floats)."""
    if bits is not None:
        raise LUT3DError(f".cube stores floats; a bit depth ({bits}) does not apply")
    if '"' in lut.title:
        raise LUT3DError(f"a .cube TITLE cannot hold a double quote: {lut.title!r}")
    head = [f"# {comment}".rstrip() for comment in lut.comments]
    if lut.title:
        head.append(f'TITLE "{lut.title}"')
    head.append(f"LUT_3D_SIZE {lut.size}")
    head.append("DOMAIN_MIN " + " ".join(_number(v) for v in lut.domain_min))
    head.append("DOMAIN_MAX " + " ".join(_number(v) for v in lut.domain_max))
    # Red fastest: the file's order is table[r, g, b] with b the slowest index.
    rows = lut.table.transpose(2, 1, 0, 3).reshape(-1)
    rows = np.round(rows, CUBE_DECIMALS) + 0.0  # no "-0.0000000"
    row_format = f"%.{CUBE_DECIMALS}f %.{CUBE_DECIMALS}f %.{CUBE_DECIMALS}f\n"
    return "\n".join(head) + "\n" + (row_format * lut.size**3) % tuple(rows.tolist())


def _number(value: float) -> str:
    """The shortest text that reads back as ``value`` exactly."""
    return repr(float(value))


@dataclass
class _Header:
    """The keywords read so far, with the line each was on."""

    path: str
    title: str = ""
    size: int | None = None
    domain_min: tuple[float, ...] = (0.0, 0.0, 0.0)
    domain_max: tuple[float, ...] = (1.0, 1.0, 1.0)
    comments: list[str] = field(default_factory=list)
    seen: dict[str, int] = field(default_factory=dict)

    def keyword(self, text: str, line: int) -> None:
        name = text.split(None, 1)[0]
        rest = text[len(name) :].strip()
        if name in _ONE_D:
            raise LUT3DError(
                f"{name}: a 1-D LUT (or 1-D shaper) is not supported, only 3-D tables",
                path=self.path,
                line=line,
            )
        if name not in _KEYWORDS:
            raise LUT3DError(f"unknown keyword {name!r}", path=self.path, line=line)
        if name in self.seen:
            reason = f"{name} again (first on line {self.seen[name]})"
            raise LUT3DError(reason, path=self.path, line=line)
        self.seen[name] = line
        if name == "TITLE":
            match = _TITLE.match(text)
            if match is None:
                raise LUT3DError('TITLE must be "text" in double quotes', path=self.path, line=line)
            self.title = match.group(1) if match.group(1) is not None else match.group(2)
        elif name == "LUT_3D_SIZE":
            tokens = rest.split()
            if len(tokens) != 1:
                raise LUT3DError("LUT_3D_SIZE takes one integer", path=self.path, line=line)
            self.size = parse_size(tokens[0], name, self.path, line)
        else:
            self._domain(name, rest, line)

    def check_domain(self) -> None:
        """Raise unless the domain's minimum is below its maximum on every axis."""
        if not all(a < b for a, b in zip(self.domain_min, self.domain_max)):
            names = ("DOMAIN_MIN", "DOMAIN_MAX", "LUT_3D_INPUT_RANGE")
            line = max(self.seen.get(name, 0) for name in names)
            reason = f"domain minimum {self.domain_min} is not below maximum {self.domain_max}"
            raise LUT3DError(reason + " on every axis", path=self.path, line=line)

    def _domain(self, name: str, rest: str, line: int) -> None:
        count = 2 if name == "LUT_3D_INPUT_RANGE" else 3
        values = parse_rows([rest], [line], self.path)[0] if count == 3 else None
        if values is None:
            tokens = rest.split()
            if len(tokens) != 2:
                raise LUT3DError(f"{name} takes two numbers (min max)", path=self.path, line=line)
            low, high = parse_rows([f"{tokens[0]} {tokens[1]} 0"], [line], self.path)[0][:2]
            if {"DOMAIN_MIN", "DOMAIN_MAX"} & self.seen.keys():
                raise LUT3DError(
                    f"{name} and DOMAIN_MIN/DOMAIN_MAX both given", path=self.path, line=line
                )
            self.domain_min, self.domain_max = (float(low),) * 3, (float(high),) * 3
        elif "LUT_3D_INPUT_RANGE" in self.seen:
            raise LUT3DError(f"{name} and LUT_3D_INPUT_RANGE both given", path=self.path, line=line)
        elif name == "DOMAIN_MIN":
            self.domain_min = tuple(float(v) for v in values)
        else:
            self.domain_max = tuple(float(v) for v in values)


def parse_cube(data: bytes, path: str) -> LUT3D:
    """Return the table of the ``.cube`` file ``path`` whose content is ``data``."""
    header = _Header(path)
    lines = decode_lines(data, path)
    start = len(lines)
    for number, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text:
            continue
        if text.startswith("#"):
            header.comments.append(text[1:].strip())
        elif is_number_token(text):
            start = number - 1
            break
        else:
            header.keyword(text, number)
    if header.size is None:
        if start < len(lines):
            raise LUT3DError("table data before LUT_3D_SIZE", path=path, line=start + 1)
        raise LUT3DError(
            "no LUT_3D_SIZE line (not a 3-D .cube file)", path=path, line=max(len(lines), 1)
        )
    header.check_domain()
    size = header.size
    values = bulk_rows(lines[start:], 3, size**3)
    if values is None:
        rows, numbers = data_rows(lines, start, path)
        where = f"LUT_3D_SIZE {size} on line {header.seen['LUT_3D_SIZE']}"
        check_count(rows, numbers, size**3, where, path, len(lines))
        values = parse_rows(rows, numbers, path)
    # Red fastest: the rows are [b, g, r] in C order.
    table = values.reshape(size, size, size, 3).transpose(2, 1, 0, 3)
    try:
        return LUT3D(
            table,
            title=header.title,
            domain_min=(header.domain_min[0], header.domain_min[1], header.domain_min[2]),
            domain_max=(header.domain_max[0], header.domain_max[1], header.domain_max[2]),
            comments=tuple(header.comments),
        )
    except LUT3DError as exc:
        raise LUT3DError(exc.reason, path=path) from None
