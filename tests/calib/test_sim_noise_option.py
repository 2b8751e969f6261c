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


def test_sim_luminance_scales_the_display_and_the_fake_noise_with_it(
    meters: list[SimulatedColorimeter], tmp_path: Path
) -> None:
    given = ("--sim-luminance", "120.4", "--sim-noise", "argyll-fake")
    result = run_calib_in_process("latency", "--display", "ips", *given, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    (meter,) = meters
    white, black = (meter.display.XYZ_cd_m2(RGB) for RGB in ((1, 1, 1), (0, 0, 0)))
    assert white[1] == pytest.approx(120.4, rel=1e-9)
    # the same panel, dimmer: ips's 801:1 contrast and its bluish black are kept
    assert white[1] / black[1] == pytest.approx(801.0, rel=1e-6)
    assert black[0] / black[1] == pytest.approx(0.255 / 0.235, rel=1e-6)
    # at 120.4 cd/m² the fake display's noise is its own ±0.01 cd/m² in Y
    assert meter.uniform_noise_cd_m2[1] == pytest.approx(0.01, rel=1e-9)


@pytest.mark.parametrize("value", ["0", "-5", "bright"])
def test_bad_luminances_are_a_one_line_usage_error(tmp_path: Path, value: str) -> None:
    result = run_calib_in_process(
        "calibrate", "--sim-luminance", value, "-o", "x.icc", cwd=tmp_path
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "--sim-luminance" in lines[0], result.stderr


def _interrupted(tmp_path: Path, *given: str) -> str:
    result = run_calib_in_process(
        "measure", "--grey-steps", "3", "--ramp-steps", "2", "--verify", "8", "-o", "m.ti3",
        "--display", "wide", "--sim-stop-after", "5", *given, cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 1 and "Resume with" in result.stderr, result.stderr
    return "m.journal.ti3"


def test_a_resumed_run_reads_the_same_simulated_meter_and_display(
    meters: list[SimulatedColorimeter], tmp_path: Path
) -> None:
    journal = _interrupted(tmp_path, "--sim-noise", "argyll-fake", "--sim-luminance", "100")
    resumed = run_calib_in_process("measure", "--resume", journal, "-o", "m.ti3", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    first, again = meters
    for meter in (first, again):
        assert meter.noise_fraction == 0.0
        assert meter.display.XYZ_cd_m2((1, 1, 1))[1] == pytest.approx(100.0, rel=1e-9)
        assert meter.uniform_noise_cd_m2[1] == pytest.approx(0.01 * 100.0 / 120.4, rel=1e-9)


@pytest.mark.parametrize(
    "given, says",
    [
        (("--sim-noise", "default"), "--sim-noise argyll-fake"),
        (("--sim-luminance", "90"), "--sim-luminance 100.0"),
    ],
)
def test_resuming_with_other_simulator_settings_names_both(
    tmp_path: Path, given: tuple[str, ...], says: str
) -> None:
    journal = _interrupted(tmp_path, "--sim-noise", "argyll-fake", "--sim-luminance", "100")
    resumed = run_calib_in_process(
        "measure", "--resume", journal, "-o", "m.ti3", *given, cwd=tmp_path
    )
    assert resumed.returncode != 0 and "Traceback" not in resumed.stderr
    assert says in resumed.stderr and given[0] in resumed.stderr.split("says", 1)[1]


def test_a_journal_with_a_meter_noise_no_command_gives_is_refused_in_one_line(
    tmp_path: Path,
) -> None:
    journal = tmp_path / _interrupted(tmp_path)
    text = journal.read_text()
    assert '"sim_noise": "default"' in text
    journal.write_text(text.replace('"sim_noise": "default"', '"sim_noise": "loud"'))
    resumed = run_calib_in_process("measure", "--resume", journal.name, "-o", "m.ti3", cwd=tmp_path)
    assert resumed.returncode == 1 and "Traceback" not in resumed.stderr
    lines = [line for line in resumed.stderr.splitlines() if line.strip()]
    assert "meter noise 'loud'" in lines[-1], resumed.stderr
