"""``--sim-noise``: the simulated meter's noise from the command line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import drivers.sim
from drivers.sim import SimulatedColorimeter
from tests.helpers import run_calib_in_process


@pytest.fixture
def meters(monkeypatch: pytest.MonkeyPatch) -> list[SimulatedColorimeter]:
    """The simulated meters the command opens (make_simulation wrapped)."""
    opened: list[SimulatedColorimeter] = []
    original = drivers.sim.make_simulation

    def recording(*args: Any, **kwargs: Any) -> Any:
        display, meter, generator = original(*args, **kwargs)
        opened.append(meter)
        return display, meter, generator

    monkeypatch.setattr(drivers.sim, "make_simulation", recording)
    return opened


@pytest.mark.parametrize(
    "given, fraction, floor, uniform_Y_cd_m2",
    [
        ((), 0.002, 0.003, 0.0),
        (("--sim-noise", "0.0005,0.01"), 0.0005, 0.01, 0.0),
        # wide's white is 200 cd/m²: ArgyllCMS's ±0.01 cd/m² at 120.4 scaled to it
        (("--sim-noise", "argyll-fake"), 0.0, 0.0, 0.01 * 200.0 / 120.4),
    ],
)
def test_the_option_reaches_the_meter(
    meters: list[SimulatedColorimeter],
    tmp_path: Path,
    given: tuple[str, ...],
    fraction: float,
    floor: float,
    uniform_Y_cd_m2: float,
) -> None:
    result = run_calib_in_process("latency", "--display", "wide", *given, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    (meter,) = meters
    assert meter.noise_fraction == fraction
    assert meter.noise_floor_cd_m2 == floor
    np.testing.assert_allclose(meter.uniform_noise_cd_m2[1], uniform_Y_cd_m2, rtol=1e-3)


@pytest.mark.parametrize("value", ["loud", "0.1,-1", "2"])
def test_bad_values_are_a_one_line_usage_error(tmp_path: Path, value: str) -> None:
    result = run_calib_in_process("calibrate", "--sim-noise", value, "-o", "x.icc", cwd=tmp_path)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert "--sim-noise" in lines[0] and repr(value) in lines[0]
    assert not (tmp_path / "x.icc").exists()
