"""A display model corrected along the grey axis by every grey measured so far.

The calibration's model (a per-channel matrix model from 16 patches) is right in its
derivatives near the grey axis on an additive display and wrong in its level on many
others: a WOLED's white sub-pixel makes its greys up to 1.8 times brighter than its
primaries add to. The readings of greys (the characterisation's, and every refinement
pass's through the curves) say by how much, wherever they were taken. This model adds
that error back:

    XYZ′(s) = XYZ(s) + S(u(s)) · Y(s)

where ``s`` is the code values sent, ``u(s)`` their mean (the position along the grey
axis), ``Y(s)`` the base model's luminance there and ``S(u)`` the error of each of X, Y, Z
as a share of it, smoothed over ``u`` by a locally linear kernel fit of every grey read
(weighted by √Y, so the dark greys, whose readings are noisiest, count less). The error
is a function of where the code values are, not of which grey input they were sent for,
so readings through different curves agree and are averaged, and the inverse of this
model is the next pass's curves: the refinement is a fixed point of model and readings.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from calib.model.base import XYZPredictor

__all__ = ["GreyCorrectedModel", "grey_corrected"]

#: Where the share is tabulated along the grey axis (it is interpolated between).
_KNOTS = np.linspace(0.0, 1.0, 129)

#: The kernel widths along the grey axis to choose from (by held-out readings); wider
#: where the greys read are sparse (the distance to the third-nearest level read).
_WIDTHS = (0.02, 0.04, 0.08)

#: Readings count as near-grey where their code values are within this share of the
#: largest of each other.
_NEAR_GREY = 0.9

#: Ridge on the local slope (per unit of kernel weight): strong, so the fit is nearly
#: a local mean, and two nearby noisy levels cannot tilt it (measured: held back this
#: much, noisy runs end with better grey balance than with a free slope).
_SLOPE_RIDGE = 1e-2


@dataclass(frozen=True)
class GreyCorrectedModel:
    """A model plus its error along the grey axis (see the module notes); an XYZPredictor."""

    base: XYZPredictor
    share: NDArray[np.float64]  # (len(_KNOTS), 3): S(u) at the knots

    def XYZ_cd_m2(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Predict absolute XYZ (..., 3), cd/m², for code values (..., 3) in [0, 1]."""
        RGB = np.asarray(RGB, dtype=np.float64)
        XYZ = np.asarray(self.base.XYZ_cd_m2(RGB), dtype=np.float64)
        u = np.clip(RGB.mean(axis=-1), 0.0, 1.0)
        S = np.stack([np.interp(u, _KNOTS, self.share[:, c]) for c in range(3)], axis=-1)
        return XYZ + S * _luminance(self.base, XYZ)[..., None]

    @property
    def white_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted white (RGB = 1), (3,) cd/m²."""
        return self.XYZ_cd_m2(np.ones(3))


def _luminance(base: XYZPredictor, XYZ: NDArray[np.float64]) -> NDArray[np.float64]:
    """The base model's Y, floored at a thousandth of its white's (the share's divisor)."""
    floor = 1e-3 * float(np.asarray(base.white_XYZ_cd_m2)[1])
    return np.maximum(XYZ[..., 1], floor)


def _local_linear(
    u0: float,
    u: NDArray[np.float64],
    share: NDArray[np.float64],
    weight: NDArray[np.float64],
    h: float,
) -> NDArray[np.float64]:
    """The locally linear kernel fit of ``share`` (N, K) over ``u`` (N,) at ``u0`` (K,)."""
    w = weight * np.exp(-0.5 * ((u - u0) / h) ** 2)
    X = np.column_stack([np.ones_like(u), u - u0])
    A = X.T @ (X * w[:, None]) + np.diag([1e-12, _SLOPE_RIDGE * float(w.sum()) + 1e-12])
    return np.linalg.solve(A, X.T @ (share * w[:, None]))[0]


def _width(u0: float, levels: NDArray[np.float64], width: float) -> float:
    """The kernel width at ``u0``: ``width``, or wider where the levels read are sparse."""
    distance = np.sort(np.abs(levels - u0))
    return max(width, 0.75 * float(distance[min(2, len(distance) - 1)]))


def _held_out_error(
    u: NDArray[np.float64], share: NDArray[np.float64], weight: NDArray[np.float64], width: float
) -> float:
    """The weighted error of predicting each reading from the others (those within 0.005
    of it along the grey axis left out too, so repeats do not vouch for each other)."""
    total = 0.0
    for i, u0 in enumerate(u):
        others = np.abs(u - u0) > 0.005
        if np.count_nonzero(others) < 3:
            continue
        levels = np.unique(np.round(u[others], 4))
        fit = _local_linear(u0, u[others], share[others], weight[others], _width(u0, levels, width))
        total += float(weight[i] * np.sum((fit - share[i]) ** 2))
    return total


def _smoothed(
    u: NDArray[np.float64], share: NDArray[np.float64], weight: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``share`` (N, K) smoothed over ``u`` (N,) at the knots, at the width of
    :data:`_WIDTHS` that predicts held-out readings best."""
    width = min(_WIDTHS, key=lambda w: _held_out_error(u, share, weight, w))
    levels = np.unique(np.round(u, 4))
    return np.array(
        [_local_linear(u0, u, share, weight, _width(u0, levels, width)) for u0 in _KNOTS]
    )


def grey_corrected(base: XYZPredictor, RGB: ArrayLike, XYZ_cd_m2: ArrayLike) -> GreyCorrectedModel:
    """Return ``base`` corrected by near-grey readings: code values sent (N, 3), XYZ read.

    Only readings near the grey axis count (code values within 90 % of their largest of
    each other: what calibration curves send for a grey). Readings at black (every code
    value 0) are left out too: the curves send black as it is, and its share of a
    near-zero prediction says nothing about the greys.
    """
    sent = np.asarray(RGB, dtype=np.float64).reshape(-1, 3)
    read = np.asarray(XYZ_cd_m2, dtype=np.float64).reshape(-1, 3)
    top = sent.max(axis=1)
    keep = (top > 0.0) & (top - sent.min(axis=1) <= _NEAR_GREY * top)
    sent, read = sent[keep], read[keep]
    if not len(sent):
        return GreyCorrectedModel(base, np.zeros((len(_KNOTS), 3)))
    predicted = np.asarray(base.XYZ_cd_m2(sent), dtype=np.float64)
    Y = _luminance(base, predicted)
    shares = (read - predicted) / Y[:, None]
    white_Y = float(np.asarray(base.white_XYZ_cd_m2)[1])
    weight = np.sqrt(np.clip(read[:, 1], 0.0, None) / white_Y) + 1e-6
    u = sent.mean(axis=1)
    Y_share = _smoothed(u, shares[:, 1:2], weight)
    chroma = _smoothed(u, shares[:, [0, 2]] - shares[:, 1:2], weight)
    zero = np.zeros((len(_KNOTS), 1))
    share = np.hstack([chroma[:, :1], zero, chroma[:, 1:]]) + Y_share
    return GreyCorrectedModel(base, share)
