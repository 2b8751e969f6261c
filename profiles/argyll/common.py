"""What the ArgyllCMS files share: field names, number formats, value and table checks.

Array arguments use tristim's scales (RGB on [0, 1], XYZ in cd/m² or white Y = 1); the
files' 0-100 scales are converted here, in :func:`_percent` and by the readers.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from profiles.cgats import CGATSTable, read_cgats

__all__ = [
    "CAL_FIELDS",
    "NDArrayFloat",
    "ORIGINATOR",
    "RGB_FIELDS",
    "TI3_FIELDS",
    "XYZ_FIELDS",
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
