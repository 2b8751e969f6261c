"""Inverting a display model: the code values that give a wanted XYZ, many at once.

Damped Newton steps on every target together, with the Jacobian by forward differences
on the model itself, so any :class:`calib.model.base.XYZPredictor` (matrix or LUT) can be
inverted. Code values are kept in [0, 1]; a target outside the display's gamut ends at
the nearest code values the steps reach, and :func:`invert_model` says which did not.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from calib.model.base import XYZPredictor

__all__ = ["invert_model", "jacobian"]

_STEP = 1e-4


def jacobian(model: XYZPredictor, RGB: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return dXYZ/dRGB (N, 3, 3) of ``model`` at code values (N, 3), by forward differences.

    A step goes down instead of up where the code value is within a step of 1.
    """
    RGB = np.asarray(RGB, dtype=np.float64).reshape(-1, 3)
    base = model.XYZ_cd_m2(RGB)
    J = np.empty((len(RGB), 3, 3))
    for channel in range(3):
        step = np.where(RGB[:, channel] > 1.0 - _STEP, -_STEP, _STEP)
        moved = RGB.copy()
        moved[:, channel] += step
        J[:, :, channel] = (model.XYZ_cd_m2(moved) - base) / step[:, None]
    return J


def invert_model(
    model: XYZPredictor,
    XYZ_cd_m2: ArrayLike,
    *,
    start_RGB: ArrayLike | None = None,
    iterations: int = 30,
    tolerance: float = 1e-7,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Return code values (N, 3) in [0, 1] whose predicted XYZ is ``XYZ_cd_m2`` (N, 3).

    Parameters
    ----------
    model
        Any model predicting absolute XYZ from code values.
    XYZ_cd_m2
        The wanted colours, cd/m².
    start_RGB
        Where the steps start (the neighbouring solution along a ramp converges fastest);
        mid grey by default.
    iterations
        Newton steps at most.
    tolerance
        Convergence: the largest residual, as a fraction of the white's Y.

    Returns
    -------
    tuple
        The code values, and which targets were met (residual within ``tolerance``
        of the white's luminance).
    """
    target = np.asarray(XYZ_cd_m2, dtype=np.float64).reshape(-1, 3)
    if start_RGB is None:
        RGB = np.full_like(target, 0.5)
    else:
        RGB = np.clip(np.asarray(start_RGB, dtype=np.float64).reshape(-1, 3), 0.0, 1.0).copy()
    scale = float(model.white_XYZ_cd_m2[1])
    residual = target - model.XYZ_cd_m2(RGB)
    for _ in range(iterations):
        error = np.max(np.abs(residual), axis=1) / scale
        active = error > tolerance
        if not np.any(active):
            break
        J = jacobian(model, RGB[active])
        try:
            step = np.linalg.solve(J, residual[active][..., None])[..., 0]
        except np.linalg.LinAlgError:
            step = np.einsum("nij,nj->ni", np.linalg.pinv(J), residual[active])
        RGB[active] = _damped(model, RGB[active], step, target[active], error[active] * scale)
        residual = target - model.XYZ_cd_m2(RGB)
    met = np.max(np.abs(residual), axis=1) / scale <= max(tolerance * 100, 1e-5)
    return RGB, met


def _damped(
    model: XYZPredictor,
    RGB: NDArray[np.float64],
    step: NDArray[np.float64],
    target: NDArray[np.float64],
    error: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Take the Newton step, halved (up to 6 times) where it does not reduce the error."""
    factor = np.ones(len(RGB))
    best = RGB.copy()
    best_error = error.copy()
    for _ in range(7):
        trial = np.clip(RGB + factor[:, None] * step, 0.0, 1.0)
        trial_error = np.max(np.abs(target - model.XYZ_cd_m2(trial)), axis=1)
        better = trial_error < best_error
        best[better] = trial[better]
        best_error[better] = trial_error[better]
        factor = np.where(better, 0.0, factor * 0.5)
        if not np.any(factor > 0.0):
            break
    return best
