"""Refining the curves by measurement: greys read through them, corrected where the model is off.

Each pass measures grey levels through the current curves. Where a reading misses its
target, the model's error there (reading minus prediction, at the code values the curves
sent) is kept as a correction; the correction between the measured levels is interpolated
(monotone cubic in the share of the target luminance), and the next curves invert the
model toward target minus correction. A pass re-measures only the levels still outside
``accuracy_dE``; the run stops when every level is within it, or before a pass that the
reading budget cannot pay for (the curves kept are always ones that were measured).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from calib.calibration.curves import CURVE_ENTRIES, ResolvedTarget, curves_for, grey_targets

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from calib.model.base import XYZPredictor

__all__ = ["REFINE_LEVELS", "GreyPass", "MeasureGreys", "Refinement", "refine", "sample_curves"]

#: The grey inputs a first pass measures (8-bit code values, so every link shows them
#: exactly): 5 % and each tenth, white three times (its reading sets the white point, and
#: a meter's noise is largest there).
REFINE_LEVELS = tuple(
    round(v * 255) / 255 for v in (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.0, 1.0)
)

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
    """Return the code values (…, 3) curves (N, 3) at evenly spaced inputs give at ``v``."""
    curves = np.asarray(curves, dtype=np.float64)
    x = np.linspace(0.0, 1.0, len(curves))
    v = np.asarray(v, dtype=np.float64)
    return np.stack([np.interp(v, x, curves[:, c]) for c in range(3)], axis=-1)


def _delta_E(
    XYZ: NDArray[np.float64], target: NDArray[np.float64], white: NDArray[np.float64]
) -> NDArray[np.float64]:
    from calib.colorimetry import XYZ_to_Lab_relative, delta_E2000

    return delta_E2000(XYZ_to_Lab_relative(XYZ, white), XYZ_to_Lab_relative(target, white))


def _correction(
    model: XYZPredictor,
    greys: list[tuple[float, NDArray[np.float64], NDArray[np.float64]]],
    v: NDArray[np.float64],
    Y_target: NDArray[np.float64],
    Y_at: Callable[[NDArray[np.float64]], NDArray[np.float64]],
) -> NDArray[np.float64]:
    """The model's error (reading − prediction), as a share of the target luminance, fitted
    by a low-order polynomial in v over every grey read so far (weighted by luminance, so
    the noisy dark greys count less), then evaluated over ``v`` (N,) as XYZ (N, 3)."""
    at = np.array([g[0] for g in greys])
    sent = np.array([g[1] for g in greys])
    read = np.array([g[2] for g in greys])
    share = (read - model.XYZ_cd_m2(sent)) / Y_at(at)[:, None]
    distinct = len(np.unique(at))
    degree = min(3, distinct - 1)
    weights = np.sqrt(Y_at(at) / float(Y_at(np.array([1.0]))[0]))
    basis = np.vander(at, degree + 1)
    coefficients, *_ = np.linalg.lstsq(
        basis * weights[:, None], share * weights[:, None], rcond=None
    )
    return (np.vander(v, degree + 1) @ coefficients) * Y_target[:, None]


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


def refine(
    model: XYZPredictor,
    resolved: ResolvedTarget,
    *,
    measure: MeasureGreys,
    accuracy_dE: float,
    budget: int,
    black_XYZ_cd_m2: ArrayLike,
    levels: tuple[float, ...] = REFINE_LEVELS,
    entries: int = CURVE_ENTRIES,
    native_Y_cd_m2: ArrayLike | None = None,
) -> Refinement:
    """Return curves refined by measuring greys through them (see the module notes).

    ``black_XYZ_cd_m2`` is the measured black (the curves send black as it is, so its
    reading anchors the correction at 0). ``budget`` counts the readings the passes may
    take; a first pass needs ``len(levels)``.
    """
    v_all = np.linspace(0.0, 1.0, entries)
    targets = grey_targets(model, resolved, v_all, native_Y_cd_m2)
    white = targets[-1]
    curves = curves_for(model, targets)
    model_curves = curves

    def target_at(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.stack([np.interp(v, v_all, targets[:, c]) for c in range(3)], axis=-1)

    def Y_at(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.maximum(np.interp(v, v_all, targets[:, 1]), 1e-9)

    black = np.asarray(black_XYZ_cd_m2, dtype=np.float64).reshape(3)
    greys: list[tuple[float, NDArray[np.float64], NDArray[np.float64]]] = [
        (0.0, np.zeros(3), black)
    ]
    passes: list[GreyPass] = []
    todo = np.array(levels, dtype=np.float64)
    readings = 0
    while readings + len(todo) <= budget:
        XYZ = np.asarray(measure(todo, curves, len(passes) + 1), dtype=np.float64).reshape(-1, 3)
        readings += len(todo)
        sent = sample_curves(curves, todo)
        greys.extend((float(v), d, r) for v, d, r in zip(todo, sent, XYZ, strict=True))
        delta_E = _delta_E(XYZ, target_at(todo), white)
        passes.append(GreyPass(len(passes) + 1, todo, XYZ, target_at(todo), delta_E))
        correction = _correction(model, greys, v_all, targets[:, 1], Y_at)
        scale = _white_scale(model, targets[-1] - correction[-1], resolved)
        if scale < 1.0:  # the display's white is dimmer than the model said: aim lower
            resolved = dataclasses.replace(
                resolved,
                white_cd_m2=resolved.white_cd_m2 * scale,
                notes=(*_without_dimmed(resolved.notes), _dimmed_note(resolved, scale)),
            )
            targets = grey_targets(model, resolved, v_all, native_Y_cd_m2)
            correction = _correction(model, greys, v_all, targets[:, 1], Y_at)
        corrected = curves_for(model, targets - correction)
        moved = _delta_E(
            model.XYZ_cd_m2(sample_curves(corrected, todo)),
            model.XYZ_cd_m2(sample_curves(curves, todo)),
            white,
        )
        if float(np.max(moved)) < 0.5 * accuracy_dE or readings + len(todo) > budget:
            break
        curves = corrected
    met = bool(passes) and float(np.mean(passes[-1].delta_E)) <= accuracy_dE
    return Refinement(
        curves, model_curves, tuple(passes), readings, met, accuracy_dE, resolved, targets
    )
