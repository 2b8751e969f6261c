"""ArgyllCMS display test charts (``.ti1``): :class:`Ti1`, :func:`read_ti1`, :func:`write_ti1`."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy.typing as npt

from profiles.argyll.common import (
    _TI1_FIXED,
    ORIGINATOR,
    RGB_FIELDS,
    XYZ_FIELDS,
    NDArrayFloat,
    _as_array,
    _as_unit_array,
    _checked_range,
    _created,
    _first_table,
    _keywords,
    _percent,
    _real,
    _require_fields,
    _require_keyword,
    _sample_ids,
    _white_XYZ,
)
from profiles.cgats import CGATSTable, write_cgats

__all__ = ["Ti1", "read_ti1", "write_ti1"]


@dataclass
class Ti1:
    """An ArgyllCMS display test chart (``.ti1``).

    Parameters
    ----------
    sample_ids
        ``SAMPLE_ID`` of each patch.
    RGB
        Device RGB, shape (N, 3), on [0, 1] (the file holds 0-100).
    expected_XYZ
        Expected XYZ, shape (N, 3), relative with white Y = 1 (the file holds
        white Y = 100), or ``None`` when the chart has no XYZ fields.
    keywords
        The chart's keywords (``DESCRIPTOR``, ``APPROX_WHITE_POINT``, ...).
    """

    sample_ids: list[str]
    RGB: NDArrayFloat
    expected_XYZ: NDArrayFloat | None = None
    keywords: dict[str, str] = field(default_factory=dict)


def read_ti1(path: str | os.PathLike[str]) -> Ti1:
    """Read an ArgyllCMS display test chart (``targen`` output or ours).

    Requires what ``dispread`` requires: a ``CTI1`` first table with
    ``COLOR_REP "RGB"`` and fields ``SAMPLE_ID RGB_R RGB_G RGB_B``. Further
    tables (``targen``'s density and device-combination lists) are ignored.

    Parameters
    ----------
    path
        The ``.ti1`` file.

    Returns
    -------
    Ti1
        RGB on [0, 1]; expected XYZ with white Y = 1.

    Raises
    ------
    CGATSError
        The file is malformed or not a display RGB chart.
    """
    table = _first_table(path, "CTI1")[0]
    _require_keyword(table, "COLOR_REP", "RGB")
    _require_fields(table, ["SAMPLE_ID", *RGB_FIELDS])
    RGB = _checked_range(table, table.array(*RGB_FIELDS), RGB_FIELDS, 100.0) / 100.0
    expected_XYZ = None
    present = [name for name in XYZ_FIELDS if name in table.fields]
    if present:
        _require_fields(table, XYZ_FIELDS)
        expected_XYZ = table.array(*XYZ_FIELDS) / 100.0
    return Ti1(table.strings("SAMPLE_ID"), RGB, expected_XYZ, dict(table.keywords))


def write_ti1(
    path: str | os.PathLike[str],
    RGB: npt.ArrayLike,
    *,
    expected_XYZ: npt.ArrayLike | None = None,
    sample_ids: Sequence[str] | None = None,
    description: str = "tristim display test chart",
    extra_keywords: Mapping[str, str] | None = None,
) -> Path:
    """Write an ArgyllCMS display test chart that ``dispread`` accepts.

    Parameters
    ----------
    path
        The ``.ti1`` file, written atomically.
    RGB
        Device RGB, shape (N, 3), on [0, 1]; written on 0-100.
    expected_XYZ
        Optional expected XYZ, shape (N, 3), relative with white Y = 1;
        written with white Y = 100 together with ``APPROX_WHITE_POINT`` (the
        expected XYZ of RGB (1, 1, 1), or of the brightest patch).
    sample_ids
        One word per patch; ``"1"`` to ``"N"`` by default.
    description
        The ``DESCRIPTOR`` keyword.
    extra_keywords
        Further keywords, e.g. ``{"WHITE_COLOR_PATCHES": "4"}``.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ValueError
        Wrong shapes, RGB outside [0, 1], non-finite values, bad sample ids or keywords.
    """
    RGB = _as_unit_array(RGB, "RGB")
    ids = _sample_ids(sample_ids, len(RGB))
    defaults = [
        ("DESCRIPTOR", description),
        ("ORIGINATOR", ORIGINATOR),
        ("CREATED", _created()),
    ]
    fields = ["SAMPLE_ID", *RGB_FIELDS]
    columns = [ids, *([_percent(v) for v in RGB[:, c]] for c in range(3))]
    if expected_XYZ is not None:
        XYZ = _as_array(expected_XYZ, "expected_XYZ")
        if XYZ.shape != RGB.shape:
            raise ValueError(f"expected_XYZ has shape {XYZ.shape}, RGB {RGB.shape}")
        white = _white_XYZ(RGB, XYZ) * 100.0
        defaults.append(("APPROX_WHITE_POINT", " ".join(f"{v:.6f}" for v in white)))
        fields.extend(XYZ_FIELDS)
        columns.extend([_real(v * 100.0) for v in XYZ[:, c]] for c in range(3))
    defaults.append(("COLOR_REP", "RGB"))
    keywords = _keywords(defaults, extra_keywords, _TI1_FIXED)
    rows = [list(row) for row in zip(*columns)]
    return write_cgats(path, [CGATSTable("CTI1", keywords, fields, rows)])
