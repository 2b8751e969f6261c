"""Readings of an adaptive run at the simulated meter: the latency's settled readings taken as
the start set's white and grey, the count of a whole run, and a resume after the reuse."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import drivers.sim
from calib.calibrate import measure
from calib.errors import CalibError
from calib.specs import run_specs
from profiles.argyll import read_ti3

WHITE, GREY = (1.0, 1.0, 1.0), (0.5, 0.5, 0.5)


@pytest.fixture
def meters(monkeypatch: pytest.MonkeyPatch) -> list:
    """The simulated meters the runs open (latency and plan readings both count)."""
    opened: list = []
    make = drivers.sim.make_simulation

    def counted(*args, **kwargs):
        display, meter, generator = make(*args, **kwargs)
        opened.append(meter)
        return display, meter, generator

    monkeypatch.setattr(drivers.sim, "make_simulation", counted)
    return opened


def quietly(specs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return measure(specs)


def rows_of(journal: Path, RGB: tuple[float, float, float]) -> list[str]:
    ti3 = read_ti3(journal, allow_incomplete=True)
    return [i for i, rgb in zip(ti3.sample_ids, ti3.RGB, strict=True) if np.allclose(rgb, RGB)]


def test_the_latency_readings_serve_as_the_start_sets_white_and_grey(
    tmp_path: Path, meters: list
) -> None:
    specs = run_specs(output=tmp_path / "a.icc", accuracy=0.3, settle_time_s=None, verify=0)
    measured = quietly(specs)
    result = measured.adaptive
    assert result is not None and result.stopped_because.startswith("target reached")
    # white and the ½ grey of the start set and their repeats: 4 readings not taken again
    assert result.reused_from_latency == 4
    assert measured.measured == len(measured.plan) - 4 == 20
    (meter,) = meters
    assert meter.measurement_count == 12 + 20  # the latency's 12, then the plan's 20
    # journalled under the plan's ids like any other reading: twice each
    journal = tmp_path / "a.journal.ti3"
    assert len(rows_of(journal, WHITE)) == len(rows_of(journal, GREY)) == 2
    assert result.repeatability is not None and result.repeatability.pairs == 2
    # two readings of one patch, not one reading twice
    whites = measured.XYZ_cd_m2[np.all(measured.plan.RGB == WHITE, axis=1)]
    assert len(whites) == 2 and not np.array_equal(whites[0], whites[1])
    assert whites[0] == pytest.approx(whites[1], rel=0.01)


@pytest.mark.parametrize("preset", ["ips", "wide"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_accuracy_0_3_on_an_additive_display_takes_40_readings_all_told(
    tmp_path: Path, meters: list, preset: str, seed: int
) -> None:
    """Issue 13's goal, counted at the simulated meter: ``calib calibrate --accuracy 0.3
    --no-calibration`` on ``ips`` and ``wide``."""
    specs = run_specs(
        output=tmp_path / "g.icc", preset=preset, seed=seed, accuracy=0.3, settle_time_s=None
    )
    measured = quietly(specs)
    assert measured.adaptive is not None
    assert measured.adaptive.stopped_because.startswith("target reached")
    (meter,) = meters
    # latency 12 (20 before), the start set 22 + 2 of which 4 are the latency's (24
    # before), verification 8 (16 before): 60 before
    assert meter.measurement_count == 12 + 20 + 8 == 40
    assert measured.measured == 28 and measured.adaptive.reused_from_latency == 4


def test_a_calibrating_run_does_not_take_the_latency_readings(tmp_path: Path, meters: list) -> None:
    # its plan is measured through curves the latency measurement did not see
    specs = run_specs(
        output=tmp_path / "c.icc",
        accuracy=0.3,
        settle_time_s=None,
        verify=0,
        calibration=True,
        calibration_budget=17,  # one pass
    )
    measured = quietly(specs)
    assert measured.adaptive is not None and measured.adaptive.reused_from_latency == 0
    # readings.latency counts the latency measurement's own readings, and every reading at
    # the meter is counted once
    assert measured.calibration is not None
    readings = measured.calibration.readings
    assert readings["latency"] == 12
    (meter,) = meters
    assert meter.measurement_count == sum(readings.values()) + len(measured.plan)
    assert measured.measured == len(measured.plan)


def test_a_run_that_took_latency_readings_resumes_from_its_journal(tmp_path: Path) -> None:
    specs = run_specs(
        output=tmp_path / "r.icc", accuracy=0.3, settle_time_s=None, sim_stop_after=10
    )
    with pytest.raises(CalibError, match="Resume with"):
        quietly(specs)
    journal = tmp_path / "r.journal.ti3"
    held = read_ti3(journal, allow_incomplete=True)
    # ten readings measured before the stop, and the start set's white (measured among
    # them in the settling order) taken from the latency measurement under its id
    taken = len(rows_of(journal, WHITE)) + len(rows_of(journal, GREY))
    assert taken >= 1 and len(held.sample_ids) == 10 + taken
    resumed = quietly(run_specs(output=tmp_path / "r.icc", resume=journal))
    assert resumed.adaptive is not None
    assert resumed.from_journal == len(held.sample_ids)
    # the resumed run measured no latency: the rest of white and grey are read anew
    assert resumed.adaptive.reused_from_latency == 0
    assert resumed.measured == len(resumed.plan) - len(held.sample_ids)
    for sample_id, RGB, XYZ in zip(held.sample_ids, held.RGB, held.XYZ_cd_m2, strict=True):
        assert np.allclose(resumed.plan.RGB[int(sample_id) - 1], RGB, atol=1e-4)
        assert np.allclose(resumed.XYZ_cd_m2[int(sample_id) - 1], XYZ)
    assert read_ti3(journal).complete
