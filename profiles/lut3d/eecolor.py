"""eeColor LUT box 3-D tables (``.txt``), as ArgyllCMS's ``collink -3 e`` writes them.

The eeColor box interpolates a 65-point grid (spacing 1/64) whose last plane on each
axis (input 1.0) is not in the file: the file holds the 64³ = 262 144 points with inputs
``0, 1/64, ... 63/64``. Each line is six floats with six decimals, ``R G B`` input then
``R G B`` output, with a leading space; green changes fastest, then red, then blue (so
line ``k`` holds input ``(r, g, b) / 64`` with ``k = g + 64 r + 64² b``). These facts are
from the files ArgyllCMS 2.3.1 writes (``collink -3 e``), which the tests read.

We write a 65-point table (domain 0..1) by dropping its input-1.0 planes, or a 64-point
table on the domain 0..63/64 as it is. A file is read by the inputs on each line (so any
line order is accepted, each grid point once), into a 64-point :class:`LUT3D` whose
``domain_max`` is 63/64: the points at input 1.0 are not in the file, so they are not
made up. The box's optional 1-D tables before and after the 3-D one
(``-first1d*.txt``/``-second1d*.txt``) are not written: the 3-D table here is the whole
transform.
"""

from __future__ import annotations

from typing import NoReturn

import numpy as np

from profiles.lut3d.lut import LUT3D, LUT3DError
from profiles.lut3d.text import (
    bulk_rows,
    check_count,
    data_rows,
    decode_lines,
    parse_rows,
    quantise,
)

__all__ = ["EECOLOR_POINTS", "EECOLOR_SIZES", "format_eecolor", "parse_eecolor"]

#: Grid points in the file along each axis (inputs 0 .. 63/64).
EECOLOR_POINTS = 64
#: Table sizes the writer takes: the box's 65-point grid, or the 64 points of a file.
EECOLOR_SIZES = (65, 64)
_STEP = 1.0 / EECOLOR_POINTS
_TOP = (EECOLOR_POINTS - 1) * _STEP


def format_eecolor(lut: LUT3D, bits: int | None = None) -> str:
    """Return the eeColor text of ``lut`` (65 points on 0..1, or 64 on 0..63/64)."""
    if bits is not None:
        raise LUT3DError(f"eeColor stores floats; a bit depth ({bits}) does not apply")
    domains = {65: (1.0,) * 3, 64: (_TOP,) * 3}
    if lut.size not in domains or lut.domain_max != domains[lut.size]:
        raise LUT3DError("eeColor holds a 65-point table on 0..1 (or its 64 points on 0..63/64)")
    if lut.domain_min != (0.0, 0.0, 0.0):
        raise LUT3DError("eeColor holds tables whose domain starts at 0")
    n = EECOLOR_POINTS
    quantise(lut.table, 16, "eeColor")  # refuses values outside 0..1
    output = np.clip(lut.table[:n, :n, :n], 0.0, 1.0)
    index = np.arange(n) * _STEP
    R, G, B = np.meshgrid(index, index, index, indexing="ij")
    rows = np.concatenate([np.stack([R, G, B], axis=-1), output], axis=-1)
    # table[r, g, b] to the file's order: blue slowest, then red, green fastest.
    rows = np.round(rows.transpose(2, 0, 1, 3).reshape(-1), 6) + 0.0
    return (" %.6f %.6f %.6f %.6f %.6f %.6f\n" * n**3) % tuple(rows.tolist())


def parse_eecolor(data: bytes, path: str) -> LUT3D:
    """Return the 64-point table of the eeColor file ``path`` whose content is ``data``."""
    text = decode_lines(data, path)
    n = EECOLOR_POINTS
    values = bulk_rows(text, 6, n**3)
    if values is None:
        rows, lines = data_rows(text, 0, path)
        check_count(rows, lines, n**3, "an eeColor table is 64³", path, len(text))
        values = parse_rows(rows, lines, path, width=6)
    grid = values[:, :3] / _STEP
    index = np.round(grid).astype(np.int64)
    off_grid = (np.abs(grid - index) > 1e-3).any(axis=1) | ((index < 0) | (index >= n)).any(axis=1)
    if off_grid.any():
        _fault(text, int(np.argmax(off_grid)), "input {} is not a point k/64 (k = 0..63)", path)
    flat = (index[:, 0] * n + index[:, 1]) * n + index[:, 2]
    order = np.argsort(flat, kind="stable")
    repeated = np.flatnonzero(np.diff(flat[order]) == 0)
    if repeated.size:
        _fault(text, int(order[repeated[0] + 1]), "input {} again", path)
    output = values[order, 3:]
    outside = ((output < 0) | (output > 1)).any(axis=1)
    if outside.any():
        _fault(text, int(order[np.argmax(outside)]), "output {} is outside 0..1", path, 3)
    return LUT3D(output.reshape(n, n, n, 3), domain_max=(_TOP, _TOP, _TOP))


def _fault(text: list[str], index: int, reason: str, path: str, first: int = 0) -> NoReturn:
    """Raise the error ``reason`` about data row ``index`` (its values from ``first``)."""
    rows, lines = data_rows(text, 0, path)
    values = " ".join(rows[index].split()[first : first + 3])
    raise LUT3DError(reason.format(values), path=path, line=lines[index])
