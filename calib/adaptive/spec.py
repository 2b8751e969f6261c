"""What an adaptive run aims for, where it starts, and what it returns.

:class:`AdaptiveSpec` is stored in the journal (``TRISTIM_ADAPTIVE``) so that a run can
resume; :func:`start_set` is the designed start; :class:`AdaptiveResult` holds the
readings with their roles and an account of the rounds.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError

if TYPE_CHECKING:
    from calib.adaptive.noise import Repeatability

__all__ = [
    "AdaptiveResult",
    "AdaptiveSpec",
    "AdaptiveStep",
    "MeasureFunction",
    "start_set",
]

#: ``measure(RGB (N, 3), role)`` → XYZ (N, 3) cd/m²; the session journals behind it.
MeasureFunction = Callable[[NDArray[np.float64], str], NDArray[np.float64]]


@dataclass(frozen=True)
class AdaptiveSpec:
    """What an adaptive run aims for; stored in the journal so a run can resume.

    Attributes
    ----------
    accuracy_dE
        Target mean ΔE2000 of the chosen model: its cross-validated mean with the meter's
        noise taken out (``None``: no target, measure until a budget runs out or more
        patches stop helping).
    max_patches
        Most fitting patches to measure (the start set included).
    time_budget_s
        Most measuring time for the fitting patches, s (the verification set comes after).
    verification
        Held-out patches measured after the fit set is complete, never fitted.
    seed
        Seeds the pool and the verification set.
    growth
        Each round adds this fraction of the patches measured so far (at least ``min_batch``).
    min_batch
        Fewest patches a round adds.
    plateau
        Stop when two rounds in a row improve the best error by less than this fraction.
    targeted_fraction
        Share of each round's patches placed where the fit is least certain; the rest
        continue the space-filling sequence. None on a non-additive display: its LUT
        needs even cover (targeting there measured worse than plain Sobol, 0.79 against
        0.73 ΔE2000 on ``woled`` at 150 patches).
    repeats
        Patches of the start set read again right after it for the meter's noise: white
        and the ½ grey (2), or none (0: a journal written before the repeats, which
        resumes as it was measured, its stop rule without the noise).
    """

    accuracy_dE: float | None = 0.5
    max_patches: int = 300
    time_budget_s: float | None = None
    verification: int = 8
    seed: int = 0
    growth: float = 0.3
    min_batch: int = 6
    plateau: float = 0.03
    targeted_fraction: float = 0.5
    repeats: int = 2

    def check(self) -> None:
        """Raise :class:`CalibError` for a target or budget the loop cannot work with."""
        if self.accuracy_dE is not None and not self.accuracy_dE > 0:
            raise CalibError(f"--accuracy must be > 0 ΔE2000, got {self.accuracy_dE}")
        if self.repeats not in range(3):
            raise CalibError(f"the adaptive plan repeats 0 to 2 patches, not {self.repeats}")
        first = len(start_set(self.seed)) + self.repeats
        if self.max_patches < first:
            raise CalibError(
                f"--patches {self.max_patches} is below the {first} patches of the start set"
            )
        if self.time_budget_s is not None and not self.time_budget_s > 0:
            raise CalibError(f"--time-budget must be > 0 s, got {self.time_budget_s}")

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> AdaptiveSpec:
        try:
            return cls(**({"repeats": 0} | json.loads(text)))
        except (TypeError, ValueError) as exc:
            raise CalibError(f"the journal's adaptive plan is not valid: {exc}") from None


def start_set(seed: int = 0, mixes: int = 8) -> NDArray[np.float64]:
    """Return the designed start set: 22 patches with the default 8 mixes.

    White, black, the three primaries and three secondaries at full drive (what the
    additivity check needs), greys at 1/4, 1/2, 3/4, each primary at half drive (the tone
    curves), and ``mixes`` scrambled-Sobol points (the interior).
    """
    from scipy.stats import qmc

    corners = [
        [1, 1, 1],
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [0, 1, 1],
        [1, 0, 1],
        [1, 1, 0],
    ]
    greys = [[v, v, v] for v in (0.25, 0.5, 0.75)]
    halves = [[0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]]
    sobol = qmc.Sobol(d=3, scramble=True, seed=20_000 + seed).random(max(mixes, 1))[:mixes]
    return np.vstack([np.array(corners + greys + halves, dtype=np.float64), sobol])


@dataclass(frozen=True)
class AdaptiveStep:
    """One round: how many patches, each candidate's cross-validated mean, the choice.

    ``noise_dE`` is the mean ΔE2000 the meter's noise alone explains over the scored patches,
    ``model_dE`` the chosen model's held-out mean with that share taken out (what the target
    is compared with); NaN when not known.
    """

    patches: int
    candidates: dict[str, float]
    chosen: str
    chosen_dE: float
    measuring_time_s: float
    noise_dE: float = float("nan")
    model_dE: float = float("nan")


@dataclass
class AdaptiveResult:
    """The readings of an adaptive run and how it went."""

    RGB: NDArray[np.float64]
    XYZ_cd_m2: NDArray[np.float64]
    roles: tuple[str, ...]
    steps: list[AdaptiveStep]
    stopped_because: str
    additivity_error: float | None
    additive: bool
    candidates: tuple[str, ...]
    rereads: int = 0
    notes: list[str] = field(default_factory=list)
    repeatability: Repeatability | None = None
    #: Fitting patches that took a settled reading of the latency measurement.
    reused_from_latency: int = 0

    def summary(self) -> dict[str, object]:
        """Return a JSON-ready account of the run for the report."""
        return {
            "stopped_because": self.stopped_because,
            "additivity_error": None
            if self.additivity_error is None
            else round(self.additivity_error, 4),
            "additive": self.additive,
            "candidates": list(self.candidates),
            "rereads": self.rereads,
            "reused_from_latency": self.reused_from_latency,
            "repeatability": None if self.repeatability is None else self.repeatability.as_dict(),
            "rounds": [
                {
                    "patches": s.patches,
                    "chosen": s.chosen,
                    "cv_mean_dE2000": round(s.chosen_dE, 4),
                    "noise_dE2000": _rounded(s.noise_dE),
                    "model_dE2000": _rounded(s.model_dE),
                    "candidates": {k: round(v, 4) for k, v in s.candidates.items()},
                    "measuring_time_s": round(s.measuring_time_s, 2),
                }
                for s in self.steps
            ],
        }


def _rounded(value: float) -> float | None:
    """Round for JSON; NaN (not known) becomes ``None``."""
    return None if value != value else round(value, 4)
