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
from profiles.icc.vcgt import first_decrease

__all__ = ["DISPCAL_TARGET_KEYWORDS", "Cal", "cal_target_keywords", "read_cal", "write_cal"]

#: The target keywords ``dispcal`` writes into a ``.cal``, in its order.
DISPCAL_TARGET_KEYWORDS = (
    "TV_OUTPUT_ENCODING",
    "TARGET_WHITE_XYZ",
    "TARGET_GAMMA",
    "DEGREE_OF_BLACK_OUTPUT_OFFSET",
    "BLACK_POINT_CORRECTION",
    "BLACK_NEUTRAL_BLEND_RATE",
    "QUALITY",
)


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

    @property
    def is_monotone(self) -> bool:
        """Get whether no curve falls anywhere (what a loader requires)."""
        return first_decrease(self.curves) is None

    def resampled(self, entries: int | None = None) -> NDArrayFloat:
        """Return the curves at ``entries`` evenly spaced inputs, shape (entries, 3).

        ``entries`` defaults to the table's own count; where ``RGB_I`` is already
        evenly spaced at that count (within 1e-6) the curves are returned as they are,
        else they are linearly interpolated. This is what a ``vcgt`` holds.
        """
        count = len(self.RGB_input) if entries is None else int(entries)
        grid = np.linspace(0.0, 1.0, count)
        if count == len(self.RGB_input) and np.allclose(self.RGB_input, grid, rtol=0, atol=1e-6):
            return self.curves.copy()
        return np.column_stack(
            [np.interp(grid, self.RGB_input, self.curves[:, i]) for i in range(3)]
        )


def _cal_from_table(table: CGATSTable, *, require_monotone: bool = False) -> Cal:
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
    if require_monotone:
        _check_monotone(table, values)
    return Cal(values[:, 0], values[:, 1:], dict(table.keywords))


def _check_monotone(table: CGATSTable, values: NDArrayFloat) -> None:
    found = first_decrease(values[:, 1:])
    if found is not None:
        entry, channel = found
        name = CAL_FIELDS[1 + channel]
        raise table.fault(
            f"{name} falls from {values[entry - 1, 1 + channel]:g} to "
            f"{values[entry, 1 + channel]:g} at RGB_I {values[entry, 0]:g}: calibration "
            "curves must not decrease",
            row=entry,
        )


def read_cal(path: str | os.PathLike[str], *, require_monotone: bool = False) -> Cal:
    """Read ArgyllCMS display calibration curves (``.cal``).

    Parameters
    ----------
    path
        The ``.cal`` file; its first table must be a display RGB ``CAL``
        table. Further tables (``dispcal``'s model parameters) are ignored.
    require_monotone
        Refuse curves that fall anywhere: what a loader asks before it sets them
        into a video card. Off by default: a ``.cal`` says what the video LUT held
        while measuring, and readings taken through a LUT that dips are still
        readings (so ``calib profile`` and the ``.ti3`` reader accept it).

    Returns
    -------
    Cal
        Inputs and curves on [0, 1].

    Raises
    ------
    CGATSError
        The file is malformed (truncated, a ``NUMBER_OF_SETS`` other than the rows
        there are, a row with too few values), not display RGB curves, has fewer than
        2 entries, inputs that do not increase, values outside [0, 1], or (with
        ``require_monotone``) a falling curve; the message names the file and line.
    """
    return _cal_from_table(_first_table(path, "CAL")[0], require_monotone=require_monotone)


def _fixed(value: float) -> str:
    return f"{float(value):.6f}"


def cal_target_keywords(
    *,
    white_XYZ: npt.ArrayLike | None = None,
    gamma: float | str | None = None,
    black_output_offset: float | None = None,
    black_point_correction: float | None = None,
    tv_output_encoding: bool | None = None,
    quality: str | None = None,
) -> dict[str, str]:
    """Return the target keywords ``dispcal`` writes, for those given, for :func:`write_cal`.

    Parameters
    ----------
    white_XYZ
        ``TARGET_WHITE_XYZ``: the target white, shape (3,), on the file's scale
        (Y = 100), written with 6 decimals.
    gamma
        ``TARGET_GAMMA``: an exponent (written with 6 decimals) or a curve's name as
        ``dispcal`` writes it (e.g. ``"sRGB"``, ``"L_STAR"``, ``"REC709"``).
    black_output_offset
        ``DEGREE_OF_BLACK_OUTPUT_OFFSET``, 0..1 (``dispcal -f``).
    black_point_correction
        ``BLACK_POINT_CORRECTION``, 0..1 (``dispcal -k``).
    tv_output_encoding
        ``TV_OUTPUT_ENCODING``: ``"YES"`` for video levels (16-235), else ``"NO"``.
    quality
        ``QUALITY``, e.g. ``"low"``, ``"medium"``.

    Examples
    --------
    >>> cal_target_keywords(white_XYZ=[95.047, 100.0, 108.883], gamma=2.2)
    {'TARGET_WHITE_XYZ': '95.047000 100.000000 108.883000', 'TARGET_GAMMA': '2.200000'}
    """
    found: dict[str, str] = {}
    if white_XYZ is not None:
        white = np.asarray(white_XYZ, dtype=np.float64)
        if white.shape != (3,) or not np.all(np.isfinite(white)):
            raise ValueError(f"white_XYZ must be three finite numbers, got {white.tolist()}")
        found["TARGET_WHITE_XYZ"] = " ".join(_fixed(v) for v in white)
    if gamma is not None:
        found["TARGET_GAMMA"] = gamma if isinstance(gamma, str) else _fixed(gamma)
    for name, fraction in (
        ("DEGREE_OF_BLACK_OUTPUT_OFFSET", black_output_offset),
        ("BLACK_POINT_CORRECTION", black_point_correction),
    ):
        if fraction is not None:
            if not 0.0 <= float(fraction) <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {fraction}")
            found[name] = _fixed(fraction)
    if tv_output_encoding is not None:
        found["TV_OUTPUT_ENCODING"] = "YES" if tv_output_encoding else "NO"
    if quality is not None:
        found["QUALITY"] = quality
    return found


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
        Further keywords, written after the writer's own in the order given and read
        back by :func:`read_cal` (``Cal.keywords``): the targets ``dispcal`` writes
        (:data:`DISPCAL_TARGET_KEYWORDS`; :func:`cal_target_keywords` formats them)
        or any other; ``VIDEO_LUT_CALIBRATION_POSSIBLE`` ("YES") and
        ``TV_OUTPUT_ENCODING`` ("NO") may be overridden.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ValueError
        Wrong shape, values outside [0, 1], fewer than 2 entries, bad keywords.

    Notes
    -----
    Falling curves are written (a ``.cal`` records what a LUT held); the ``vcgt``
    writer refuses them, and loaders read with ``require_monotone=True``.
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
