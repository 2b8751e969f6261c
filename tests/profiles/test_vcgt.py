"""The ``vcgt`` tag: written, read back, refused when malformed, and read by other tools.

Referees: ``iccdump`` (ArgyllCMS 2.3.1, v2 only: it refuses every v4 profile) and
LittleCMS through ctypes (its own ``vcgt`` reader, v2 and v4), Pillow's ImageCms.
"""

from __future__ import annotations

import ctypes
import io
import re
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

from calib.commands.info import describe_profile
from profiles.errors import FileFormatError
from profiles.icc import (
    ICCProfile,
    ParametricCurve,
    ProfileError,
    VideoCardGamma,
    build_display_profile,
    build_lut_display_profile,
    check_monotone,
    read_profile,
    write_profile,
)
from profiles.icc.clut import CLUT
from profiles.icc.lut import LutAToB, LutBToA
from profiles.icc.vcgt import read_vcgt, write_vcgt
from tests.helpers import require_tool

LCMS_PATH = "/usr/lib/x86_64-linux-gnu/liblcms2.so.2"
HALF_STEP = 0.5 / 65535
COLORANTS = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])


def curves(entries: int = 1024) -> np.ndarray:
    """Calibration-like curves: a lifted black, a lowered white, a different power each."""
    x = np.linspace(0.0, 1.0, entries)[:, None]
    return 0.01 + 0.97 * x ** np.array([1.0, 0.93, 1.08])


def display_profile(version: int, vcgt: object = None) -> ICCProfile:
    return build_display_profile(
        colorants_XYZ=COLORANTS,
        white_XYZ=COLORANTS.sum(axis=1),
        curves=[ParametricCurve(0, (2.2,))] * 3,
        luminance_cd_m2=120.0,
        description=f"vcgt test v{version}",
        version=version,
        vcgt=vcgt,
    )


def element(gamma_type: int, body: bytes) -> bytes:
    return b"vcgt" + bytes(4) + struct.pack(">I", gamma_type) + body


def table(channels: int, count: int, size: int, data: bytes) -> bytes:
    return element(0, struct.pack(">HHH", channels, count, size) + data)


# -- round trips ----------------------------------------------------------------


@pytest.mark.parametrize("version", [2, 4])
@pytest.mark.parametrize("entries", [2, 256, 1024, 65535])
def test_round_trip_to_16_bits(version, entries):
    written = curves(entries)
    data = display_profile(version, written).to_bytes()
    again = read_profile(data)
    assert isinstance(again.tags["vcgt"], VideoCardGamma)
    assert again.vcgt is not None and again.vcgt.shape == (entries, 3)
    assert np.max(np.abs(again.vcgt - written)) <= HALF_STEP
    assert again.to_bytes() == data  # re-written byte for byte
    entry = next(e for e in again.tag_table if e.signature == "vcgt")
    assert entry.size == 18 + 3 * entries * 2
    if version == 4:
        assert again.profile_id_valid is True
    assert again.validate() == []


def test_lut_profile_carries_vcgt_too():
    nodes = np.stack(np.meshgrid(*[[0.0, 1.0]] * 3, indexing="ij"), axis=-1)  # a 2³ grid
    linear = (ParametricCurve(0, (1.0,)),) * 3
    a2b = LutAToB(linear, None, None, CLUT(nodes * 0.5), linear)
    b2a = LutBToA(linear, None, None, CLUT(nodes), linear)
    for version in (2, 4):
        profile = build_lut_display_profile(
            a2b=a2b,
            b2a=b2a,
            colorants_XYZ=COLORANTS,
            white_XYZ=COLORANTS.sum(axis=1),
            curves=[ParametricCurve(0, (2.2,))] * 3,
            luminance_cd_m2=100.0,
            description="LUT with vcgt",
            version=version,
            vcgt=VideoCardGamma(curves(256)),
        )
        again = read_profile(profile.to_bytes())
        assert "A2B0" in again.tags
        assert np.max(np.abs(again.vcgt - curves(256))) <= HALF_STEP


def test_no_vcgt_is_none():
    assert display_profile(2).vcgt is None
    assert read_profile(display_profile(4).to_bytes()).vcgt is None


def test_value_class():
    vcgt = VideoCardGamma(np.linspace(0.0, 1.0, 5))  # one channel: used for all three
    assert vcgt.curves.shape == (5, 3) and vcgt.is_identity and vcgt.is_monotone
    assert not vcgt.curves.flags.writeable
    assert VideoCardGamma.identity(17).entries == 17
    np.testing.assert_allclose(vcgt.evaluate([0.3, 0.6, 0.9]), [0.3, 0.6, 0.9])
    assert not VideoCardGamma(curves(64)).is_identity
    assert vcgt == VideoCardGamma(np.linspace(0.0, 1.0, 5)[:, None].repeat(3, axis=1))


def test_reads_8_bit_one_channel_and_formula_elements():
    eight = read_vcgt(table(1, 4, 1, bytes([0, 85, 170, 255])))
    assert eight.entry_size == 1
    np.testing.assert_allclose(eight.curves, np.repeat([[0], [1 / 3], [2 / 3], [1]], 3, axis=1))
    numbers = [2.0, 0.0, 1.0, 1.0, 0.1, 0.9, 0.5, 0.2, 0.8]
    formula = read_vcgt(element(1, struct.pack(">9i", *(round(v * 65536) for v in numbers))))
    assert formula.entries == 1024 and formula.formula is not None
    x = formula.inputs
    np.testing.assert_allclose(formula.curves[:, 0], x**2, atol=1e-9)
    np.testing.assert_allclose(formula.curves[:, 1], 0.1 + 0.8 * x, atol=1e-4)
    np.testing.assert_allclose(formula.curves[:, 2], 0.2 + 0.6 * x**0.5, atol=1e-4)
    again = read_vcgt(write_vcgt(formula))  # a formula is written back as its table
    assert np.max(np.abs(again.curves - formula.curves)) <= HALF_STEP


# -- refused ----------------------------------------------------------------------

MALFORMED = {
    "truncated header": (b"vcgt" + bytes(4) + b"\0\0", "truncated"),
    "truncated table header": (element(0, b"\0\3\1\0"), "truncated vcgt table"),
    "gamma type 2": (element(2, bytes(40)), "gamma type 2"),
    "no channels": (table(0, 256, 2, bytes(10)), "0 channels"),
    "two channels": (table(2, 2, 2, bytes(8)), "2 channels"),
    "entry size 4": (table(3, 2, 4, bytes(24)), "entry size 4"),
    "one entry": (table(3, 1, 2, bytes(6)), "1 entries"),
    "count beyond the data": (table(3, 256, 2, bytes(3 * 200 * 2)), "truncated or a wrong"),
    "count short of the data": (table(3, 200, 2, bytes(3 * 256 * 2)), "a wrong entry count"),
    "truncated formula": (element(1, bytes(20)), "truncated vcgt formula"),
    "formula gamma 0": (element(1, bytes(36)), "gamma 0"),
}


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_elements_are_refused_in_one_line(name, tmp_path):
    data, expected = MALFORMED[name]
    with pytest.raises(ProfileError, match=re.escape(expected)):
        read_vcgt(data)
    profile = display_profile(2)
    profile.tags["vcgt"] = data  # raw bytes go out as they are...
    path = tmp_path / "bad vcgt.icc"
    path.write_bytes(profile.to_bytes())
    with pytest.raises(ProfileError) as caught:
        read_profile(path)  # ...and are refused on reading, naming file and tag
    message = str(caught.value)
    assert message.startswith(f"{path}: tag 'vcgt' ('vcgt'): ")
    assert expected in message and "\n" not in message


def test_padding_after_the_table_is_accepted():
    data = table(3, 2, 2, struct.pack(">6H", 0, 65535, 0, 65535, 0, 65535) + bytes(3))
    np.testing.assert_array_equal(read_vcgt(data).curves, [[0, 0, 0], [1, 1, 1]])


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (np.zeros((10, 2)), "shape (N, 3)"),
        (np.zeros((1, 3)), "1 entries"),
        (np.zeros((65536, 3)), "65536 entries"),
        (np.full((4, 3), np.nan), "NaN"),
        (np.full((4, 3), 1.5), "[0, 1]"),
        ("curves", "numbers"),
    ],
)
def test_bad_values_are_refused_when_building(value, expected):
    with pytest.raises(ProfileError, match=re.escape(expected)):
        display_profile(4, value)


def test_falling_curves_are_never_written_but_are_read():
    falling = curves(256)
    falling[100, 1] = falling[99, 1] - 0.01
    with pytest.raises(ProfileError, match=r"vcgt curve G falls at entry 100"):
        display_profile(2, falling)
    profile = display_profile(2)
    profile.tags["vcgt"] = VideoCardGamma(falling)
    with pytest.raises(ProfileError, match="tag 'vcgt'.*falls at entry 100"):
        profile.to_bytes()
    # A profile from elsewhere whose vcgt falls is still read (info shows it) ...
    raw = table(3, 3, 2, struct.pack(">9H", 0, 40000, 30000, 0, 1, 2, 0, 1, 2))
    profile.tags["vcgt"] = raw
    again = read_profile(profile.to_bytes())
    assert again.vcgt is not None and not again.tags["vcgt"].is_monotone
    info = describe_profile(again)
    assert info["vcgt"]["monotone"] is False
    assert "NOT monotone (R falls at entry 2)" in info["vcgt"]["text"]
    # ... and a loader refuses it in one line naming where.
    with pytest.raises(
        FileFormatError, match=r"^x\.icc vcgt: calibration curve R falls at entry 2"
    ):
        check_monotone(again.vcgt, "x.icc vcgt")
    check_monotone(curves(16), "fine")


def test_info_says_identity():
    info = describe_profile(read_profile(display_profile(2, VideoCardGamma.identity()).to_bytes()))
    assert info["vcgt"]["identity"] is True
    assert info["vcgt"]["text"].endswith("identity (loading it changes nothing)")


# -- independent readers -----------------------------------------------------------


def _run(args: list[str], timeout_s: float = 30.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        args,
        capture_output=True,
        text=True,
        timeout=timeout_s,
        stdin=subprocess.DEVNULL,
        check=False,
    )


def _iccdump_channels(text: str) -> list[list[int]]:
    channels: list[list[int]] = []
    for line in text.splitlines():
        if re.match(r"\s*channel #\d+", line):
            channels.append([])
        elif channels and (found := re.match(r"\s*\d+: (\d+)$", line)):
            channels[-1].append(int(found.group(1)))
    return channels


@pytest.mark.argyll
def test_iccdump_shows_the_v2_vcgt_and_refuses_v4(tmp_path):
    iccdump = require_tool("iccdump")
    vcgt = VideoCardGamma(curves(256))
    v2 = write_profile(display_profile(2, vcgt), tmp_path / "v2.icc")
    result = _run([iccdump, "-v", "3", "-t", "vcgt", str(v2)])
    assert result.returncode == 0, result.stderr
    assert "VideoCardGammaTable" in result.stdout
    assert re.search(r"channels\s*=\s*3\b", result.stdout)
    assert re.search(r"entries\s*=\s*256\b", result.stdout)
    assert re.search(r"entrysize\s*=\s*2\b", result.stdout)
    assert _iccdump_channels(result.stdout) == vcgt.codes.T.tolist()
    # ArgyllCMS 2.3.1 reads no v4 profile at all, with or without a vcgt.
    v4 = write_profile(display_profile(4, vcgt), tmp_path / "v4.icc")
    result = _run([iccdump, "-v", "3", "-t", "vcgt", str(v4)])
    assert "ICC V4 not supported" in result.stdout + result.stderr


def _lcms_vcgt_tables(data: bytes) -> list[list[int]]:
    lib = ctypes.CDLL(LCMS_PATH)
    lib.cmsOpenProfileFromMem.restype = ctypes.c_void_p
    lib.cmsOpenProfileFromMem.argtypes = [ctypes.c_char_p, ctypes.c_uint32]
    lib.cmsReadTag.restype = ctypes.c_void_p
    lib.cmsReadTag.argtypes = [ctypes.c_void_p, ctypes.c_uint32]
    lib.cmsGetToneCurveEstimatedTableEntries.restype = ctypes.c_uint32
    lib.cmsGetToneCurveEstimatedTableEntries.argtypes = [ctypes.c_void_p]
    lib.cmsGetToneCurveEstimatedTable.restype = ctypes.POINTER(ctypes.c_uint16)
    lib.cmsGetToneCurveEstimatedTable.argtypes = [ctypes.c_void_p]
    lib.cmsCloseProfile.argtypes = [ctypes.c_void_p]
    handle = lib.cmsOpenProfileFromMem(data, len(data))
    assert handle, "LittleCMS did not open the profile"
    try:
        tag = lib.cmsReadTag(handle, int.from_bytes(b"vcgt", "big"))
        assert tag, "LittleCMS did not read the vcgt"
        triple = ctypes.cast(tag, ctypes.POINTER(ctypes.c_void_p))
        tables = []
        for channel in range(3):
            count = lib.cmsGetToneCurveEstimatedTableEntries(triple[channel])
            values = lib.cmsGetToneCurveEstimatedTable(triple[channel])
            tables.append([values[i] for i in range(count)])
        return tables
    finally:
        lib.cmsCloseProfile(handle)


@pytest.mark.parametrize("version", [2, 4])
def test_littlecms_reads_the_vcgt(version):
    if not Path(LCMS_PATH).exists():
        pytest.fail(f"{LCMS_PATH} is missing (apt-get install liblcms2-2)")
    vcgt = VideoCardGamma(curves(1024))
    tables = _lcms_vcgt_tables(display_profile(version, vcgt).to_bytes())
    assert tables == vcgt.codes.T.tolist()


@pytest.mark.parametrize("version", [2, 4])
def test_pillow_opens_a_profile_with_vcgt(version):
    ImageCms = pytest.importorskip("PIL.ImageCms")
    data = display_profile(version, VideoCardGamma(curves(256))).to_bytes()
    profile = ImageCms.ImageCmsProfile(io.BytesIO(data))
    assert ImageCms.getProfileDescription(profile).strip() == f"vcgt test v{version}"
    transform = ImageCms.buildTransform(profile, ImageCms.createProfile("sRGB"), "RGB", "RGB")
    assert transform is not None
