"""The fixed parts of an ICC profile: header size, PCS illuminant, profile ID, tag table rows.

References: ICC.1:2010 7.2 (header), 7.2.16 (PCS illuminant), 7.2.18 (profile ID),
7.3 (tag table).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from profiles.icc.binary import ProfileError, decode_s15Fixed16, encode_s15Fixed16

__all__ = [
    "D50_XYZ",
    "HEADER_SIZE",
    "MAX_PROFILE_BYTES",
    "PCS_ILLUMINANT_XYZ",
    "TagEntry",
    "compute_profile_id",
]

HEADER_SIZE = 128

#: Largest file :func:`~profiles.icc.profile.read_profile` accepts (real LUT profiles are a few MB).
MAX_PROFILE_BYTES = 256 * 1024 * 1024

#: The PCS illuminant D50 as ICC.1:2010 7.2.16 gives it, relative (Y = 1).
D50_XYZ: NDArray[np.float64] = np.array([0.9642, 1.0, 0.8249])

#: D50 as the header stores it (0000F6D6h, 00010000h, 0000D32Dh), decoded.
PCS_ILLUMINANT_XYZ: NDArray[np.float64] = decode_s15Fixed16(encode_s15Fixed16(D50_XYZ), 0, 3)


@dataclass(frozen=True)
class TagEntry:
    """One row of a tag table as read from a file.

    Attributes
    ----------
    signature
        Tag signature, e.g. ``'rTRC'``.
    offset
        Byte offset of the element from the start of the profile.
    size
        Element size in bytes, without padding.
    type_signature
        The element's type signature, e.g. ``'curv'``.
    """

    signature: str
    offset: int
    size: int
    type_signature: str


def compute_profile_id(data: bytes) -> bytes:
    """Return the ICC profile ID of a whole encoded profile.

    MD5 (RFC 1321) of the profile with the header's profile flags (bytes
    44–47), rendering intent (64–67) and profile ID (84–99) set to zero
    (ICC.1:2010 7.2.18).
    """
    if len(data) < HEADER_SIZE:
        raise ProfileError(f"a profile ID needs a {HEADER_SIZE}-byte header, got {len(data)}")
    zeroed = bytearray(data)
    zeroed[44:48] = bytes(4)
    zeroed[64:68] = bytes(4)
    zeroed[84:100] = bytes(16)
    return hashlib.md5(zeroed).digest()
