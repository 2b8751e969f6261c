"""Tag types: every reader/writer pair round-trips, and foreign encodings read right."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from profiles.icc.binary import ProfileError
from profiles.icc.curves import ParametricCurve, TabulatedCurve
from profiles.icc.tags import TAG_SPECS, decode_tag, encode_tag, tag_type_for
from profiles.icc.types import TYPE_HANDLERS, read_type, write_type
from profiles.icc.vcgt import VideoCardGamma
from tests.helpers import TOLERANCE_S15F16

VALUES = {
    "XYZ ": [np.array([0.9642, 1.0, 0.8249]), np.array([[0.1, 0.2, 0.3], [-1.5, 2.0, 300.0]])],
    "sf32": [np.array([1.0478, 0.0229, -0.0502, 0.0295, 0.9905, -0.0171, -0.0092, 0.0151, 0.7519])],
    "curv": [
        TabulatedCurve.identity(),
        TabulatedCurve.from_gamma(2.2),
        TabulatedCurve(np.linspace(0, 1, 4096) ** 2.2),
    ],
    "para": [
        ParametricCurve(0, (2.2,)),
        ParametricCurve(1, (2.4, 1.1, -0.1)),
        ParametricCurve(2, (2.2, 0.95, 0.05, 0.01)),
        ParametricCurve(3, (2.4, 0.9479, 0.0521, 0.0774, 0.0405)),
        ParametricCurve(4, (2.4, 0.9, 0.08, 0.1, 0.05, 0.002, 0.001)),
    ],
    "mluc": ["", "Display", "Écran – ✓ 𝄞"],
    "desc": ["", "Display", "Écran – ✓ 𝄞"],
    "text": ["", "No copyright"],
    "vcgt": [
        VideoCardGamma(np.arange(256) * 257 / 65535.0),  # one channel for three
        VideoCardGamma(
            np.round(np.linspace(0, 1, 256)[:, None] ** [1.0, 0.9, 1.1] * 65535) / 65535
        ),
    ],
}


def test_every_type_has_values_here():
    assert set(VALUES) == set(TYPE_HANDLERS)


@pytest.mark.parametrize("signature", sorted(VALUES))
def test_write_read_write(signature):
    for value in VALUES[signature]:
        element = write_type(signature, value)
        assert element[:4] == signature.encode()
        assert element[4:8] == bytes(4)
        decoded = read_type(element)
        assert write_type(signature, decoded) == element
        if isinstance(value, np.ndarray):
            np.testing.assert_allclose(decoded, value, atol=TOLERANCE_S15F16)
        elif isinstance(value, ParametricCurve):
            np.testing.assert_allclose(decoded.params, value.params, atol=TOLERANCE_S15F16)
        else:
            assert decoded == value


def test_known_encodings():
    assert write_type("XYZ ", [0.9642, 1.0, 0.8249]) == bytes.fromhex(
        "58595A20 00000000 0000F6D6 00010000 0000D32D"
    )
    assert write_type("curv", TabulatedCurve.from_gamma(1.8)) == bytes.fromhex(
        "63757276 00000000 00000001 01CD"
    )
    assert write_type("para", ParametricCurve(0, (2.2,))) == bytes.fromhex(
        "70617261 00000000 0000 0000 00023333"
    )
    assert write_type("text", "ab") == b"text\0\0\0\0ab\0"
    mluc = write_type("mluc", "ab")
    assert mluc == bytes.fromhex(
        "6D6C7563 00000000 00000001 0000000C 656E5553 00000004 0000001C"
    ) + (b"\0a\0b")
    desc = write_type("desc", "ab")
    assert desc[:15] == b"desc\0\0\0\0\0\0\0\x03ab\0"
    assert len(desc) == 90 + 3


@settings(max_examples=60, deadline=None)
@given(st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\0")))
def test_text_round_trips(text):
    assume(text[:1] not in ("\ufeff", "\ufffe"))  # refused, see test_wrong_python_values
    for signature in ("mluc", "desc"):
        assert read_type(write_type(signature, text)) == text


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.floats(-32768.0, 32767.0, allow_nan=False, allow_infinity=False), min_size=3, max_size=3
    )
)
def test_XYZ_round_trips(values):
    element = write_type("XYZ ", values)
    np.testing.assert_allclose(read_type(element), values, atol=TOLERANCE_S15F16 + 1e-9)
    assert write_type("XYZ ", read_type(element)) == element


def _mluc(records: list[tuple[bytes, str]]) -> bytes:
    head = b"mluc" + bytes(4) + struct.pack(">II", len(records), 12)
    strings, offset, table = b"", 16 + 12 * len(records), b""
    for locale, text in records:
        raw = text.encode("utf-16-be")
        table += locale + struct.pack(">II", len(raw), offset + len(strings))
        strings += raw
    return head + table + strings


def test_mluc_picks_en_us_else_english_else_first():
    assert read_type(_mluc([(b"deDE", "Bildschirm"), (b"enUS", "Display")])) == "Display"
    assert read_type(_mluc([(b"deDE", "Bildschirm"), (b"enGB", "Monitor")])) == "Monitor"
    assert read_type(_mluc([(b"deDE", "Bildschirm"), (b"frFR", "Écran")])) == "Bildschirm"


def test_utf16_byte_order_marks():
    assert read_type(_mluc([(b"enUS", "\ufeffDisplay")])) == "Display"
    little = b"\xff\xfe" + "Display".encode("utf-16-le")
    element = b"mluc" + bytes(4) + struct.pack(">II", 1, 12) + b"enUS"
    element += struct.pack(">II", len(little), 28) + little
    assert read_type(element) == "Display"


def test_desc_prefers_unicode_and_tolerates_missing_parts():
    element = write_type("desc", "Écran")
    assert element[12:18] == b"?cran\0"
    assert read_type(element) == "Écran"
    # ASCII part only, the rest cut off (seen in real profiles): the ASCII text.
    assert read_type(b"desc" + bytes(4) + struct.pack(">I", 4) + b"abc\0") == "abc"
    # Unterminated ASCII part: taken as it is.
    assert read_type(b"desc" + bytes(4) + struct.pack(">I", 3) + b"abc") == "abc"


def test_curv_of_a_parametric_curve():
    # v2 cannot hold para: an exact u8Fixed8 gamma becomes one entry, others a table.
    assert read_type(write_type("curv", ParametricCurve(0, (2.5,)))) == TabulatedCurve.from_gamma(
        2.5
    )
    table = read_type(write_type("curv", ParametricCurve(0, (2.2,))))
    assert len(table.values) == 4096


def test_wrong_python_values():
    with pytest.raises(ProfileError):
        write_type("XYZ ", [1.0, 2.0])
    with pytest.raises(ProfileError):
        write_type("para", TabulatedCurve.identity())
    with pytest.raises(ProfileError):
        write_type("mluc", 42)
    with pytest.raises(ProfileError, match="NUL"):
        write_type("text", "a\0b")
    with pytest.raises(ProfileError, match="byte order mark"):
        write_type("mluc", "\ufeffDisplay")
    with pytest.raises(ProfileError, match="no writer"):
        write_type("mft2", b"")


class TestTagTable:
    def test_type_by_version(self):
        assert tag_type_for("desc", "x", 4) == "mluc"
        assert tag_type_for("desc", "x", 2) == "desc"
        assert tag_type_for("cprt", "x", 2) == "text"
        assert tag_type_for("rTRC", ParametricCurve(0, (2.2,)), 4) == "para"
        assert tag_type_for("rTRC", ParametricCurve(0, (2.2,)), 2) == "curv"
        assert tag_type_for("rTRC", TabulatedCurve.identity(), 4) == "curv"
        assert tag_type_for("chad", np.eye(3), 2) == "sf32"
        for spec in TAG_SPECS.values():
            assert set(spec.types_v2 + spec.types_v4) <= set(TYPE_HANDLERS)

    def test_unknown_tags_and_types_stay_raw(self):
        arts = write_type("sf32", np.eye(3))
        assert decode_tag("arts", arts) == arts  # not a tag we know
        priv = b"priv" + bytes(20)
        assert decode_tag("priv", priv) == priv
        odd = write_type("sf32", [1.0])
        assert decode_tag("wtpt", odd) == odd  # a type wtpt may not have
        assert encode_tag("priv", priv, 4) == priv
        with pytest.raises(ProfileError, match="'zzzz'"):
            encode_tag("zzzz", "text", 4)
        with pytest.raises(ProfileError, match="under 8"):
            encode_tag("priv", b"priv", 4)
