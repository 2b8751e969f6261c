"""Simulated display: vectorisation, input checks and the settle transient."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.clock import SimulatedClock
from drivers.sim import CodeValueClippedWarning, SimulatedDisplay
from tests.helpers import TOLERANCE_FLOAT

WHITE = (1.0, 1.0, 1.0)
BLACK = (0.0, 0.0, 0.0)


@pytest.mark.parametrize("name", ["ips", "wide", "woled", "crosstalk"])
def test_XYZ_is_vectorised(name: str, rng: np.random.Generator) -> None:
    display = SimulatedDisplay(name)
    RGB = rng.random((4, 5, 3))
    XYZ = display.XYZ_cd_m2(RGB)
    assert XYZ.shape == (4, 5, 3)
    for index in np.ndindex(4, 5):
        np.testing.assert_allclose(XYZ[index], display.XYZ_cd_m2(RGB[index]), rtol=TOLERANCE_FLOAT)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_RGB_raises(bad: float) -> None:
    display = SimulatedDisplay("ips")
    with pytest.raises(ValueError, match="finite"):
        display.XYZ_cd_m2((0.5, bad, 0.5))
    with pytest.raises(ValueError, match="finite"):
        display.show((0.5, bad, 0.5))
    with pytest.raises(ValueError, match="finite"):
        display.show((0.5, 0.5, 0.5), background=(bad, 0.0, 0.0))


def test_misshapen_RGB_raises() -> None:
    display = SimulatedDisplay("ips")
    with pytest.raises(ValueError, match="shape"):
        display.XYZ_cd_m2((0.5, 0.5))
    with pytest.raises(ValueError, match="one patch"):
        display.show(np.zeros((2, 3)))


def test_out_of_range_RGB_is_clipped_with_a_warning() -> None:
    display = SimulatedDisplay("ips")
    with pytest.warns(CodeValueClippedWarning):
        clipped = display.XYZ_cd_m2((1.5, -0.2, 0.5))
    np.testing.assert_array_equal(clipped, display.XYZ_cd_m2((1.0, 0.0, 0.5)))


@pytest.mark.parametrize("name", ["ips", "wide", "woled", "crosstalk"])
@settings(max_examples=50, deadline=None)
@given(
    RGB=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3),
    window_percent=st.floats(0.1, 100.0),
)
def test_XYZ_is_nan_free(name: str, RGB: list[float], window_percent: float) -> None:
    display = SimulatedDisplay(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CodeValueClippedWarning)
        XYZ = display.XYZ_cd_m2(RGB, window_percent=window_percent)
    assert np.all(np.isfinite(XYZ)) and np.all(XYZ >= 0.0)


@pytest.mark.parametrize("bad", [0.0, -5.0, 101.0, math.nan])
def test_bad_window_raises(bad: float) -> None:
    with pytest.raises(ValueError, match="window_percent"):
        SimulatedDisplay("ips").XYZ_cd_m2(WHITE, window_percent=bad)


@pytest.mark.parametrize("bad", [0, 17, 8.0, True])
def test_bad_bit_depth_raises(bad: object) -> None:
    with pytest.raises(ValueError, match="bit_depth"):
        SimulatedDisplay("ips", bit_depth=bad)  # type: ignore[arg-type]


def test_initial_patch_is_shown_at_start() -> None:
    display = SimulatedDisplay("ips", initial_RGB=(0.5, 0.5, 0.5))
    np.testing.assert_allclose(display.emitted_XYZ_cd_m2(), display.XYZ_cd_m2((0.5,) * 3))
    np.testing.assert_array_equal(display.current_RGB, (0.5, 0.5, 0.5))


def test_show_quantises_to_the_generator_bit_depth() -> None:
    display = SimulatedDisplay("ips", bit_depth=10)
    display.show((0.3, 0.3, 0.3), bit_depth=8)
    np.testing.assert_allclose(display.current_RGB, (round(0.3 * 255) / 255,) * 3)
    assert display.current_patch.bit_depth == 8


def test_settle_transient_is_exponential_with_rise_and_fall() -> None:
    clock = SimulatedClock(10.0)
    display = SimulatedDisplay("ips", clock=clock)
    black, white = display.XYZ_cd_m2(BLACK), display.XYZ_cd_m2(WHITE)
    display.show(WHITE)
    rise_s = display.rise_time_constant_s
    np.testing.assert_allclose(display.emitted_XYZ_cd_m2(), black, rtol=TOLERANCE_FLOAT)
    np.testing.assert_allclose(
        display.emitted_XYZ_cd_m2(10.0 + rise_s), white + (black - white) * math.exp(-1.0)
    )
    clock.sleep(1.0)
    np.testing.assert_allclose(display.emitted_XYZ_cd_m2(), white, rtol=1e-9)
    display.show(BLACK)
    fall_s = display.fall_time_constant_s
    assert fall_s != rise_s
    np.testing.assert_allclose(
        display.emitted_XYZ_cd_m2(11.0 + fall_s), black + (white - black) * math.exp(-1.0)
    )


def test_pipeline_delay_keeps_the_old_patch() -> None:
    clock = SimulatedClock()
    display = SimulatedDisplay("ips", clock=clock, pipeline_delay_s=0.05, response_time_s=0.01)
    black, white = display.XYZ_cd_m2(BLACK), display.XYZ_cd_m2(WHITE)
    display.show(WHITE)
    np.testing.assert_allclose(display.emitted_XYZ_cd_m2(0.049), black, rtol=TOLERANCE_FLOAT)
    np.testing.assert_allclose(
        display.emitted_XYZ_cd_m2(0.06), white + (black - white) * math.exp(-1.0)
    )
    assert display.settle_time_s(0.001) == pytest.approx(0.05 + 0.01 * math.log(1000))


def test_change_during_the_transient_starts_from_what_is_emitted() -> None:
    clock = SimulatedClock()
    display = SimulatedDisplay("ips", clock=clock, response_time_s=0.02)
    display.show(WHITE)
    clock.sleep(0.01)
    halfway = display.emitted_XYZ_cd_m2()
    display.show(BLACK)
    np.testing.assert_allclose(display.emitted_XYZ_cd_m2(), halfway, rtol=TOLERANCE_FLOAT)
    assert display.emitted_XYZ_cd_m2(0.02)[1] < halfway[1]


def test_mean_emitted_matches_sampled_average() -> None:
    clock = SimulatedClock()
    display = SimulatedDisplay("ips", clock=clock, pipeline_delay_s=0.03)
    display.show(WHITE)
    clock.sleep(0.04)
    display.show((0.2, 0.5, 0.1))
    times_s = np.linspace(0.0, 0.3, 300_001)
    sampled = np.array([display.emitted_XYZ_cd_m2(t) for t in times_s[::100]])
    exact = display.mean_emitted_XYZ_cd_m2(0.0, 0.3)
    np.testing.assert_allclose(exact, sampled.mean(axis=0), rtol=2e-3)
    np.testing.assert_allclose(
        display.mean_emitted_XYZ_cd_m2(0.1, 0.1), display.emitted_XYZ_cd_m2(0.1)
    )


def test_long_runs_keep_a_bounded_history() -> None:
    clock = SimulatedClock()
    display = SimulatedDisplay("ips", clock=clock)
    for index in range(5_000):
        display.show((index % 7 / 6,) * 3)
        clock.sleep(0.01)
    clock.sleep(1.0)
    np.testing.assert_allclose(display.emitted_XYZ_cd_m2(), display.XYZ_cd_m2(display.current_RGB))


def test_time_before_history_raises() -> None:
    clock = SimulatedClock(5.0)
    display = SimulatedDisplay("ips", clock=clock)
    with pytest.raises(ValueError, match="before"):
        display.emitted_XYZ_cd_m2(1.0)
