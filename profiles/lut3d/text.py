"""Line-oriented text shared by the text LUT formats: decoding and the data rows.

The rows of a 65-point table are 274 625 lines, so they are checked and converted in
bulk with numpy; only when a check fails is the offending line looked for, so that the
error can name it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from profiles.lut3d.lut import MAX_LUT3D_SIZE, MIN_LUT3D_SIZE, LUT3DError

__all__ = ["decode_lines", "is_number_token", "parse_rows", "parse_size"]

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
    """Tell whether ``token`` starts like a number (data) rather than a keyword."""
    return token[0] in _NUMBER_START or token.lower() in _NON_FINITE_WORDS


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
    rows: Sequence[str], lines: Sequence[int], path: str, *, integer: bool = False
) -> NDArray[np.float64]:
    """Return the ``(len(rows), 3)`` numbers of the data ``rows`` (found on ``lines``).

    Every row must hold three finite numbers (integers when ``integer``); the error names
    the first line that does not.
    """
    tokens = [row.split() for row in rows]
    for index, row_tokens in enumerate(tokens):
        if len(row_tokens) != 3:
            count = len(row_tokens)
            reason = f"{count} value{'s' * (count != 1)} on a data line, not 3 (R G B)"
            raise LUT3DError(reason, path=path, line=lines[index])
    flat = [token for row_tokens in tokens for token in row_tokens]
    try:
        values = np.array(flat, dtype=np.float64).reshape(-1, 3)
    except ValueError:
        values = _locate_non_number(flat, lines, path)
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


def _locate_non_number(flat: list[str], lines: Sequence[int], path: str) -> NDArray[np.float64]:
    """Raise the error for the first token of ``flat`` that is not a number."""
    for index, token in enumerate(flat):
        try:
            float(token)
        except ValueError:
            raise LUT3DError(
                f"{token!r} is not a number", path=path, line=lines[index // 3]
            ) from None
    raise LUT3DError("the data is not numbers", path=path)  # pragma: no cover
