"""ArgyllCMS display measurement files: ``.ti1`` charts, ``.ti3`` readings, ``.cal`` curves.

Built on :mod:`profiles.cgats`. The files hold:

- ``.ti1`` (``CTI1``): the test chart ``dispread`` shows, ``COLOR_REP "RGB"``,
  fields ``SAMPLE_ID RGB_R RGB_G RGB_B`` (RGB on 0-100) and optionally the
  expected ``XYZ_X XYZ_Y XYZ_Z`` (white Y = 100) with ``APPROX_WHITE_POINT``.
- ``.ti3`` (``CTI3``): readings, ``DEVICE_CLASS "DISPLAY"``, ``COLOR_REP
  "RGB_XYZ"``, fields ``SAMPLE_ID RGB_R RGB_G RGB_B XYZ_X XYZ_Y XYZ_Z``. With
  ``NORMALIZED_TO_Y_100 "YES"`` the XYZ are scaled so white Y = 100 and
  ``LUMINANCE_XYZ_CDM2`` holds the absolute white in cd/m²; with ``"NO"``
  (``dispread -w``, our journal) the XYZ are absolute cd/m². A second ``CAL``
  table may hold the video LUT in effect while measuring.
- ``.cal`` (``CAL``): per-channel calibration curves, fields ``RGB_I RGB_R
  RGB_G RGB_B``, all on 0-1.

Array arguments and attributes use tristim's scales: RGB on [0, 1], absolute
XYZ in cd/m², relative XYZ with white Y = 1. The file scales (0-100) are
converted on reading and writing.

References
----------
ArgyllCMS, "File Formats" (.ti1, .ti3, .cal),
https://www.argyllcms.com/doc/File_Formats.html
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import numpy as np
import numpy.typing as npt

from profiles.cgats import (
    CGATSError,
    CGATSTable,
    format_cgats_header,
    format_cgats_row,
    read_cgats,
    write_cgats,
)
from profiles.errors import FileInUseError

__all__ = [
    "Ti1",
    "read_ti1",
    "write_ti1",
    "Ti3",
    "read_ti3",
    "write_ti3",
    "Ti3Journal",
    "lock_path",
    "Cal",
    "read_cal",
    "write_cal",
]

NDArrayFloat = npt.NDArray[np.float64]

ORIGINATOR = "tristim"
RGB_FIELDS = ("RGB_R", "RGB_G", "RGB_B")
XYZ_FIELDS = ("XYZ_X", "XYZ_Y", "XYZ_Z")
TI3_FIELDS = ["SAMPLE_ID", *RGB_FIELDS, *XYZ_FIELDS]
CAL_FIELDS = ["RGB_I", *RGB_FIELDS]
# Keywords that fix what the data mean; callers cannot override them.
_TI3_FIXED = frozenset(
    {"DESCRIPTOR", "DEVICE_CLASS", "COLOR_REP", "TARGET_INSTRUMENT"}
    | {"LUMINANCE_XYZ_CDM2", "NORMALIZED_TO_Y_100"}
)
_TI1_FIXED = frozenset({"DESCRIPTOR", "COLOR_REP", "APPROX_WHITE_POINT"})
_CAL_FIXED = frozenset({"DESCRIPTOR", "DEVICE_CLASS", "COLOR_REP"})
_WHITE_TOLERANCE = 1e-9


# -- shared helpers -----------------------------------------------------------


def _real(value: float) -> str:
    """Format a real with 10 significant digits (lossless to 5e-10 relative)."""
    return format(float(value), ".10g")


def _percent(value: float) -> str:
    """Format a [0, 1] value on the file's 0-100 scale with 6 decimals."""
    return f"{float(value) * 100.0:.6f}"


def _created() -> str:
    return time.asctime()


def _keywords(
    defaults: Sequence[tuple[str, str]],
    extra_keywords: Mapping[str, str] | None,
    fixed: frozenset[str],
) -> dict[str, str]:
    """Merge ``extra_keywords`` into ``defaults``; refuse to override ``fixed`` ones."""
    keywords = dict(defaults)
    for name, value in (extra_keywords or {}).items():
        if name in fixed:
            raise ValueError(f"keyword {name} is set by the writer and cannot be overridden")
        if not isinstance(name, str) or not isinstance(value, str):
            raise ValueError(f"keywords must map text to text, got {name!r}: {value!r}")
        keywords[name] = value
    return keywords


def _as_array(values: npt.ArrayLike, name: str, width: int = 3) -> NDArrayFloat:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != width:
        raise ValueError(f"{name} must have shape (N, {width}), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} holds NaN or infinite values")
    return array


def _as_unit_array(values: npt.ArrayLike, name: str, width: int = 3) -> NDArrayFloat:
    array = _as_array(values, name, width)
    if array.size and (array.min() < 0.0 or array.max() > 1.0):
        raise ValueError(f"{name} must lie in [0, 1], got [{array.min():g}, {array.max():g}]")
    return array


def _sample_ids(sample_ids: Sequence[str] | None, count: int) -> list[str]:
    if sample_ids is None:
        return [str(i + 1) for i in range(count)]
    ids = [str(s) for s in sample_ids]
    if len(ids) != count:
        raise ValueError(f"{len(ids)} sample ids for {count} patches")
    for sample_id in ids:
        _check_sample_id(sample_id)
    return ids


def _check_sample_id(sample_id: str) -> str:
    if (
        not isinstance(sample_id, str)
        or not sample_id
        or sample_id.startswith("#")
        or '"' in sample_id
        or any(c.isspace() for c in sample_id)
    ):
        raise ValueError(f"sample id {sample_id!r} must be one word without quotes")
    return sample_id


def _white_XYZ(RGB: NDArrayFloat, XYZ: NDArrayFloat) -> NDArrayFloat:
    """Return the brightest reading of RGB (1, 1, 1), else the brightest reading.

    The brightest, not the mean of repeated whites: ArgyllCMS normalises so,
    and with the same white its ``profcheck`` and our figures agree.
    """
    is_white = np.all(np.abs(RGB - 1.0) <= _WHITE_TOLERANCE, axis=-1)
    candidates = XYZ[is_white] if np.any(is_white) else XYZ
    return candidates[int(np.argmax(candidates[:, 1]))]


def _first_table(path: str | os.PathLike[str], file_type: str, **kwargs: bool) -> list[CGATSTable]:
    tables = read_cgats(path, **kwargs)
    if tables[0].file_type != file_type:
        raise tables[0].fault(
            f"not a .{file_type.lower().replace('cti', 'ti')} file: its first table is "
            f"{tables[0].file_type}, expected {file_type}",
            keyword="",
        )
    return tables


def _require_keyword(table: CGATSTable, name: str, expected: str) -> None:
    value = table.keywords.get(name)
    if value is None:
        raise table.fault(f'missing keyword {name} (expected {name} "{expected}")', keyword="")
    if value.strip().upper() != expected:
        raise table.fault(f"{name} is {value!r}, expected {expected!r}", keyword=name)


def _require_fields(table: CGATSTable, names: Sequence[str]) -> None:
    missing = [name for name in names if name not in table.fields]
    if missing:
        raise table.fault(
            f"{table.file_type} table lacks field(s) {' '.join(missing)} "
            f"(fields: {' '.join(table.fields)})",
            keyword="BEGIN_DATA_FORMAT",
        )


def _checked_range(
    table: CGATSTable, values: NDArrayFloat, names: Sequence[str], high: float
) -> NDArrayFloat:
    bad = np.argwhere((values < 0.0) | (values > high))
    if bad.size:
        row, column = (int(v) for v in bad[0])
        raise table.fault(
            f"{names[column]} is {values[row, column]:g}, outside [0, {high:g}]", row=row
        )
    return values


def _keyword_triple(table: CGATSTable, name: str) -> NDArrayFloat | None:
    text = table.keywords.get(name)
    if text is None:
        return None
    try:
        values = np.array([float(v) for v in text.split()], dtype=np.float64)
    except ValueError:
        values = np.array([])
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise table.fault(f"{name} must be three finite numbers, found {text!r}", keyword=name)
    return values


# -- .ti1 ---------------------------------------------------------------------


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


# -- .cal ---------------------------------------------------------------------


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


# -- .ti3 ---------------------------------------------------------------------


@dataclass
class Ti3:
    """Display readings from an ArgyllCMS ``.ti3`` (``dispread``'s, ours, or a journal).

    Parameters
    ----------
    sample_ids
        ``SAMPLE_ID`` of each reading.
    RGB
        Device RGB, shape (N, 3), on [0, 1].
    XYZ_cd_m2
        Readings, shape (N, 3), absolute in cd/m² when ``luminance_cd_m2`` is
        known; otherwise (a normalised file without ``LUMINANCE_XYZ_CDM2``) as
        in the file, with white Y = 100.
    luminance_cd_m2
        White luminance Y in cd/m², from ``LUMINANCE_XYZ_CDM2``, or, for an
        absolute file without it (a journal), from the white reading; ``None``
        when unknown.
    normalized
        Whether the file had ``NORMALIZED_TO_Y_100 "YES"``.
    keywords
        The readings table's keywords, in file order.
    calibration
        The ``CAL`` table in effect while measuring, shape (M, 4) with columns
        ``RGB_I, R, G, B`` on [0, 1] (M = 256 from ``dispread``), or ``None``.
    complete
        ``False`` for an incomplete journal (no ``END_DATA``).
    dropped_lines
        Partial last lines dropped from an incomplete journal.
    """

    sample_ids: list[str]
    RGB: NDArrayFloat
    XYZ_cd_m2: NDArrayFloat
    luminance_cd_m2: float | None
    normalized: bool
    keywords: dict[str, str] = field(default_factory=dict)
    calibration: NDArrayFloat | None = None
    complete: bool = True
    dropped_lines: int = 0

    @property
    def XYZ_relative(self) -> NDArrayFloat:
        """Get the readings relative to white (white Y = 1), shape (N, 3).

        White is ``luminance_cd_m2``; a normalised file without it is divided by 100.

        Raises
        ------
        ValueError
            An absolute file whose white reading has Y <= 0 (no relative scale).
        """
        if self.luminance_cd_m2 is not None:
            return self.XYZ_cd_m2 / self.luminance_cd_m2
        if self.normalized:
            return self.XYZ_cd_m2 / 100.0
        if len(self.XYZ_cd_m2) == 0:
            return self.XYZ_cd_m2.copy()
        raise ValueError("the white reading has Y <= 0, so there is no relative scale")


def _normalized(table: CGATSTable) -> bool:
    value = table.keywords.get("NORMALIZED_TO_Y_100")
    if value is None:
        return False  # as ArgyllCMS: absent means the values are as measured
    flag = value.strip().upper()
    if flag not in ("YES", "NO"):
        raise table.fault(
            f"NORMALIZED_TO_Y_100 is {value!r}, expected 'YES' or 'NO'",
            keyword="NORMALIZED_TO_Y_100",
        )
    return flag == "YES"


def read_ti3(path: str | os.PathLike[str], *, allow_incomplete: bool = False) -> Ti3:
    """Read display readings from an ArgyllCMS ``.ti3``.

    Parameters
    ----------
    path
        The file: ``dispread`` output (normalised, or absolute with ``-w``),
        :func:`write_ti3` output, or a :class:`Ti3Journal`.
    allow_incomplete
        Accept an interrupted journal: no ``NUMBER_OF_SETS``, no ``END_DATA``,
        a partial last line (dropped; see ``Ti3.dropped_lines``), no readings.

    Returns
    -------
    Ti3
        RGB on [0, 1]; XYZ in cd/m² when the luminance is known (a normalised
        file's values × ``LUMINANCE_XYZ_CDM2`` Y / 100).

    Raises
    ------
    CGATSError
        The file is malformed, not display RGB_XYZ readings, lacks a required
        field or keyword, or holds a NaN/inf reading (the message names the
        line and ``SAMPLE_ID``).
    """
    tables = _first_table(path, "CTI3", allow_incomplete=allow_incomplete)
    table = tables[0]
    _require_keyword(table, "DEVICE_CLASS", "DISPLAY")
    _require_keyword(table, "COLOR_REP", "RGB_XYZ")
    _require_fields(table, TI3_FIELDS)
    RGB = _checked_range(table, table.array(*RGB_FIELDS), RGB_FIELDS, 100.0) / 100.0
    XYZ = table.array(*XYZ_FIELDS)
    if not table.rows and not allow_incomplete:
        raise table.fault("the .ti3 holds no readings", keyword="BEGIN_DATA")
    normalized = _normalized(table)
    white = _keyword_triple(table, "LUMINANCE_XYZ_CDM2")
    if white is not None and white[1] <= 0.0:
        raise table.fault(
            f"LUMINANCE_XYZ_CDM2 has white Y = {white[1]:g} cd/m²", keyword="LUMINANCE_XYZ_CDM2"
        )
    luminance_cd_m2: float | None = None if white is None else float(white[1])
    if normalized and luminance_cd_m2 is not None:
        XYZ = XYZ * (luminance_cd_m2 / 100.0)
    elif not normalized and luminance_cd_m2 is None and len(XYZ):
        white_Y = float(_white_XYZ(RGB, XYZ)[1])
        luminance_cd_m2 = white_Y if white_Y > 0.0 else None
    calibration = None
    for other in tables[1:]:
        if other.file_type == "CAL":
            cal = _cal_from_table(other)
            calibration = np.column_stack([cal.RGB_input, cal.curves])
            break
    return Ti3(
        sample_ids=table.strings("SAMPLE_ID"),
        RGB=RGB,
        XYZ_cd_m2=XYZ,
        luminance_cd_m2=luminance_cd_m2,
        normalized=normalized,
        keywords=dict(table.keywords),
        calibration=calibration,
        complete=tables[-1].complete,
        dropped_lines=tables[-1].dropped_lines,
    )


def _ti3_keywords(
    description: str,
    instrument: str,
    extra_keywords: Mapping[str, str] | None,
    *,
    white_XYZ_cd_m2: NDArrayFloat | None,
    normalized: bool,
) -> dict[str, str]:
    defaults = [
        ("DESCRIPTOR", description),
        ("ORIGINATOR", ORIGINATOR),
        ("CREATED", _created()),
        ("DEVICE_CLASS", "DISPLAY"),
        ("COLOR_REP", "RGB_XYZ"),
        ("TARGET_INSTRUMENT", instrument),
        ("DISPLAY_TYPE_REFRESH", "NO"),
        ("INSTRUMENT_TYPE_SPECTRAL", "NO"),
    ]
    if white_XYZ_cd_m2 is not None:
        defaults.append(("LUMINANCE_XYZ_CDM2", " ".join(_real(v) for v in white_XYZ_cd_m2)))
    defaults.append(("NORMALIZED_TO_Y_100", "YES" if normalized else "NO"))
    return _keywords(defaults, extra_keywords, _TI3_FIXED)


def _ti3_row(sample_id: str, RGB: Sequence[float], XYZ: Sequence[float]) -> list[str]:
    return [sample_id, *(_percent(v) for v in RGB), *(_real(v) for v in XYZ)]


def write_ti3(
    path: str | os.PathLike[str],
    RGB: npt.ArrayLike,
    XYZ_cd_m2: npt.ArrayLike,
    *,
    sample_ids: Sequence[str] | None = None,
    instrument: str = "tristim simulated colorimeter",
    description: str = "tristim display measurements",
    extra_keywords: Mapping[str, str] | None = None,
    calibration: npt.ArrayLike | None = None,
) -> Path:
    """Write display readings as an ArgyllCMS ``.ti3`` that ``colprof`` accepts.

    The XYZ are normalised so white Y = 100, with the absolute white in
    ``LUMINANCE_XYZ_CDM2`` and ``NORMALIZED_TO_Y_100 "YES"``, as ``dispread``
    writes by default. White is the reading of RGB (1, 1, 1), averaged if
    repeated, or of the brightest patch when there is none.

    Parameters
    ----------
    path
        The ``.ti3`` file, written atomically.
    RGB
        Device RGB, shape (N, 3), on [0, 1]; written on 0-100 with 6 decimals.
    XYZ_cd_m2
        Absolute readings, shape (N, 3), in cd/m²; written with 10 significant
        digits, so a round trip is lossless to about 1e-9 relative.
    sample_ids
        One word per reading; ``"1"`` to ``"N"`` by default.
    instrument
        The ``TARGET_INSTRUMENT`` keyword.
    description
        The ``DESCRIPTOR`` keyword.
    extra_keywords
        Further keywords, kept in the file (e.g. ``{"TRISTIM_PLAN": "..."}``);
        ``ORIGINATOR``, ``CREATED``, ``DISPLAY_TYPE_REFRESH`` and
        ``INSTRUMENT_TYPE_SPECTRAL`` may be overridden.
    calibration
        Optional video LUT in effect, written as a second ``CAL`` table:
        shape (M, 3) curves at evenly spaced inputs, or (M, 4) with the inputs
        first, all on [0, 1].

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ValueError
        Wrong shapes, RGB outside [0, 1], non-finite values, a white with
        Y <= 0, bad sample ids or keywords.
    """
    RGB = _as_unit_array(RGB, "RGB")
    XYZ = _as_array(XYZ_cd_m2, "XYZ_cd_m2")
    if XYZ.shape != RGB.shape:
        raise ValueError(f"XYZ_cd_m2 has shape {XYZ.shape}, RGB {RGB.shape}")
    if len(RGB) == 0:
        raise ValueError("no readings to write")
    ids = _sample_ids(sample_ids, len(RGB))
    white = _white_XYZ(RGB, XYZ)
    if white[1] <= 0.0:
        raise ValueError(f"the white reading has Y = {white[1]:g} cd/m²; cannot normalise")
    keywords = _ti3_keywords(
        description, instrument, extra_keywords, white_XYZ_cd_m2=white, normalized=True
    )
    XYZ_100 = XYZ * (100.0 / white[1])
    rows = [_ti3_row(i, rgb, xyz) for i, rgb, xyz in zip(ids, RGB, XYZ_100)]
    tables = [CGATSTable("CTI3", keywords, list(TI3_FIELDS), rows)]
    if calibration is not None:
        cal_keywords = {
            "DESCRIPTOR": "Argyll Device Calibration State",
            "ORIGINATOR": ORIGINATOR,
            "CREATED": keywords["CREATED"],
            "DEVICE_CLASS": "DISPLAY",
            "COLOR_REP": "RGB",
        }
        tables.append(_cal_table(calibration, cal_keywords))
    return write_cgats(path, tables)


# -- journal ------------------------------------------------------------------


def _fsync_directory(path: Path) -> None:
    try:
        fd = os.open(path.parent, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def lock_path(path: str | os.PathLike[str]) -> Path:
    """Return the file beside a journal that names the PID holding it (``<journal>.lock``)."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


def _lock(handle: io.FileIO, path: Path) -> None:
    """Take the journal's advisory lock (``flock``, exclusive, not waiting) and record
    this process's PID beside it.

    Raises
    ------
    FileInUseError
        Another open of the journal holds the lock; the message names its PID.
    """
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _lock_holder(path)
        who = f"PID {holder}" if holder is not None else "another process"
        raise FileInUseError(
            f"{path} is in use by {who}: another run is writing this journal; wait for it "
            "to finish or stop it"
        ) from None
    with contextlib.suppress(OSError):  # the PID is for messages only; the flock is the lock
        lock_path(path).write_text(f"{os.getpid()}\n", encoding="ascii")


def _lock_holder(path: Path) -> int | None:
    try:
        text = lock_path(path).read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return None
    return int(text) if text.isdigit() else None


def _unlock(path: Path) -> None:
    """Remove the PID file if it is this process's (the flock goes with the handle)."""
    if _lock_holder(path) == os.getpid():
        with contextlib.suppress(OSError):
            lock_path(path).unlink()


def _open_appending(path: Path, flags: int) -> io.FileIO:
    """Open ``path`` unbuffered with ``O_APPEND`` added to ``flags`` (``os.open`` flags)."""
    fd = os.open(path, flags | os.O_APPEND | getattr(os, "O_CLOEXEC", 0), 0o666)
    try:
        return io.FileIO(fd, "r+" if flags & os.O_RDWR else "w", closefd=True)
    except BaseException:
        os.close(fd)
        raise


class Ti3Journal:
    """An append-only ``.ti3`` that keeps every reading through a crash.

    :meth:`create` writes the CGATS header up to ``BEGIN_DATA`` with
    ``NORMALIZED_TO_Y_100 "NO"`` (absolute cd/m², no ``NUMBER_OF_SETS``);
    :meth:`append` writes one data line and flushes and fsyncs it, so an
    interrupted run loses at most the line being written. Read a journal with
    ``read_ti3(path, allow_incomplete=True)``; continue it with
    :meth:`open_existing`. :meth:`finish` completes it as an ordinary absolute
    ``.ti3`` (``LUMINANCE_XYZ_CDM2``, ``NUMBER_OF_SETS``, ``END_DATA``);
    :meth:`close` alone leaves it open-ended, and the context manager only
    closes. Use the class methods; the constructor is internal.

    One writer at a time: a journal holds an advisory lock (``flock``, exclusive) on
    its file from :meth:`create` or :meth:`open_existing` until :meth:`close` or
    :meth:`finish`, and writes its PID to ``<journal>.lock`` beside it (removed on
    close; a stale one after a crash is simply overwritten, since the kernel drops the
    lock with the process). A second open of the same journal, in this process or
    another, raises :class:`~profiles.errors.FileInUseError` (*"run.ti3 is in use by
    PID 4242: ..."*) before it reads or changes anything. Lines are written with
    ``O_APPEND``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.ti3"
    >>> with Ti3Journal.create(path, instrument="sim", description="run") as journal:
    ...     journal.append("1", [1, 1, 1], [95.0, 100.0, 108.9])
    ...     journal.append("2", [0, 0, 0], [0.1, 0.1, 0.1])
    >>> read_ti3(path, allow_incomplete=True).XYZ_cd_m2[:, 1].tolist()
    [100.0, 0.1]
    """

    def __init__(self, path: Path, handle: io.FileIO, count: int) -> None:
        self._path = path
        self._handle: io.FileIO | None = handle
        self._count = count

    @classmethod
    def create(
        cls,
        path: str | os.PathLike[str],
        *,
        instrument: str,
        description: str,
        extra_keywords: Mapping[str, str] | None = None,
    ) -> Ti3Journal:
        """Start a new journal; refuse to overwrite an existing file.

        Parameters
        ----------
        path
            The journal file; must not exist (an interrupted journal is
            continued with :meth:`open_existing`, never overwritten).
        instrument
            The ``TARGET_INSTRUMENT`` keyword.
        description
            The ``DESCRIPTOR`` keyword.
        extra_keywords
            Further keywords, e.g. the plan identity ``{"TRISTIM_PLAN": ...}``.

        Raises
        ------
        FileExistsError
            ``path`` exists.
        FileInUseError
            Another open of it holds its lock (it was created a moment ago).
        ValueError
            Bad keywords.
        """
        path = Path(path)
        keywords = _ti3_keywords(
            description, instrument, extra_keywords, white_XYZ_cd_m2=None, normalized=False
        )
        try:
            header = format_cgats_header(CGATSTable("CTI3", keywords, list(TI3_FIELDS)))
        except CGATSError as error:
            raise ValueError(error.reason) from None
        handle = _open_appending(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL)
        try:
            _lock(handle, path)
        except BaseException:
            handle.close()
            raise
        try:
            cls._write_all(handle, header.encode("utf-8"))
            os.fsync(handle.fileno())
            _fsync_directory(path)
        except BaseException:
            handle.close()
            _unlock(path)
            raise
        return cls(path, handle, 0)

    @classmethod
    def open_existing(cls, path: str | os.PathLike[str]) -> Ti3Journal:
        """Continue an interrupted journal, cutting off a partial last line.

        Raises
        ------
        FileInUseError
            Another open of the journal holds its lock (another run writes it).
        CGATSError
            The file is not an unfinished journal (malformed, normalised, or
            already finished with ``END_DATA``).
        """
        path = Path(path)
        handle = _open_appending(path, os.O_RDWR)
        try:
            _lock(handle, path)
        except BaseException:
            handle.close()
            raise
        try:
            count = cls._prepare_existing(path, handle)
        except BaseException:
            handle.close()
            _unlock(path)
            raise
        return cls(path, handle, count)

    @classmethod
    def _prepare_existing(cls, path: Path, handle: io.FileIO) -> int:
        """Check a locked journal, cut a partial last line; return its reading count."""
        journal = read_ti3(path, allow_incomplete=True)
        tables = read_cgats(path, allow_incomplete=True)
        if journal.normalized:
            raise tables[0].fault(
                'not a journal: NORMALIZED_TO_Y_100 is "YES"; a journal holds cd/m²',
                keyword="NORMALIZED_TO_Y_100",
            )
        if len(tables) != 1 or journal.complete:
            raise tables[-1].fault(
                "not an unfinished journal: the readings already end with END_DATA",
                keyword="BEGIN_DATA",
            )
        raw = path.read_bytes()
        keep = len(raw.rstrip(b"\x00"))
        if journal.dropped_lines or keep < len(raw):
            keep = raw.rfind(b"\n", 0, keep) + 1
            handle.truncate(keep)
        if keep and raw[keep - 1 : keep] not in (b"\n", b"\r"):
            cls._write_all(handle, b"\n")
        os.fsync(handle.fileno())
        return len(journal.sample_ids)

    @staticmethod
    def _write_all(handle: io.FileIO, data: bytes) -> None:
        view = memoryview(data)
        while view:
            written = handle.write(view)
            view = view[written or 0 :]

    @property
    def path(self) -> Path:
        """Get the journal's path."""
        return self._path

    @property
    def closed(self) -> bool:
        """Get whether the journal is closed."""
        return self._handle is None

    def __len__(self) -> int:
        return self._count

    def append(self, sample_id: str, RGB: npt.ArrayLike, XYZ_cd_m2: npt.ArrayLike) -> None:
        """Write one reading and make it durable (flush and fsync) before returning.

        Parameters
        ----------
        sample_id
            One word without quotes, e.g. ``"17"``.
        RGB
            Device RGB, shape (3,), on [0, 1].
        XYZ_cd_m2
            The reading, shape (3,), absolute in cd/m².

        Raises
        ------
        ValueError
            The journal is closed, or bad values.
        """
        if self._handle is None:
            raise ValueError(f"{self._path}: journal is closed")
        rgb = _as_unit_array(np.reshape(np.asarray(RGB, dtype=np.float64), (1, -1)), "RGB")[0]
        xyz = _as_array(np.reshape(np.asarray(XYZ_cd_m2, dtype=np.float64), (1, -1)), "XYZ_cd_m2")
        line = format_cgats_row(TI3_FIELDS, _ti3_row(_check_sample_id(sample_id), rgb, xyz[0]))
        self._write_all(self._handle, line.encode("utf-8"))
        os.fsync(self._handle.fileno())
        self._count += 1

    def finish(self) -> Path:
        """Complete the journal as an ordinary absolute ``.ti3`` and close it.

        The file is replaced atomically by the same header and data lines plus
        ``LUMINANCE_XYZ_CDM2`` (the white reading, see :func:`write_ti3`),
        ``NUMBER_OF_SETS`` and ``END_DATA``; the readings' text is kept as is.

        Raises
        ------
        ValueError
            The journal is closed or holds no readings.
        """
        if self._handle is None:
            raise ValueError(f"{self._path}: journal is closed")
        if self._count == 0:
            raise ValueError(f"{self._path}: journal holds no readings to finish")
        try:  # still holding the lock, so no other run opens the journal meanwhile
            table = read_cgats(self._path, allow_incomplete=True)[0]
            journal = read_ti3(self._path, allow_incomplete=True)
            white = _white_XYZ(journal.RGB, journal.XYZ_cd_m2)
            keywords: dict[str, str] = {}
            for name, value in table.keywords.items():
                if name == "NORMALIZED_TO_Y_100" and white[1] > 0.0:
                    keywords["LUMINANCE_XYZ_CDM2"] = " ".join(_real(v) for v in white)
                keywords[name] = value
            table = CGATSTable(table.file_type, keywords, table.fields, table.rows)
            return write_cgats(self._path, [table])
        finally:
            self.close()

    def close(self) -> None:
        """Close the journal without finishing it (it stays resumable) and release its
        lock; idempotent."""
        if self._handle is not None:
            handle, self._handle = self._handle, None
            handle.close()
            _unlock(self._path)

    def __enter__(self) -> Ti3Journal:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
