"""Line-oriented text shared by the text LUT formats: decoding and the data rows.

The rows of a 65-point table are 274 625 lines, so they are checked and converted in
bulk with numpy; only when a check fails is the offending line looked for, so that the
error can name it.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from profiles.lut3d.lut import MAX_LUT3D_SIZE, MIN_LUT3D_SIZE, LUT3DError

__all__ = [
    "bulk_rows",
    "check_count",
    "data_rows",
    "decode_lines",
    "is_number_token",
    "parse_rows",
    "parse_size",
    "quantise",
]

_NUMBER_START = frozenset("0123456789+-.")
_NON_FINITE_WORDS = ("nan", "inf", "infinity", "+inf", "-inf", "+nan", "-nan")


def decode_lines(data: bytes, path: str) -> list[str]:
    """Return the UTF-8 text ``data`` split into lines (``\\n``, ``\\r\\n`` or ``\\r``)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise LUT3DError("not UTF-8 text", path=path, line=line) from None
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise LUT3DError("a NUL byte: this is not a text LUT file", path=path, line=line)
    return text.splitlines()


def is_number_token(token: str) -> bool:
    """Tell whether the line ``token`` starts like a number (data) rather than a keyword."""
    return token[0] in _NUMBER_START or token.split(None, 1)[0].lower() in _NON_FINITE_WORDS


def bulk_rows(
    lines: Sequence[str], width: int, count: int, *, integer: bool = False
) -> NDArray[np.float64] | None:
    """Return the ``(count, width)`` numbers of ``lines`` if they are all valid data, else None.

    The fast path (numpy's C reader): blank lines and ``#`` comments are skipped. Any
    fault (a wrong count, a non-number, NaN, a non-integer where integers are due) gives
    ``None``, and the caller reads the lines again one by one to name the faulty line.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data"
            values = np.loadtxt(lines, dtype=np.float64, comments="#", ndmin=2)
    except ValueError:
        return None
    if values.shape != (count, width) or not np.isfinite(values).all():
        return None
    if integer and (values != np.round(values)).any():
        return None
    return values


def data_rows(lines: Sequence[str], start: int, path: str) -> tuple[list[str], list[int]]:
    """Return the data lines from index ``start`` on, and their 1-based line numbers.

    Blank lines and ``#`` comments (whole lines or after the numbers) are skipped; a line
    that starts with a word rather than a number raises :class:`LUT3DError`.
    """
    rows: list[str] = []
    numbers: list[int] = []
    for number in range(start + 1, len(lines) + 1):
        text = lines[number - 1].split("#", 1)[0].strip()
        if not text:
            continue
        if not is_number_token(text):
            word = text.split()[0]
            raise LUT3DError(f"keyword {word!r} after the table data", path=path, line=number)
        rows.append(text)
        numbers.append(number)
    return rows, numbers


def check_count(
    rows: Sequence[str], lines: Sequence[int], expected: int, where: str, path: str, end: int
) -> None:
    """Raise unless there are ``expected`` rows (``where`` says what set the size)."""
    if len(rows) < expected:
        reason = f"the table ends after {len(rows)} of the {expected} entries ({where})"
        raise LUT3DError(reason, path=path, line=lines[-1] if lines else end)
    if len(rows) > expected:
        reason = f"entry {expected + 1}: more than the {expected} entries ({where})"
        raise LUT3DError(reason, path=path, line=lines[expected])


def parse_size(token: str, keyword: str, path: str, line: int) -> int:
    """Return the grid size ``token`` states, checked against the size limits."""
    try:
        size = int(token)
    except ValueError:
        raise LUT3DError(f"{keyword} {token!r} is not an integer", path=path, line=line) from None
    if size > MAX_LUT3D_SIZE:
        reason = f"{keyword} {size} is over the maximum {MAX_LUT3D_SIZE}"
        raise LUT3DError(f"{reason} (no LUT consumer uses grids that large)", path=path, line=line)
    if size < MIN_LUT3D_SIZE:
        reason = f"{keyword} {size} is under the minimum {MIN_LUT3D_SIZE}"
        raise LUT3DError(reason, path=path, line=line)
    return size


def parse_rows(
    rows: Sequence[str],
    lines: Sequence[int],
    path: str,
    *,
    integer: bool = False,
    width: int = 3,
) -> NDArray[np.float64]:
    """Return the ``(len(rows), width)`` numbers of the data ``rows`` (found on ``lines``).

    Every row must hold ``width`` finite numbers (integers when ``integer``); the error
    names the first line that does not.
    """
    tokens = [row.split() for row in rows]
    for index, row_tokens in enumerate(tokens):
        if len(row_tokens) != width:
            count = len(row_tokens)
            what = "R G B" if width == 3 else "input R G B, output R G B"
            reason = f"{count} value{'s' * (count != 1)} on a data line, not {width} ({what})"
            raise LUT3DError(reason, path=path, line=lines[index])
    flat = [token for row_tokens in tokens for token in row_tokens]
    try:
        values = np.array(flat, dtype=np.float64).reshape(-1, width)
    except ValueError:
        values = _locate_non_number(flat, lines, path, width)
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        index = int(np.argmin(finite))
        raise LUT3DError(f"{rows[index].strip()!r} is not finite", path=path, line=lines[index])
    if integer:
        whole = (values == np.round(values)).all(axis=1)
        if not whole.all():
            index = int(np.argmin(whole))
            reason = f"{rows[index].strip()!r} holds a non-integer (this format stores integers)"
            raise LUT3DError(reason, path=path, line=lines[index])
    return values


def _locate_non_number(
    flat: list[str], lines: Sequence[int], path: str, width: int
) -> NDArray[np.float64]:
    """Raise the error for the first token of ``flat`` that is not a number."""
    for index, token in enumerate(flat):
        try:
            float(token)
        except ValueError:
            raise LUT3DError(
                f"{token!r} is not a number", path=path, line=lines[index // width]
            ) from None
    raise LUT3DError("the data is not numbers", path=path)  # pragma: no cover


def quantise(table: NDArray[np.float64], bits: int, name: str) -> NDArray[np.int64]:
    """Return ``table`` (nominally 0..1) as ``bits``-bit integer codes.

    Values up to 1e-6 outside [0, 1] (rounding in a builder) are clipped; anything
    further out is refused, since an integer format cannot hold it.
    """
    outside = (table < -1e-6) | (table > 1 + 1e-6)
    if outside.any():
        where = [int(i) for i in np.argwhere(outside)[0][:3]]
        value = float(table[where[0], where[1], where[2]][outside[where[0], where[1], where[2]]][0])
        raise LUT3DError(f"table{where} holds {value:g}, outside the 0..1 that {name} holds")
    full = 2**bits - 1
    return np.round(np.clip(table, 0.0, 1.0) * full).astype(np.int64)
