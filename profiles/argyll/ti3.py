"""ArgyllCMS display readings (``.ti3``): :class:`Ti3`, :func:`read_ti3`, :func:`write_ti3`."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from profiles.argyll.cal import _cal_from_table, _cal_table
from profiles.argyll.common import (
    _TI3_FIXED,
    ORIGINATOR,
    RGB_FIELDS,
    TI3_FIELDS,
    XYZ_FIELDS,
    NDArrayFloat,
    _as_array,
    _as_unit_array,
    _checked_range,
    _created,
    _first_table,
    _keyword_triple,
    _keywords,
    _percent,
    _real,
    _require_fields,
    _require_keyword,
    _sample_ids,
    _white_XYZ,
)
from profiles.cgats import CGATSTable, write_cgats

__all__ = ["Ti3", "read_ti3", "write_ti3"]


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
