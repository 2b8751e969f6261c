"""The adaptive stop knows the meter's noise: repeatability, the noise floor, the stop rule."""

from __future__ import annotations

import doctest
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import calib.adaptive.noise
from calib.adaptive import AdaptiveSpec, measure_adaptively, start_set
from calib.adaptive.noise import REPEATED_RGB, model_error_dE, noise_floor_dE
from calib.calibrate import measure, run_calibration
from calib.colorimetry import XYZ_to_Lab_fast, delta_E2000
from calib.devices import Devices
from calib.errors import CalibError
from calib.specs import run_specs
from calib.verify import anchor_mask
from drivers.sim import make_simulation
from tests.calib.test_adaptive import simulated_measure
from tests.helpers import run_calib

NOISE_FRACTION = 0.002  # the simulated colorimeter's proportional noise (its default)


def first_round(preset: str, seed: int) -> tuple[object, object]:
    """Measure the start set and the repeats only (a target every model meets at once)."""
    read, elapsed = simulated_measure(preset, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = measure_adaptively(
            AdaptiveSpec(accuracy_dE=50.0, verification=0, seed=seed), read, elapsed_s=elapsed
        )
    return result, read


def test_the_noise_helpers_examples() -> None:
    assert doctest.testmod(calib.adaptive.noise).failed == 0


def test_white_and_grey_read_twice_cost_two_readings_and_estimate_the_noise() -> None:
    ratios = []
    for seed in range(8):
        result, _ = first_round("ips", seed)
        assert len(result.RGB) == len(start_set(seed)) + 2
        assert np.array_equal(result.RGB[-2:], REPEATED_RGB)
        assert result.repeatability is not None and result.repeatability.pairs == 2
        ratios.append(result.repeatability.relative_sigma / NOISE_FRACTION)
    ratios = np.array(ratios)
    # six numbers (two pairs, three components): each within the spread chance gives them,
    # and together on the meter's noise
    assert np.all((ratios > 1 / 1.75) & (ratios < 1.75)), ratios
    assert np.sum((ratios > 1 / 1.5) & (ratios < 1.5)) >= 6, ratios
    assert 1 / 1.25 < math.exp(np.mean(np.log(ratios))) < 1.25, ratios


def test_the_noise_floor_is_what_repeated_readings_differ_by() -> None:
    """The floor from the known noise against ΔE2000s between readings of the same patches."""
    read, _ = simulated_measure("ips", seed=4)
    RGB = start_set()[~anchor_mask(start_set())]
    readings = np.array([read(RGB, "fit") for _ in range(5)])
    white = read(np.ones((1, 3)), "fit")[0]
    Lab = XYZ_to_Lab_fast(readings, white)
    pairs = [(i, j) for i in range(5) for j in range(i + 1, 5)]
    # two readings differ by √2 times what one differs from the truth by
    measured = np.mean([delta_E2000(Lab[i], Lab[j]).mean() for i, j in pairs]) / math.sqrt(2)
    floor = noise_floor_dE(readings.mean(axis=0), white, NOISE_FRACTION)
    assert floor == pytest.approx(measured, rel=0.15)
    assert noise_floor_dE(readings[0], white, 2 * NOISE_FRACTION) == pytest.approx(
        2 * noise_floor_dE(readings[0], white, NOISE_FRACTION), rel=0.05
    )


def test_the_run_stops_once_the_error_without_the_noise_meets_the_target() -> None:
    probe, _ = first_round("ips", 0)
    step = probe.steps[0]
    assert 0 < step.noise_dE < step.chosen_dE
    assert step.model_dE == pytest.approx(model_error_dE(step.chosen_dE, step.noise_dE))
    # a target the noise-corrected error meets but the raw cross-validated one does not
    target = 0.5 * (step.model_dE + step.chosen_dE)
    assert step.noise_dE < target < step.chosen_dE
    read, elapsed = simulated_measure("ips", seed=0)
    result = measure_adaptively(
        AdaptiveSpec(accuracy_dE=target, verification=0), read, elapsed_s=elapsed
    )
    assert result.stopped_because.startswith("target reached")
    assert len(result.RGB) == len(probe.RGB) == 24  # stopped after the start set
    # the same target against the raw held-out error needs more patches
    assert result.steps[0].chosen_dE > target


def test_adaptive_accuracy_0_3_on_ips_takes_the_start_set_and_the_verification(
    tmp_path: Path,
) -> None:
    counts = []
    for seed in (0, 1, 2):
        display, meter, generator = make_simulation("ips", seed=seed)
        output = tmp_path / f"s{seed}.icc"
        settings = run_specs(output=output, accuracy=0.3, settle_time_s=0.3, seed=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            measured = measure(settings, devices=Devices(generator, meter, display.clock))
        counts.append(meter.measurement_count)
        assert measured.adaptive is not None
        assert measured.adaptive.stopped_because.startswith("target reached")
    # 22 start patches, white and grey again, 8 verification patches (no latency: --settle)
    assert counts == [32, 32, 32]


def test_a_target_under_the_noise_floor_is_reported_unreachable_after_the_start_set(
    tmp_path: Path,
) -> None:
    display, meter, generator = make_simulation("ips", seed=0)
    settings = run_specs(output=tmp_path / "u.icc", accuracy=0.02, settle_time_s=0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = run_calibration(settings, devices=Devices(generator, meter, display.clock))
    adaptive = report.to_json()["adaptive"]
    assert adaptive["stopped_because"].startswith("target unreachable: --accuracy 0.02")
    assert "under the meter's noise floor of" in adaptive["stopped_because"]
    assert report.to_json()["patches"]["fit"] == 24  # measured no further
    result = run_calib(
        "calibrate", "--accuracy", "0.02", "--no-calibration", "-o", "c.icc", cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stderr.splitlines() if "unreachable" in line]
    assert len(lines) == 1 and lines[0].startswith("calib: target unreachable: --accuracy 0.02")
    assert "give --accuracy 0." in lines[0]


def test_a_journal_from_before_the_repeats_resumes_without_them() -> None:
    new = AdaptiveSpec(accuracy_dE=0.4)
    assert AdaptiveSpec.from_json(new.to_json()).repeats == 2
    written_before = json.loads(new.to_json())
    del written_before["repeats"]
    old = AdaptiveSpec.from_json(json.dumps(written_before))
    assert old.repeats == 0 and old.accuracy_dE == 0.4
    read, elapsed = simulated_measure("ips", seed=0)
    result = measure_adaptively(
        AdaptiveSpec(accuracy_dE=50.0, verification=0, repeats=0), read, elapsed_s=elapsed
    )
    assert len(result.RGB) == 22  # the start set alone, as such a run measured it
    assert math.isnan(result.steps[0].noise_dE)
    assert result.steps[0].model_dE == result.steps[0].chosen_dE
    assert result.summary()["rounds"][0]["noise_dE2000"] is None
    with pytest.raises(CalibError, match="repeats 0 to 2 patches, not 5"):
        AdaptiveSpec(repeats=5).check()
