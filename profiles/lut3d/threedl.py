"""Autodesk Lustre / Flame ``.3dl`` files: integer 3-D tables.

A text file of integers:

- optionally ``3DMESH`` and ``Mesh <m> <bits>`` (the Lustre header): a grid of
  ``2**m + 1`` points, output values of ``bits`` bits;
- the mesh line: the N input positions of the grid points along each axis, as 10-bit
  codes ``0 64 128 ... 1023`` (12- or 16-bit codes are read too);
- N³ lines ``R G B`` of output codes, ``0 .. 2**bits - 1``, **blue changing fastest**,
  then green, then red: line ``k`` holds ``table[r, g, b]`` with ``k = N² r + N g + b``;
- optionally the Lustre trailer ``LUT8`` and ``gamma 1.0``; ``#`` comment lines (we
  write the title as a first comment ``# Title: ...``).

We write the Lustre form (the header records the output depth, which the Flame form,
without it, leaves readers to guess from the largest value), 12-bit output by default (the
depth Lustre and Flame use and OpenColorIO bakes; 10 and 16 are offered) and a 10-bit
mesh line. The header can only state sizes ``2**m + 1``, so those are the sizes written:
3, 5, 9, 17, 33, 65 and 129. A file without the header is read with the output depth of
its largest value (10 bits if it is at most 1023, then 12, then 16), as OpenColorIO does.

References: Autodesk Lustre "3D LUT file format" (Lustre 2011 help); OpenColorIO's
``flame`` and ``lustre`` bakers (``ociobakelut``), whose output and reader we test against.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from profiles.lut3d.lut import LUT3D, MAX_LUT3D_SIZE, LUT3DError
from profiles.lut3d.text import (
    bulk_rows,
    check_count,
    data_rows,
    decode_lines,
    parse_rows,
    quantise,
)

__all__ = ["THREEDL_BITS", "THREEDL_SIZES", "format_3dl", "parse_3dl"]

#: Output bit depths the writer offers (the first is the default).
THREEDL_BITS = (12, 10, 16)
#: Grid sizes the Lustre header can state (``2**m + 1``).
THREEDL_SIZES = tuple(2**m + 1 for m in range(1, 8))
_MESH_BITS = 10
#: The comment line that holds the title (the format has no title of its own).
_TITLE = "# Title: "


def format_3dl(lut: LUT3D, bits: int | None = None) -> str:
    """Return the Lustre ``.3dl`` text of ``lut`` with ``bits``-bit output (default 12)."""
    bits = THREEDL_BITS[0] if bits is None else bits
    if bits not in THREEDL_BITS:
        raise LUT3DError(f".3dl output is 10, 12 or 16 bits, not {bits}")
    if lut.size not in THREEDL_SIZES:
        sizes = ", ".join(str(size) for size in THREEDL_SIZES)
        raise LUT3DError(f".3dl holds grid sizes {sizes} (2^m + 1), not {lut.size}")
    if lut.domain_min != (0.0, 0.0, 0.0) or lut.domain_max != (1.0, 1.0, 1.0):
        raise LUT3DError(".3dl holds the domain 0..1 only")
    codes = quantise(lut.table, bits, ".3dl")
    mesh = np.round(np.linspace(0, 2**_MESH_BITS - 1, lut.size)).astype(int)
    head = [f"{_TITLE}{lut.title}"] if lut.title else []
    head += [f"# {comment}".rstrip() for comment in lut.comments]
    head += ["3DMESH", f"Mesh {lut.size.bit_length() - 1} {bits}", " ".join(map(str, mesh))]
    rows = codes.reshape(-1).tolist()  # table[r, g, b] in C order: blue fastest
    return (
        "\n".join(head) + "\n" + ("%d %d %d\n" * lut.size**3) % tuple(rows) + "\nLUT8\ngamma 1.0\n"
    )


def parse_3dl(data: bytes, path: str) -> LUT3D:
    """Return the table of the ``.3dl`` file ``path`` whose content is ``data``."""
    lines = decode_lines(data, path)
    bits: int | None = None
    header: tuple[int, int] | None = None  # (m, line) of "Mesh m bits"
    comments: list[str] = []
    for number, raw in enumerate(lines, start=1):
        text = raw.strip()
        word = text.split()[0] if text else ""
        if not text or word == "3DMESH":
            continue
        if text.startswith("#"):
            comments.append(text[1:].strip())
        elif word == "Mesh":
            m, bits = _mesh_header(text, path, number)
            header = (m, number)
        else:
            mesh = _mesh(text, path, number)
            break
    else:
        raise LUT3DError("no mesh line (not a .3dl file)", path=path, line=max(len(lines), 1))
    if header is not None and len(mesh) != 2 ** header[0] + 1:
        reason = f"{len(mesh)} mesh points, but 'Mesh {header[0]}' on line {header[1]} says"
        raise LUT3DError(f"{reason} {2 ** header[0] + 1}", path=path, line=number)
    table = _table(lines, number, _data_end(lines), len(mesh), bits, path)
    title = ""
    if comments and comments[0].startswith(_TITLE[2:]):
        title = comments.pop(0)[len(_TITLE) - 2 :]
    return LUT3D(table, title=title, comments=tuple(comments))


def _data_end(lines: list[str]) -> int:
    """Return the index after the last data line: before the Lustre trailer, if any."""
    end = len(lines)
    while end > 0:
        word = lines[end - 1].split()[0] if lines[end - 1].split() else ""
        if word not in ("", "LUT8") and word.lower() != "gamma":
            break
        end -= 1
    return end


def _mesh_header(text: str, path: str, line: int) -> tuple[int, int]:
    """Return ``m`` and the output bit depth of a ``Mesh <m> <bits>`` line."""
    tokens = text.split()
    if len(tokens) != 3 or not all(token.isdigit() for token in tokens[1:]):
        raise LUT3DError("the Lustre header must be 'Mesh <m> <bits>'", path=path, line=line)
    bits = int(tokens[2])
    if bits not in (8, 10, 12, 14, 16):
        raise LUT3DError(
            f"output depth {bits} bits is not 8, 10, 12, 14 or 16", path=path, line=line
        )
    return int(tokens[1]), bits


def _mesh(text: str, path: str, line: int) -> list[int]:
    """Return the input positions of the mesh line, checked to be an even grid."""
    tokens = text.split()
    if not all(token.isdigit() for token in tokens):
        raise LUT3DError(f"the mesh line must be integers, not {text!r}", path=path, line=line)
    mesh = [int(token) for token in tokens]
    if len(mesh) < 2 or mesh[0] != 0:
        raise LUT3DError(
            "the mesh line must start at 0 and have 2 or more points", path=path, line=line
        )
    top = mesh[-1]
    if top not in (2**10 - 1, 2**12 - 1, 2**16 - 1):
        raise LUT3DError(
            f"the mesh line ends at {top}, not 1023, 4095 or 65535", path=path, line=line
        )
    even = np.linspace(0, top, len(mesh))
    if np.abs(np.asarray(mesh) - even).max() > 1:
        raise LUT3DError("the mesh is not evenly spaced (unsupported)", path=path, line=line)
    return mesh


def _table(
    lines: list[str], mesh_line: int, end: int, size: int, bits: int | None, path: str
) -> NDArray[np.float64]:
    """Read the N³ rows after the mesh line; return the ``(N, N, N, 3)`` table in 0..1."""
    where = f"a {size}-point mesh on line {mesh_line}"
    if size > MAX_LUT3D_SIZE:
        reason = f"{where}: over the maximum size {MAX_LUT3D_SIZE}"
        raise LUT3DError(reason, path=path, line=mesh_line)
    values = bulk_rows(lines[mesh_line:end], 3, size**3, integer=True)
    if values is None:
        rows, numbers = data_rows(lines[:end], mesh_line, path)
        check_count(rows, numbers, size**3, where, path, mesh_line)
        values = parse_rows(rows, numbers, path, integer=True)
    if bits is None:
        top = values.max()
        bits = next((b for b in (10, 12, 16) if top <= 2**b - 1), 16)
    full = 2**bits - 1
    outside = ((values < 0) | (values > full)).any(axis=1)
    if outside.any():
        rows, numbers = data_rows(lines[:end], mesh_line, path)
        index = int(np.argmax(outside))
        reason = f"{rows[index]!r} is outside 0..{full} ({bits}-bit output)"
        raise LUT3DError(reason, path=path, line=numbers[index])
    # Blue fastest: the rows are [r, g, b] in C order.
    return (values / full).reshape(size, size, size, 3)
