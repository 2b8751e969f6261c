"""ArgyllCMS calibration curves (``.cal``, and the ``CAL`` table of a ``.ti3``)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from profiles.argyll.common import (
    _CAL_FIXED,
    CAL_FIELDS,
    ORIGINATOR,
    NDArrayFloat,
    _as_unit_array,
    _checked_range,
    _created,
    _first_table,
    _keywords,
    _require_fields,
    _require_keyword,
)
from profiles.cgats import CGATSTable, write_cgats

__all__ = ["Cal", "read_cal", "write_cal"]


@dataclass
class Cal:
    """ArgyllCMS calibration curves (``.cal``, or the ``CAL`` table of a ``.ti3``).

    Parameters
    ----------
    RGB_input
        Input levels ``RGB_I``, shape (N,), increasing on [0, 1].
    curves
        Output levels for R, G, B at each input, shape (N, 3), on [0, 1].
    keywords
        The table's keywords.
    """

    RGB_input: NDArrayFloat
    curves: NDArrayFloat
    keywords: dict[str, str] = field(default_factory=dict)


def _cal_from_table(table: CGATSTable) -> Cal:
    if table.file_type != "CAL":
        raise table.fault(f"not a CAL table: {table.file_type}", keyword="")
    _require_keyword(table, "DEVICE_CLASS", "DISPLAY")
    _require_keyword(table, "COLOR_REP", "RGB")
    _require_fields(table, CAL_FIELDS)
    values = _checked_range(table, table.array(*CAL_FIELDS), CAL_FIELDS, 1.0)
    if len(values) < 2:
        raise table.fault(f"CAL table has {len(values)} rows, needs at least 2", keyword="")
    steps = np.diff(values[:, 0])
    if np.any(steps <= 0.0):
        row = int(np.argmax(steps <= 0.0)) + 1
        raise table.fault("RGB_I does not increase", row=row)
    return Cal(values[:, 0], values[:, 1:], dict(table.keywords))


def read_cal(path: str | os.PathLike[str]) -> Cal:
    """Read ArgyllCMS display calibration curves (``.cal``).

    Parameters
    ----------
    path
        The ``.cal`` file; its first table must be a display RGB ``CAL``
        table. Further tables (``dispcal``'s model parameters) are ignored.

    Returns
    -------
    Cal
        Inputs and curves on [0, 1].

    Raises
    ------
    CGATSError
        The file is malformed or not display RGB curves.
    """
    return _cal_from_table(_first_table(path, "CAL")[0])


def _cal_table(
    curves: npt.ArrayLike,
    keywords: dict[str, str],
) -> CGATSTable:
    values = np.asarray(curves, dtype=np.float64)
    if values.ndim == 2 and values.shape[1] == 4:
        values = _as_unit_array(values, "calibration", 4)
    else:
        values = _as_unit_array(values, "curves")
        values = np.column_stack([np.linspace(0.0, 1.0, len(values)), values])
    if len(values) < 2:
        raise ValueError(f"calibration curves need at least 2 entries, got {len(values)}")
    if np.any(np.diff(values[:, 0]) <= 0.0):
        raise ValueError("calibration input levels (RGB_I) must increase")
    rows = [[f"{v:.8f}" for v in row] for row in values]
    return CGATSTable("CAL", keywords, list(CAL_FIELDS), rows)


def write_cal(
    path: str | os.PathLike[str],
    curves: npt.ArrayLike,
    *,
    description: str = "tristim display calibration curves",
    extra_keywords: Mapping[str, str] | None = None,
) -> Path:
    """Write ArgyllCMS display calibration curves (``.cal``).

    Parameters
    ----------
    path
        The ``.cal`` file, written atomically.
    curves
        Output levels, shape (N, 3) on [0, 1] at N evenly spaced inputs
        (N = 256 for a video LUT), or shape (N, 4) with the inputs first.
    description
        The ``DESCRIPTOR`` keyword.
    extra_keywords
        Further keywords (``TARGET_WHITE_XYZ``, ``TARGET_GAMMA``, ...);
        ``VIDEO_LUT_CALIBRATION_POSSIBLE`` ("YES") and ``TV_OUTPUT_ENCODING``
        ("NO") may be overridden.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ValueError
        Wrong shape, values outside [0, 1], fewer than 2 entries, bad keywords.
    """
    keywords = _keywords(
        [
            ("DESCRIPTOR", description),
            ("ORIGINATOR", ORIGINATOR),
            ("CREATED", _created()),
            ("DEVICE_CLASS", "DISPLAY"),
            ("COLOR_REP", "RGB"),
            ("VIDEO_LUT_CALIBRATION_POSSIBLE", "YES"),
            ("TV_OUTPUT_ENCODING", "NO"),
        ],
        extra_keywords,
        _CAL_FIXED,
    )
    return write_cgats(path, [_cal_table(curves, keywords)])
