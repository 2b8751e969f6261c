"""``calib verify`` against the simulator: profile accuracy, reference spaces, vcgt, CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.errors import CalibError
from calib.specs import DeviceSpec, run_specs
from calib.verification.run import VerifySpec, verify_profile
from profiles.argyll import read_ti3
from tests.helpers import run_calib

#: A small fixed plan: enough for a matrix profile, quick to measure and fit.
SMALL_PLAN = {"patches": 8, "verify": 4, "grey_steps": 5, "ramp_steps": 4, "settle_time_s": 0.1}


def _profile(root: Path, preset: str) -> Path:
    output = root / f"{preset}.icc"
    run_calibration(run_specs(output=output, preset=preset, model="matrix-gog", **SMALL_PLAN))
    return output


@pytest.fixture(scope="module")
def profiles(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One profile, of the wide display, made once (a calibration takes seconds)."""
    return {"wide": _profile(tmp_path_factory.mktemp("verify"), "wide")}


def _devices(preset: str) -> DeviceSpec:
    return DeviceSpec(preset=preset, settle_time_s=0.1)


def test_verify_against_the_profile_on_the_display_it_was_made_on(profiles, tmp_path):
    output = tmp_path / "v.ti3"
    spec = VerifySpec(profiles["wide"], chart="extended", formulas=("2000", "94"), output=output)
    report = verify_profile(spec, _devices("wide"))
    assert len(report.patches) == 51
    stats = report.figures.delta_E["2000"]
    assert 0.05 < stats["mean"] < 1.0 and stats["max"] < 3.0  # fitted on other patches
    assert set(report.patches[0].delta_E) == {"2000", "94", "76"}
    assert report.figures.white_delta_E2000 < 1.0
    assert report.figures.gamma is not None and 2.0 < report.figures.gamma["at_50"] < 2.5
    assert report.figures.contrast is not None and report.figures.contrast > 100
    assert report.criteria is not None and report.criteria.preset == "displaycal"
    ti3 = read_ti3(output)  # journalled: every patch, finished
    assert len(ti3.RGB) == 51
    assert report.to_json()["figures"]["delta_E"]["2000"]["count"] == 51


def test_a_profile_of_another_display_fails(profiles, tmp_path):
    spec = VerifySpec(profiles["wide"], chart="colorchecker", output=tmp_path / "o.ti3")
    report = verify_profile(spec, _devices("ips"))
    assert report.figures.delta_E["2000"]["mean"] > 2.0
    assert report.passed is False


def test_srgb_content_on_the_wide_display_flags_what_it_cannot_show(profiles, tmp_path):
    spec = VerifySpec(profiles["wide"], chart="extended", against="srgb", output=tmp_path / "s.ti3")
    report = verify_profile(spec, _devices("wide"))
    flagged = {row.name for row in report.patches if row.out_of_gamut}
    # the wide panel's blue primary (0.151, 0.058) is less saturated than sRGB's (0.15, 0.06)
    assert "blue 100 %" in flagged and "green 100 %" not in flagged
    assert report.figures.out_of_gamut == len(flagged) < 8
    by_name = {row.name: row for row in report.patches}
    green = by_name["green 100 %"]
    # sRGB green is inside the wide gamut: about (0.46, 0.99, 0.30) there, as in Display P3
    assert green.RGB_sent[0] > 0.3 and green.RGB_sent[1] < 0.999 and green.RGB_sent[2] > 0.1
    assert by_name["grey 50 %"].delta_E["2000"] < 1.5
    assert report.figures.delta_E["2000"]["mean"] < 1.5


def test_the_profiles_vcgt_is_applied_while_measuring(profiles, tmp_path):
    from profiles.icc import read_profile, write_profile
    from profiles.icc.vcgt import VideoCardGamma

    x = np.linspace(0.0, 1.0, 256)
    profile = read_profile(profiles["wide"])
    profile.tags["vcgt"] = VideoCardGamma(np.stack([0.85 * x, x, x], axis=1))
    tinted = write_profile(profile, tmp_path / "tinted.icc")
    plain = verify_profile(
        VerifySpec(profiles["wide"], chart="greys", output=tmp_path / "a.ti3"), _devices("wide")
    )
    through = verify_profile(
        VerifySpec(tinted, chart="greys", output=tmp_path / "b.ti3"), _devices("wide")
    )
    assert plain.figures.white_delta_E2000 < 1.0
    assert through.figures.white_delta_E2000 > 3.0  # red at 85 %: a cyan white
    assert any("vcgt" in note for note in through.notes)


def test_bad_input_is_one_line(profiles, tmp_path):
    not_a_profile = tmp_path / "x.icc"
    not_a_profile.write_bytes(b"nothing")
    for spec, message in (
        (VerifySpec(not_a_profile), "x.icc"),
        (VerifySpec(tmp_path / "none.icc"), "no such profile"),
        (VerifySpec(profiles["wide"], chart="random:0"), "random:N"),
        (VerifySpec(profiles["wide"], against="prophoto"), "--against"),
    ):
        with pytest.raises((CalibError, ValueError), match=message):
            verify_profile(spec, _devices("wide"))


def test_cli_json_and_html(profiles, tmp_path):
    result = run_calib(
        "verify",
        str(profiles["wide"]),
        "--display",
        "wide",
        "--settle",
        "0.1",
        "--chart",
        "random:30",
        "--against",
        "display-p3",
        "--criteria",
        "iso14861",
        "--delta-e",
        "76",
        "--html",
        "r.html",
        "-o",
        "r.ti3",
        "--json",
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["against"] == "display-p3" and len(report["patches"]) == 30
    assert report["criteria"]["preset"] == "iso14861"
    assert report["delta_E_formulas"] == ["2000", "76"]
    assert isinstance(report["passed"], bool)
    assert (tmp_path / "r.html").read_text().startswith("<!DOCTYPE html>")
    assert len(read_ti3(tmp_path / "r.ti3").RGB) == 30
    bad = run_calib("verify", str(profiles["wide"]), "--chart", "nope", cwd=tmp_path)
    assert bad.returncode == 1 and bad.stderr.count("\n") == 1
    assert "unknown chart 'nope'" in bad.stderr
