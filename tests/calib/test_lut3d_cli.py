"""``calib lut3d`` on the command line: the file, its summary, and one-line refusals."""

from __future__ import annotations

import json
from pathlib import Path

import colour
import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.lut3d import LUT3DSpec, build_lut3d
from calib.specs import run_specs
from profiles.icc import read_profile, write_profile
from tests.helpers import run_calib, run_calib_in_process

SMALL_PLAN = {"patches": 8, "verify": 4, "grey_steps": 5, "ramp_steps": 4, "settle_time_s": 0.1}


@pytest.fixture(scope="module")
def profile(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A matrix profile of the simulated IPS display, made once."""
    output = tmp_path_factory.mktemp("lut3d_cli") / "ips.icc"
    run_calibration(run_specs(output=output, preset="ips", model="matrix-gog", **SMALL_PLAN))
    return output


def test_the_cube_is_read_back_by_colour_science(profile, tmp_path):
    out = tmp_path / "rec709.cube"
    result = run_calib_in_process("lut3d", str(profile), "-o", str(out), "--size", "17", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["size"] == 17 and summary["entries"] == 17**3
    assert summary["source"] == "rec709" and summary["tone"] == "BT.1886"
    assert 0.0 < summary["out_of_gamut_share"] < 0.5 and summary["output"] == str(out)
    read = colour.io.read_LUT(str(out))  # an independent reader
    assert isinstance(read, colour.LUT3D) and read.size == 17
    built = build_lut3d(LUT3DSpec(profile, size=17))
    np.testing.assert_allclose(read.table, built.table, atol=1e-6)
    assert "rec709" in read.name


def test_text_report_and_options(profile, tmp_path):
    out = tmp_path / "p3.cube"
    result = run_calib_in_process(
        "lut3d", str(profile), "-o", str(out), "--source", "display-p3", "--tone", "gamma:2.2",
        "--gamut", "compress", "--size", "9", "--white", "source",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "display-p3, tone gamma 2.2" in result.stdout and "compress" in result.stdout
    assert colour.io.read_LUT(str(out)).size == 9


def test_the_command_runs_as_a_user_runs_it(profile, tmp_path):
    out = tmp_path / "pq.cube"
    result = run_calib(
        "lut3d", str(profile), "-o", str(out), "--source", "rec2020", "--tone", "pq:rolloff",
        "--size", "17", "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["tone"] == "PQ (ST 2084), BT.2390 roll-off"
    table = colour.io.read_LUT(str(out)).table
    assert np.all(np.diff(table[:, 0, 0, 0]) >= -1e-9)  # red ramp rises


def _refusals(profile: Path, folder: Path) -> list[tuple[list[str], str]]:
    singular = read_profile(profile)
    singular.tags["gXYZ"] = singular.tags["rXYZ"]
    write_profile(singular, folder / "singular.icc")
    grey = read_profile(profile)
    grey.colour_space = "GRAY"
    write_profile(grey, folder / "grey.icc")
    cmyk = read_profile(profile)
    cmyk.colour_space = "CMYK"
    write_profile(cmyk, folder / "cmyk.icc")
    out = str(folder / "x.cube")
    p = str(profile)
    return [
        ([p, "-o", out, "--source", str(folder / "cmyk.icc")], "'CMYK', not RGB"),
        ([p, "-o", out, "--source", str(folder / "grey.icc")], "'GRAY', not RGB"),
        ([p, "-o", out, "--size", "200"], "--size 200: size 200 is over the maximum 129"),
        ([str(folder / "singular.icc"), "-o", out], "cannot be inverted"),
        ([str(folder / "grey.icc"), "-o", out], "grey.icc: colour space 'GRAY', not RGB"),
        ([p, "-o", out, "--source", p, "--tone", "bt1886"], "leave --tone out"),
        ([p, "-o", out, "--tone", "hlg"], "--tone hlg: not a tone curve"),
        ([p, "-o", out, "--source", "prophoto"], "--source prophoto: no such profile"),
        ([p, "-o", str(folder / "x.lut")], "no 3-D LUT format has this extension"),
        ([p, "-o", str(folder / "x.txt"), "--size", "33"], "--size 33: eecolor holds grid sizes"),
        ([str(folder / "none.icc"), "-o", out], "none.icc: no such profile"),
    ]


def test_bad_input_is_refused_in_one_line(profile, tmp_path):
    for args, message in _refusals(profile, tmp_path):
        result = run_calib_in_process("lut3d", *args)
        assert result.returncode == 1, (args, result.stdout, result.stderr)
        assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr, args
        assert result.stderr.startswith("calib: error: ") and message in result.stderr, (
            args,
            result.stderr,
        )
    assert not (tmp_path / "x.cube").exists()
