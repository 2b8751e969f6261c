"""An ICC profile in memory: header fields plus decoded tags; read, write, profile ID.

Layout written (ICC.1:2010 clause 7): the 128-byte header, the tag table
(count + 12 bytes per tag, in the order of :attr:`ICCProfile.tags`), then
each tag's data element padded with zero bytes to a multiple of four; tags
whose elements are byte-identical share one element. The header's size field
is the whole length including the last padding; v4 profiles carry the
profile ID (MD5, ICC.1:2010 7.2.18).
"""

from __future__ import annotations

import datetime as _dt
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from profiles.atomic import write_atomic
from profiles.icc.binary import (
    ProfileError,
    decode_dateTime,
    decode_s15Fixed16,
    decode_signature,
    decode_uInt32,
    encode_dateTime,
    encode_s15Fixed16,
    encode_signature,
    encode_uInt32,
    pad4,
)
from profiles.icc.curves import Curve, ParametricCurve, TabulatedCurve
from profiles.icc.header import (
    D50_XYZ,
    HEADER_SIZE,
    MAX_PROFILE_BYTES,
    PCS_ILLUMINANT_XYZ,
    TagEntry,
    compute_profile_id,
)
from profiles.icc.tags import (
    REQUIRED_TAGS_DISPLAY_MATRIX_TRC,
    TAG_SPECS,
    decode_tag,
    encode_tag,
)
from profiles.icc.types import type_signature_of
from profiles.icc.vcgt import VideoCardGamma

__all__ = [
    "D50_XYZ",
    "HEADER_SIZE",
    "MAX_PROFILE_BYTES",
    "PCS_ILLUMINANT_XYZ",
    "ICCProfile",
    "TagEntry",
    "compute_profile_id",
    "read_profile",
    "write_profile",
]

_ZERO_SIGNATURE = "\0\0\0\0"
_SUPPORTED_MAJOR_VERSIONS = (2, 4)


@dataclass(eq=False)
class ICCProfile:
    """An ICC profile: header fields and tags.

    Attributes
    ----------
    version
        (major, minor, bug-fix), e.g. (4, 3, 0) or (2, 4, 0). Major 2 or 4.
    device_class
        Profile/device class signature, e.g. ``'mntr'``.
    colour_space
        Data colour space signature, e.g. ``'RGB '``.
    pcs
        Profile connection space signature, ``'XYZ '`` or ``'Lab '``.
    rendering_intent
        Header rendering intent: 0 perceptual, 1 media-relative colorimetric,
        2 saturation, 3 ICC-absolute colorimetric.
    creator
        Profile creator signature.
    created
        Creation date and time (aware, UTC), or None (written as zeros).
    profile_id
        The 16-byte profile ID as read. :meth:`to_bytes` computes it afresh
        for v4 and writes zeros for v2.
    cmm
        Preferred CMM signature (``'\\0\\0\\0\\0'``: none).
    platform
        Primary platform signature (``'\\0\\0\\0\\0'``: none).
    flags
        Profile flags (bit 0 embedded, bit 1 not independent).
    manufacturer, model
        Device manufacturer and model signatures.
    attributes
        Device attributes, the 64-bit field.
    illuminant_XYZ
        PCS illuminant as read, shape (3,); written as D50 whatever it holds.
    tags
        Tag signature → value, in the order they are written. Decoded values
        for the tags and types :mod:`profiles.icc.tags` knows: ndarray (3,) or
        (N, 3) for ``XYZ ``, ndarray (N,) for ``sf32``, a curve object for
        ``curv``/``para``, str for ``desc``/``mluc``/``text``, a
        :class:`~profiles.icc.vcgt.VideoCardGamma` for ``vcgt``; anything else
        is the raw element (``bytes``, starting with its type signature).
    tag_table
        The tag table as read from a file (empty for a profile built in
        memory); for reporting only, :meth:`to_bytes` lays the tags out anew.
    profile_id_valid
        As read: whether the stored v4 profile ID matches the MD5 of the
        file; None when no ID is stored (zero) or the profile is v2.
    """

    version: tuple[int, int, int] = (4, 3, 0)
    device_class: str = "mntr"
    colour_space: str = "RGB "
    pcs: str = "XYZ "
    rendering_intent: int = 0
    creator: str = "trst"
    created: _dt.datetime | None = None
    profile_id: bytes = bytes(16)
    cmm: str = _ZERO_SIGNATURE
    platform: str = _ZERO_SIGNATURE
    flags: int = 0
    manufacturer: str = _ZERO_SIGNATURE
    model: str = _ZERO_SIGNATURE
    attributes: int = 0
    illuminant_XYZ: NDArray[np.float64] = field(default_factory=PCS_ILLUMINANT_XYZ.copy)
    tags: dict[str, object] = field(default_factory=dict)
    tag_table: tuple[TagEntry, ...] = ()
    profile_id_valid: bool | None = None

    # -- convenience views ----------------------------------------------------

    @property
    def description(self) -> str | None:
        """Get the profile description (``desc``), or None."""
        value = self.tags.get("desc")
        return value if isinstance(value, str) else None

    @property
    def copyright(self) -> str | None:
        """Get the copyright text (``cprt``), or None."""
        value = self.tags.get("cprt")
        return value if isinstance(value, str) else None

    @property
    def white_XYZ(self) -> NDArray[np.float64] | None:
        """Get the media white point (``wtpt``), relative (Y = 1), shape (3,), or None."""
        return self._XYZ_tag("wtpt")

    @property
    def luminance_cd_m2(self) -> float | None:
        """Get the white luminance (Y of ``lumi``), cd/m², or None."""
        lumi = self._XYZ_tag("lumi")
        return None if lumi is None else float(lumi[1])

    @property
    def chad(self) -> NDArray[np.float64] | None:
        """Get the chromatic adaptation matrix (``chad``), 3×3 row-major, or None."""
        value = self.tags.get("chad")
        if isinstance(value, np.ndarray) and value.size == 9:
            return value.reshape(3, 3)
        return None

    @property
    def vcgt(self) -> NDArray[np.float64] | None:
        """Get the calibration curves (``vcgt``), shape (N, 3) on [0, 1], or None.

        Entry ``i`` is the output at input ``i / (N − 1)``; None when the profile has
        no ``vcgt`` (or one kept raw).
        """
        value = self.tags.get("vcgt")
        return value.curves if isinstance(value, VideoCardGamma) else None

    @property
    def is_matrix_trc(self) -> bool:
        """Get whether this is an RGB → XYZ matrix/TRC profile (colorants and curves)."""
        if self.colour_space != "RGB " or self.pcs != "XYZ ":
            return False
        colorants = all(self._XYZ_tag(sig) is not None for sig in ("rXYZ", "gXYZ", "bXYZ"))
        curves = all(
            isinstance(self.tags.get(sig), ParametricCurve | TabulatedCurve)
            for sig in ("rTRC", "gTRC", "bTRC")
        )
        return colorants and curves

    @property
    def colorants_D50(self) -> NDArray[np.float64]:
        """Get the colorant matrix, 3×3, columns = R, G, B colorant XYZ adapted to D50.

        Relative: the columns sum to the PCS white (Y = 1).

        Raises
        ------
        ProfileError
            If ``rXYZ``, ``gXYZ`` or ``bXYZ`` is missing or not one XYZ number.
        """
        columns = []
        for sig in ("rXYZ", "gXYZ", "bXYZ"):
            XYZ = self._XYZ_tag(sig)
            if XYZ is None:
                raise ProfileError(f"profile has no {sig!r} colorant tag")
            columns.append(XYZ)
        return np.stack(columns, axis=1)

    @property
    def curves(self) -> tuple[Curve, Curve, Curve]:
        """Get the R, G, B tone curves (``rTRC``, ``gTRC``, ``bTRC``).

        Raises
        ------
        ProfileError
            If a TRC tag is missing or not a curve.
        """
        found = []
        for sig in ("rTRC", "gTRC", "bTRC"):
            curve = self.tags.get(sig)
            if not isinstance(curve, ParametricCurve | TabulatedCurve):
                raise ProfileError(f"profile has no {sig!r} curve tag")
            found.append(curve)
        return found[0], found[1], found[2]

    def RGB_to_XYZ(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Evaluate the matrix/TRC model: device RGB → PCS XYZ.

        Parameters
        ----------
        RGB
            Device values, shape (..., 3); [0, 1].

        Returns
        -------
        ndarray
            PCS XYZ (D50-adapted, relative: white Y = 1), shape (..., 3).
        """
        RGB = np.asarray(RGB, dtype=np.float64)
        if RGB.shape[-1:] != (3,):
            raise ValueError(f"RGB must have shape (..., 3), got {RGB.shape}")
        curves = self.curves
        linear = np.stack([curves[i].evaluate(RGB[..., i]) for i in range(3)], axis=-1)
        return linear @ self.colorants_D50.T

    def _XYZ_tag(self, signature: str) -> NDArray[np.float64] | None:
        value = self.tags.get(signature)
        if isinstance(value, np.ndarray) and value.shape == (3,):
            return value
        return None

    # -- checks -----------------------------------------------------------------

    def validate(self) -> list[str]:
        """Return what does not follow ICC.1 for this version (empty if nothing).

        Checks the tags a matrix/TRC display profile requires, that each
        known tag's value would be written with a type the version permits,
        and, in v4 display profiles, that ``wtpt`` is the PCS illuminant.
        """
        problems: list[str] = []
        major = self.version[0]
        if self.device_class == "mntr" and self.colour_space == "RGB " and "A2B0" not in self.tags:
            missing = [sig for sig in REQUIRED_TAGS_DISPLAY_MATRIX_TRC if sig not in self.tags]
            if missing:
                problems.append(f"missing required tags {', '.join(map(repr, missing))}")
        for entry in self.tag_table:
            spec = TAG_SPECS.get(entry.signature)
            if spec is not None and entry.type_signature not in spec.types_for(major):
                problems.append(
                    f"tag {entry.signature!r} has type {entry.type_signature!r}, which v{major} "
                    f"does not permit ({', '.join(map(repr, spec.types_for(major)))})"
                )
        white = self.white_XYZ
        if (
            major >= 4
            and self.device_class == "mntr"
            and white is not None
            and np.max(np.abs(white - PCS_ILLUMINANT_XYZ)) > 2.0 / 65536.0
        ):
            problems.append(f"v4 display profile wtpt {white.round(5).tolist()} is not D50")
        return problems

    # -- encoding ---------------------------------------------------------------

    def to_bytes(self) -> bytes:
        """Encode the profile.

        Raises
        ------
        ProfileError
            If a header field or a tag value cannot be encoded.
        """
        major, minor, bugfix = self.version
        if major not in _SUPPORTED_MAJOR_VERSIONS or not (0 <= minor < 16 and 0 <= bugfix < 16):
            raise ProfileError(f"cannot write ICC version {self.version}: use 2.x or 4.x")
        count = len(self.tags)
        data_start = HEADER_SIZE + 4 + 12 * count
        body = bytearray()
        placed: dict[bytes, int] = {}
        table = bytearray(encode_uInt32(count))
        for signature, value in self.tags.items():
            element = encode_tag(signature, value, major)
            offset = placed.get(element)
            if offset is None:
                offset = data_start + len(body)
                placed[element] = offset
                body += pad4(element)
            table += (
                encode_signature(signature) + encode_uInt32(offset) + encode_uInt32(len(element))
            )
        size = data_start + len(body)
        out = bytearray(self._header(size)) + table + body
        if major >= 4:
            out[84:100] = compute_profile_id(bytes(out))
        return bytes(out)

    def _header(self, size: int) -> bytes:
        major, minor, bugfix = self.version
        if not 0 <= self.rendering_intent <= 0xFFFFFFFF:
            raise ProfileError(f"rendering intent {self.rendering_intent} is out of range")
        if not 0 <= self.attributes < 2**64:
            raise ProfileError(f"device attributes {self.attributes} do not fit 64 bits")
        header = b"".join(
            (
                encode_uInt32(size),
                encode_signature(self.cmm),
                bytes((major, (minor << 4) | bugfix, 0, 0)),
                encode_signature(self.device_class),
                encode_signature(self.colour_space),
                encode_signature(self.pcs),
                encode_dateTime(self.created),
                b"acsp",
                encode_signature(self.platform),
                encode_uInt32(self.flags),
                encode_signature(self.manufacturer),
                encode_signature(self.model),
                struct.pack(">Q", self.attributes),
                encode_uInt32(self.rendering_intent),
                encode_s15Fixed16(D50_XYZ),
                encode_signature(self.creator),
                bytes(16),  # profile ID, filled in by to_bytes for v4
                bytes(28),
            )
        )
        assert len(header) == HEADER_SIZE
        return header


# -- reading ----------------------------------------------------------------------


def _parse(data: bytes) -> ICCProfile:
    length = len(data)
    if length < HEADER_SIZE + 4:
        raise ProfileError(
            f"too short to be an ICC profile ({length} bytes; header and tag count need "
            f"{HEADER_SIZE + 4})"
        )
    if data[36:40] != b"acsp":
        raise ProfileError(
            f"not an ICC profile: no 'acsp' signature at byte 36 (found {data[36:40]!r})"
        )
    declared = decode_uInt32(data, 0)
    if declared > length:
        raise ProfileError(
            f"truncated: the header size field says {declared} bytes, the profile has {length}"
        )
    if declared < length:
        raise ProfileError(
            f"header size field says {declared} bytes but the profile has {length} "
            f"({length - declared} bytes beyond its end)"
        )
    major, minor, bugfix = data[8], data[9] >> 4, data[9] & 0x0F
    if major not in _SUPPORTED_MAJOR_VERSIONS:
        raise ProfileError(f"ICC version {major}.{minor}.{bugfix} is not supported (2.x, 4.x)")
    count = decode_uInt32(data, HEADER_SIZE)
    table_end = HEADER_SIZE + 4 + 12 * count
    if table_end > length:
        raise ProfileError(
            f"tag count {count} needs a {12 * count}-byte tag table, beyond the "
            f"{length}-byte profile"
        )
    tags: dict[str, object] = {}
    entries: list[TagEntry] = []
    for index in range(count):
        base = HEADER_SIZE + 4 + 12 * index
        signature = decode_signature(data, base)
        offset = decode_uInt32(data, base + 4)
        size = decode_uInt32(data, base + 8)
        if signature in tags:
            raise ProfileError(f"tag {signature!r} appears twice in the tag table")
        if offset < table_end:
            raise ProfileError(
                f"tag {signature!r} at offset {offset} points into the header or tag table "
                f"(tag data starts at {table_end})"
            )
        if offset + size > length:
            raise ProfileError(
                f"tag {signature!r} (offset {offset}, size {size}) ends beyond the "
                f"{length}-byte profile"
            )
        if size < 8:
            raise ProfileError(f"tag {signature!r} has size {size}, under the 8-byte minimum")
        element = data[offset : offset + size]
        entries.append(TagEntry(signature, offset, size, type_signature_of(element)))
        tags[signature] = decode_tag(signature, element)
    stored_id = bytes(data[84:100])
    id_valid = None
    if major >= 4 and any(stored_id):
        id_valid = compute_profile_id(data) == stored_id
    return ICCProfile(
        version=(major, minor, bugfix),
        device_class=decode_signature(data, 12),
        colour_space=decode_signature(data, 16),
        pcs=decode_signature(data, 20),
        rendering_intent=decode_uInt32(data, 64),
        creator=decode_signature(data, 80),
        created=decode_dateTime(data, 24),
        profile_id=stored_id,
        cmm=decode_signature(data, 4),
        platform=decode_signature(data, 40),
        flags=decode_uInt32(data, 44),
        manufacturer=decode_signature(data, 48),
        model=decode_signature(data, 52),
        attributes=int(struct.unpack_from(">Q", data, 56)[0]),
        illuminant_XYZ=decode_s15Fixed16(data, 68, 3),
        tags=tags,
        tag_table=tuple(entries),
        profile_id_valid=id_valid,
    )


def read_profile(
    source: str | os.PathLike[str] | bytes | bytearray | memoryview, *, name: str | None = None
) -> ICCProfile:
    """Read an ICC profile from a file or from bytes.

    Parameters
    ----------
    source
        A path, or the encoded profile itself.
    name
        What to call the profile in error messages; default: the path, or
        ``'<bytes>'``.

    Returns
    -------
    ICCProfile
        Header fields, decoded tags, the tag table as read and whether the
        v4 profile ID verifies.

    Raises
    ------
    ProfileError
        On any malformed input (not a profile, truncated, a wrong size field,
        a tag outside the file, counts beyond what the element holds); the
        message names the file and the fault on one line.
    OSError
        If the file cannot be opened.
    """
    if isinstance(source, bytes | bytearray | memoryview):
        data = bytes(source)
        label = name or "<bytes>"
    else:
        path = Path(source)
        label = name or str(path)
        size = path.stat().st_size
        if size > MAX_PROFILE_BYTES:
            raise ProfileError(
                f"{label}: {size} bytes is larger than any ICC profile this reader accepts "
                f"({MAX_PROFILE_BYTES})"
            )
        data = path.read_bytes()
    if len(data) > MAX_PROFILE_BYTES:
        raise ProfileError(f"{label}: {len(data)} bytes is larger than {MAX_PROFILE_BYTES}")
    try:
        return _parse(data)
    except ProfileError as exc:
        raise ProfileError(f"{label}: {exc}") from None
    except (ValueError, IndexError, struct.error, OverflowError, MemoryError) as exc:
        raise ProfileError(f"{label}: malformed profile ({type(exc).__name__}: {exc})") from None


def write_profile(profile: ICCProfile, path: str | os.PathLike[str]) -> Path:
    """Encode ``profile`` and write it to ``path`` atomically; return the path."""
    return write_atomic(path, profile.to_bytes())
