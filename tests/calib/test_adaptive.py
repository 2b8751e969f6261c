"""Adaptive measurement: start set, additivity check, rounds, budgets, re-reads, resume, CLI."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from calib.adaptive import (
    SUSPECT_SUFFIX,
    AdaptiveSpec,
    ReadingCheck,
    measure_adaptively,
    start_set,
)
from calib.calibrate import measure, run_calibration
from calib.devices import Devices
from calib.errors import CalibError
from calib.fit import fit_readings
from calib.model import fit_display_model
from calib.model.checks import is_additive, worst_mixing_error
from calib.sequence import Runner
from calib.specs import RunSpecs, run_specs
from calib.verify import model_delta_E
from drivers.sim import SimulatedDisplay, make_simulation
from drivers.sim.unplug import GlitchAt
from profiles.argyll import read_ti3
from tests.helpers import run_calib, run_calib_in_process

TRUTH_RGB = np.random.default_rng(123).random((600, 3))


def truth_error(model, preset: str) -> float:
    display = SimulatedDisplay(preset)
    white = display.XYZ_cd_m2(np.ones(3))
    return float(model_delta_E(model, TRUTH_RGB, display.XYZ_cd_m2(TRUTH_RGB), white).mean())


def simulated_measure(preset: str, seed: int = 1):
    display, meter, generator = make_simulation(preset, seed=seed)
    runner = Runner(generator, meter, display.clock, settle_time_s=0.3)
    start_s = display.clock.monotonic()

    def read(RGB, role):
        return np.array([runner.measure_one(0, "x", rgb).reading.XYZ_cd_m2 for rgb in RGB])

    return read, (lambda: display.clock.monotonic() - start_s)


def test_start_set_holds_what_the_additivity_check_and_the_curves_need() -> None:
    first = start_set(seed=0)
    assert first.shape == (22, 3)
    for corner in ([1, 1, 1], [0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 1, 1], [1, 1, 0]):
        assert np.any(np.all(first == corner, axis=1)), corner
    assert len(np.unique(first, axis=0)) == 22
    assert np.all((first >= 0) & (first <= 1))


@pytest.mark.parametrize(("preset", "adds"), [("ips", True), ("wide", True), ("woled", False)])
def test_additivity_check_tells_additive_displays_from_the_rest(preset: str, adds: bool) -> None:
    display = SimulatedDisplay(preset)
    RGB = start_set()
    error = worst_mixing_error(RGB, display.XYZ_cd_m2(RGB))
    assert (error < 0.03) is adds, error
    assert is_additive(RGB, display.XYZ_cd_m2(RGB)) is adds
    assert worst_mixing_error(RGB[1:], display.XYZ_cd_m2(RGB[1:])) is not None  # secondaries
    assert worst_mixing_error(RGB[2:], display.XYZ_cd_m2(RGB[2:])) is None  # no black


def test_an_additive_display_stops_at_the_target_after_a_few_dozen_patches() -> None:
    read, elapsed = simulated_measure("ips")
    result = measure_adaptively(AdaptiveSpec(accuracy_dE=0.35), read, elapsed_s=elapsed)
    fit = np.array([r == "fit" for r in result.roles])
    assert result.additive and "lut" not in result.candidates
    assert result.stopped_because.startswith("target reached")
    assert 24 <= fit.sum() <= 48  # the start set and white and grey read again
    assert result.steps[-1].model_dE <= 0.35
    assert (~fit).sum() == 8  # the verification set, after the fit set
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fitted = fit_readings(result.RGB[fit], result.XYZ_cd_m2[fit])
    assert truth_error(fitted.model, "ips") < 0.3


def test_a_non_additive_display_grows_the_plan_for_the_lut() -> None:
    read, elapsed = simulated_measure("woled")
    spec = AdaptiveSpec(accuracy_dE=None, max_patches=60, verification=0)
    result = measure_adaptively(spec, read, elapsed_s=elapsed)
    assert not result.additive and "lut" in result.candidates
    assert result.notes and "do not add" in result.notes[0]
    assert len(result.RGB) == 60 and result.stopped_because.startswith("patch budget")
    # the LUT is tried from the start set on, and wins every round
    assert all(step.chosen == "lut" for step in result.steps)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lut = fit_display_model(result.RGB, result.XYZ_cd_m2, method="lut")
        matrix = fit_display_model(result.RGB, result.XYZ_cd_m2, method="matrix-shaper")
    assert truth_error(lut, "woled") < 0.5 * truth_error(matrix, "woled")


def test_time_and_patch_budgets_stop_the_run() -> None:
    read, elapsed = simulated_measure("crosstalk")
    spec = AdaptiveSpec(accuracy_dE=None, time_budget_s=25.0, verification=0)
    result = measure_adaptively(spec, read, elapsed_s=elapsed)
    assert result.stopped_because.startswith("time budget")
    per_patch_s = elapsed() / len(result.RGB)
    assert elapsed() <= 25.0 + per_patch_s
    with pytest.raises(CalibError, match="below the 24 patches of the start set"):
        measure_adaptively(AdaptiveSpec(max_patches=10), read, elapsed_s=elapsed)
    with pytest.raises(CalibError, match="--accuracy must be > 0"):
        measure_adaptively(AdaptiveSpec(accuracy_dE=0.0), read, elapsed_s=elapsed)


def test_a_fixed_model_is_the_only_candidate() -> None:
    read, elapsed = simulated_measure("ips")
    spec = AdaptiveSpec(accuracy_dE=None, max_patches=40, verification=0)
    result = measure_adaptively(spec, read, elapsed_s=elapsed, model="matrix-gamma")
    assert result.candidates == ("matrix-gamma",)
    assert {s.chosen for s in result.steps} == {"matrix-gamma"}


def test_reading_check_flags_readings_far_from_the_fit() -> None:
    display = SimulatedDisplay("ips")
    RGB = start_set()
    model = fit_display_model(RGB, display.XYZ_cd_m2(RGB), method="matrix-gog")
    check = ReadingCheck(factor=4.0, floor_dE=2.0)
    patch = np.array([0.3, 0.6, 0.2])
    XYZ = display.XYZ_cd_m2(patch)
    assert not check.is_suspect(patch, 3 * XYZ)  # no fit yet: nothing is suspect
    check.update(model, display.XYZ_cd_m2(np.ones(3)), p95_dE=0.3)
    assert check.threshold_dE == 2.0
    assert not check.is_suspect(patch, XYZ)
    assert check.is_suspect(patch, 1.5 * XYZ)
    assert check.is_suspect(patch, np.array([np.nan, 1.0, 1.0]))


def adaptive_settings(tmp_path: Path, **extra) -> RunSpecs:
    options = {"output": tmp_path / "a.icc", "accuracy": 0.35, "settle_time_s": 0.3} | extra
    return run_specs(**options)


def test_a_glitch_is_read_again_and_both_readings_are_journalled(tmp_path: Path) -> None:
    display, meter, generator = make_simulation("ips", seed=2)
    glitching = GlitchAt(meter, {25: 2.0})  # the first patch after the start set's fit
    settings = adaptive_settings(tmp_path, accuracy=None, time_budget_s=1000.0, patches=36)
    devices = Devices(generator, glitching, display.clock)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = run_calibration(settings, devices=devices).to_json()
    assert report["adaptive"]["rereads"] == 1
    journal = read_ti3(tmp_path / "a.journal.ti3")
    suspects = [i for i in journal.sample_ids if i.endswith(SUSPECT_SUFFIX)]
    assert len(suspects) == 1
    kept_id = suspects[0].removesuffix(SUSPECT_SUFFIX)
    first = journal.XYZ_cd_m2[journal.sample_ids.index(suspects[0])]
    kept = journal.XYZ_cd_m2[journal.sample_ids.index(kept_id)]
    assert first == pytest.approx(2.0 * kept, rel=0.02)
    # the measurement file holds the kept reading only
    measured = read_ti3(tmp_path / "a.ti3")
    assert suspects[0] not in measured.sample_ids
    assert measured.XYZ_cd_m2[measured.sample_ids.index(kept_id)] == pytest.approx(kept)


def test_an_interrupted_adaptive_run_resumes_from_its_journal(tmp_path: Path) -> None:
    settings = adaptive_settings(
        tmp_path, sim_stop_after=30, accuracy=None, time_budget_s=1000.0, patches=40
    )
    with pytest.raises(CalibError, match="Resume with"):
        measure(settings)
    journal = tmp_path / "a.journal.ti3"
    held = read_ti3(journal, allow_incomplete=True)
    assert len(held.sample_ids) == 30 and "TRISTIM_ADAPTIVE" in held.keywords
    resumed = measure(run_specs(output=tmp_path / "a.icc", resume=journal))
    assert resumed.adaptive is not None
    assert resumed.from_journal == 30
    assert resumed.measured == len(resumed.plan) - 30
    assert np.allclose(resumed.plan.RGB[:30], held.RGB)
    assert read_ti3(journal).complete


def test_cli_calibrate_adaptively_reports_how_it_went(tmp_path: Path) -> None:
    result = run_calib("calibrate", "--accuracy", "0.4", "--json", "-o", "d.icc", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["adaptive"]["stopped_because"].startswith("target reached")
    assert report["patches"]["fit"] < 40 and report["patches"]["verify"] == 8
    assert report["heldout_dE2000"]["method"] == "verification patches, not fitted"
    assert "cross-validates at" in result.stderr
    text = run_calib_in_process("calibrate", "--accuracy", "0.4", "-o", "t.icc", cwd=tmp_path)
    assert "Adaptive       " in text.stdout and "Measured       " in text.stdout


def test_dry_run_prints_the_plan_and_its_time_and_measures_nothing(tmp_path: Path) -> None:
    fixed = run_calib_in_process("calibrate", "--dry-run", cwd=tmp_path)
    assert fixed.returncode == 0, fixed.stderr
    assert "Plan           95 patches: 63 to fit" in fixed.stdout
    assert "Estimate       " in fixed.stdout and "simulated display 'ips'" in fixed.stdout
    adaptive = run_calib_in_process("measure", "--dry-run", "--accuracy", "0.4", cwd=tmp_path)
    assert adaptive.returncode == 0, adaptive.stderr
    assert "adaptive: a start set of 22 patches" in adaptive.stdout
    assert adaptive.stderr == ""  # the trial run's progress is not shown
    real = run_calib_in_process(
        "calibrate", "--dry-run", "--meter", "k10", "--port", "/dev/null", cwd=tmp_path
    )
    assert real.returncode == 0, real.stderr
    assert "assuming 0.3 s settle and 0.5 s per reading for k10" in real.stdout
    assert list(tmp_path.iterdir()) == []


def test_a_budget_below_the_start_set_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    result = run_calib_in_process("calibrate", "--accuracy", "0.5", "--patches", "10", cwd=tmp_path)
    assert result.returncode == 1
    assert result.stderr.strip() == (
        "calib: error: --patches 10 is below the 24 patches of the start set"
    )
    assert list(tmp_path.iterdir()) == []


def test_measure_refuses_adaptive_options_with_a_chart(tmp_path: Path) -> None:
    chart = tmp_path / "c.ti1"
    from profiles.argyll import write_ti1

    write_ti1(chart, np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]))
    result = run_calib_in_process("measure", str(chart), "--accuracy", "0.5", cwd=tmp_path)
    assert result.returncode == 2
    assert "not with a CHART" in result.stderr and "Traceback" not in result.stderr


def test_an_interrupted_measure_says_to_resume_with_measure(tmp_path: Path) -> None:
    result = run_calib_in_process(
        "measure", "--accuracy", "0.5", "-o", "m.ti3", "--sim-stop-after", "5", cwd=tmp_path
    )
    assert result.returncode == 1
    assert "Resume with: calib measure --resume m.journal.ti3 -o m.ti3" in result.stderr
    resumed = run_calib_in_process(
        "measure", "--resume", "m.journal.ti3", "-o", "m.ti3", cwd=tmp_path
    )
    assert resumed.returncode == 0, resumed.stderr
    assert "Adaptive       24 patches fitted" in resumed.stdout
