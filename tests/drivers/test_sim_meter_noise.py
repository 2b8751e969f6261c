"""The simulated meter's noise models: parsing, the uniform (ArgyllCMS fake) noise, scaling."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.sim import MeterNoise, SimulatedColorimeter, SimulatedDisplay, make_simulation
from drivers.sim.presets import ARGYLL_FAKE_NOISE_CD_M2, ARGYLL_FAKE_WHITE_CD_M2, parse_meter_noise

WHITE = (1.0, 1.0, 1.0)


def _white_readings(colorimeter: SimulatedColorimeter, count: int) -> np.ndarray:
    display = colorimeter.display
    display.show(WHITE)
    display.clock.sleep(1.0)
    return np.array([colorimeter.measure().XYZ_cd_m2 for _ in range(count)])


@pytest.mark.parametrize(
    "text, expected",
    [
        ("default", MeterNoise(0.002, 0.003)),
        ("none", MeterNoise(0.0, 0.0)),
        ("0.0005", MeterNoise(0.0005, 0.003)),
        ("0.0005,0.001", MeterNoise(0.0005, 0.001)),
        (" Argyll-Fake ", MeterNoise(0.0, 0.0, (0.02 / 120.4, 0.01 / 120.4, 0.04 / 120.4))),
    ],
)
def test_parse_meter_noise(text: str, expected: MeterNoise) -> None:
    parsed = parse_meter_noise(text)
    assert parsed.fraction == expected.fraction
    assert parsed.floor_cd_m2 == expected.floor_cd_m2
    np.testing.assert_allclose(parsed.uniform_of_white, expected.uniform_of_white, rtol=1e-12)


@pytest.mark.parametrize("text", ["loud", "", "0.1,0.2,0.3", "-0.1", "1.5", "0.1,nan", "0.1,-1"])
def test_bad_meter_noise_is_a_one_line_value_error(text: str) -> None:
    with pytest.raises(ValueError, match="meter noise") as error:
        parse_meter_noise(text)
    assert "\n" not in str(error.value)


def test_argyll_fake_noise_is_uniform_absolute_and_scaled_to_the_white() -> None:
    display, colorimeter, _ = make_simulation("wide", seed=2, meter_noise="argyll-fake")
    white_Y = display.XYZ_cd_m2(WHITE)[1]
    scale = white_Y / ARGYLL_FAKE_WHITE_CD_M2
    half_widths = np.array(ARGYLL_FAKE_NOISE_CD_M2) * scale
    np.testing.assert_allclose(colorimeter.uniform_noise_cd_m2, half_widths)
    assert colorimeter.noise_fraction == 0.0 and colorimeter.noise_floor_cd_m2 == 0.0
    errors = _white_readings(colorimeter, 3000) - display.XYZ_cd_m2(WHITE)
    assert np.all(np.abs(errors) <= half_widths)
    # uniform in ±h: standard deviation h/√3, and reaching close to both edges
    np.testing.assert_allclose(errors.std(axis=0), half_widths / np.sqrt(3.0), rtol=0.08)
    assert np.all(errors.max(axis=0) > 0.95 * half_widths)
    assert np.all(errors.min(axis=0) < -0.95 * half_widths)


def test_argyll_fake_is_far_quieter_than_the_default() -> None:
    spread = {}
    for noise in ("default", "argyll-fake"):
        display, colorimeter, _ = make_simulation("ips", seed=1, meter_noise=noise)
        spread[noise] = (_white_readings(colorimeter, 400) - display.XYZ_cd_m2(WHITE)).std(axis=0)
    assert np.all(spread["argyll-fake"] < spread["default"] / 10.0)


def test_default_noise_draws_as_before() -> None:
    # meter_noise="default" is the colorimeter's own default: the same readings by seed.
    _, named, _ = make_simulation("ips", seed=4, meter_noise="default")
    _, plain, _ = make_simulation("ips", seed=4)
    np.testing.assert_array_equal(_white_readings(named, 5), _white_readings(plain, 5))


def test_colorimeter_kwargs_win_over_meter_noise() -> None:
    _, colorimeter, _ = make_simulation(
        "ips", meter_noise="argyll-fake", colorimeter_kwargs={"noise_fraction": 0.01}
    )
    assert colorimeter.noise_fraction == 0.01
    assert colorimeter.uniform_noise_cd_m2[1] > 0.0


@pytest.mark.parametrize("uniform", [(-0.1, 0.0, 0.0), (0.0, float("inf"), 0.0), (0.1, 0.1)])
def test_bad_uniform_noise_raises(uniform: tuple[float, ...]) -> None:
    with pytest.raises(ValueError, match="uniform_noise_cd_m2"):
        SimulatedColorimeter(SimulatedDisplay("ips"), uniform_noise_cd_m2=uniform)  # type: ignore[arg-type]
