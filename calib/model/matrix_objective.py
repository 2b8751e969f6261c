"""The matrix fit's objective: CIELAB residuals of a matrix display model and their Jacobian.

XYZ = M·(c + (1 − c)·g(RGB)) (+ N·φ(g) with the interaction terms φ), residuals
CIELAB(XYZ) − CIELAB(readings) relative to the white, then the tone curves' prior and the
interaction coefficients' ridge; the Jacobian is the chain rule through CIELAB's
derivative, M, the black shares c, the family's drive derivatives and the priors'
(:mod:`calib.model.matrix_families`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.colorimetry import XYZ_to_Lab_fast, XYZ_to_Lab_relative
from calib.errors import CalibError
from calib.model.matrix_families import Family
from calib.model.readings import finite_readings, reference_white

__all__ = [
    "INTERACTION_PRIOR",
    "INTERACTION_TERM_COUNT",
    "Lab_derivative",
    "Objective",
    "fit_objective",
    "interaction_derivative",
    "interaction_terms",
]

Vector = NDArray[np.float64]

#: Ridge weight of the interaction coefficients (ΔE2000-like residual per unit, white Y = 1):
#: only keeps them determined where the chart cannot tell a term from the matrix.
INTERACTION_PRIOR = 1.0


def interaction_terms(drive: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the non-additive terms of linear drives (N, 3) in [0, 1]: (N, 4).

    ``min(r, g, b)``, the drive of a white sub-pixel on an RGBW panel (WOLED
    panels light W from the common part of linear R, G and B), and the three
    pairwise products ``r·g``, ``g·b``, ``b·r``: to first order, channel
    crosstalk and power limiting that depends on what else is lit. All vanish
    on black and on a single channel, so the primaries' ramps are unchanged.
    """
    return np.column_stack(
        [
            drive.min(axis=1),
            drive[:, 0] * drive[:, 1],
            drive[:, 1] * drive[:, 2],
            drive[:, 2] * drive[:, 0],
        ]
    )


INTERACTION_TERM_COUNT = 4


#: The CIELAB rows' weights on f(X/Xn), f(Y/Yn), f(Z/Zn): L*, a*, b*.
_LAB_ROWS = np.array([[0.0, 116.0, 0.0], [500.0, -500.0, 0.0], [0.0, 200.0, -200.0]])
_EPSILON = (6.0 / 29.0) ** 3
_KAPPA_SLOPE = 1.0 / (3.0 * (6.0 / 29.0) ** 2)


def Lab_derivative(XYZ: Vector, white: Vector) -> Vector:
    """Return dLab/dXYZ of :func:`~calib.colorimetry.XYZ_to_Lab_fast` per row: (N, 3, 3)."""
    t = XYZ / white
    with np.errstate(divide="ignore"):
        slope = np.where(t > _EPSILON, 1.0 / (3.0 * np.cbrt(t) ** 2), _KAPPA_SLOPE)
    return _LAB_ROWS[None, :, :] * (slope / white)[:, None, :]


def interaction_derivative(shape: Vector) -> Vector:
    """Return d :func:`interaction_terms` / d shape per row: (N, 4, 3)."""
    count = len(shape)
    out = np.zeros((count, INTERACTION_TERM_COUNT, 3))
    out[np.arange(count), 0, np.argmin(shape, axis=1)] = 1.0
    for term, (i, j) in enumerate(((0, 1), (1, 2), (2, 0)), start=1):
        out[:, term, i] = shape[:, j]
        out[:, term, j] = shape[:, i]
    return out


@dataclass(frozen=True)
class Objective:
    """The fit's residuals and their Jacobian, with the parameters' layout.

    Parameters are M (9, white Y = 1), the black shares c (3), the curve parameters,
    then with K interaction terms their 3·K coefficients; residuals are the CIELAB
    differences (N·3), then the family's penalty, then the interaction prior.
    """

    family: Family
    RGB: Vector
    white_n: Vector
    Lab_measured: Vector
    K: int

    @property
    def end(self) -> int:
        return 12 + self.family.size

    def unpack(self, x: Vector) -> tuple[Vector, Vector, Vector, Vector]:
        end = self.end
        return x[:9].reshape(3, 3), x[9:12], x[12:end], x[end:].reshape(3, self.K)

    @property
    def penalty_weight(self) -> float:
        return np.sqrt(len(self.RGB)) if self.family.penalty_grows_with_data else 1.0

    def residuals(self, x: Vector) -> Vector:
        family, K = self.family, self.K
        M, c, p, N = self.unpack(x)
        if K:
            shape = family.drive(self.RGB, np.zeros(3), p)
            XYZ_model = (c + (1.0 - c) * shape) @ M.T + interaction_terms(shape) @ N.T
        else:
            XYZ_model = family.drive(self.RGB, c, p) @ M.T
        r = (XYZ_to_Lab_fast(XYZ_model, self.white_n) - self.Lab_measured).ravel()
        if family.penalty is not None:
            r = np.concatenate([r, family.penalty(p) * self.penalty_weight])
        if K:
            r = np.concatenate([r, INTERACTION_PRIOR * x[self.end :]])
        return r

    @property
    def has_jacobian(self) -> bool:
        family = self.family
        return family.derivatives is not None and (
            family.penalty is None or family.penalty_derivative is not None
        )

    def jacobian(self, x: Vector) -> Vector:
        """Return d residuals / d x: (rows, parameters), the chain rule through CIELAB."""
        family, K, end = self.family, self.K, self.end
        assert family.derivatives is not None
        M, c, p, N = self.unpack(x)
        shape, d_shape = family.derivatives(self.RGB, p)
        drive = c + (1.0 - c) * shape
        XYZ_model = drive @ M.T
        count = len(self.RGB)
        d_XYZ = np.zeros((count, 3, len(x)))
        for i in range(3):
            d_XYZ[:, i, 3 * i : 3 * i + 3] = drive
        d_XYZ[:, :, 9:12] = M[None, :, :] * (1.0 - shape)[:, None, :]
        d_XYZ[:, :, 12:end] = (M * (1.0 - c)) @ d_shape
        if K:
            terms = interaction_terms(shape)
            XYZ_model = XYZ_model + terms @ N.T
            d_terms = interaction_derivative(shape)
            d_XYZ[:, :, 12:end] += (N @ d_terms) @ d_shape
            for i in range(3):
                d_XYZ[:, i, end + i * K : end + (i + 1) * K] = terms
        d_Lab = Lab_derivative(XYZ_model, self.white_n) @ d_XYZ
        rows = [d_Lab.reshape(3 * count, len(x))]
        if family.penalty is not None:
            assert family.penalty_derivative is not None
            d_penalty = family.penalty_derivative(p) * self.penalty_weight
            block = np.zeros((len(d_penalty), len(x)))
            block[:, 12:end] = d_penalty
            rows.append(block)
        if K:
            block = np.zeros((3 * K, len(x)))
            block[:, end:] = INTERACTION_PRIOR * np.eye(3 * K)
            rows.append(block)
        return np.vstack(rows)


def _checked(
    RGB: ArrayLike, XYZ_cd_m2: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    RGB, XYZ = finite_readings(RGB, XYZ_cd_m2)
    if len(RGB) < 4:
        raise CalibError(f"too few readings to fit a display model: {len(RGB)} (need at least 4)")
    RGB = np.clip(RGB, 0.0, 1.0)
    distinct = len(np.unique(np.round(RGB, 6), axis=0))
    if distinct < 4 or np.any(RGB.max(axis=0) <= 0.0):
        raise CalibError(
            f"the readings cover too little of the RGB cube to fit a display model "
            f"({distinct} distinct patches; every channel must be driven)"
        )
    return RGB, XYZ


def fit_objective(
    family: Family,
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    white_XYZ_cd_m2: ArrayLike | None,
    K: int,
) -> tuple[Objective, Vector, float]:
    """Return the objective of a fit, the readings relative to the white (Y = 1), Y_w."""
    RGB, XYZ = _checked(RGB, XYZ_cd_m2)
    white = reference_white(RGB, XYZ) if white_XYZ_cd_m2 is None else np.asarray(white_XYZ_cd_m2)
    Y_w = float(white[1])
    if not Y_w > 0:
        raise CalibError(f"the white reading has no luminance (Y = {Y_w:g} cd/m²)")
    XYZ_n = XYZ / Y_w
    white_n = white / Y_w
    Lab_measured = XYZ_to_Lab_relative(XYZ_n, white_n)
    return Objective(family, RGB, white_n, Lab_measured, K), XYZ_n, Y_w
