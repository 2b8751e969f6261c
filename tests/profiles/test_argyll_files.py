"""ArgyllCMS .ti1/.ti3/.cal files and the crash-safe journal, without the Argyll tools."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from profiles.argyll import (
    Ti3Journal,
    read_cal,
    read_ti1,
    read_ti3,
    write_cal,
    write_ti1,
    write_ti3,
)
from profiles.cgats import CGATSError, read_cgats
from tests.helpers import TOLERANCE_FLOAT

RESOURCES = Path(__file__).resolve().parents[1] / "resources" / "cgats"
FIXED = {"CREATED": "Mon Dec 14 12:00:00 2026"}
GOLDEN_RGB = np.array(
    [[1, 1, 1], [0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.25, 0.125]], dtype=float
)
GOLDEN_XYZ_cd_m2 = np.array(
    [
        [114.0, 120.0, 130.5],
        [0.12, 0.125, 0.2],
        [49.2, 25.4, 2.4],
        [42.6, 85.3, 14.3],
        [21.4, 8.6, 113.0],
        [7.25, 5.125, 1.5],
    ]
)
GOLDEN_CAL = np.column_stack([np.linspace(0, 1, 4)] * 3) ** [1.0, 1.1, 1.2]


def readings(rng: np.random.Generator, count: int = 40) -> tuple[np.ndarray, np.ndarray]:
    RGB = np.vstack([np.ones((1, 3)), np.zeros((1, 3)), rng.random((count - 2, 3))])
    XYZ_cd_m2 = (RGB**2.2) @ np.array([[41, 21, 2], [36, 72, 12], [18, 7, 95]]) * 1.3 + 0.05
    return RGB, XYZ_cd_m2


# -- golden files ---------------------------------------------------------------


def test_write_ti3_golden_bytes(tmp_path):
    path = write_ti3(
        tmp_path / "golden.ti3",
        GOLDEN_RGB,
        GOLDEN_XYZ_cd_m2,
        description="tristim golden file",
        extra_keywords={**FIXED, "TRISTIM_PLAN": "plan-0001"},
        calibration=GOLDEN_CAL,
    )
    assert path.read_bytes() == (RESOURCES / "golden.ti3").read_bytes()


def test_write_ti1_golden_bytes(tmp_path):
    path = write_ti1(
        tmp_path / "golden.ti1",
        GOLDEN_RGB,
        expected_XYZ=GOLDEN_XYZ_cd_m2 / 120.0,
        description="tristim golden chart",
        extra_keywords=FIXED,
    )
    assert path.read_bytes() == (RESOURCES / "golden.ti1").read_bytes()


def test_write_cal_golden_bytes(tmp_path):
    curves = np.column_stack([np.linspace(0, 1, 5)] * 3) ** [1.0, 0.9, 1.1]
    path = write_cal(
        tmp_path / "golden.cal", curves, description="tristim golden curves", extra_keywords=FIXED
    )
    assert path.read_bytes() == (RESOURCES / "golden.cal").read_bytes()


def test_read_golden_ti3():
    ti3 = read_ti3(RESOURCES / "golden.ti3")
    assert ti3.sample_ids == ["1", "2", "3", "4", "5", "6"]
    np.testing.assert_allclose(ti3.RGB, GOLDEN_RGB, atol=TOLERANCE_FLOAT)
    np.testing.assert_allclose(ti3.XYZ_cd_m2, GOLDEN_XYZ_cd_m2, rtol=1e-9)
    assert ti3.luminance_cd_m2 == 120.0 and ti3.normalized
    np.testing.assert_allclose(ti3.XYZ_relative[0], [0.95, 1.0, 1.0875], rtol=TOLERANCE_FLOAT)
    assert ti3.keywords["TRISTIM_PLAN"] == "plan-0001"
    assert ti3.keywords["TARGET_INSTRUMENT"] == "tristim simulated colorimeter"
    assert ti3.calibration is not None and ti3.calibration.shape == (4, 4)
    np.testing.assert_allclose(ti3.calibration[:, 1:], GOLDEN_CAL, atol=5e-9)
    assert ti3.complete and ti3.dropped_lines == 0


def test_read_dispread_style_file():
    ti3 = read_ti3(RESOURCES / "displaycal_style.ti3")
    assert ti3.normalized and ti3.luminance_cd_m2 == 115.0
    np.testing.assert_allclose(ti3.XYZ_cd_m2[0], [95.0 * 1.15, 115.0, 108.0 * 1.15])
    np.testing.assert_allclose(ti3.XYZ_relative[1], [0.0015, 0.0016, 0.0027])
    assert ti3.keywords["ARGYLL_COLPROF_ARGS"].startswith("-v -qh")
    assert ti3.calibration is not None
    np.testing.assert_allclose(ti3.calibration[-1], [1.0, 0.9999, 0.968, 0.956])


# -- .ti3 -----------------------------------------------------------------------


def test_ti3_round_trip_is_lossless(tmp_path, rng):
    RGB, XYZ = readings(rng)
    XYZ[1] = [1.234567e-4, 2.5e-5, 3e-6]  # a very dark black keeps its digits too
    plan = json.dumps({"patches": 40, "name": 'a "quoted" name', "seed": 3})
    path = write_ti3(
        tmp_path / "m.ti3",
        RGB,
        XYZ,
        sample_ids=[f"P{i}" for i in range(len(RGB))],
        instrument="sim K-10",
        description="round trip",
        extra_keywords={"TRISTIM_PLAN": plan, "NOTE": "multi\nline"},
    )
    ti3 = read_ti3(path)
    np.testing.assert_allclose(ti3.RGB, RGB, rtol=0, atol=5e-9)
    np.testing.assert_allclose(ti3.XYZ_cd_m2, XYZ, rtol=1e-9, atol=0)
    assert ti3.sample_ids == [f"P{i}" for i in range(len(RGB))]
    assert ti3.luminance_cd_m2 == pytest.approx(XYZ[0, 1], rel=1e-9)
    np.testing.assert_allclose(ti3.XYZ_relative, XYZ / XYZ[0, 1], rtol=1e-9)
    assert json.loads(ti3.keywords["TRISTIM_PLAN"]) == json.loads(plan)
    assert ti3.keywords["NOTE"] == "multi\nline"
    assert ti3.keywords["TARGET_INSTRUMENT"] == "sim K-10"
    assert ti3.keywords["DESCRIPTOR"] == "round trip"
    assert ti3.calibration is None


def test_ti3_normalises_to_the_brightest_white(tmp_path):
    """As ArgyllCMS does, so that profcheck's figures and ours agree."""
    RGB = np.array([[1, 1, 1], [0.5, 0.5, 0.5], [1, 1, 1]], dtype=float)
    XYZ = np.array([[95, 100, 108], [20, 21, 23], [97, 102, 110]], dtype=float)
    path = write_ti3(tmp_path / "w.ti3", RGB, XYZ)
    table = read_cgats(path)[0]
    assert table.keywords["LUMINANCE_XYZ_CDM2"] == "97 102 110"
    assert table.keywords["NORMALIZED_TO_Y_100"] == "YES"
    np.testing.assert_allclose(table.column("XYZ_Y"), [100 * 100 / 102, 2100 / 102, 100])


def test_ti3_without_white_patch_uses_the_brightest(tmp_path):
    RGB = np.array([[0.9, 0.9, 0.9], [0.2, 0.2, 0.2]])
    XYZ = np.array([[80, 85, 90], [3, 4, 5]], dtype=float)
    ti3 = read_ti3(write_ti3(tmp_path / "b.ti3", RGB, XYZ))
    assert ti3.luminance_cd_m2 == 85.0
    np.testing.assert_allclose(read_cgats(tmp_path / "b.ti3")[0].column("XYZ_Y"), [100, 400 / 85])


def test_ti3_keywords_dispread_needs(tmp_path, rng):
    keywords = read_ti3(write_ti3(tmp_path / "k.ti3", *readings(rng))).keywords
    for name, value in {
        "DEVICE_CLASS": "DISPLAY",
        "COLOR_REP": "RGB_XYZ",
        "NORMALIZED_TO_Y_100": "YES",
        "TARGET_INSTRUMENT": "tristim simulated colorimeter",
        "INSTRUMENT_TYPE_SPECTRAL": "NO",
        "DISPLAY_TYPE_REFRESH": "NO",
        "ORIGINATOR": "tristim",
    }.items():
        assert keywords[name] == value
    assert len(keywords["LUMINANCE_XYZ_CDM2"].split()) == 3


def test_ti3_calibration_round_trip(tmp_path, rng):
    curves = np.column_stack([np.linspace(0, 1, 256) ** g for g in (0.9, 1.0, 1.1)])
    ti3 = read_ti3(write_ti3(tmp_path / "c.ti3", *readings(rng), calibration=curves))
    assert ti3.calibration is not None and ti3.calibration.shape == (256, 4)
    np.testing.assert_allclose(ti3.calibration[:, 0], np.linspace(0, 1, 256), atol=5e-9)
    np.testing.assert_allclose(ti3.calibration[:, 1:], curves, atol=5e-9)


def _ti3_text(**changes: str) -> str:
    text = (RESOURCES / "golden.ti3").read_text().split("CAL\n")[0]
    for old, new in changes.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


BAD_TI3 = {
    "color_rep": (_ti3_text(**{'"RGB_XYZ"': '"RGB_LAB"'}), 7, "COLOR_REP is 'RGB_LAB'"),
    "device_class": (_ti3_text(**{'"DISPLAY"': '"OUTPUT"'}), 6, "DEVICE_CLASS is 'OUTPUT'"),
    "no_device_class": (_ti3_text(**{'DEVICE_CLASS "DISPLAY"\n': ""}), 1, "missing keyword DEVICE"),
    "no_color_rep": (_ti3_text(**{'COLOR_REP "RGB_XYZ"\n': ""}), 1, "missing keyword COLOR_REP"),
    "no_XYZ_Y": (
        _ti3_text(**{"XYZ_X XYZ_Y": "XYZ_X XYZ_W", "NUMBER_OF_FIELDS 7": "NUMBER_OF_FIELDS 7"}),
        16,
        "lacks field(s) XYZ_Y",
    ),
    "no_RGB_B": (_ti3_text(**{"RGB_B": "RGB_Q"}), 16, "lacks field(s) RGB_B"),
    "nan_reading": (
        _ti3_text(**{" 21.16666667 ": " nan "}),
        24,
        "'nan' in field XYZ_Y (SAMPLE_ID 3)",
    ),
    "inf_reading": (_ti3_text(**{"0.1 0.1041666667": "0.1 inf"}), 23, "(SAMPLE_ID 2)"),
    "rgb_range": (
        _ti3_text(**{"6 50.000000": "6 150.000000"}),
        27,
        "RGB_R is 150, outside [0, 100]",
    ),
    "rgb_negative": (_ti3_text(**{"2 0.000000": "2 -1.000000"}), 23, "RGB_R is -1"),
    "luminance": (_ti3_text(**{'"114 120 130.5"': '"114 120"'}), 11, "three finite numbers"),
    "luminance_zero": (_ti3_text(**{'"114 120 130.5"': '"114 0 130.5"'}), 11, "white Y = 0"),
    "normalized_flag": (_ti3_text(**{'_100 "YES"': '_100 "MAYBE"'}), 12, "'YES' or 'NO'"),
    "not_ti3": (_ti3_text(**{"CTI3\n": "CTI1\n"}), 1, "not a .ti3 file"),
    "no_readings": (
        _ti3_text(**{"NUMBER_OF_SETS 6": "NUMBER_OF_SETS 0"}).split("1 100.000000")[0]
        + "END_DATA\n",
        21,
        "holds no readings",
    ),
    "row_length": (_ti3_text(**{"6 50.000000 ": "6 "}), 27, "row has 6 values"),
}


@pytest.mark.parametrize("text, line, words", BAD_TI3.values(), ids=BAD_TI3.keys())
def test_bad_ti3_names_file_and_line(tmp_path, text, line, words):
    path = tmp_path / "bad.ti3"
    path.write_text(text)
    with pytest.raises(CGATSError) as info:
        read_ti3(path)
    message = str(info.value)
    assert message.startswith(f"{path}: line {line}: "), message
    assert words in message


def test_ti3_normalised_without_luminance(tmp_path):
    path = tmp_path / "rel.ti3"
    path.write_text(_ti3_text(**{'LUMINANCE_XYZ_CDM2 "114 120 130.5"\n': ""}))
    ti3 = read_ti3(path)
    assert ti3.luminance_cd_m2 is None and ti3.normalized
    np.testing.assert_allclose(ti3.XYZ_cd_m2[0], [95, 100, 108.75])  # white Y = 100, as in the file
    np.testing.assert_allclose(ti3.XYZ_relative[0], [0.95, 1, 1.0875])


@pytest.mark.parametrize("flag", ['NORMALIZED_TO_Y_100 "NO"\n', ""])
def test_ti3_absolute_values(tmp_path, flag):
    # dispread -w writes NORMALIZED_TO_Y_100 "NO"; ArgyllCMS reads a missing flag the same way
    path = tmp_path / "abs.ti3"
    path.write_text(_ti3_text(**{'NORMALIZED_TO_Y_100 "YES"\n': flag}))
    ti3 = read_ti3(path)
    assert not ti3.normalized and ti3.luminance_cd_m2 == 120.0
    np.testing.assert_allclose(ti3.XYZ_cd_m2[0], [95, 100, 108.75])
    np.testing.assert_allclose(ti3.XYZ_relative[0], [95 / 120, 100 / 120, 108.75 / 120])


def test_bad_cal_table_in_ti3(tmp_path):
    text = (RESOURCES / "golden.ti3").read_text().replace("0.66666667 0.66666667", "0.66666667 1.5")
    path = tmp_path / "badcal.ti3"
    path.write_text(text)
    with pytest.raises(CGATSError, match=r"line 46: RGB_R is 1.5, outside \[0, 1\]"):
        read_ti3(path)


@pytest.mark.parametrize(
    "RGB, XYZ, kwargs, words",
    [
        (np.ones((2, 3)) * 1.1, np.ones((2, 3)), {}, r"RGB must lie in \[0, 1\]"),
        (np.ones((2, 3)), np.ones((3, 3)), {}, "XYZ_cd_m2 has shape"),
        (np.ones((2, 4)), np.ones((2, 4)), {}, r"RGB must have shape \(N, 3\)"),
        (np.ones((2, 3)), [[1, np.nan, 1], [1, 1, 1]], {}, "NaN or infinite"),
        (np.ones((2, 3)), np.zeros((2, 3)), {}, "white reading has Y = 0"),
        (np.zeros((0, 3)), np.zeros((0, 3)), {}, "no readings"),
        (np.ones((2, 3)), np.ones((2, 3)), {"sample_ids": ["a b", "c"]}, "one word"),
        (np.ones((2, 3)), np.ones((2, 3)), {"sample_ids": ["a"]}, "1 sample ids for 2"),
        (np.ones((1, 3)), np.ones((1, 3)), {"extra_keywords": {"COLOR_REP": "RGB"}}, "set by"),
        (np.ones((1, 3)), np.ones((1, 3)), {"extra_keywords": {"X": 1}}, "text to text"),
    ],
)
def test_write_ti3_refuses_bad_arguments(tmp_path, RGB, XYZ, kwargs, words):
    with pytest.raises(ValueError, match=words):
        write_ti3(tmp_path / "x.ti3", RGB, XYZ, **kwargs)
    assert not (tmp_path / "x.ti3").exists()


def test_write_ti3_overridable_keywords(tmp_path, rng):
    extra = {"DISPLAY_TYPE_REFRESH": "YES", "ORIGINATOR": "bench", **FIXED}
    keywords = read_ti3(
        write_ti3(tmp_path / "o.ti3", *readings(rng), extra_keywords=extra)
    ).keywords
    assert keywords["DISPLAY_TYPE_REFRESH"] == "YES" and keywords["ORIGINATOR"] == "bench"
    assert keywords["CREATED"] == FIXED["CREATED"]
    assert list(keywords)[:3] == ["DESCRIPTOR", "ORIGINATOR", "CREATED"]


# -- .ti1 -----------------------------------------------------------------------


def test_read_golden_ti1():
    ti1 = read_ti1(RESOURCES / "golden.ti1")
    np.testing.assert_allclose(ti1.RGB, GOLDEN_RGB, atol=TOLERANCE_FLOAT)
    assert ti1.expected_XYZ is not None
    np.testing.assert_allclose(ti1.expected_XYZ, GOLDEN_XYZ_cd_m2 / 120.0, rtol=1e-9)
    assert ti1.keywords["APPROX_WHITE_POINT"] == "95.000000 100.000000 108.750000"
    assert ti1.keywords["COLOR_REP"] == "RGB"


def test_ti1_round_trip_without_expected_XYZ(tmp_path, rng):
    RGB = rng.random((30, 3))
    ids = [f"A{i}" for i in range(30)]
    path = write_ti1(tmp_path / "c.ti1", RGB, sample_ids=ids, extra_keywords={"NOTE": "x"})
    ti1 = read_ti1(path)
    np.testing.assert_allclose(ti1.RGB, RGB, atol=5e-9)
    assert ti1.sample_ids == ids and ti1.expected_XYZ is None
    assert "APPROX_WHITE_POINT" not in ti1.keywords and ti1.keywords["NOTE"] == "x"
    assert read_cgats(path)[0].fields == ["SAMPLE_ID", "RGB_R", "RGB_G", "RGB_B"]


@pytest.mark.parametrize(
    "old, new, line, words",
    [
        ('COLOR_REP "RGB"\n', "", 1, "missing keyword COLOR_REP"),
        ('COLOR_REP "RGB"', 'COLOR_REP "CMYK"', 7, "COLOR_REP is 'CMYK'"),
        ("SAMPLE_ID RGB_R", "INDEX RGB_R", 10, "lacks field(s) SAMPLE_ID"),
        ("XYZ_Z", "LAB_B", 10, "lacks field(s) XYZ_Z"),
        ("CTI1\n", "CTI3\n", 1, "not a .ti1 file"),
        ("3 100.000000", "3 100.5", 18, "RGB_R is 100.5"),
    ],
)
def test_bad_ti1(tmp_path, old, new, line, words):
    path = tmp_path / "bad.ti1"
    path.write_text((RESOURCES / "golden.ti1").read_text().replace(old, new))
    with pytest.raises(CGATSError) as info:
        read_ti1(path)
    assert str(info.value).startswith(f"{path}: line {line}: ") and words in str(info.value)


def test_write_ti1_refuses_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        write_ti1(tmp_path / "x.ti1", [[0, 0, -0.1]])
    with pytest.raises(ValueError, match="expected_XYZ has shape"):
        write_ti1(tmp_path / "x.ti1", np.ones((2, 3)), expected_XYZ=np.ones((3, 3)))
    with pytest.raises(ValueError, match="set by the writer"):
        write_ti1(tmp_path / "x.ti1", np.ones((2, 3)), extra_keywords={"COLOR_REP": "RGB"})


# -- .cal -----------------------------------------------------------------------


def test_cal_round_trip(tmp_path):
    curves = np.column_stack([np.linspace(0, 1, 256) ** g for g in (1 / 1.1, 1.0, 1.05)])
    extra = {"TARGET_GAMMA": "2.2", "TARGET_WHITE_XYZ": "95 100 108"}
    cal = read_cal(write_cal(tmp_path / "c.cal", curves, extra_keywords=extra))
    np.testing.assert_allclose(cal.curves, curves, atol=5e-9)
    np.testing.assert_allclose(cal.RGB_input, np.linspace(0, 1, 256), atol=5e-9)
    assert cal.keywords["TARGET_GAMMA"] == "2.2"
    assert cal.keywords["DEVICE_CLASS"] == "DISPLAY" and cal.keywords["COLOR_REP"] == "RGB"
    assert cal.keywords["VIDEO_LUT_CALIBRATION_POSSIBLE"] == "YES"


def test_cal_with_explicit_inputs(tmp_path):
    table = np.array([[0, 0, 0, 0], [0.2, 0.1, 0.2, 0.3], [1, 1, 0.9, 0.8]])
    cal = read_cal(write_cal(tmp_path / "c.cal", table))
    np.testing.assert_allclose(cal.RGB_input, table[:, 0])
    np.testing.assert_allclose(cal.curves, table[:, 1:])


def test_read_golden_cal():
    cal = read_cal(RESOURCES / "golden.cal")
    assert cal.curves.shape == (5, 3) and cal.keywords["TV_OUTPUT_ENCODING"] == "NO"
    np.testing.assert_allclose(cal.curves[1], [0.25, 0.25**0.9, 0.25**1.1], atol=5e-9)


@pytest.mark.parametrize(
    "old, new, line, words",
    [
        ("0.50000000 0.50000000", "0.10000000 0.50000000", 20, "RGB_I does not increase"),
        ("0.75000000 0.75000000", "0.75000000 1.75000000", 21, "outside [0, 1]"),
        ('COLOR_REP "RGB"', 'COLOR_REP "CMYK"', 7, "COLOR_REP is 'CMYK'"),
        ('DEVICE_CLASS "DISPLAY"', 'DEVICE_CLASS "OUTPUT"', 6, "DEVICE_CLASS is 'OUTPUT'"),
        ("RGB_I RGB_R", "RGB_X RGB_R", 12, "lacks field(s) RGB_I"),
        ("CAL\n", "CTI3\n", 1, "not a .cal file"),
    ],
)
def test_bad_cal(tmp_path, old, new, line, words):
    path = tmp_path / "bad.cal"
    path.write_text((RESOURCES / "golden.cal").read_text().replace(old, new))
    with pytest.raises(CGATSError) as info:
        read_cal(path)
    assert str(info.value).startswith(f"{path}: line {line}: ") and words in str(info.value)


def test_write_cal_refuses_bad_curves(tmp_path):
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        write_cal(tmp_path / "c.cal", np.full((4, 3), 1.5))
    with pytest.raises(ValueError, match="at least 2"):
        write_cal(tmp_path / "c.cal", np.ones((1, 3)))
    with pytest.raises(ValueError, match="must increase"):
        write_cal(tmp_path / "c.cal", [[0, 0, 0, 0], [0, 1, 1, 1]])


# -- journal --------------------------------------------------------------------


def _journal_readings(rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
    RGB, XYZ = readings(rng, max(count, 2))
    return RGB[:count], XYZ[:count]


def test_journal_survives_a_crash_and_resumes(tmp_path, rng):
    RGB, XYZ = _journal_readings(rng, 10)
    path = tmp_path / "run.journal.ti3"
    plan = json.dumps({"plan": "abc", "patches": 10})
    journal = Ti3Journal.create(
        path, instrument="sim", description="journal", extra_keywords={"TRISTIM_PLAN": plan}
    )
    for i in range(10):
        journal.append(str(i + 1), RGB[i], XYZ[i])
    journal.close()  # the process dies: no finish()

    # the crash cut the last line mid-way
    data = path.read_bytes()
    last_line_start = data.rstrip(b"\n").rfind(b"\n") + 1
    path.write_bytes(data[: last_line_start + (len(data) - last_line_start) // 2])

    partial = read_ti3(path, allow_incomplete=True)
    assert len(partial.sample_ids) == 9 and partial.dropped_lines == 1 and not partial.complete
    np.testing.assert_allclose(partial.XYZ_cd_m2, XYZ[:9], rtol=1e-9)
    assert not partial.normalized
    assert partial.luminance_cd_m2 == pytest.approx(XYZ[0, 1], rel=1e-9)
    assert json.loads(partial.keywords["TRISTIM_PLAN"]) == json.loads(plan)
    with pytest.raises(CGATSError, match=rf"{path.name}: line \d+: row has \d values"):
        read_ti3(path)

    with Ti3Journal.open_existing(path) as journal:
        assert len(journal) == 9
        journal.append("10", RGB[9], XYZ[9])
        assert len(journal) == 10
    resumed = read_ti3(path, allow_incomplete=True)
    assert resumed.sample_ids == [str(i + 1) for i in range(10)] and resumed.dropped_lines == 0
    np.testing.assert_allclose(resumed.RGB, RGB, atol=5e-9)
    np.testing.assert_allclose(resumed.XYZ_cd_m2, XYZ, rtol=1e-9)


def test_journal_lines_are_durable_before_append_returns(tmp_path, rng, monkeypatch):
    synced: list[int] = []
    real_fsync = os.fsync

    def spy(fd: int) -> None:
        synced.append(fd)
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", spy)
    RGB, XYZ = _journal_readings(rng, 3)
    with Ti3Journal.create(tmp_path / "j.ti3", instrument="sim", description="d") as journal:
        before = len(synced)
        for i in range(3):
            journal.append(str(i), RGB[i], XYZ[i])
            # visible to another reader without closing, and fsynced each time
            assert len(read_ti3(journal.path, allow_incomplete=True).sample_ids) == i + 1
            assert len(synced) == before + i + 1


def test_journal_finish_makes_a_complete_absolute_ti3(tmp_path, rng):
    RGB, XYZ = _journal_readings(rng, 12)
    path = tmp_path / "f.ti3"
    with Ti3Journal.create(
        path, instrument="sim", description="d", extra_keywords={"TRISTIM_PLAN": "p"}
    ) as journal:
        for i in range(12):
            journal.append(str(i + 1), RGB[i], XYZ[i])
        before = read_ti3(path, allow_incomplete=True)
        assert journal.finish() == path
        assert journal.closed
    journal.close()  # idempotent
    ti3 = read_ti3(path)  # strict: NUMBER_OF_SETS and END_DATA present
    assert ti3.complete and not ti3.normalized
    np.testing.assert_array_equal(ti3.XYZ_cd_m2, before.XYZ_cd_m2)  # text kept as is
    assert ti3.keywords["TRISTIM_PLAN"] == "p"
    assert ti3.keywords["NORMALIZED_TO_Y_100"] == "NO"
    np.testing.assert_allclose(
        [float(v) for v in ti3.keywords["LUMINANCE_XYZ_CDM2"].split()], XYZ[0], rtol=1e-9
    )
    with pytest.raises(CGATSError, match="already end with END_DATA"):
        Ti3Journal.open_existing(path)


def test_journal_header_only_and_reopen(tmp_path):
    path = tmp_path / "empty.ti3"
    Ti3Journal.create(path, instrument="sim", description="d").close()
    empty = read_ti3(path, allow_incomplete=True)
    assert empty.sample_ids == [] and empty.luminance_cd_m2 is None
    assert empty.XYZ_relative.shape == (0, 3)
    # a crash inside the BEGIN_DATA line's newline: reopening adds it back
    path.write_bytes(path.read_bytes().rstrip(b"\n"))
    with Ti3Journal.open_existing(path) as journal:
        journal.append("1", [1, 1, 1], [90, 100, 110])
    assert read_ti3(path, allow_incomplete=True).sample_ids == ["1"]


def test_journal_with_trailing_nul_bytes(tmp_path):
    path = tmp_path / "nul.ti3"
    with Ti3Journal.create(path, instrument="sim", description="d") as journal:
        journal.append("1", [1, 1, 1], [90, 100, 110])
        journal.append("2", [0, 0, 0], [0.1, 0.1, 0.1])
    with path.open("ab") as handle:
        handle.write(b"3 50.0\x00\x00" + b"\x00" * 4000)
    with Ti3Journal.open_existing(path) as journal:
        journal.append("3", [0.5, 0.5, 0.5], [20, 21, 22])
    assert read_ti3(path, allow_incomplete=True).sample_ids == ["1", "2", "3"]
    assert b"\x00" not in path.read_bytes()


def test_journal_refusals(tmp_path, rng):
    path = tmp_path / "j.ti3"
    journal = Ti3Journal.create(path, instrument="sim", description="d")
    with pytest.raises(FileExistsError):
        Ti3Journal.create(path, instrument="sim", description="d")
    with pytest.raises(ValueError, match="one word"):
        journal.append("two words", [1, 1, 1], [1, 1, 1])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        journal.append("1", [2, 1, 1], [1, 1, 1])
    with pytest.raises(ValueError, match="NaN"):
        journal.append("1", [1, 1, 1], [1, np.nan, 1])
    with pytest.raises(ValueError, match="no readings"):
        journal.finish()
    journal.close()
    with pytest.raises(ValueError, match="closed"):
        journal.append("1", [1, 1, 1], [1, 1, 1])
    assert read_ti3(path, allow_incomplete=True).sample_ids == []
    with pytest.raises(ValueError, match="set by the writer"):
        Ti3Journal.create(
            tmp_path / "k.ti3",
            instrument="sim",
            description="d",
            extra_keywords={"NORMALIZED_TO_Y_100": "YES"},
        )
    with pytest.raises(CGATSError, match='NORMALIZED_TO_Y_100 is "YES"'):
        Ti3Journal.open_existing(write_ti3(tmp_path / "n.ti3", *readings(rng)))
    with pytest.raises(CGATSError, match="not a CGATS file"):
        (tmp_path / "bogus.ti3").write_text("this is not CGATS\n")
        Ti3Journal.open_existing(tmp_path / "bogus.ti3")


def test_journal_of_black_only_has_no_relative_scale(tmp_path):
    path = tmp_path / "black.ti3"
    with Ti3Journal.create(path, instrument="sim", description="d") as journal:
        journal.append("1", [0, 0, 0], [0, 0, 0])
    ti3 = read_ti3(path, allow_incomplete=True)
    assert ti3.luminance_cd_m2 is None and not ti3.normalized
    with pytest.raises(ValueError, match="no relative scale"):
        _ = ti3.XYZ_relative
