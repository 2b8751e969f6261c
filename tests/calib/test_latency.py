"""Settle time measured against simulated displays whose delay and response are known."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from calib.devices import open_devices
from calib.specs import run_specs
from calib.timing.latency import (
    LatencyError,
    format_latency,
    measure_latency,
)
from calib.timing.order import order_for_settling
from drivers.base import Reading
from drivers.sim import SimulatedPatternGenerator, make_simulation
from tests.helpers import run_calib, run_calib_in_process


def true_settle_s(display, tolerance: float = 0.01) -> float:
    tau = max(display.rise_time_constant_s, display.fall_time_constant_s)
    return display.pipeline_delay_s + tau * math.log(1.0 / tolerance)


@pytest.mark.parametrize(
    ("delay_s", "response_s"), [(0.0, None), (0.5, None), (2.0, 0.05), (0.3, 0.3)]
)
def test_delay_and_settle_are_found(delay_s: float, response_s: float | None) -> None:
    display, meter, generator = make_simulation(
        "ips", seed=2, pipeline_delay_s=delay_s, response_time_s=response_s
    )
    result = measure_latency(generator, meter, display.clock, cycles=2)
    reading_s = result.reading_time_s
    assert reading_s == pytest.approx(meter.min_integration_time_s)
    # the change begins after the pipeline delay, within one time constant of it
    tau = max(display.rise_time_constant_s, display.fall_time_constant_s)
    assert delay_s <= result.update_delay_s <= delay_s + tau + 0.02
    # settled means settled: never shorter than the truth, at most two readings longer
    truth = true_settle_s(display)
    assert truth <= result.settle_time_s <= 1.1 * (truth + 2 * reading_s) + 0.02
    assert result.dark_Y_cd_m2 < result.bright_Y_cd_m2
    assert len(result.transitions) == 4
    assert {t.kind for t in result.transitions} == {"rise", "fall"}
    text = format_latency(result)
    assert "Update delay" in text and "Settle time" in text


def test_readings_taken_after_the_settle_time_are_right() -> None:
    display, meter, generator = make_simulation("ips", seed=4, pipeline_delay_s=1.0)
    result = measure_latency(generator, meter, display.clock)
    for RGB in [(1.0, 1.0, 1.0), (0.0, 0.0, 0.0), (0.2, 0.9, 0.4), (1.0, 1.0, 1.0)]:
        generator.show(RGB)
        display.clock.sleep(result.settle_time_s)
        truth = display.XYZ_cd_m2(RGB)[1]
        assert meter.measure().XYZ_cd_m2[1] == pytest.approx(truth, rel=0.01, abs=0.02)


def test_a_change_still_in_the_pipeline_is_not_taken_for_the_baseline() -> None:
    # White is on the screen, the delay is longer than a few readings: the first dark
    # readings are still white. The priming switch must absorb that.
    display, meter, generator = make_simulation(
        "ips", seed=1, pipeline_delay_s=3.0, initial_RGB=(1.0, 1.0, 1.0)
    )
    result = measure_latency(generator, meter, display.clock)
    assert result.dark_Y_cd_m2 == pytest.approx(display.XYZ_cd_m2((0.5,) * 3)[1], rel=0.02)
    assert 3.0 <= result.update_delay_s < 3.1
    # the start read the white still arriving, so the first rise is set aside and another
    # measured after the fall
    assert [t.kind for t in result.set_aside] == ["rise"]
    assert [t.kind for t in result.transitions] == ["fall", "rise"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_clean_start_trusts_the_first_rise_and_takes_a_dozen_readings(seed: int) -> None:
    display, meter, generator = make_simulation("ips", seed=seed)
    result = measure_latency(generator, meter, display.clock)
    assert [t.kind for t in result.transitions] == ["rise", "fall"]
    assert result.set_aside == ()
    # the start (its first reading straddles the change from black, so 4), then a rise
    # and a fall of 4 each: the change, three that agree (20 before, with a priming pair)
    assert result.readings == meter.measurement_count == 12


@pytest.mark.parametrize("delay_s", [0.7, 1.0])
def test_a_delay_from_a_steady_start_still_trusts_the_first_rise(delay_s: float) -> None:
    # the readings before the change are the delay, not the rise's settling
    display, meter, generator = make_simulation(
        "ips", seed=0, pipeline_delay_s=delay_s, initial_RGB=(0.5, 0.5, 0.5)
    )
    result = measure_latency(generator, meter, display.clock)
    assert result.set_aside == ()
    assert [t.kind for t in result.transitions] == ["rise", "fall"]
    assert delay_s <= result.update_delay_s < delay_s + 0.1


@pytest.mark.parametrize("delay_s", [1.0, 2.0, 3.0, 5.0])
def test_a_long_delay_still_bounds_the_time_constants_from_above(delay_s: float) -> None:
    # the delay grid's step grows with the delay; the readings allow a valley of (delay,
    # time constant) far narrower than it (0.22 of the rise's constant at 5 s before)
    for seed in (0, 1):
        display, meter, generator = make_simulation("ips", seed=seed, pipeline_delay_s=delay_s)
        model = measure_latency(generator, meter, display.clock).settle_model()
        assert model.rise_time_constant_s >= display.rise_time_constant_s
        assert model.fall_time_constant_s >= display.fall_time_constant_s
        assert delay_s <= model.update_delay_s < delay_s + 0.1


@pytest.mark.parametrize(
    ("preset", "options", "each"),
    [("ips", {}, 2), ("wide", {}, 2), ("woled", {}, 2), ("ips", {"response_time_s": 0.3}, 0)],
)
def test_settled_readings_read_their_patches_as_the_runner_would(preset, options, each) -> None:
    display, meter, generator = make_simulation(preset, seed=1, **options)
    result = measure_latency(generator, meter, display.clock)
    model = result.settle_model()
    settled = result.settled_readings(model)
    patches = [r.RGB for r in settled]
    # a slow panel's switches are stable (to 1 %) long before the runner's wait (0.2 %)
    assert patches.count((1.0, 1.0, 1.0)) >= each and patches.count((0.5, 0.5, 0.5)) >= each
    assert set(patches) <= {(1.0, 1.0, 1.0), (0.5, 0.5, 0.5)}
    for reading in settled:
        truth = display.XYZ_cd_m2(np.array(reading.RGB))
        # the meter's noise is 0.2 % a component: 1 % is five of it
        assert np.allclose(reading.XYZ_cd_m2, truth, rtol=0.01), (reading, truth)
    # each began after the wait the runner would wait for its switch's jump
    starts = {
        (t.level, s.start_s): model.wait_s(t.from_Y_cd_m2, t.to_Y_cd_m2)
        for t in result.transitions
        for s in t.samples
        if s.XYZ_cd_m2 in [r.XYZ_cd_m2 for r in settled]
    }
    assert len(starts) == len(settled)
    assert all(start >= wait for (_, start), wait in starts.items())


class Elsewhere:
    """A generator driving another display than the one the meter reads."""

    def __init__(self) -> None:
        other, _, _ = make_simulation("wide")
        self.inner = SimulatedPatternGenerator(other)

    def show(self, RGB, **options) -> None:
        self.inner.show(RGB, **options)

    def close(self) -> None:
        self.inner.close()


def test_a_meter_that_sees_no_change_is_told_where_to_look() -> None:
    display, meter, _ = make_simulation("ips")
    with pytest.raises(LatencyError, match="no change seen within 20 s.*screen the generator"):
        measure_latency(Elsewhere(), meter, display.clock, max_wait_s=20.0)


def test_patches_that_read_alike_are_an_error() -> None:
    display, meter, generator = make_simulation("ips", seed=3)
    with pytest.raises(LatencyError, match="read alike"):
        measure_latency(generator, meter, display.clock, dark=0.98, bright=1.0)


class Drifting:
    """A meter whose readings never stop rising."""

    def __init__(self, clock) -> None:
        self.clock = clock
        self.identity = "drifting"
        self.count = 0

    def measure(self) -> Reading:
        self.clock.sleep(0.2)
        self.count += 1
        Y = 10.0 * 1.05**self.count
        return Reading((Y, Y, Y), self.clock.monotonic(), 0.2, "drifting")

    def close(self) -> None:
        return None


def test_readings_that_never_settle_end_within_the_deadline() -> None:
    display, _, generator = make_simulation("ips")
    meter = Drifting(display.clock)
    with pytest.raises(LatencyError, match="did not settle within 3 s"):
        measure_latency(generator, meter, display.clock, max_wait_s=3.0)
    assert meter.count < 40


@pytest.mark.parametrize(
    "options", [{"dark": 0.8, "bright": 0.2}, {"cycles": 0}, {"tolerance": 0.0}]
)
def test_bad_options(options) -> None:
    display, meter, generator = make_simulation("ips")
    with pytest.raises(LatencyError):
        measure_latency(generator, meter, display.clock, **options)


def test_order_for_settling_keeps_jumps_small() -> None:
    RGB = np.random.default_rng(5).random((60, 3))
    order = order_for_settling(RGB)
    assert sorted(order.tolist()) == list(range(60))
    luma = RGB**2.2 @ np.array([0.2126, 0.7152, 0.0722])
    assert np.abs(np.diff(luma[order])).sum() < 0.25 * np.abs(np.diff(luma)).sum()
    assert order_for_settling(np.zeros((0, 3))).tolist() == []
    with pytest.raises(ValueError):
        order_for_settling([1, 2, 3])


def test_opening_the_devices_measures_the_settle_time_when_not_given() -> None:
    specs = run_specs(settle_time_s=None)
    assert specs.devices.measure_settle
    devices, timing = open_devices(specs.devices)
    devices.close()
    assert timing.settle_model is not None and timing.reading_time_s is not None
    assert timing.settle_time_s != 0.2
    assert specs.devices.settle_time_s is None  # nothing written back into the spec
    given = run_specs(settle_time_s=0.3)
    devices, timing = open_devices(given.devices)
    devices.close()
    assert timing.settle_time_s == 0.3 and timing.settle_model is None


def test_a_resume_keeps_the_timing_of_its_journal_and_measures_nothing() -> None:
    from calib.records import Timing

    kept = Timing(settle_time_s=0.123)
    devices, timing = open_devices(run_specs(settle_time_s=None).devices, timing=kept)
    devices.close()
    assert timing is kept


def test_latency_command_on_the_simulator() -> None:
    result = run_calib("latency", "--json", "--cycles", "1")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["settle_time_s"] > report["update_delay_s"] >= 0
    assert len(report["transitions"]) == 2
    text = run_calib_in_process("latency", "--display", "woled")
    assert text.returncode == 0 and "Settle time" in text.stdout


def test_latency_command_refuses_manual_patches() -> None:
    result = run_calib_in_process(
        "latency", "--meter", "k10", "--port", "/dev/null", "--pattern", "manual"
    )
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        "calib: error: calib latency needs a pattern generator it drives (sim, window, "
        "resolve or pgenerator), not --pattern manual"
    ]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_noisy_meter_still_gets_a_safe_settle_time(seed: int) -> None:
    display, meter, generator = make_simulation(
        "ips", seed=seed, pipeline_delay_s=0.5, colorimeter_kwargs={"noise_fraction": 0.02}
    )
    result = measure_latency(generator, meter, display.clock, cycles=2)
    assert 0.5 <= result.update_delay_s < 0.6
    assert true_settle_s(display) <= result.settle_time_s < 3.0
