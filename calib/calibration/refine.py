"""Refining the curves by measurement: greys read through them, the model corrected by them.

Each pass measures grey levels through the current curves. Every grey read so far (the
characterisation's and each pass's) corrects the model along the grey axis
(:mod:`calib.calibration.corrected`: the model's error where the code values were, as a
share of its luminance, smoothed along the axis), and the next curves invert the
corrected model at the targets. A pass that would move no grey by more than half of
``accuracy_dE`` is not taken; nor is one the reading budget cannot pay for. The curves
kept are always ones that were measured.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from calib.calibration.corrected import grey_corrected
from calib.calibration.curves import CURVE_ENTRIES, ResolvedTarget, curves_for, grey_targets

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from calib.model.base import XYZPredictor

__all__ = [
    "FIRST_PASS_EXTRA_WHITES",
    "REFINE_LEVELS",
    "GreyPass",
    "MeasureGreys",
    "Refinement",
    "refine",
    "sample_curves",
]

#: The grey inputs a pass measures (8-bit code values, so every link shows them exactly):
#: 5 %, 10 %, 15 % (the dark end, where the error changes fastest) and each tenth, white
#: three times (its reading sets the white point, and a meter's noise is largest there).
REFINE_LEVELS = tuple(
    round(v * 255) / 255
    for v in (0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.0, 1.0)
)

#: More readings of white in the first pass. The curves a pass measures come from the
#: readings before it, so the last pass's whites check the white and the first pass's
#: set it; and the white's chromaticity is what a meter's noise moves most (one reading
#: of a 0.2 % meter is 0.59 ΔE2000 off on average, the mean of n about 0.59/√n). On the
#: simulated ``ips`` display, 30 seeds: the white 0.29 mean, over 0.5 on 3 runs, with
#: three; 0.26, over 0.5 on 1, with six (``docs/benchmarks.md``).
FIRST_PASS_EXTRA_WHITES = 3

#: Measure greys ``v`` (K,) through ``curves`` (N, 3) in pass ``index``; return XYZ (K, 3).
MeasureGreys = Callable[["NDArray[np.float64]", "NDArray[np.float64]", int], "NDArray[np.float64]"]


@dataclass(frozen=True)
class GreyPass:
    """One pass: the greys measured, through which curves, and how far each missed."""

    index: int
    v: NDArray[np.float64]
    XYZ_cd_m2: NDArray[np.float64]
    target_XYZ_cd_m2: NDArray[np.float64]
    delta_E: NDArray[np.float64]


@dataclass(frozen=True)
class Refinement:
    """The refined curves and how they were reached."""

    curves: NDArray[np.float64]
    model_curves: NDArray[np.float64]
    passes: tuple[GreyPass, ...]
    readings: int
    met: bool
    accuracy_dE: float
    resolved: ResolvedTarget
    targets_XYZ_cd_m2: NDArray[np.float64]

    def target_at(self, v: ArrayLike) -> NDArray[np.float64]:
        """Return the XYZ (…, 3) the greys at inputs ``v`` are aimed at, cd/m²."""
        return sample_curves(self.targets_XYZ_cd_m2, v)

    def final_greys(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return each level's latest readings (averaged where read more than once in a pass)
        through the final curves: v (K,), XYZ (K, 3)."""
        latest: dict[float, NDArray[np.float64]] = {}
        for grey_pass in self.passes:
            for v in np.unique(grey_pass.v):
                latest[float(v)] = grey_pass.XYZ_cd_m2[grey_pass.v == v].mean(axis=0)
        v = np.array(sorted(latest))
        return v, np.array([latest[k] for k in v]).reshape(-1, 3)


def sample_curves(curves: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """Return the code values (…, 3) curves (N, 3) at evenly spaced inputs give at greys ``v``."""
    from drivers.curves import apply_curves

    v = np.asarray(v, dtype=np.float64)
    return apply_curves(np.asarray(curves, dtype=np.float64), np.stack([v, v, v], axis=-1))


def _delta_E(
    XYZ: NDArray[np.float64], target: NDArray[np.float64], white: NDArray[np.float64]
) -> NDArray[np.float64]:
    from calib.colorimetry import XYZ_to_Lab_relative, delta_E2000

    return delta_E2000(XYZ_to_Lab_relative(XYZ, white), XYZ_to_Lab_relative(target, white))


_DIMMED = "the white measured dimmer than the model predicted"


def _without_dimmed(notes: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(n for n in notes if not n.startswith(_DIMMED))


def _dimmed_note(resolved: ResolvedTarget, scale: float) -> str:
    luminance = resolved.white_cd_m2 * scale
    return f"{_DIMMED}: aiming at {luminance:.1f} cd/m², the most it shows at this white"


def _white_scale(
    model: XYZPredictor, white: NDArray[np.float64], resolved: ResolvedTarget
) -> float:
    """The largest share (≤ 1) of the corrected white the model can still show."""
    from calib.calibration.invert import invert_model

    shares = np.linspace(0.9, 1.0, 21)
    _, met = invert_model(model, shares[:, None] * white[None, :], tolerance=1e-6)
    if met[-1] or not met.any():
        return 1.0
    requested = resolved.target.luminance_cd_m2
    best = float(shares[met].max())
    if requested is not None and requested < resolved.white_cd_m2 * best:
        return 1.0
    return best


def _pass_levels(
    levels: tuple[float, ...], first_extra_whites: int, native_black: bool
) -> tuple[NDArray[np.float64], int]:
    """Return a later pass's greys and the first pass's extra readings of white.

    A black moved off the display's own is sent through the curves, so every pass
    measures it too; it takes the place of one of the pass's readings of white (where
    white is read more than once), so a pass reads as many greys either way and the
    default budget still pays for two passes (17 + 14 readings).
    """
    extra = first_extra_whites if 1.0 in levels else 0
    if native_black:
        return np.array(levels, dtype=np.float64), extra
    later = list(levels)
    if later.count(1.0) > 1:
        later.remove(1.0)
    return np.array((0.0, *later), dtype=np.float64), extra


def refine(
    model: XYZPredictor,
    resolved: ResolvedTarget,
    *,
    measure: MeasureGreys,
    accuracy_dE: float,
    budget: int,
    start_greys: tuple[ArrayLike, ArrayLike],
    levels: tuple[float, ...] = REFINE_LEVELS,
    first_extra_whites: int = FIRST_PASS_EXTRA_WHITES,
    entries: int = CURVE_ENTRIES,
    native_Y_cd_m2: ArrayLike | None = None,
) -> Refinement:
    """Return curves refined by measuring greys through them (see the module notes).

    ``start_greys`` are the code values (K, 3) and XYZ (K, 3) of greys read before (the
    characterisation's white, black and greys), which correct ``model`` from the start.
    ``budget`` counts the readings the passes may take; a first pass needs ``len(levels)``
    and ``first_extra_whites`` more readings of white (when ``levels`` has white).
    """
    v_all = np.linspace(0.0, 1.0, entries)
    sent_all = np.asarray(start_greys[0], dtype=np.float64).reshape(-1, 3)
    read_all = np.asarray(start_greys[1], dtype=np.float64).reshape(-1, 3)
    current = grey_corrected(model, sent_all, read_all)
    targets = grey_targets(current, resolved, v_all, native_Y_cd_m2)
    white = targets[-1]
    curves = curves_for(current, targets, native_black=resolved.native_black)
    model_curves = curves

    def target_at(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return sample_curves(targets, v)

    passes: list[GreyPass] = []
    later, extra_whites = _pass_levels(levels, first_extra_whites, resolved.native_black)
    todo = np.append(later, np.ones(extra_whites))
    readings = 0
    while readings + len(todo) <= budget:
        XYZ = np.asarray(measure(todo, curves, len(passes) + 1), dtype=np.float64).reshape(-1, 3)
        readings += len(todo)
        sent_all = np.vstack([sent_all, sample_curves(curves, todo)])
        read_all = np.vstack([read_all, XYZ])
        delta_E = _delta_E(XYZ, target_at(todo), white)
        passes.append(GreyPass(len(passes) + 1, todo, XYZ, target_at(todo), delta_E))
        current = grey_corrected(model, sent_all, read_all)
        scale = _white_scale(current, targets[-1], resolved)
        if scale < 1.0:  # the display's white is dimmer than the model said: aim lower
            resolved = dataclasses.replace(
                resolved,
                white_cd_m2=resolved.white_cd_m2 * scale,
                notes=(*_without_dimmed(resolved.notes), _dimmed_note(resolved, scale)),
            )
        targets = grey_targets(current, resolved, v_all, native_Y_cd_m2)
        corrected = curves_for(current, targets, native_black=resolved.native_black)
        moved = _delta_E(
            current.XYZ_cd_m2(sample_curves(corrected, todo)),
            current.XYZ_cd_m2(sample_curves(curves, todo)),
            white,
        )
        todo = later
        if float(np.max(moved)) < 0.5 * accuracy_dE or readings + len(todo) > budget:
            break
        curves = corrected
    met = bool(passes) and float(np.mean(passes[-1].delta_E)) <= accuracy_dE
    return Refinement(
        curves, model_curves, tuple(passes), readings, met, accuracy_dE, resolved, targets
    )
