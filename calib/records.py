"""What a run produces, as frozen records: timing, readings, the fit, the report.

Each stage returns one of these and the next stage reads it; nothing is written back.
The reports serialise with ``to_json()`` (a JSON-ready dict, keys in the order the
``--json`` output has always had) and print with :mod:`calib.report`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # annotations only: the command line imports this before numpy is needed
    import numpy as np
    from numpy.typing import NDArray

    from calib.adaptive import AdaptiveResult
    from calib.calibration.run import CalibrationResult
    from calib.model.base import DisplayModel
    from calib.patches import Plan
    from calib.specs import FitSpec
    from calib.timing.latency import SettledReading
    from calib.timing.settle import SettleModel
    from profiles.icc.profile import ICCProfile

__all__ = [
    "CalibrationReport",
    "FitReport",
    "FitResult",
    "Measurements",
    "PatchCounts",
    "Timing",
]


@dataclass(frozen=True)
class Timing:
    """How long to wait after each patch change, and how long a reading takes.

    ``settle_model`` sizes each wait by its jump (measured at the start of a run); without
    one the runner waits ``settle_time_s`` after every patch. ``reading_time_s`` (measured
    with the settle model) feeds the time estimates.
    """

    settle_time_s: float = 0.2
    settle_model: SettleModel | None = None
    reading_time_s: float | None = None
    #: Readings the latency measurement took (0 when none was made in this run).
    latency_readings: int = 0
    #: Its readings of its grey patches once settled (an adaptive plan takes them as its own).
    settled_readings: tuple[SettledReading, ...] = ()


@dataclass(frozen=True)
class Measurements:
    """The readings of a whole plan, in plan order."""

    plan: Plan
    XYZ_cd_m2: NDArray[np.float64]
    instrument: str
    journal: Path
    measured: int
    from_journal: int
    measuring_time_s: float
    adaptive: AdaptiveResult | None = None
    #: The fit options the run was measured for (a resumed run's are its journal's).
    fit: FitSpec | None = None
    #: The calibration phase (curves, figures), in a calibrating run.
    calibration: CalibrationResult | None = None


@dataclass(frozen=True)
class FitReport:
    """What was fitted and how well: held out, and the self-fit (labelled as such).

    ``heldout_dE2000`` and ``fit_dE2000`` are ΔE2000 statistics (mean, p95, max, count)
    with a ``method`` entry saying where the held-out patches came from.
    """

    model: str
    model_requested: str
    primaries_xy: dict[str, list[float]]
    white: dict[str, Any]
    black_cd_m2: float
    contrast: float | None
    effective_gamma: float
    curves: list[str]
    heldout_dE2000: dict[str, Any]
    fit_dE2000: dict[str, Any]
    model_choice: dict[str, Any] | None = None
    warnings: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """Return the report as a JSON-ready dict."""
        out: dict[str, Any] = {
            "model": self.model,
            "model_requested": self.model_requested,
            "primaries_xy": self.primaries_xy,
            "white": self.white,
            "black_cd_m2": self.black_cd_m2,
            "contrast": self.contrast,
            "effective_gamma": self.effective_gamma,
            "curves": self.curves,
            "heldout_dE2000": self.heldout_dE2000,
            "fit_dE2000": self.fit_dE2000,
        }
        if self.model_choice is not None:
            out["model_choice"] = self.model_choice
        if self.warnings:
            out["warnings"] = list(self.warnings)
        return out


@dataclass(frozen=True)
class FitResult:
    """The fitted model, its ICC profile (when asked for) and the report scored on it."""

    model: DisplayModel
    report: FitReport
    profile: ICCProfile | None = None


@dataclass(frozen=True)
class PatchCounts:
    """How many patches were fitted and held out, and (live runs) where they came from."""

    fit: int
    verify: int
    measured: int | None = None
    from_journal: int | None = None

    def to_json(self) -> dict[str, int]:
        out = {"fit": self.fit, "verify": self.verify}
        if self.measured is not None:
            out["measured"] = self.measured
        if self.from_journal is not None:
            out["from_journal"] = self.from_journal
        return out


@dataclass(frozen=True)
class CalibrationReport:
    """The whole report of ``calib calibrate`` or ``calib profile``.

    ``journal``, ``meter`` and ``measuring_time_s`` belong to a live measurement;
    ``adaptive`` to an adaptive one. ``gamut`` is :func:`calib.gamut.gamut_report`'s.
    """

    fit: FitReport
    profile: Path
    measurements: Path
    patches: PatchCounts
    gamut: dict[str, Any]
    journal: Path | None = None
    meter: str | None = None
    measuring_time_s: float | None = None
    adaptive: dict[str, Any] | None = None
    warnings: tuple[str, ...] = field(default=())
    #: The calibration phase of a calibrating run, and the ``.cal`` written.
    calibration: CalibrationResult | None = None
    cal_file: Path | None = None
    #: The held-out patches (RGB, XYZ cd/m², sample ids) and the white and black read
    #: (for ``--html``; not in ``--json``).
    verification: tuple[Any, Any, tuple[str, ...]] | None = None
    white_black: tuple[Any, Any] = (None, None)

    @property
    def all_warnings(self) -> tuple[str, ...]:
        """The fit's warnings and the run's own (e.g. relative luminances)."""
        return self.fit.warnings + self.warnings

    def to_json(self) -> dict[str, Any]:
        """Return the report as a JSON-ready dict (what ``--json`` prints)."""
        out = self.fit.to_json()
        if self.all_warnings:
            out["warnings"] = list(self.all_warnings)
        out["profile"] = str(self.profile)
        out["measurements"] = str(self.measurements)
        if self.journal is not None:
            out["journal"] = str(self.journal)
        if self.meter is not None:
            out["meter"] = self.meter
        out["patches"] = self.patches.to_json()
        if self.measuring_time_s is not None:
            out["measuring_time_s"] = round(self.measuring_time_s, 2)
        if self.adaptive is not None:
            out["adaptive"] = self.adaptive
        if self.calibration is not None:
            out["calibration"] = self.calibration.to_json()
            out["calibration"]["cal_file"] = str(self.cal_file)
            out["readings"] = {
                **self.calibration.readings,
                "profile": self.patches.measured if self.patches.measured is not None else 0,
            }
        out["gamut"] = self.gamut
        return out
