"""The calibration phase inside a ``calibrate`` run: on open devices, or replayed from a journal.

:func:`calibrate_devices` runs :func:`calib.calibration.run.run_calibration_phase` with
the run's runner (which journals every reading) and leaves the final curves loaded in
``devices.generator``, so the profile that follows is measured through them.
:func:`replay_calibration` rebuilds the result from a finished journal's readings with
nothing opened (a run that stopped after measuring).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NoReturn

from calib.calibration.run import CalibrationResult, run_calibration_phase
from calib.errors import CalibError

if TYPE_CHECKING:
    from collections.abc import Sequence

    import numpy as np
    from numpy.typing import NDArray

    from calib.devices import Devices
    from calib.patches import Plan
    from calib.sequence import MeasuredPatch, Runner
    from calib.specs import RunSpecs
    from profiles.argyll import Ti3Journal

__all__ = ["calibrate_devices", "replay_calibration", "reuse_in_plan"]


def calibrate_devices(
    specs: RunSpecs, devices: Devices, runner: Runner, done: dict[str, MeasuredPatch]
) -> CalibrationResult:
    """Calibrate on ``devices``; the final curves stay loaded in ``devices.generator``."""
    from drivers.generators.calibrated import max_bit_depth

    spec = specs.calibration
    link_bits = max(specs.devices.bit_depth, max_bit_depth(devices.generator))
    result, generator = run_calibration_phase(
        spec.target(),
        runner,
        done,
        accuracy_dE=spec.calibration_accuracy,
        budget=spec.calibration_budget,
        link_bits=link_bits,
    )
    devices.generator = generator
    return result


def reuse_in_plan(
    result: CalibrationResult,
    plan: Plan,
    done: dict[str, MeasuredPatch],
    journal: Ti3Journal,
) -> dict[str, MeasuredPatch]:
    """Return the plan's patches the calibration has read (:mod:`calib.calibration.reuse`),
    each written to ``journal`` under its plan sample id."""
    from calib.calibration.reuse import reused_readings

    def record(patch: MeasuredPatch) -> None:
        journal.append(patch.sample_id, patch.RGB, patch.reading.XYZ_cd_m2)

    return reused_readings(result, plan, done, record)


class _JournalOnly:
    """A generator for a replay: every patch must come from the journal."""

    def __init__(self, where: str) -> None:
        self.where = where

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        raise CalibError(f"{self.where}: the journal lacks calibration readings it needs")

    def load_video_lut(self, curves: NDArray[np.float64] | None) -> None:
        """Nothing is shown, so nothing is loaded."""

    def close(self) -> None:
        """Nothing to close."""


def replay_calibration(specs: RunSpecs, done: dict[str, MeasuredPatch]) -> CalibrationResult:
    """Return the calibration of a finished journal, from its ``cal-`` readings alone."""
    from calib.sequence import Runner
    from drivers.clock import SimulatedClock

    where = str(specs.journal.path)
    runner = Runner(_JournalOnly(where), _NoMeter(where), SimulatedClock(), settle_time_s=0.0)
    spec = specs.calibration
    result, _ = run_calibration_phase(
        spec.target(),
        runner,
        done,
        accuracy_dE=spec.calibration_accuracy,
        budget=spec.calibration_budget,
        link_bits=16,
    )
    return result


class _NoMeter:
    def __init__(self, where: str) -> None:
        self.where = where

    @property
    def identity(self) -> str:
        return "journal"

    def measure(self) -> NoReturn:
        raise CalibError(f"{self.where}: the journal lacks calibration readings it needs")

    def close(self) -> None:
        """Nothing to close."""
