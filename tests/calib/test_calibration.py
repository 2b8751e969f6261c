"""calib calibrate calibrates: targets, curves, refinement, outputs, resume."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
from pathlib import Path

import colour
import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.calibration.curves import levels_kept, white_direction
from calib.calibration.targets import parse_target, parse_tone, parse_white, tone_Y_cd_m2
from calib.colorimetry import XYZ_to_Lab_relative, delta_E2000
from calib.devices import Devices
from calib.errors import CalibError
from calib.specs import run_specs
from drivers.sim import make_simulation
from profiles.argyll.cal import read_cal
from profiles.icc import read_profile
from tests.helpers import run_calib

QUIET = {"noise_fraction": 0.0, "noise_floor_cd_m2": 0.0}
SMALL = {"patches": 8, "verify": 4, "ramp_steps": 3, "grey_steps": 3, "settle_time_s": 1.0}


# -- targets ------------------------------------------------------------------------------


def test_named_and_cct_whites_are_the_cie_chromaticities() -> None:
    assert parse_white("D65").xy == (0.3127, 0.3290)
    assert parse_white("d50").xy == (0.3457, 0.3585)
    daylight = colour.temperature.CCT_to_xy_CIE_D(5000)
    assert parse_white("5000K").xy == pytest.approx(tuple(daylight))
    planck = colour.temperature.CCT_to_xy_Kang2002(3200)
    assert parse_white("3200K:planckian").xy == pytest.approx(tuple(planck))
    assert parse_white("0.3,0.31").xy == (0.3, 0.31)
    assert parse_white("native").native


@pytest.mark.parametrize(
    ("white", "tone", "luminance", "black", "message"),
    [
        ("0.9,0.9", "gamma:2.2", "native", 1.0, "--white 0.9,0.9: x + y must be below 1"),
        ("0.02,0.9", "gamma:2.2", "native", 1.0, "outside the spectral locus"),
        ("2000K", "gamma:2.2", "native", 1.0, "daylight CCT must be 4000..25000 K"),
        ("purple", "gamma:2.2", "native", 1.0, "--white purple: not a white"),
        ("D65", "gamma:0", "native", 1.0, "--tone gamma:0: the exponent must be 0.5..5"),
        ("D65", "gamma:x", "native", 1.0, "--tone gamma:x: the exponent"),
        ("D65", "pq", "native", 1.0, "--tone pq: not a tone curve"),
        ("D65", "srgb", "-5", 1.0, "--luminance -5: must be above 0"),
        ("D65", "srgb", "bright", 1.0, "--luminance bright: give native"),
        ("D65", "srgb", "native", 1.5, "--black-output 1.5: must be 0..1"),
    ],
)
def test_a_target_that_makes_no_sense_is_refused(white, tone, luminance, black, message) -> None:
    with pytest.raises(CalibError, match=re.escape(message)):
        parse_target(white, luminance, tone, black)


def test_tone_curves_follow_their_formulas() -> None:
    v = np.linspace(0.0, 1.0, 11)
    Lw, Lb = 120.0, 0.3

    def Y(tone: str, f: float = 1.0) -> np.ndarray:
        return tone_Y_cd_m2(parse_tone(tone), v, white_cd_m2=Lw, black_cd_m2=Lb, black_output=f)

    # gamma:G with the black offset on the output (dispcal -G G -f1)
    assert Y("gamma:2.2") == pytest.approx(Lb + (Lw - Lb) * v**2.2)
    # ITU-R BT.1886: L = a·max(V + b, 0)^2.4 with the measured white and black
    a = (Lw ** (1 / 2.4) - Lb ** (1 / 2.4)) ** 2.4
    b = Lb ** (1 / 2.4) / (Lw ** (1 / 2.4) - Lb ** (1 / 2.4))
    assert Y("bt1886") == pytest.approx(a * (v + b) ** 2.4)
    # gamma:2.4 with all of the offset on the input is BT.1886
    assert Y("gamma:2.4", 0.0) == pytest.approx(Y("bt1886"))
    # advertised: the ideal power's output at 50 % input (dispcal -g)
    half = tone_Y_cd_m2(
        parse_tone("gamma-advertised:2.2"), [0.5], white_cd_m2=Lw, black_cd_m2=Lb, black_output=1
    )
    assert half[0] == pytest.approx(Lw * 0.5**2.2)
    # sRGB and L* with no black are the IEC 61966-2-1 and CIE curves
    zero = {"white_cd_m2": 100.0, "black_cd_m2": 0.0, "black_output": 1.0}
    srgb = tone_Y_cd_m2(parse_tone("srgb"), v, **zero)
    assert srgb == pytest.approx(100 * colour.models.eotf_sRGB(v))
    lstar = tone_Y_cd_m2(parse_tone("lstar"), [0.5], **zero)
    assert colour.colorimetry.lightness_CIE1976(lstar[0]) == pytest.approx(50.0)
    for tone in ("gamma:2.2", "srgb", "lstar", "bt1886"):
        assert Y(tone)[0] == pytest.approx(Lb) and Y(tone)[-1] == pytest.approx(Lw)


def test_a_bad_target_stops_the_command_before_anything_is_measured(tmp_path: Path) -> None:
    result = run_calib("calibrate", "-o", "x.icc", "--white", "0.9,0.9", cwd=tmp_path)
    assert result.returncode != 0
    assert result.stderr.strip().splitlines() == [
        "calib: error: --white 0.9,0.9: x + y must be below 1 (a chromaticity)"
    ]
    assert not list(tmp_path.iterdir())  # no journal: nothing was measured


@pytest.mark.parametrize(
    ("budget", "hue", "first_pass"), [(0, 0.0, 17), (16, 0.0, 17), (16, 0.5, 17), (16, -1.0, 17)]
)
def test_a_budget_under_one_refinement_pass_is_refused(budget, hue, first_pass) -> None:
    from calib.specs import CalibrationSpec

    spec = CalibrationSpec(calibration=True, calibration_budget=budget, black_hue=hue)
    with pytest.raises(
        CalibError, match=rf"--calibration-budget {budget}: .* {first_pass} or more"
    ):
        spec.check()
    CalibrationSpec(True, calibration_budget=first_pass, black_hue=hue).check()  # one pass


def test_a_budget_of_0_stops_the_command_in_one_line(tmp_path: Path) -> None:
    result = run_calib("calibrate", "-o", "x.icc", "--calibration-budget", "0", cwd=tmp_path)
    assert result.returncode != 0
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("calib: error: --calibration-budget 0: a refinement pass reads 17")
    assert not list(tmp_path.iterdir())  # refused before anything was measured


def test_an_output_in_a_folder_that_does_not_exist_is_one_line(tmp_path: Path) -> None:
    result = run_calib("calibrate", "-o", "nowhere/x.icc", cwd=tmp_path)
    assert result.returncode != 0
    assert result.stderr.strip().splitlines() == [
        "calib: error: nowhere/x.journal.ti3: cannot write the journal: "
        "the folder nowhere does not exist"
    ]


# -- a whole calibration on the simulator -------------------------------------------------


def _calibrated(tmp_path: Path, preset: str, **target: object):
    display, meter, generator = make_simulation(preset, seed=3, colorimeter_kwargs=QUIET)
    devices = Devices(generator, meter, display.clock)
    specs = run_specs(
        output=tmp_path / f"{preset}.icc", preset=preset, calibration=True, **SMALL, **target
    )
    return display, run_calibration(specs, devices=devices)


def _truth(display, curves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.arange(256) / 255
    display.load_video_lut(curves)
    XYZ = display.XYZ_cd_m2(np.repeat(v[:, None], 3, axis=1))
    display.load_video_lut(None)
    return v, XYZ


@pytest.mark.parametrize(
    ("preset", "tone"), [("ips", "gamma:2.2"), ("wide", "bt1886"), ("woled", "gamma:2.2")]
)
def test_the_curves_bring_the_true_display_to_the_target(tmp_path: Path, preset, tone) -> None:
    display, report = _calibrated(tmp_path, preset, white="0.3127,0.3290", tone=tone)
    calibration = report.calibration
    assert calibration is not None
    resolved = calibration.resolved
    v, XYZ = _truth(display, calibration.curves)
    target_white = white_direction(resolved.white_xy) * XYZ[-1, 1]
    Lab = XYZ_to_Lab_relative(XYZ, target_white)
    assert float(delta_E2000(Lab[-1], [100.0, 0.0, 0.0])) < 0.3  # the white
    bright = XYZ[:, 1] >= 0.01 * XYZ[-1, 1]
    assert np.hypot(Lab[bright, 1], Lab[bright, 2]).mean() < 0.3  # grey balance
    black = XYZ[0, 1]
    aimed = tone_Y_cd_m2(
        parse_tone(tone), v, white_cd_m2=XYZ[-1, 1], black_cd_m2=black, black_output=1.0
    )
    tone_dE = delta_E2000(
        Lab, XYZ_to_Lab_relative(aimed[:, None] * white_direction(resolved.white_xy), target_white)
    )
    assert tone_dE[bright].mean() < 0.4
    assert min(levels_kept(calibration.curves)) >= 225
    # the white keeps the display's measured peak (a WOLED's greys are brighter than its
    # primaries add up to: the model alone put its white 13 % too dim)
    native_white = display.XYZ_cd_m2(np.ones(3))[1]
    assert XYZ[-1, 1] >= 0.97 * native_white or resolved.white_xy != (0.3127, 0.3290)
    assert calibration.readings["characterisation"] == 16
    assert 0 < calibration.readings["refinement"] <= 31


class _ToeModel:
    """A display model dark below a toe (code values under 0.035 show only its black)."""

    black = np.array([0.16, 0.15, 0.29])
    matrix = np.array([[41.2, 35.8, 18.0], [21.3, 71.5, 7.2], [1.9, 11.9, 95.0]])

    def XYZ_cd_m2(self, RGB):
        drive = np.maximum(np.asarray(RGB, dtype=np.float64) - 0.035, 0.0) / 0.965
        return self.black + drive**2.2 @ self.matrix.T

    @property
    def white_XYZ_cd_m2(self):
        return self.XYZ_cd_m2(np.ones(3))


def test_the_curves_reach_the_greys_just_above_a_toe() -> None:
    from calib.calibration.curves import curves_for

    model = _ToeModel()
    v = np.linspace(0.0, 1.0, 256)
    XYZ = model.XYZ_cd_m2(np.repeat((0.035 + 0.965 * v**1.1)[:, None], 3, axis=1))
    XYZ[0] = model.black
    curves = curves_for(model, XYZ, native_black=True)
    assert np.all(curves[0] == 0.0)
    # each grey above black is met, those under the first tenth too: where the model is
    # flat at an input, the inverse starts again from mid grey (started at the input
    # itself, it stayed there, in the toe)
    shown = model.XYZ_cd_m2(curves)
    assert np.max(np.abs(shown - XYZ)) < 2e-5 * model.white_XYZ_cd_m2[1]
    above = XYZ[:, 1] > model.black[1] + 0.002  # (from code 3 up)
    assert np.all(curves[above][:26] > 0.035) and np.count_nonzero(above[:26]) >= 23
    # a target the model cannot reach there (darker than its black) keeps the first answer
    XYZ[1:4] = 0.5 * model.black
    assert curves_for(model, XYZ)[1:4] == pytest.approx(np.repeat(v[1:4, None], 3, 1))


def test_the_greys_below_the_first_level_leave_a_crushed_toe() -> None:
    from bench.calibration_score import score_calibration
    from calib.calibration.corrected import grey_corrected
    from calib.calibration.curves import resolve_target
    from calib.calibration.refine import refine, sample_curves
    from calib.calibration.run import CHARACTERISATION_RGB, CURVE_MODEL
    from calib.model import fit_display_model
    from drivers.sim.display import SimulatedDisplay

    display = SimulatedDisplay("crosstalk")  # the truth, as a noise-free meter reads it
    XYZ = display.XYZ_cd_m2(CHARACTERISATION_RGB)
    model = fit_display_model(CHARACTERISATION_RGB, XYZ, method=CURVE_MODEL)
    grey = np.ptp(CHARACTERISATION_RGB, axis=1) == 0.0
    greys = (CHARACTERISATION_RGB[grey], XYZ[grey])
    target = parse_target("0.3127,0.3290", "native", "bt1886", 0.0)
    resolved = resolve_target(grey_corrected(model, *greys), target, black_XYZ_cd_m2=XYZ[1])
    refinement = refine(
        model,
        resolved,
        measure=lambda v, curves, _: display.XYZ_cd_m2(sample_curves(curves, v)),
        accuracy_dE=1.0,
        budget=31,
        start_greys=greys,
        entries=256,
    )
    curves = refinement.curves
    shown = display.XYZ_cd_m2(sample_curves(curves, np.arange(14) / 255))
    tone_dE = np.array(score_calibration("crosstalk", curves, tone="bt1886").tone_delta_E)
    # codes 1-12 come from the model alone (the first level read is 13), and the panel
    # shows only its black below code 9: each code shows more than the one under it (the
    # curves used to send codes 1-9 as they are, into the toe: tone ΔE2000 1.4-2.2 there),
    # and from code 6 on on the white's hue (code 0 is the native black's hue, 1.78)
    assert np.all(np.diff(shown[:, 1]) > 0.0)
    assert np.max(tone_dE[1:13]) < 1.65
    assert np.max(tone_dE[6:13]) < 0.3


def test_the_profile_carries_the_curves_and_the_cal_file_holds_them(tmp_path: Path) -> None:
    _, report = _calibrated(tmp_path, "ips", tone="srgb")
    curves = report.calibration.curves
    profile = read_profile(report.profile)
    assert profile.vcgt is not None and profile.vcgt.shape == (1024, 3)
    assert np.abs(profile.vcgt - curves).max() <= 0.5 / 65535 + 1e-12
    cal = read_cal(report.cal_file, require_monotone=True)
    assert np.abs(cal.curves - curves).max() < 1e-7
    assert cal.keywords["TARGET_GAMMA"].strip('"') == "sRGB"
    dump = subprocess.run(
        ["iccdump", "-v", "3", "-t", "vcgt", str(report.profile)],
        capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=30, check=True,
    )  # fmt: skip
    assert "Entries = 1024" in dump.stdout or "1024" in dump.stdout
    out = report.to_json()["calibration"]
    assert set(out["before"]) >= {"white_xy", "white_CCT_K", "white_delta_E2000", "contrast"}
    assert set(out["after"]["gamma"]) == {"10%", "50%", "90%"}
    assert out["readings"] == report.calibration.readings


@pytest.mark.parametrize("black_hue", [0.0, -1.0], ids=["native-black", "black-hue-auto"])
def test_the_plan_takes_the_last_pass_greys_as_its_own(tmp_path: Path, black_hue: float) -> None:
    from calib.calibration.reuse import CALIBRATION_GREY_LEVELS
    from calib.journal import read_resume_state

    _, report = _calibrated(tmp_path, "ips", tone="gamma:2.2", black_hue=black_hue)
    done = read_resume_state(tmp_path / "ips.journal.ti3").done
    last = report.calibration.refinement.passes[-1].index
    plan = {k: p for k, p in done.items() if not k.startswith("cal-")}
    greys = {k: p for k, p in plan.items() if np.ptp(p.RGB) == 0 and 0 < p.RGB[0] < 1}
    assert sorted(round(p.RGB[0] * 255) for p in greys.values()) == [
        round(v * 255) for v in CALIBRATION_GREY_LEVELS
    ]
    for patch in greys.values():  # each the last pass's reading of that code value
        code = round(patch.RGB[0] * 255)
        cal = done[f"cal-p{last}-{code:03d}a"]
        assert patch.reading.XYZ_cd_m2 == pytest.approx(cal.reading.XYZ_cd_m2, rel=1e-7)
    white = [p for p in plan.values() if np.all(p.RGB == 1.0)]
    black = [p for p in plan.values() if np.all(p.RGB == 0.0)]
    assert len(white) == 2 and len(black) == 2  # one of each reused, one measured (drift)
    # the characterisation's black where the curves send 0; a moved black (--black-hue,
    # auto by default) is the last pass's reading of it through the curves
    moved = not np.all(report.calibration.curves[0] == 0.0)
    assert moved == (black_hue != 0.0)  # ips's 0.2 cd/m² black: auto moves it (K 0.2)
    black_id = f"cal-p{last}-000a" if moved else "cal-c02"
    assert black[0].reading.XYZ_cd_m2 == pytest.approx(done[black_id].reading.XYZ_cd_m2)
    counts = report.patches
    assert counts.measured == counts.fit + counts.verify - len(greys) - 2


def test_the_black_hue_moves_toward_the_white_raising_the_black(tmp_path: Path) -> None:
    with pytest.raises(CalibError, match=re.escape("--black-hue 1.5: must be 0..1")):
        parse_target("D65", "native", "bt1886", 0.0, 1.5)
    display, report = _calibrated(tmp_path, "ips", tone="bt1886", black_hue=1.0)
    calibration = report.calibration
    assert any("black's hue moved 1 of the way" in n for n in calibration.resolved.notes)
    assert np.all(calibration.curves[0] > 0.0) or calibration.curves[0, 2] == 0.0
    _, XYZ = _truth(display, calibration.curves)
    native = display.XYZ_cd_m2(np.zeros(3))
    assert XYZ[0, 1] > 1.5 * native[1]  # the black raised, as dispcal -k1 does
    black_xy = colour.XYZ_to_xy(XYZ[0])
    assert np.hypot(*(black_xy - np.array([0.3127, 0.3290]))) < 0.005  # on the white's hue
    assert np.hypot(*(colour.XYZ_to_xy(native) - np.array([0.3127, 0.3290]))) > 0.05
    # the tone curve starts from the black aimed at
    assert calibration.resolved.black_cd_m2 == pytest.approx(XYZ[0, 1], rel=0.05)


def test_an_unreachable_target_is_clipped_and_said(tmp_path: Path) -> None:
    display, report = _calibrated(tmp_path, "ips", white="0.25,0.60", luminance="5000")
    notes = report.calibration.resolved.notes
    assert any("outside the display's gamut" in n for n in notes), notes
    assert any("above the display's peak" in n for n in notes), notes
    _, XYZ = _truth(display, report.calibration.curves)
    assert XYZ[-1, 1] < 5000
    # the aimed white is a real one: the display shows it
    aimed = report.calibration.resolved.white_xy
    shown = colour.XYZ_to_xy(XYZ[-1])
    assert np.hypot(*(np.asarray(aimed) - shown)) < 0.003


# -- the command line: report, journal, resume --------------------------------------------


def test_an_interrupted_calibration_resumes_from_its_journal(tmp_path: Path) -> None:
    fast = ("--patches", "8", "--verify", "4", "--ramp-steps", "3", "--grey-steps", "3")
    stopped = run_calib(
        "calibrate", "-o", "c.icc", "--settle", "0.05", *fast, "--tone", "bt1886",
        "--sim-stop-after", "24", "--sim-stop-kind", "unplug", cwd=tmp_path,
    )  # fmt: skip
    assert stopped.returncode == 1, stopped.stderr
    hint = re.search(r"Resume with: calib (.*)$", stopped.stderr.strip())
    assert hint, stopped.stderr
    journal = (tmp_path / "c.journal.ti3").read_text()
    assert journal.count("\ncal-") == 24  # every reading before the stop was kept
    resumed = run_calib(*shlex.split(hint.group(1)), "--json", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    report = json.loads(resumed.stdout)
    # the command's default black hue is dispcal's automatic one
    assert report["calibration"]["target"].endswith("tone BT.1886, black hue auto")
    assert report["calibration"]["readings"]["characterisation"] == 16
    curves = read_cal(tmp_path / "c.cal").curves
    # the finished journal replays to the same curves with nothing measured
    again = run_calib(
        "calibrate", "-o", "c.icc", "--resume", "c.journal.ti3", "--json", cwd=tmp_path
    )
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["patches"]["measured"] == 0
    # (the same to the journal's 8 decimals: the live run used its readings unrounded)
    assert np.abs(read_cal(tmp_path / "c.cal").curves - curves).max() < 1e-5


def test_no_calibration_profiles_the_display_as_it_is(tmp_path: Path) -> None:
    result = run_calib(
        "calibrate", "-o", "p.icc", "--settle", "0.05", "--patches", "8", "--verify", "4",
        "--no-calibration", "--json", cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "calibration" not in json.loads(result.stdout)
    assert read_profile(tmp_path / "p.icc").vcgt is None
    assert not (tmp_path / "p.cal").exists()


def test_calibrate_html_is_the_verification_report_of_the_run(tmp_path: Path) -> None:
    from calib.calibration.html import write_calibration_html

    _, report = _calibrated(tmp_path, "ips", tone="gamma:2.2")
    page = write_calibration_html(tmp_path / "run.html", report).read_text()
    assert "held-out verification (4 patches, not fitted)" in page
    assert "Calibration" in page and "<svg" in page
    # self-contained: inline scripts only (the 3-D gamut view), nothing fetched
    assert "https://" not in page and "<script src" not in page and "<link" not in page
    assert f"{report.calibration.readings['refinement']}" in page


@pytest.mark.parametrize("tone", ["gamma:2.2", "bt1886"])
def test_the_dark_greys_the_model_cannot_guide_follow_the_ray_above_them(tone: str) -> None:
    from bench.calibration_score import score_calibration
    from calib.calibration.corrected import grey_corrected
    from calib.calibration.curves import resolve_target
    from calib.calibration.refine import refine, sample_curves
    from calib.calibration.run import CHARACTERISATION_RGB, CURVE_MODEL
    from calib.model import fit_display_model
    from drivers.sim.display import SimulatedDisplay

    # a WOLED's white sub-pixel follows the least channel, and the model of its 16
    # patches puts a toe in blue up to code 13 and its black 500 times too bright: the
    # dark greys went out with blue far under red and green (tone ΔE2000 1.05 at code 20
    # on BT.1886, 0.69 at 16 on gamma 2.2, read noise-free)
    display = SimulatedDisplay("woled")
    XYZ = display.XYZ_cd_m2(CHARACTERISATION_RGB)
    model = fit_display_model(CHARACTERISATION_RGB, XYZ, method=CURVE_MODEL)
    grey = np.ptp(CHARACTERISATION_RGB, axis=1) == 0.0
    greys = (CHARACTERISATION_RGB[grey], XYZ[grey])
    target = parse_target("0.3127,0.3290", "native", tone, 1.0)
    resolved = resolve_target(grey_corrected(model, *greys), target, black_XYZ_cd_m2=XYZ[1])
    refinement = refine(
        model,
        resolved,
        measure=lambda v, curves, _: display.XYZ_cd_m2(sample_curves(curves, v)),
        accuracy_dE=0.5,
        budget=31,
        start_greys=greys,
    )
    codes = sample_curves(refinement.curves, np.arange(1, 40) / 255)
    lit = codes.max(axis=1) > 0.0
    spread = np.ptp(codes[lit], axis=1) / codes[lit].max(axis=1)
    assert np.max(spread) < 0.16  # near-neutral code values (0.17-0.24 before)
    tone_dE = np.array(score_calibration("woled", refinement.curves, tone=tone).tone_delta_E)
    assert np.max(tone_dE[:40]) < 0.66  # (0.69 and 1.05 before; 0.44 and 0.63 now)
