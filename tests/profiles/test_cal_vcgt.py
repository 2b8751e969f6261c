"""``.cal`` files: target keywords, faults named by line, the loader's monotone check,
``applycal`` and ``iccvcgt`` reading our curves (and ``iccvcgt`` our vcgt), and a
``.ti3``'s CAL table becoming the profile's vcgt.

``dispwin`` is no referee here: under Xvfb (ArgyllCMS 2.3.1, Debian 12) it says
"Calibration set" but what it reads back (``dispwin -s``) is by turns unchanged, garbage
in part of the red ramp, or a segmentation fault.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from calib.calibrate import profile_file
from calib.errors import CalibError
from calib.fit import calibration_vcgt
from calib.specs import FitSpec
from drivers.sim.display import SimulatedDisplay
from profiles.argyll import read_ti3, write_ti3
from profiles.argyll.cal import (
    DISPCAL_TARGET_KEYWORDS,
    Cal,
    cal_target_keywords,
    read_cal,
    write_cal,
)
from profiles.cgats import CGATSError
from profiles.icc import ParametricCurve, build_display_profile, read_profile, write_profile
from tests.helpers import require_tool, run_calib

HALF_STEP = 0.5 / 65535


def curves(entries: int = 256) -> np.ndarray:
    x = np.linspace(0.0, 1.0, entries)[:, None]
    return 0.01 + 0.97 * x ** np.array([1.0, 0.93, 1.08])


def test_target_keywords_are_written_and_read_back(tmp_path):
    targets = cal_target_keywords(
        white_XYZ=[95.047, 100.0, 108.883],
        gamma=2.4,
        black_output_offset=1.0,
        black_point_correction=0.0,
        tv_output_encoding=False,
        quality="medium",
    )
    assert set(targets) == set(DISPCAL_TARGET_KEYWORDS) - {"BLACK_NEUTRAL_BLEND_RATE"}
    assert cal_target_keywords(gamma="sRGB") == {"TARGET_GAMMA": "sRGB"}
    extra = targets | {"BLACK_NEUTRAL_BLEND_RATE": "4.000000", "TRISTIM_NOTE": "a b"}
    path = write_cal(tmp_path / "t.cal", curves(), extra_keywords=extra)
    cal = read_cal(path)
    for name, value in extra.items():
        assert cal.keywords[name] == value
    assert cal.keywords["TARGET_WHITE_XYZ"] == "95.047000 100.000000 108.883000"
    assert cal.keywords["DEGREE_OF_BLACK_OUTPUT_OFFSET"] == "1.000000"
    assert cal.keywords["TV_OUTPUT_ENCODING"] == "NO"
    np.testing.assert_allclose(cal.curves, curves(), atol=1e-8)
    with pytest.raises(ValueError, match="DEGREE_OF_BLACK_OUTPUT_OFFSET"):
        cal_target_keywords(black_output_offset=1.5)


def _cal_text(tmp_path: Path) -> list[str]:
    return write_cal(tmp_path / "good.cal", curves(8)).read_text().splitlines()


@pytest.mark.parametrize(
    ("fault", "expected"),
    [
        ("count", r"line \d+: NUMBER_OF_SETS is 9 but table 1 \(CAL\) has 8 rows"),
        ("cut", r"line \d+: unexpected end of file in the data of table 1 \(CAL\)"),
        ("short row", r"line \d+: row has 3 values, expected 4"),
        ("one row", r"line \d+: CAL table has 1 rows, needs at least 2"),
        ("above 1", r"line \d+: .*RGB_G"),
    ],
)
def test_malformed_cal_files_are_named_by_line(tmp_path, fault, expected):
    lines = _cal_text(tmp_path)
    data = lines.index("BEGIN_DATA") + 1
    if fault == "count":
        lines = [line.replace("NUMBER_OF_SETS 8", "NUMBER_OF_SETS 9") for line in lines]
    elif fault == "cut":
        lines = lines[: data + 4]
    elif fault == "short row":
        lines[data + 2] = " ".join(lines[data + 2].split()[:3])
    elif fault == "one row":
        lines = [line.replace("NUMBER_OF_SETS 8", "NUMBER_OF_SETS 1") for line in lines]
        del lines[data + 1 : data + 8]
    else:
        fields = lines[data + 3].split()
        lines[data + 3] = " ".join([fields[0], fields[1], "1.5", fields[3]])
    path = tmp_path / "bad.cal"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(CGATSError) as caught:
        read_cal(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: line ") and "\n" not in message
    assert re.search(expected, message), message


def test_falling_curves_are_read_for_profiling_and_refused_for_loading(tmp_path):
    falling = curves(8)
    falling[5, 2] = falling[4, 2] - 0.05
    path = write_cal(tmp_path / "falling.cal", falling)  # a .cal records what a LUT held
    cal = read_cal(path)
    assert not cal.is_monotone
    line = path.read_text().splitlines().index("BEGIN_DATA") + 1 + 5 + 1
    with pytest.raises(CGATSError, match=rf"^{re.escape(str(path))}: line {line}: RGB_B falls"):
        read_cal(path, require_monotone=True)
    assert read_cal(write_cal(tmp_path / "fine.cal", curves(8)), require_monotone=True).is_monotone


def test_resampled_keeps_an_even_table_and_interpolates_an_uneven_one():
    even = Cal(np.linspace(0.0, 1.0, 256), curves(256))
    np.testing.assert_array_equal(even.resampled(), curves(256))
    inputs = np.array([0.0, 0.1, 0.5, 1.0])
    uneven = Cal(inputs, np.column_stack([inputs, inputs**2, np.sqrt(inputs)]))
    np.testing.assert_allclose(
        uneven.resampled()[:, 1], np.interp(np.linspace(0, 1, 4), inputs, inputs**2)
    )
    assert uneven.resampled(1024).shape == (1024, 3)


def test_calibration_vcgt_keeps_the_count_and_refuses_falling_curves():
    table = np.column_stack([np.linspace(0.0, 1.0, 256), curves(256)])
    vcgt = calibration_vcgt(table)
    assert vcgt is not None and vcgt.entries == 256
    np.testing.assert_array_equal(vcgt.curves, curves(256))
    assert calibration_vcgt(None) is None
    table[10, 1] = 0.9
    with pytest.raises(CalibError, match=r"CAL table: calibration curve R falls at entry 11"):
        calibration_vcgt(table)


@pytest.mark.argyll
def test_applycal_applies_our_cal(tmp_path):
    applycal = require_tool("applycal")
    colorants = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    )
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colorants.sum(axis=1),
        curves=[ParametricCurve(0, (2.2,))] * 3,
        luminance_cd_m2=100.0,
        description="applycal",
        version=2,
    )
    source = write_profile(profile, tmp_path / "in.icc")
    cal = write_cal(
        tmp_path / "t.cal",
        curves(),
        extra_keywords=cal_target_keywords(white_XYZ=[95.047, 100, 108.883], gamma=2.2),
    )
    result = subprocess.run(
        [applycal, str(cal), str(source), str(tmp_path / "out.icc")],
        capture_output=True,
        text=True,
        timeout=30,
        stdin=subprocess.DEVNULL,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    applied = read_profile(tmp_path / "out.icc")
    # applycal folds the curves into the TRCs: TRC'(cal(x)) = TRC(x).
    x = np.linspace(0.0, 1.0, 256)
    for channel in range(3):
        through = applied.curves[channel].evaluate(curves()[:, channel])
        expected = profile.curves[channel].evaluate(x)
        np.testing.assert_allclose(through, expected, atol=2e-4)


def _ti3_with_cal(path: Path, calibration: np.ndarray) -> Path:
    display = SimulatedDisplay("ips")
    grey = np.linspace(0.0, 1.0, 9)
    ramps = [np.outer(grey, np.eye(3)[c]) for c in range(3)] + [np.outer(grey, np.ones(3))]
    RGB = np.vstack(ramps + [np.random.default_rng(1).random((32, 3))])
    return write_ti3(path, RGB, display.XYZ_cd_m2(RGB), calibration=calibration)


@pytest.mark.parametrize("version", [2, 4])
def test_profile_file_embeds_a_ti3_cal_table_as_vcgt(tmp_path, version):
    ti3 = _ti3_with_cal(tmp_path / "k.ti3", curves(256))
    table = read_ti3(ti3).calibration
    assert table is not None
    spec = FitSpec(model="matrix-gog", icc_version=version)
    profile_file(ti3, tmp_path / "k.icc", spec)  # what `calib profile` runs
    profile = read_profile(tmp_path / "k.icc")
    assert profile.vcgt is not None and profile.vcgt.shape == (256, 3)
    assert np.max(np.abs(profile.vcgt - table[:, 1:])) <= HALF_STEP


def test_calib_profile_refuses_a_falling_cal_table_in_one_line(tmp_path):
    falling = curves(256)
    falling[40, 1] = 0.2
    ti3 = _ti3_with_cal(tmp_path / "falling.ti3", falling)
    result = run_calib("profile", str(ti3), "-o", str(tmp_path / "f.icc"))
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"calib: error: {ti3}: its CAL table: calibration curve G falls")
    assert "cannot be embedded as the profile's vcgt" in lines[0]
    assert not (tmp_path / "f.icc").exists()


@pytest.mark.argyll
def test_iccvcgt_moves_curves_between_our_cal_and_our_profile(tmp_path):
    iccvcgt = require_tool("iccvcgt")
    colorants = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    )
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colorants.sum(axis=1),
        curves=[ParametricCurve(0, (2.2,))] * 3,
        luminance_cd_m2=100.0,
        description="iccvcgt",
        version=2,
        vcgt=curves(1024),
    )
    ours = write_profile(profile, tmp_path / "ours.icc")
    cal = write_cal(tmp_path / "t.cal", curves(256), extra_keywords=cal_target_keywords(gamma=2.2))

    def run(*args: str) -> None:
        result = subprocess.run(
            [iccvcgt, *args],
            capture_output=True,
            text=True,
            timeout=30,
            stdin=subprocess.DEVNULL,
            check=False,
        )
        assert result.returncode == 0, result.stdout + result.stderr

    run("-x", str(ours), str(tmp_path / "extracted.cal"))  # ArgyllCMS reads our vcgt
    extracted = read_cal(tmp_path / "extracted.cal")
    assert extracted.curves.shape == (1024, 3)
    np.testing.assert_allclose(extracted.curves, read_profile(ours).vcgt, atol=1e-5)  # %g text
    run("-i", str(ours), str(cal), str(tmp_path / "inserted.icc"))  # ... and our .cal
    inserted = read_profile(tmp_path / "inserted.icc")
    assert inserted.vcgt is not None and inserted.vcgt.shape == (256, 3)
    # ArgyllCMS's rounding to 16 bits, of values our .cal holds to 8 decimals.
    assert np.max(np.abs(inserted.vcgt - read_cal(cal).curves)) <= HALF_STEP + 1e-8
