"""ICC profile layout, round trips, profile ID, and reading other tools' profiles."""

from __future__ import annotations

import datetime as dt
import hashlib
import struct
from pathlib import Path

import numpy as np
import pytest

from profiles.icc import (
    ICCProfile,
    ParametricCurve,
    ProfileError,
    TabulatedCurve,
    build_display_profile,
    compute_profile_id,
    read_profile,
    write_profile,
)

ARGYLL_REF = Path("/usr/share/color/argyll/ref")
CREATED = dt.datetime(2024, 5, 6, 7, 8, 9, tzinfo=dt.UTC)

#: sRGB primaries and D65 white (IEC 61966-2-1), relative (Y_white = 1).
COLORANTS_XYZ = np.array(
    [
        [0.4124, 0.3576, 0.1805],
        [0.2126, 0.7152, 0.0722],
        [0.0193, 0.1192, 0.9505],
    ]
)
WHITE_XYZ = COLORANTS_XYZ.sum(axis=1)
SRGB_CURVE = ParametricCurve(3, (2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045))
#: The same as a para element stores it (s15Fixed16Number parameters).
SRGB_CURVE_QUANTISED = ParametricCurve(
    3, tuple(round(p * 65536) / 65536 for p in SRGB_CURVE.params)
)


def _profile(version: int = 4, curves=None, description: str = "tristim test") -> ICCProfile:
    return build_display_profile(
        colorants_XYZ=COLORANTS_XYZ,
        white_XYZ=WHITE_XYZ,
        curves=curves
        or [
            ParametricCurve(0, (2.2,)),
            SRGB_CURVE,
            TabulatedCurve.from_curve(ParametricCurve(0, (1.8,)), 4096),
        ],
        luminance_cd_m2=160.0,
        description=description,
        copyright="No copyright",
        version=version,
        created=CREATED,
    )


def _tag_table(data: bytes) -> list[tuple[bytes, int, int]]:
    count = struct.unpack_from(">I", data, 128)[0]
    return [struct.unpack_from(">4sII", data, 132 + 12 * i) for i in range(count)]


@pytest.mark.parametrize("version", [4, 2])
class TestLayout:
    def test_header(self, version):
        data = _profile(version).to_bytes()
        assert struct.unpack_from(">I", data, 0)[0] == len(data)
        assert len(data) % 4 == 0
        assert data[8:10] == (b"\x04\x30" if version == 4 else b"\x02\x40")
        assert data[12:24] == b"mntrRGB XYZ "
        assert data[24:36] == bytes.fromhex("07E8 0005 0006 0007 0008 0009")
        assert data[36:40] == b"acsp"
        assert data[68:80] == bytes.fromhex("0000F6D6 00010000 0000D32D")
        assert data[80:84] == b"trst"
        assert data[100:128] == bytes(28)

    def test_tag_table(self, version):
        data = _profile(version).to_bytes()
        table = _tag_table(data)
        signatures = [sig for sig, _, _ in table]
        assert signatures == [
            b"desc", b"cprt", b"wtpt", b"chad", b"rXYZ", b"gXYZ", b"bXYZ",
            b"rTRC", b"gTRC", b"bTRC", b"lumi",
        ]  # fmt: skip
        end_of_table = 132 + 12 * len(table)
        assert min(offset for _, offset, _ in table) == end_of_table
        for signature, offset, size in table:
            assert offset % 4 == 0, signature
            assert offset + size <= len(data)
        # Every element is followed by at most 3 zero pad bytes up to the next one.
        ends = sorted((offset, offset + size) for _, offset, size in table)
        for (_, end), (start, _) in zip(ends, ends[1:] + [(len(data), 0)]):
            assert 0 <= start - end <= 3
            assert data[end:start] == bytes(start - end)

    def test_tag_types(self, version):
        data = _profile(version).to_bytes()
        types = {sig: data[offset : offset + 4] for sig, offset, _ in _tag_table(data)}
        text = b"mluc" if version == 4 else b"desc"
        assert types[b"desc"] == text
        assert types[b"cprt"] == (b"mluc" if version == 4 else b"text")
        assert types[b"chad"] == b"sf32"
        assert types[b"rTRC"] == (b"para" if version == 4 else b"curv")
        assert types[b"bTRC"] == b"curv"
        assert types[b"lumi"] == b"XYZ "

    def test_round_trip_byte_identical(self, version, tmp_path):
        first = _profile(version)
        path = write_profile(first, tmp_path / "a.icc")
        data = path.read_bytes()
        assert data == first.to_bytes()
        again = read_profile(path)
        assert again.to_bytes() == data
        write_profile(again, tmp_path / "b.icc")
        assert (tmp_path / "b.icc").read_bytes() == data

    def test_decoded_values(self, version):
        profile = read_profile(_profile(version).to_bytes())
        assert profile.version == ((4, 3, 0) if version == 4 else (2, 4, 0))
        assert profile.device_class == "mntr"
        assert profile.colour_space == "RGB "
        assert profile.pcs == "XYZ "
        assert profile.created == CREATED
        assert profile.description == "tristim test"
        assert profile.copyright == "No copyright"
        assert profile.luminance_cd_m2 == 160.0
        assert profile.is_matrix_trc
        assert profile.validate() == []
        if version == 4:
            assert profile.tags["rTRC"] == ParametricCurve(0, (round(2.2 * 65536) / 65536,))
        else:
            assert profile.tags["rTRC"] == TabulatedCurve.from_curve(ParametricCurve(0, (2.2,)))
        assert isinstance(profile.tags["bTRC"], TabulatedCurve)
        assert len(profile.tags["bTRC"].values) == 4096
        assert profile.chad.shape == (3, 3)
        np.testing.assert_allclose(
            profile.colorants_D50.sum(axis=1), [0.9642, 1.0, 0.8249], atol=5e-5
        )


def test_v4_wtpt_is_D50_and_v2_wtpt_is_the_display_white():
    v4 = read_profile(_profile(4).to_bytes())
    np.testing.assert_array_equal(v4.white_XYZ, [63190 / 65536, 1.0, 54061 / 65536])
    v2 = read_profile(_profile(2).to_bytes())
    np.testing.assert_allclose(v2.white_XYZ, WHITE_XYZ, atol=1 / 65536)
    # The chad tag maps the display white to D50 in both.
    for profile in (v4, v2):
        np.testing.assert_allclose(profile.chad @ WHITE_XYZ, [0.9642, 1.0, 0.8249], atol=1e-4)


def test_v2_curves_become_curv():
    profile = read_profile(_profile(2).to_bytes())
    red, green, _ = profile.curves
    assert red == TabulatedCurve.from_curve(ParametricCurve(0, (2.2,)), 4096)
    x = np.linspace(0, 1, 257)
    np.testing.assert_allclose(green.evaluate(x), SRGB_CURVE.evaluate(x), atol=2e-5)
    # A gamma a u8Fixed8Number holds exactly becomes the one-entry curv.
    exact = read_profile(_profile(2, curves=[ParametricCurve(0, (2.5,))] * 3).to_bytes())
    assert exact.tags["rTRC"] == TabulatedCurve.from_gamma(2.5)


def test_identical_elements_are_shared():
    data = _profile(4, curves=[SRGB_CURVE] * 3).to_bytes()
    table = {sig: (offset, size) for sig, offset, size in _tag_table(data)}
    assert table[b"rTRC"] == table[b"gTRC"] == table[b"bTRC"]
    profile = read_profile(data)
    assert profile.tags["rTRC"] == profile.tags["bTRC"] == SRGB_CURVE_QUANTISED


class TestProfileID:
    def test_v4_id_is_md5_with_fields_zeroed(self):
        data = _profile(4).to_bytes()
        zeroed = bytearray(data)
        zeroed[44:48] = bytes(4)
        zeroed[64:68] = bytes(4)
        zeroed[84:100] = bytes(16)
        assert data[84:100] == hashlib.md5(zeroed).digest()
        assert compute_profile_id(data) == data[84:100]
        assert read_profile(data).profile_id_valid is True

    def test_id_ignores_flags_and_intent_but_not_tags(self):
        data = bytearray(_profile(4).to_bytes())
        data[47] = 1  # embedded flag
        data[67] = 3  # rendering intent
        assert read_profile(bytes(data)).profile_id_valid is True
        text = data.index(b"t\x00r\x00i")  # in the mluc description
        data[text] = ord("T")
        assert read_profile(bytes(data)).profile_id_valid is False

    def test_v2_has_no_id(self):
        data = _profile(2).to_bytes()
        assert data[84:100] == bytes(16)
        assert read_profile(data).profile_id_valid is None


def test_unicode_description():
    for version in (4, 2):
        text = "Écran « test » – 90 % DCI-P3 ✓"
        profile = read_profile(_profile(version, description=text).to_bytes())
        assert profile.description == text


def test_unknown_tags_are_kept_raw():
    profile = _profile(4)
    priv = b"priv" + bytes(4) + bytes(range(19))  # 27 bytes, not a multiple of four
    profile.tags["priv"] = priv
    profile.tags["arts"] = b"sf32" + bytes(4) + bytes(36)
    data = profile.to_bytes()
    again = read_profile(data)
    assert again.tags["priv"] == priv
    assert again.to_bytes() == data
    entry = next(e for e in again.tag_table if e.signature == "priv")
    assert (entry.type_signature, entry.size) == ("priv", 27)


def test_bad_values_raise_profile_error():
    profile = _profile(4)
    profile.tags["wtpt"] = np.array([1.0, 2.0])
    with pytest.raises(ProfileError, match="wtpt"):
        profile.to_bytes()
    profile = _profile(4)
    profile.tags["zzzz"] = np.array([1.0, 2.0, 3.0])
    with pytest.raises(ProfileError, match="zzzz"):
        profile.to_bytes()
    profile = _profile(2)
    profile.tags["cprt"] = "© tristim"
    with pytest.raises(ProfileError, match="ASCII"):
        profile.to_bytes()


@pytest.mark.argyll
@pytest.mark.parametrize("name", ["sRGB.icm", "DisplayP3.icm", "Rec2020.icm", "ClayRGB1998.icm"])
def test_reads_argyll_reference_profiles(name):
    path = ARGYLL_REF / name
    if not path.exists():
        pytest.fail(f"{path} is missing (apt-get install argyll-ref)")
    profile = read_profile(path)
    assert profile.version[0] == 2
    assert profile.device_class == "mntr"
    assert profile.is_matrix_trc
    assert profile.description
    # The colorants sum to the PCS white, as a D50-adapted matrix/TRC profile's do.
    np.testing.assert_allclose(profile.colorants_D50.sum(axis=1), [0.9642, 1.0, 0.8249], atol=2e-3)
    XYZ = profile.RGB_to_XYZ([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(XYZ[0], [0.9642, 1.0, 0.8249], atol=2e-3)
    np.testing.assert_allclose(XYZ[1], 0.0, atol=1e-6)
    # Re-encoded, it reads back to the same values.
    again = read_profile(profile.to_bytes())
    np.testing.assert_array_equal(again.colorants_D50, profile.colorants_D50)
    assert again.curves == profile.curves
