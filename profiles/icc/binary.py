"""Big-endian primitives of ICC.1: fixed-point numbers, integers, dates, padding.

This is the lowest layer of :mod:`profiles.icc`: pure functions between bytes
and numbers, with every read bounded by the buffer it reads from. Everything
that goes wrong raises :class:`ProfileError`, whose message says what was
expected and what was found; :func:`profiles.icc.profile.read_profile` adds the
file name.

Encodings (ICC.1:2010 clause 4):

===============  =======  ==============================================
type             bytes    value
===============  =======  ==============================================
s15Fixed16Number 4        signed, ``k / 65536``, [-32768, 32767.99998]
u16Fixed16Number 4        unsigned, ``k / 65536``, [0, 65535.99998]
u8Fixed8Number   2        unsigned, ``k / 256``, [0, 255.996]
uInt16Number     2        unsigned integer
uInt32Number     4        unsigned integer
dateTimeNumber   12       six uInt16: year, month, day, hour, minute, second (UTC)
signature        4        four bytes, shown as Latin-1 characters
===============  =======  ==============================================

Fixed-point encoders round to the nearest step, halves up
(``floor(v * 2**16 + 0.5)``, as LittleCMS's ``_cmsDoubleTo15Fixed16``), so the
D50 PCS illuminant (0.9642, 1.0, 0.8249) encodes as
``0000F6D6h 00010000h 0000D32Dh``, the bytes ICC.1 lists, and every decoded
value re-encodes to its own bytes.
"""

from __future__ import annotations

import datetime as _dt
import struct

import numpy as np
from numpy.typing import ArrayLike, NDArray

from profiles.errors import FileFormatError

__all__ = [
    "ProfileError",
    "S15FIXED16_MAX",
    "S15FIXED16_MIN",
    "TYPE_HEADER_SIZE",
    "check_type_header",
    "decode_dateTime",
    "decode_s15Fixed16",
    "decode_signature",
    "decode_u8Fixed8",
    "decode_u16Fixed16",
    "decode_uInt16",
    "decode_uInt16_array",
    "decode_uInt32",
    "encode_dateTime",
    "encode_s15Fixed16",
    "encode_signature",
    "encode_u8Fixed8",
    "encode_u16Fixed16",
    "encode_uInt16",
    "encode_uInt16_array",
    "encode_uInt32",
    "pad4",
    "padding_length",
    "require",
    "type_header",
]


class ProfileError(FileFormatError):
    """An ICC profile cannot be read or written; the message says why in one line."""


S15FIXED16_MIN = -32768.0
S15FIXED16_MAX = 32767.0 + 65535.0 / 65536.0


def require(data: bytes, offset: int, length: int, what: str) -> None:
    """Check that ``data[offset:offset + length]`` exists.

    Raises
    ------
    ProfileError
        If the range leaves the buffer; the message names ``what``.
    """
    if offset < 0 or length < 0 or offset + length > len(data):
        raise ProfileError(
            f"truncated {what}: needs {length} bytes at offset {offset}, "
            f"only {max(len(data) - max(offset, 0), 0)} available"
        )


def _fixed_to_int(
    values: ArrayLike, scale: float, low: float, high: float, what: str
) -> NDArray[np.int64]:
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(x)):
        raise ProfileError(f"{what}: non-finite value in {x.tolist()}")
    k = np.floor(x * scale + 0.5)
    if np.any(k < low * scale) or np.any(k > high * scale):
        raise ProfileError(f"{what}: value out of range [{low}, {high:.5f}] in {x.tolist()}")
    return k.astype(np.int64)


def encode_s15Fixed16(values: ArrayLike) -> bytes:
    """Encode numbers as big-endian s15Fixed16Number.

    Parameters
    ----------
    values
        Scalar or array, any shape (flattened in C order); each in
        [-32768, 32767.99998].

    Returns
    -------
    bytes
        Four bytes per value.

    Examples
    --------
    >>> encode_s15Fixed16([0.9642, 1.0, 0.8249]).hex()
    '0000f6d6000100000000d32d'
    """
    k = _fixed_to_int(values, 65536.0, S15FIXED16_MIN, S15FIXED16_MAX, "s15Fixed16Number")
    return k.astype(">i4").tobytes()


def decode_s15Fixed16(data: bytes, offset: int = 0, count: int = 1) -> NDArray[np.float64]:
    """Decode ``count`` s15Fixed16Number at ``offset`` into an array of shape (count,)."""
    require(data, offset, 4 * count, f"s15Fixed16Number[{count}]")
    raw = np.frombuffer(data, dtype=">i4", count=count, offset=offset)
    return raw.astype(np.float64) / 65536.0


def encode_u16Fixed16(values: ArrayLike) -> bytes:
    """Encode numbers in [0, 65535.99998] as big-endian u16Fixed16Number."""
    k = _fixed_to_int(values, 65536.0, 0.0, 65535.0 + 65535.0 / 65536.0, "u16Fixed16Number")
    return k.astype(">u4").tobytes()


def decode_u16Fixed16(data: bytes, offset: int = 0, count: int = 1) -> NDArray[np.float64]:
    """Decode ``count`` u16Fixed16Number at ``offset`` into an array of shape (count,)."""
    require(data, offset, 4 * count, f"u16Fixed16Number[{count}]")
    raw = np.frombuffer(data, dtype=">u4", count=count, offset=offset)
    return raw.astype(np.float64) / 65536.0


def encode_u8Fixed8(values: ArrayLike) -> bytes:
    """Encode numbers in [0, 255.996] as big-endian u8Fixed8Number.

    Examples
    --------
    >>> encode_u8Fixed8(2.2).hex()  # 563 / 256 = 2.19921875
    '0233'
    """
    k = _fixed_to_int(values, 256.0, 0.0, 255.0 + 255.0 / 256.0, "u8Fixed8Number")
    return k.astype(">u2").tobytes()


def decode_u8Fixed8(data: bytes, offset: int = 0, count: int = 1) -> NDArray[np.float64]:
    """Decode ``count`` u8Fixed8Number at ``offset`` into an array of shape (count,)."""
    require(data, offset, 2 * count, f"u8Fixed8Number[{count}]")
    raw = np.frombuffer(data, dtype=">u2", count=count, offset=offset)
    return raw.astype(np.float64) / 256.0


def encode_uInt16_array(values: ArrayLike) -> bytes:
    """Encode integers in [0, 65535] as big-endian uInt16Number."""
    x = np.asarray(values).reshape(-1)
    if x.size and (not np.issubdtype(x.dtype, np.integer) or x.min() < 0 or x.max() > 0xFFFF):
        raise ProfileError(f"uInt16Number: values must be integers in [0, 65535], got {x!r}")
    return x.astype(">u2").tobytes()


def decode_uInt16_array(data: bytes, offset: int = 0, count: int = 1) -> NDArray[np.uint16]:
    """Decode ``count`` uInt16Number at ``offset`` into an array of shape (count,)."""
    require(data, offset, 2 * count, f"uInt16Number[{count}]")
    return np.frombuffer(data, dtype=">u2", count=count, offset=offset).astype(np.uint16)


def encode_uInt16(value: int) -> bytes:
    """Encode one uInt16Number."""
    if not 0 <= value <= 0xFFFF:
        raise ProfileError(f"uInt16Number out of range: {value}")
    return struct.pack(">H", value)


def decode_uInt16(data: bytes, offset: int = 0) -> int:
    """Decode one uInt16Number at ``offset``."""
    require(data, offset, 2, "uInt16Number")
    return int(struct.unpack_from(">H", data, offset)[0])


def encode_uInt32(value: int) -> bytes:
    """Encode one uInt32Number."""
    if not 0 <= value <= 0xFFFFFFFF:
        raise ProfileError(f"uInt32Number out of range: {value}")
    return struct.pack(">I", value)


def decode_uInt32(data: bytes, offset: int = 0) -> int:
    """Decode one uInt32Number at ``offset``."""
    require(data, offset, 4, "uInt32Number")
    return int(struct.unpack_from(">I", data, offset)[0])


def encode_signature(signature: str) -> bytes:
    """Encode a four-character signature (Latin-1), e.g. ``'mntr'`` or ``'XYZ '``."""
    try:
        raw = signature.encode("latin-1")
    except UnicodeEncodeError:
        raise ProfileError(f"signature {signature!r} is not four Latin-1 characters") from None
    if len(raw) != 4:
        raise ProfileError(f"signature {signature!r} is not four characters long")
    return raw


def decode_signature(data: bytes, offset: int = 0) -> str:
    """Decode the four-byte signature at ``offset`` as four Latin-1 characters."""
    require(data, offset, 4, "signature")
    return data[offset : offset + 4].decode("latin-1")


def encode_dateTime(moment: _dt.datetime | None) -> bytes:
    """Encode a moment as dateTimeNumber (UTC, whole seconds).

    A naive ``datetime`` is taken as UTC (ICC.1 dates are UTC); an aware one is
    converted to UTC. ``None`` encodes as twelve zero bytes ("no date").
    """
    if moment is None:
        return bytes(12)
    if moment.tzinfo is not None:
        moment = moment.astimezone(_dt.UTC)
    fields = (moment.year, moment.month, moment.day, moment.hour, moment.minute, moment.second)
    return struct.pack(">6H", *fields)


def decode_dateTime(data: bytes, offset: int = 0) -> _dt.datetime | None:
    """Decode a dateTimeNumber into an aware UTC ``datetime``.

    Returns ``None`` when the twelve bytes do not form a valid date (all zero,
    or a month 13 and the like, which real profiles carry); the rest of such a
    profile is still readable.
    """
    require(data, offset, 12, "dateTimeNumber")
    year, month, day, hour, minute, second = struct.unpack_from(">6H", data, offset)
    try:
        return _dt.datetime(year, month, day, hour, minute, second, tzinfo=_dt.UTC)
    except ValueError:
        return None


def padding_length(size: int) -> int:
    """Return how many zero bytes bring ``size`` to a multiple of four."""
    return -size % 4


def pad4(data: bytes) -> bytes:
    """Return ``data`` followed by zero bytes up to a multiple of four (ICC.1 7.1)."""
    return data + bytes(padding_length(len(data)))


#: Bytes before a tag type's data: the type signature and 4 reserved bytes (ICC.1 10.1).
TYPE_HEADER_SIZE = 8


def type_header(signature: str) -> bytes:
    """Return the start of a tag type element: its signature and 4 reserved zero bytes."""
    return encode_signature(signature) + bytes(4)


def check_type_header(data: bytes, signature: str, minimum: int) -> None:
    """Check that ``data`` is a ``signature`` element of at least ``minimum`` bytes."""
    require(data, 0, minimum, f"{signature!r} element")
    found = decode_signature(data, 0)
    if found != signature:
        raise ProfileError(f"expected a {signature!r} element, found type {found!r}")
