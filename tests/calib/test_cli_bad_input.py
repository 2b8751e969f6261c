"""Bad input gets one line that names the file and the fault, and a non-zero exit.

The refusals run in this process (tests.helpers.run_calib_in_process); ``--debug`` and the
bytes that are not UTF-8 (which reach the command through the child's argv) in a child.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import run_calib, run_calib_in_process

GOOD_TI3 = """CTI3

DESCRIPTOR "test"
DEVICE_CLASS "DISPLAY"
COLOR_REP "RGB_XYZ"
NORMALIZED_TO_Y_100 "YES"
LUMINANCE_XYZ_CDM2 "95.0 100.0 108.9"

NUMBER_OF_FIELDS 7
BEGIN_DATA_FORMAT
SAMPLE_ID RGB_R RGB_G RGB_B XYZ_X XYZ_Y XYZ_Z
END_DATA_FORMAT

NUMBER_OF_SETS 3
BEGIN_DATA
1 100 100 100 95.0 100.0 108.9
2 0 0 0 0.1 0.1 0.1
3 50 50 50 20.0 21.0 23.0
END_DATA
"""


MISSING_XYZ_Z = (
    GOOD_TI3.replace(" XYZ_Z\n", "\n")
    .replace("NUMBER_OF_FIELDS 7", "NUMBER_OF_FIELDS 6")
    .replace(" 108.9\n", "\n")
    .replace(" 0.1 0.1 0.1", " 0.1 0.1")
    .replace(" 23.0\n", "\n")
)


def assert_one_line_error(result, *needles):
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


@pytest.mark.parametrize(
    "name, text, needles",
    [
        ("missing-field.ti3", MISSING_XYZ_Z, ["XYZ_Z"]),
        ("nan.ti3", GOOD_TI3.replace("20.0 21.0 23.0", "20.0 nan 23.0"), ["SAMPLE_ID", "3"]),
        ("garbage.ti3", "\x00\x01 not cgats at all", []),
        ("printer.ti3", GOOD_TI3.replace('"DISPLAY"', '"OUTPUT"'), ["DISPLAY"]),
        ("few.ti3", GOOD_TI3, ["too few"]),
    ],
)
def test_profile_rejects_a_bad_measurement_file(tmp_path, name, text, needles):
    (tmp_path / name).write_text(text)
    result = run_calib_in_process("profile", name, "-o", "out.icc", cwd=tmp_path)
    assert_one_line_error(result, name, *needles)
    assert not (tmp_path / "out.icc").exists()


def test_unknown_model_name_is_one_line(tmp_path):
    (tmp_path / "m.ti3").write_text(GOOD_TI3)
    result = run_calib_in_process("profile", "m.ti3", "--model", "lut-of-doom", cwd=tmp_path)
    assert_one_line_error(result, "--model", "lut-of-doom")


def test_gamut_of_a_file_that_is_not_a_profile(tmp_path):
    (tmp_path / "fake.icc").write_bytes(b"GIF89a" + bytes(200))
    result = run_calib_in_process("gamut", "fake.icc", cwd=tmp_path)
    assert_one_line_error(result, "fake.icc")


def test_debug_shows_the_traceback(tmp_path):
    (tmp_path / "fake.icc").write_bytes(b"GIF89a" + bytes(200))
    result = run_calib("--debug", "info", "fake.icc", cwd=tmp_path)
    assert result.returncode != 0
    assert "Traceback" in result.stderr


def test_an_empty_chart_is_refused_before_anything_is_opened_or_written(tmp_path):
    from profiles.argyll import write_ti1

    write_ti1(tmp_path / "empty.ti1", np.zeros((0, 3)))
    result = run_calib_in_process("measure", "empty.ti1", "-o", "e.ti3", cwd=tmp_path)
    assert_one_line_error(result, "empty.ti1", "no patches")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.ti1"]  # no journal left


def test_the_dry_run_of_a_big_chart_is_estimated_from_a_sample(tmp_path):
    import re

    from calib.dry_run import EXACT_TRIAL_MAX_PATCHES
    from profiles.argyll import write_ti1

    count = 3 * EXACT_TRIAL_MAX_PATCHES
    write_ti1(tmp_path / "big.ti1", np.random.default_rng(1).random((count, 3)))
    result = run_calib_in_process("measure", "big.ti1", "--dry-run", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    found = re.search(r"about (\d+) s of measuring for (\d+) patches: (\d+) of them", result.stdout)
    assert found, result.stdout
    total_s, patches, sampled = (int(v) for v in found.groups())
    assert (patches, sampled) == (count, EXACT_TRIAL_MAX_PATCHES)
    # The simulated ips display: a reading and a settle wait cost 0.3 to 2 s per patch.
    assert 0.3 * count < total_s < 2.0 * count
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.ti1"]


def test_a_description_or_file_name_that_is_not_utf8_is_read_as_latin1(tmp_path):
    """Bytes that are not UTF-8 (a Latin-1 terminal) reach the profile as text, not a crash."""
    from profiles.icc import read_profile

    latin1 = "caf\udce9"  # the byte 0xE9 as Python hands it over (PEP 383)
    result = run_calib(
        "calibrate", "--patches", "8", "--verify", "0", "--settle", "0.1", "-o", "d.icc",
        "--description", latin1, cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert read_profile(tmp_path / "d.icc").description == "café"
    result = run_calib("profile", "d.ti3", "-o", f"{latin1}.icc", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert read_profile(tmp_path / f"{latin1}.icc").description == "café"
