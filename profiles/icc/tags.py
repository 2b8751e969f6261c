"""ICC tags: which types each tag signature may use, by profile version.

A second table over :mod:`profiles.icc.types`, as LittleCMS keeps one: for
each tag the types ICC.1 permits in v2 (ICC.1:2001-04 clause 6.4) and in v4
(ICC.1:2010 clause 9), and a decider that picks the type a value is written
as. Tags not listed here, and listed tags whose element has a type not
permitted for them, are kept as raw bytes (the whole element) so that a
re-written profile carries them unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from profiles.icc.binary import ProfileError, require
from profiles.icc.curves import ParametricCurve
from profiles.icc.lut import Lut16, LutAToB, LutBToA
from profiles.icc.types import type_handler, type_signature_of, write_type

__all__ = [
    "LUT_TAG_SPECS",
    "REQUIRED_TAGS_DISPLAY_MATRIX_TRC",
    "TAG_SPECS",
    "TagSpec",
    "decode_tag",
    "encode_tag",
    "tag_spec",
    "tag_type_for",
]


@dataclass(frozen=True)
class TagSpec:
    """What ICC.1 allows for one tag signature.

    Attributes
    ----------
    signature
        Tag signature, e.g. ``'rXYZ'``.
    name
        The tag's name in ICC.1, e.g. ``'redMatrixColumnTag'``.
    types_v2
        Types permitted in a v2 profile (first: the one written).
    types_v4
        Types permitted in a v4 profile.
    decide
        ``decide(value, version_major) -> type signature``; None means the
        first permitted type of that version.
    """

    signature: str
    name: str
    types_v2: tuple[str, ...]
    types_v4: tuple[str, ...]
    decide: Callable[[object, int], str] | None = None

    def types_for(self, version_major: int) -> tuple[str, ...]:
        """Return the types permitted in a profile of that major version."""
        return self.types_v2 if version_major < 4 else self.types_v4


def _decide_curve(value: object, version_major: int) -> str:
    # v2 has no para; write_curv turns a parametric curve into a curv there.
    if version_major >= 4 and isinstance(value, ParametricCurve):
        return "para"
    return "curv"


_CURVE = ("curv", "para")


def _decide_lut(value: object, version_major: int, multi_stage: type, signature: str) -> str:
    if isinstance(value, Lut16):
        return "mft2"
    if isinstance(value, multi_stage):
        if version_major < 4:
            raise ProfileError(
                f"a {signature!r} (lutAToB/lutBToA) is v4 only; give v2 a Lut16 "
                "(profiles.icc.lut.lut16_from_lut)"
            )
        return signature
    raise ProfileError(
        f"a LUT tag value must be a Lut16 or a {multi_stage.__name__}, got {type(value).__name__}"
    )


def _decide_a2b(value: object, version_major: int) -> str:
    return _decide_lut(value, version_major, LutAToB, "mAB ")


def _decide_b2a(value: object, version_major: int) -> str:
    return _decide_lut(value, version_major, LutBToA, "mBA ")


# lut8Type (mft1) is permitted too; it is not decoded and stays raw bytes.
_A2B_V2, _A2B_V4 = ("mft2", "mft1"), ("mAB ", "mft2", "mft1")
_B2A_V2, _B2A_V4 = ("mft2", "mft1"), ("mBA ", "mft2", "mft1")

TAG_SPECS: dict[str, TagSpec] = {
    spec.signature: spec
    for spec in (
        TagSpec("desc", "profileDescriptionTag", ("desc",), ("mluc",)),
        TagSpec("cprt", "copyrightTag", ("text",), ("mluc",)),
        TagSpec("dmnd", "deviceMfgDescTag", ("desc",), ("mluc",)),
        TagSpec("dmdd", "deviceModelDescTag", ("desc",), ("mluc",)),
        TagSpec("vued", "viewingCondDescTag", ("desc",), ("mluc",)),
        TagSpec("wtpt", "mediaWhitePointTag", ("XYZ ",), ("XYZ ",)),
        TagSpec("bkpt", "mediaBlackPointTag", ("XYZ ",), ("XYZ ",)),
        TagSpec("lumi", "luminanceTag", ("XYZ ",), ("XYZ ",)),
        TagSpec("rXYZ", "redMatrixColumnTag", ("XYZ ",), ("XYZ ",)),
        TagSpec("gXYZ", "greenMatrixColumnTag", ("XYZ ",), ("XYZ ",)),
        TagSpec("bXYZ", "blueMatrixColumnTag", ("XYZ ",), ("XYZ ",)),
        TagSpec("rTRC", "redTRCTag", ("curv",), _CURVE, _decide_curve),
        TagSpec("gTRC", "greenTRCTag", ("curv",), _CURVE, _decide_curve),
        TagSpec("bTRC", "blueTRCTag", ("curv",), _CURVE, _decide_curve),
        TagSpec("kTRC", "grayTRCTag", ("curv",), _CURVE, _decide_curve),
        # chad is a v4 tag; v2 readers (ArgyllCMS, LittleCMS) accept it too.
        TagSpec("chad", "chromaticAdaptationTag", ("sf32",), ("sf32",)),
        # Apple's private tag, in v2 and v4 alike (profiles.icc.vcgt).
        TagSpec("vcgt", "videoCardGammaTag", ("vcgt",), ("vcgt",)),
    )
}

#: The multi-dimensional LUT tags (device ↔ PCS per rendering intent), a second
#: table beside :data:`TAG_SPECS` whose types are in
#: :data:`profiles.icc.types.LUT_TYPE_HANDLERS`; :func:`tag_spec` consults both.
LUT_TAG_SPECS: dict[str, TagSpec] = {
    spec.signature: spec
    for spec in (
        TagSpec("A2B0", "AToB0Tag", _A2B_V2, _A2B_V4, _decide_a2b),
        TagSpec("A2B1", "AToB1Tag", _A2B_V2, _A2B_V4, _decide_a2b),
        TagSpec("A2B2", "AToB2Tag", _A2B_V2, _A2B_V4, _decide_a2b),
        TagSpec("B2A0", "BToA0Tag", _B2A_V2, _B2A_V4, _decide_b2a),
        TagSpec("B2A1", "BToA1Tag", _B2A_V2, _B2A_V4, _decide_b2a),
        TagSpec("B2A2", "BToA2Tag", _B2A_V2, _B2A_V4, _decide_b2a),
    )
}


def tag_spec(signature: str) -> TagSpec | None:
    """Return what ICC.1 allows for a tag, from either table, or None."""
    return TAG_SPECS.get(signature) or LUT_TAG_SPECS.get(signature)


#: Tags ICC.1:2010 8.5 requires of an RGB matrix/TRC display profile.
REQUIRED_TAGS_DISPLAY_MATRIX_TRC = (
    "desc",
    "cprt",
    "wtpt",
    "rXYZ",
    "gXYZ",
    "bXYZ",
    "rTRC",
    "gTRC",
    "bTRC",
)

#: Types a reader accepts for a listed tag: what either version permits, plus
#: the text types seen in the wild in the other version (v2 profiles with
#: mluc descriptions, v4 profiles with a text copyright).
_READABLE_TEXT = ("desc", "mluc", "text")


def _readable_types(spec: TagSpec) -> tuple[str, ...]:
    types = spec.types_v2 + spec.types_v4
    if set(types) & set(_READABLE_TEXT):
        types += _READABLE_TEXT
    return types


def tag_type_for(signature: str, value: object, version_major: int) -> str:
    """Return the type a value of tag ``signature`` is written as in that version.

    Raises
    ------
    ProfileError
        If :func:`tag_spec` does not know the tag (give such tags as raw bytes).
    """
    spec = tag_spec(signature)
    if spec is None:
        raise ProfileError(
            f"tag {signature!r}: unknown tag; give its value as raw bytes "
            f"(the whole element), not {type(value).__name__}"
        )
    if spec.decide is not None:
        return spec.decide(value, version_major)
    return spec.types_for(version_major)[0]


def encode_tag(signature: str, value: object, version_major: int) -> bytes:
    """Encode a tag value as its data element (unpadded).

    ``bytes`` values are raw elements and are returned as they are (they must
    start with a four-byte type signature). Curves in a v2 profile are
    written as ``curv`` (see :func:`profiles.icc.types.write_curv`).

    Raises
    ------
    ProfileError
        If the value cannot be written as that tag; the message names the tag.
    """
    if isinstance(value, bytes | bytearray | memoryview):
        raw = bytes(value)
        if len(raw) < 8:
            raise ProfileError(f"tag {signature!r}: raw element of {len(raw)} bytes is under 8")
        return raw
    type_signature = tag_type_for(signature, value, version_major)
    try:
        return write_type(type_signature, value)
    except ProfileError as exc:
        raise ProfileError(f"tag {signature!r} ({type_signature!r}): {exc}") from None


def decode_tag(signature: str, data: bytes) -> object:
    """Decode a tag data element, or return it as raw bytes.

    The element is decoded when :func:`tag_spec` knows the tag and its type
    is one the tag permits (in either version) and one
    :func:`profiles.icc.types.type_handler` knows; otherwise ``data``
    itself is returned.

    Raises
    ------
    ProfileError
        If a decodable element is malformed; the message names the tag.
    """
    require(data, 0, 8, f"tag {signature!r} element header")
    type_signature = type_signature_of(data)
    spec = tag_spec(signature)
    if spec is None or type_signature not in _readable_types(spec):
        return bytes(data)
    handler = type_handler(type_signature)
    if handler is None:
        return bytes(data)
    try:
        return handler.read(data)
    except ValueError as exc:  # ProfileError, or a curve's own validation
        raise ProfileError(f"tag {signature!r} ({type_signature!r}): {exc}") from None
