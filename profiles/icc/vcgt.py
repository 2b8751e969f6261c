"""The video card gamma tag (``vcgt``): calibration curves a profile carries for the GPU.

Apple's private tag (ColorSync 2.5), also written and read by ArgyllCMS, DisplayCAL,
colord and Windows loaders; not part of ICC.1, so v2 and v4 profiles hold it alike.
The element (all numbers big-endian):

=======  =====================================================================
bytes    field
=======  =====================================================================
0-3      type signature ``'vcgt'``
4-7      reserved, zero
8-11     uInt32 gamma type: 0 = table, 1 = formula
table    uInt16 channels (1 or 3), uInt16 entry count, uInt16 entry size (1 or 2
         bytes), then the entries channel by channel (all of R, then G, then B),
         each an unsigned integer on [0, 255] or [0, 65535]
formula  for R, G, B in turn: gamma, minimum, maximum, each an s15Fixed16Number;
         output = minimum + (maximum − minimum) · input ^ gamma
=======  =====================================================================

The table's entries are the outputs at evenly spaced inputs ``i / (N − 1)``. This
module writes the table form only (3 channels, 16-bit entries, as many entries as the
curves have: 1024 by default, ArgyllCMS writes 256) and reads both forms (a formula is
sampled into a :data:`DEFAULT_VCGT_ENTRIES`-entry table; one channel is used for all
three).

Curves that fall somewhere are read (a profile that holds them is still a profile) but
never written; :func:`check_monotone` is what loaders call before they set a curve into
a video card.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from profiles.errors import FileFormatError
from profiles.icc.binary import (
    TYPE_HEADER_SIZE,
    ProfileError,
    check_type_header,
    decode_s15Fixed16,
    decode_uInt16,
    decode_uInt32,
    encode_uInt16,
    encode_uInt16_array,
    encode_uInt32,
    type_header,
)

__all__ = [
    "DEFAULT_VCGT_ENTRIES",
    "VCGT_MAX_ENTRIES",
    "VCGT_MIN_ENTRIES",
    "VideoCardGamma",
    "as_vcgt",
    "check_monotone",
    "first_decrease",
    "read_vcgt",
    "write_vcgt",
]

#: Entries of a table tristim writes, and of the table a formula is sampled into.
DEFAULT_VCGT_ENTRIES = 1024
#: The fewest entries a table may have (an entry count is a uInt16, so at most 65535).
VCGT_MIN_ENTRIES = 2
VCGT_MAX_ENTRIES = 65535

_TABLE, _FORMULA = 0, 1
_TABLE_HEADER = TYPE_HEADER_SIZE + 10  # gamma type, channels, count, entry size
_FORMULA_SIZE = TYPE_HEADER_SIZE + 4 + 9 * 4
_CHANNELS = "RGB"


def first_decrease(curves: ArrayLike) -> tuple[int, int] | None:
    """Return ``(entry, channel)`` of the first entry lower than the one before, or None.

    Parameters
    ----------
    curves
        Shape (N, C): N entries of C channels. ``entry`` is the 0-based index of the
        lower entry; entries are scanned in order, channels within an entry.

    Examples
    --------
    >>> first_decrease([[0.0, 0.0, 0.0], [0.5, 0.4, 0.5], [1.0, 0.3, 1.0]])
    (2, 1)
    >>> first_decrease([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]) is None
    True
    """
    values = np.asarray(curves, dtype=np.float64)
    falls = np.diff(values, axis=0) < 0.0
    if not np.any(falls):
        return None
    entry, channel = np.argwhere(falls)[0]
    return int(entry) + 1, int(channel)


def check_monotone(curves: ArrayLike, where: str) -> None:
    """Refuse calibration curves that fall anywhere (a loader's check).

    Parameters
    ----------
    curves
        Shape (N, 3) (or (N, C)), outputs at increasing inputs, e.g.
        :attr:`VideoCardGamma.curves`, :attr:`profiles.argyll.Cal.curves`.
    where
        What to name in the message: the file, and the tag or table.

    Raises
    ------
    FileFormatError
        One line: ``where``, the channel, the entry and the two values.
    """
    values = np.asarray(curves, dtype=np.float64)
    found = first_decrease(values)
    if found is not None:
        entry, channel = found
        name = _CHANNELS[channel] if values.shape[1] == 3 else str(channel)
        raise FileFormatError(
            f"{where}: calibration curve {name} falls at entry {entry} "
            f"({values[entry - 1, channel]:.6f} → {values[entry, channel]:.6f}); "
            "curves must not decrease"
        )


@dataclass(frozen=True, eq=False)
class VideoCardGamma:
    """The value of a ``vcgt`` tag: R, G, B calibration curves at evenly spaced inputs.

    Parameters
    ----------
    curves
        Outputs, shape (N, 3) on [0, 1], N in [2, 65535], at inputs ``i / (N − 1)``;
        one channel (shape (N,) or (N, 1)) is used for all three. Stored read-only.
    entry_size
        Bytes per entry as read (1 or 2); tristim always writes 2.
    formula
        As read from a formula element: ``((gamma, minimum, maximum),) * 3`` per
        channel; None for a table. Written back as the sampled table.

    Raises
    ------
    ProfileError
        Wrong shape or count, non-finite values, values outside [0, 1].

    Notes
    -----
    Two values are equal (``==``) when their curves are equal, entry for entry.
    """

    curves: NDArray[np.float64]
    entry_size: int = 2
    formula: tuple[tuple[float, float, float], ...] | None = field(default=None)

    def __post_init__(self) -> None:
        try:
            values = np.array(self.curves, dtype=np.float64)
        except (TypeError, ValueError):
            raise ProfileError(f"vcgt curves must be numbers, got {self.curves!r}") from None
        if values.ndim == 1 or (values.ndim == 2 and values.shape[1] == 1):
            values = np.repeat(values.reshape(-1, 1), 3, axis=1)
        if values.ndim != 2 or values.shape[1] != 3:
            raise ProfileError(f"vcgt curves must have shape (N, 3), got {values.shape}")
        if not VCGT_MIN_ENTRIES <= len(values) <= VCGT_MAX_ENTRIES:
            raise ProfileError(
                f"vcgt curves have {len(values)} entries "
                f"({VCGT_MIN_ENTRIES}-{VCGT_MAX_ENTRIES} allowed)"
            )
        if not np.all(np.isfinite(values)):
            raise ProfileError("vcgt curves hold NaN or infinite values")
        if values.min() < 0.0 or values.max() > 1.0:
            raise ProfileError(
                f"vcgt curves must lie in [0, 1], got [{values.min():g}, {values.max():g}]"
            )
        if self.entry_size not in (1, 2):
            raise ProfileError(f"vcgt entry size {self.entry_size} is not 1 or 2 bytes")
        values.setflags(write=False)
        object.__setattr__(self, "curves", values)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, VideoCardGamma):
            return NotImplemented
        return bool(np.array_equal(self.curves, other.curves))

    __hash__ = None  # type: ignore[assignment]

    @classmethod
    def identity(cls, entries: int = DEFAULT_VCGT_ENTRIES) -> VideoCardGamma:
        """Return the linear curves (output = input) of ``entries`` entries."""
        return cls(np.repeat(np.linspace(0.0, 1.0, entries)[:, None], 3, axis=1))

    @property
    def entries(self) -> int:
        """Get the number of entries per channel, N."""
        return len(self.curves)

    @property
    def inputs(self) -> NDArray[np.float64]:
        """Get the inputs the entries are at, ``i / (N − 1)``, shape (N,)."""
        return np.linspace(0.0, 1.0, self.entries)

    @property
    def codes(self) -> NDArray[np.uint16]:
        """Get the entries as written: 16-bit codes, ``round(curves · 65535)``, shape (N, 3)."""
        return np.floor(self.curves * 65535.0 + 0.5).astype(np.uint16)

    @property
    def is_identity(self) -> bool:
        """Get whether every entry is its input (within half a 16-bit step)."""
        return bool(np.all(np.abs(self.curves - self.inputs[:, None]) <= 0.5 / 65535.0))

    @property
    def is_monotone(self) -> bool:
        """Get whether no curve falls anywhere (what :func:`check_monotone` requires)."""
        return first_decrease(self.curves) is None

    def evaluate(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Apply the curves to device values, shape (..., 3) on [0, 1] (linear interpolation)."""
        RGB = np.clip(np.asarray(RGB, dtype=np.float64), 0.0, 1.0)
        return np.stack(
            [np.interp(RGB[..., i], self.inputs, self.curves[:, i]) for i in range(3)], axis=-1
        )


def as_vcgt(value: object) -> VideoCardGamma:
    """Return ``value`` as a :class:`VideoCardGamma` (given one, or curves of shape (N, 3)).

    Raises
    ------
    ProfileError
        If ``value`` is no such curves (see :class:`VideoCardGamma`).
    """
    if isinstance(value, VideoCardGamma):
        return value
    try:
        curves = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ProfileError(
            f"vcgt curves must be numbers of shape (N, 3), got {type(value).__name__}"
        ) from None
    return VideoCardGamma(curves)


def _read_table(data: bytes) -> VideoCardGamma:
    if len(data) < _TABLE_HEADER:
        raise ProfileError(
            f"truncated vcgt table: {len(data)} bytes, its header needs {_TABLE_HEADER}"
        )
    channels = decode_uInt16(data, 12)
    count = decode_uInt16(data, 14)
    entry_size = decode_uInt16(data, 16)
    if channels not in (1, 3):
        raise ProfileError(f"vcgt table has {channels} channels (1 or 3)")
    if entry_size not in (1, 2):
        raise ProfileError(f"vcgt table entry size {entry_size} is not 1 or 2 bytes")
    if count < VCGT_MIN_ENTRIES:
        raise ProfileError(f"vcgt table has {count} entries (at least {VCGT_MIN_ENTRIES})")
    needed = channels * count * entry_size
    held = len(data) - _TABLE_HEADER
    if needed > held:
        raise ProfileError(
            f"vcgt table declares {channels} × {count} entries of {entry_size} bytes "
            f"({needed} bytes) but the tag holds {held}: truncated or a wrong entry count"
        )
    if held - needed >= 4:
        raise ProfileError(
            f"vcgt table declares {channels} × {count} entries of {entry_size} bytes "
            f"({needed} bytes) but the tag holds {held}: a wrong entry count"
        )
    dtype, scale = (">u2", 65535.0) if entry_size == 2 else ("u1", 255.0)
    raw = np.frombuffer(data, dtype=dtype, count=channels * count, offset=_TABLE_HEADER)
    curves = raw.astype(np.float64).reshape(channels, count).T / scale
    return VideoCardGamma(curves, entry_size=entry_size)


def _read_formula(data: bytes) -> VideoCardGamma:
    if len(data) < _FORMULA_SIZE:
        raise ProfileError(
            f"truncated vcgt formula: {len(data)} bytes, its 9 numbers need {_FORMULA_SIZE}"
        )
    numbers = decode_s15Fixed16(data, 12, 9).reshape(3, 3)
    x = np.linspace(0.0, 1.0, DEFAULT_VCGT_ENTRIES)
    columns = []
    for name, (gamma, low, high) in zip(_CHANNELS, numbers):
        if gamma <= 0.0 or not (0.0 <= low <= 1.0 and 0.0 <= high <= 1.0):
            raise ProfileError(
                f"vcgt formula {name}: gamma {gamma:g}, minimum {low:g}, maximum {high:g} "
                "(gamma > 0, minimum and maximum on [0, 1])"
            )
        columns.append(low + (high - low) * x**gamma)
    formula = tuple((float(g), float(lo), float(hi)) for g, lo, hi in numbers)
    return VideoCardGamma(np.column_stack(columns), formula=formula)


def read_vcgt(data: bytes) -> VideoCardGamma:
    """Read a ``vcgt`` element, table or formula.

    Raises
    ------
    ProfileError
        Truncated, a gamma type other than 0 or 1, channels other than 1 or 3, an entry
        size other than 1 or 2, an entry count the tag's size does not hold (more than
        three bytes of padding left over counts too), a formula outside its range.
    """
    check_type_header(data, "vcgt", TYPE_HEADER_SIZE + 4)
    gamma_type = decode_uInt32(data, TYPE_HEADER_SIZE)
    if gamma_type == _TABLE:
        return _read_table(data)
    if gamma_type == _FORMULA:
        return _read_formula(data)
    raise ProfileError(f"vcgt gamma type {gamma_type} is not 0 (table) or 1 (formula)")


def write_vcgt(value: object) -> bytes:
    """Write a ``vcgt`` table element: 3 channels, 16-bit entries, the curves' own count.

    ``value`` is a :class:`VideoCardGamma` or an array of shape (N, 3) on [0, 1].

    Raises
    ------
    ProfileError
        A value that is no curves, or curves that fall somewhere (after rounding to
        16 bits): a video card would show a falling ramp.
    """
    vcgt = as_vcgt(value)
    codes = vcgt.codes
    found = first_decrease(codes.astype(np.float64))
    if found is not None:
        entry, channel = found
        raise ProfileError(
            f"vcgt curve {_CHANNELS[channel]} falls at entry {entry} "
            f"({codes[entry - 1, channel]} → {codes[entry, channel]} of 65535); "
            "calibration curves must not decrease"
        )
    head = type_header("vcgt") + encode_uInt32(_TABLE)
    head += encode_uInt16(3) + encode_uInt16(vcgt.entries) + encode_uInt16(2)
    return head + encode_uInt16_array(codes.T.reshape(-1))
