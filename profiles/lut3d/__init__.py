"""3-D lookup tables (RGB to RGB) and the files that hold them.

:class:`LUT3D` is the table (``table[r, g, b]``, red index first, with trilinear and
tetrahedral :meth:`~LUT3D.apply`). :data:`LUT_FORMATS` registers the file formats and
:func:`write_lut3d` / :func:`read_lut3d` dispatch on it, by default from the file's
extension. Every fault in a file raises :class:`LUT3DError`, whose one-line message names
the file and the line. See ``docs/lut3d_formats.md`` for each format's layout and sources.

Examples
--------
>>> import tempfile, pathlib
>>> lut = LUT3D(identity_table(17) ** 2.2, title="gamma 2.2")
>>> path = pathlib.Path(tempfile.mkdtemp()) / "g.cube"
>>> write_lut3d(path, lut)
>>> back = read_lut3d(path)
>>> back.size, back.title, float(abs(back.table - lut.table).max()) < 1e-7
(17, 'gamma 2.2', True)
"""

from __future__ import annotations

from profiles.lut3d.formats import LUT_FORMATS, LUTFormat, format_for, read_lut3d, write_lut3d
from profiles.lut3d.lut import (
    LUT3D,
    MAX_LUT3D_SIZE,
    MIN_LUT3D_SIZE,
    LUT3DError,
    check_size,
    identity_table,
)

__all__ = [
    "LUT3D",
    "LUT3DError",
    "LUT_FORMATS",
    "LUTFormat",
    "MAX_LUT3D_SIZE",
    "MIN_LUT3D_SIZE",
    "check_size",
    "format_for",
    "identity_table",
    "read_lut3d",
    "write_lut3d",
]
