"""profiles.lcms: the ctypes binding to LittleCMS 2."""

from __future__ import annotations

import ctypes
import ctypes.util
from pathlib import Path

import colour
import numpy as np
import pytest

from profiles import lcms, lcms_binding
from profiles.errors import FileFormatError

pytestmark = pytest.mark.lcms

REF = Path("/usr/share/color/argyll/ref")
SRGB = REF / "sRGB.icm"
D50 = np.array([0.9642, 1.0, 0.8249])
TOLERANCE_FLOAT32 = 2e-6  # LittleCMS evaluates pipelines in float32


@pytest.fixture(scope="module")
def srgb_bytes() -> bytes:
    if not SRGB.exists():
        pytest.fail(f"{SRGB} is missing (apt-get install argyll)")
    return SRGB.read_bytes()


def test_open_from_path_and_bytes(srgb_bytes):
    with lcms.open_profile(SRGB) as from_path, lcms.open_profile(srgb_bytes) as from_bytes:
        for profile in (from_path, from_bytes):
            assert profile.colour_space == "RGB "
            assert profile.pcs == "XYZ "
            assert profile.device_class == "mntr"
            assert profile.version == pytest.approx(2.2)
            assert profile.description.startswith("sRGB IEC61966-2.1")
            assert profile.is_matrix_shaper
            assert not profile.is_clut("relative", "input")
            assert profile.has_tag("rTRC") and not profile.has_tag("A2B0")
        assert from_path.name == str(SRGB)
        assert from_bytes.name == "<bytes>"


def test_closed_profile_raises(srgb_bytes):
    profile = lcms.open_profile(srgb_bytes)
    profile.close()
    profile.close()  # idempotent
    with pytest.raises(ValueError, match="closed"):
        _ = profile.colour_space


def test_read_tags(srgb_bytes):
    with lcms.open_profile(srgb_bytes) as profile:
        # iccdump prints 8 decimals of the s15Fixed16 values.
        np.testing.assert_allclose(
            profile.read_XYZ_tag("wtpt"), [0.95045471, 1.0, 1.08905029], atol=1e-8
        )
        colorants = profile.read_colorants_XYZ()
        np.testing.assert_allclose(colorants[:, 0], [0.43603516, 0.22248840, 0.01391602], atol=1e-8)
        np.testing.assert_allclose(colorants.sum(axis=1), D50, atol=1e-4)
        assert profile.read_chromatic_adaptation() is None
        assert profile.read_XYZ_tag("A2B0") is None


def test_chad_of_a_v4_profile():
    from profiles.icc import ParametricCurve, build_display_profile, matrix_chad_Bradford

    white = colour.xy_to_XYZ([0.3127, 0.3290])
    colorants = colour.normalised_primary_matrix(
        colour.RGB_COLOURSPACES["sRGB"].primaries, [0.3127, 0.3290]
    )
    built = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=white,
        curves=[ParametricCurve(0, (2.2,))] * 3,
        luminance_cd_m2=120.0,
        description="test v4",
    )
    with lcms.open_profile(built.to_bytes()) as profile:
        assert profile.version >= 4
        np.testing.assert_allclose(
            profile.read_chromatic_adaptation(), matrix_chad_Bradford(white), atol=2e-5
        )


def test_transform_RGB_to_XYZ_white_and_colorants(srgb_bytes):
    XYZ = lcms.transform_RGB_to_XYZ(srgb_bytes, np.vstack([np.ones(3), np.eye(3)]))
    np.testing.assert_allclose(XYZ[0], D50, atol=1e-4)
    with lcms.open_profile(srgb_bytes) as profile:
        np.testing.assert_allclose(XYZ[1:].T, profile.read_colorants_XYZ(), atol=TOLERANCE_FLOAT32)


def test_transform_RGB_to_Lab_agrees_with_colour(srgb_bytes, rng):
    RGB = rng.random((200, 3))
    XYZ = lcms.transform_RGB_to_XYZ(srgb_bytes, RGB)
    Lab = lcms.transform_RGB_to_Lab(srgb_bytes, RGB)
    expected = colour.XYZ_to_Lab(XYZ, colour.XYZ_to_xy(D50))
    np.testing.assert_allclose(Lab, expected, atol=1e-3)


def test_transform_against_the_srgb_formula(srgb_bytes, rng):
    RGB = rng.random((100, 3))
    linear = colour.models.eotf_sRGB(RGB)
    space = colour.RGB_COLOURSPACES["sRGB"]
    XYZ_D65 = linear @ colour.normalised_primary_matrix(space.primaries, space.whitepoint).T
    XYZ_D50 = colour.chromatic_adaptation(
        XYZ_D65, colour.xy_to_XYZ(space.whitepoint), D50, method="Von Kries", transform="Bradford"
    )
    # The profile's curv has 1024 entries and s15Fixed16 colorants.
    np.testing.assert_allclose(lcms.transform_RGB_to_XYZ(SRGB, RGB), XYZ_D50, atol=3e-4)


def test_n_dimensional_input(srgb_bytes, rng):
    RGB = rng.random((2, 4, 3))
    Lab = lcms.transform_RGB_to_Lab(srgb_bytes, RGB)
    assert Lab.shape == (2, 4, 3)
    np.testing.assert_array_equal(
        Lab.reshape(-1, 3), lcms.transform_RGB_to_Lab(srgb_bytes, RGB.reshape(-1, 3))
    )
    assert lcms.transform_RGB_to_Lab(srgb_bytes, [0.5, 0.5, 0.5]).shape == (3,)
    with pytest.raises(ValueError, match="shape"):
        lcms.transform_RGB_to_Lab(srgb_bytes, np.zeros((4, 2)))


def test_round_trip_Lab_to_RGB(srgb_bytes, rng):
    RGB = 0.05 + 0.9 * rng.random((100, 3))
    back = lcms.transform_Lab_to_RGB(srgb_bytes, lcms.transform_RGB_to_Lab(srgb_bytes, RGB))
    np.testing.assert_allclose(back, RGB, atol=1e-3)
    back = lcms.transform_XYZ_to_RGB(srgb_bytes, lcms.transform_RGB_to_XYZ(srgb_bytes, RGB))
    np.testing.assert_allclose(back, RGB, atol=1e-3)


def test_intents(srgb_bytes):
    relative = lcms.transform_RGB_to_XYZ(srgb_bytes, [1, 1, 1], intent=1)
    np.testing.assert_allclose(relative, D50, atol=1e-4)
    # LittleCMS takes the media white of a v2 display profile as D50, so for
    # this profile the absolute intent gives the relative result.
    absolute = lcms.transform_RGB_to_XYZ(srgb_bytes, [1, 1, 1], intent="absolute")
    np.testing.assert_allclose(absolute, relative, atol=1e-6)
    perceptual = lcms.transform_RGB_to_XYZ(srgb_bytes, [[0.2, 0.5, 0.7]], intent="perceptual")
    np.testing.assert_allclose(perceptual, lcms.transform_RGB_to_XYZ(srgb_bytes, [[0.2, 0.5, 0.7]]))
    same = lcms.transform_RGB_to_XYZ(srgb_bytes, [1, 1, 1], intent="relative-colorimetric")
    np.testing.assert_array_equal(same, relative)
    with pytest.raises(ValueError, match="perceptual"):
        lcms.transform_RGB_to_XYZ(srgb_bytes, [1, 1, 1], intent="vivid")
    with pytest.raises(ValueError):
        lcms.transform_RGB_to_XYZ(srgb_bytes, [1, 1, 1], intent=7)


def test_nan_input_does_not_crash(srgb_bytes):
    out = lcms.transform_RGB_to_Lab(srgb_bytes, [[np.nan, 0.5, 0.5], [np.inf, 0.0, 0.0]])
    assert out.shape == (2, 3)


def test_bad_bytes_name_the_source(tmp_path):
    with pytest.raises(lcms.LittleCMSError, match="<bytes>"):
        lcms.open_profile(b"not a profile at all" * 10)
    bad = tmp_path / "broken.icc"
    bad.write_bytes(b"\0" * 200)
    with pytest.raises(FileFormatError, match="broken.icc"):
        lcms.open_profile(bad)
    truncated = tmp_path / "truncated.icc"
    truncated.write_bytes(SRGB.read_bytes()[:300])
    with pytest.raises(FileFormatError, match="truncated.icc"):
        lcms.transform_RGB_to_Lab(truncated, [0.5, 0.5, 0.5])


def test_missing_file_is_an_OSError(tmp_path):
    with pytest.raises(OSError, match="nothing.icc"):
        lcms.open_profile(tmp_path / "nothing.icc")


def test_missing_library(monkeypatch):
    def no_library(name, *args, **kwargs):
        raise OSError(f"{name}: cannot open shared object file")

    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    monkeypatch.setattr(ctypes, "CDLL", no_library)
    lcms_binding.load_library.cache_clear()
    try:
        with pytest.raises(lcms.LittleCMSNotFoundError) as caught:
            lcms.transform_RGB_to_Lab(SRGB, [0.5, 0.5, 0.5])
        assert str(caught.value) == "LittleCMS (liblcms2) not found: apt-get install liblcms2-2"
        assert isinstance(caught.value, RuntimeError)
    finally:
        monkeypatch.undo()
        lcms_binding.load_library.cache_clear()
    assert lcms.lcms_version() >= 2000


def test_signatures():
    assert lcms.signature_to_int("wtpt") == 0x77747074
    with pytest.raises(ValueError):
        lcms.signature_to_int("toolong")
