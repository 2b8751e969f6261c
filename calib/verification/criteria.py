"""Pass/fail criteria presets for a verification, with where each threshold comes from.

========================  ==================================================================
preset                    criteria (each "≤")
========================  ==================================================================
``displaycal``            white ΔE2000 2, mean ΔE2000 1.5, max ΔE2000 4, mean ΔE76 3, grey
                          balance mean ΔC 1.0, grey a*/b* range 2.0 (DisplayCAL nominal)
``displaycal-recommended``  1, 1, 3, 1.5, 0.5, 1.5 (DisplayCAL recommended)
``iso14861``              mean ΔE2000 2.5, 99th percentile ΔE2000 4.5 (ISO 14861:2015 colour
                          accuracy, as DisplayCAL evaluates it on its 318-patch chart)
========================  ==================================================================

Source: DisplayCAL 3.9.10 ``share/DisplayCAL/report/compare.variables.js``, as summarised
in the project's reference notes (anchors, section B2). The nominal values derive from
UGRA/Fogra Media Wedge and UDACT; the recommended ones are DisplayCAL's stricter picks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from calib.errors import CalibError
from calib.verification.figures import Figures

__all__ = [
    "CRITERIA_PRESETS",
    "Criterion",
    "CriterionResult",
    "Judgement",
    "judge",
]

_DISPLAYCAL = "DisplayCAL 3.9.10 report/compare.variables.js"
_ISO = "ISO 14861:2015 colour accuracy (DisplayCAL 3.9.10 report/compare.variables.js)"


@dataclass(frozen=True)
class Criterion:
    """One threshold on one figure: ``figure`` (a key of :data:`FIGURE_VALUES`) ≤ ``limit``."""

    label: str
    figure: str
    limit: float
    source: str


def _displaycal(
    white: float, mean: float, peak: float, mean76: float, dC: float, ab: float, tag: str
) -> tuple[Criterion, ...]:
    source = f"{_DISPLAYCAL} ({tag})"
    return (
        Criterion("white point ΔE2000", "white_dE2000", white, source),
        Criterion("mean ΔE2000", "mean_dE2000", mean, source),
        Criterion("max ΔE2000", "max_dE2000", peak, source),
        Criterion("mean ΔE76", "mean_dE76", mean76, source),
        Criterion("grey balance mean ΔC*", "grey_mean_dC", dC, source),
        Criterion("grey balance a*/b* range", "grey_ab_range", ab, source),
    )


#: Preset name -> its criteria.
CRITERIA_PRESETS: dict[str, tuple[Criterion, ...]] = {
    "displaycal": _displaycal(2.0, 1.5, 4.0, 3.0, 1.0, 2.0, "nominal"),
    "displaycal-recommended": _displaycal(1.0, 1.0, 3.0, 1.5, 0.5, 1.5, "recommended"),
    "iso14861": (
        Criterion("mean ΔE2000", "mean_dE2000", 2.5, _ISO),
        Criterion("99th percentile ΔE2000", "p99_dE2000", 4.5, _ISO),
    ),
}


def _figure_values(figures: Figures) -> dict[str, float | None]:
    """The figures a criterion can name, None where the verification has none."""

    def stat(formula: str, name: str) -> float | None:
        values = figures.delta_E.get(formula)
        return None if values is None or not values.get("count") else values[name]

    grey = figures.grey_balance
    return {
        "white_dE2000": figures.white_delta_E2000,
        "mean_dE2000": stat("2000", "mean"),
        "max_dE2000": stat("2000", "max"),
        "p99_dE2000": stat("2000", "p99"),
        "mean_dE76": stat("76", "mean"),
        "grey_mean_dC": None if grey is None else grey["mean_dC"],
        "grey_ab_range": None if grey is None else grey["ab_range"],
    }


@dataclass(frozen=True)
class CriterionResult:
    """A criterion with the figure measured and whether it passed (None: no such figure)."""

    criterion: Criterion
    value: float | None
    passed: bool | None

    def to_json(self) -> dict[str, Any]:
        """Return the result as plain JSON values."""
        return {
            "label": self.criterion.label,
            "figure": self.criterion.figure,
            "limit": self.criterion.limit,
            "source": self.criterion.source,
            "value": self.value,
            "passed": self.passed,
        }


@dataclass(frozen=True)
class Judgement:
    """A preset's criteria applied to one verification."""

    preset: str
    results: tuple[CriterionResult, ...]

    @property
    def passed(self) -> bool:
        """Get whether every criterion that could be evaluated passed (and one could)."""
        evaluated = [r.passed for r in self.results if r.passed is not None]
        return bool(evaluated) and all(evaluated)

    def to_json(self) -> dict[str, Any]:
        """Return the judgement as plain JSON values."""
        return {
            "preset": self.preset,
            "passed": self.passed,
            "criteria": [r.to_json() for r in self.results],
        }


def judge(figures: Figures, preset: str) -> Judgement:
    """Apply the criteria ``preset`` to ``figures``.

    A figure equal to its limit passes (the criteria are "≤"). A figure the verification
    has not got (no greys at ≥ 1 % of white for the grey balance) is not evaluated.

    Raises
    ------
    CalibError
        An unknown preset.
    """
    criteria = CRITERIA_PRESETS.get(preset)
    if criteria is None:
        raise CalibError(
            f"unknown --criteria {preset!r}: choose one of {', '.join(CRITERIA_PRESETS)}"
        )
    values = _figure_values(figures)
    results = []
    for criterion in criteria:
        value = values[criterion.figure]
        if value is None or not math.isfinite(value):
            results.append(CriterionResult(criterion, None, None))
        else:
            results.append(CriterionResult(criterion, value, bool(value <= criterion.limit)))
    return Judgement(preset, tuple(results))
