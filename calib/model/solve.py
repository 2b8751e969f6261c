"""Bounded nonlinear least squares in numpy: the trust-region reflective method.

The display models' fits (:mod:`calib.model.matrix`, and through it the lut's bases)
minimise a sum of squared CIELAB differences with some parameters bounded (the black
shares in [0, 0.2], the curves' exponents and toes). This is the algorithm of
:func:`scipy.optimize.least_squares` with ``method="trf"``, ``x_scale="jac"``, the
linear loss and the exact (SVD) trust-region solver, carried over step for step
(Branch, Coleman and Li 1999; the trust-region subproblem after Moré 1977; the SVD taken
of the Jacobian's QR factor R, the same to rounding and faster), so the fits
reach the same optima without importing scipy.optimize, whose import alone costs about
as much as a matrix model's whole fit. Adapted from SciPy's ``scipy/optimize/_lsq``
(``trf.py``, ``common.py``; BSD-3-Clause, Copyright (c) 2001-2002 Enthought, Inc.
2003, SciPy Developers).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.linalg import norm, qr, svd
from numpy.typing import NDArray

from calib.model.trust_region import (
    TrustRegion,
    cl_scaling_vector,
    in_bounds,
    jac_scale,
    make_strictly_feasible,
)

Vector = NDArray[np.float64]

EPS = float(np.finfo(float).eps)

#: Why a fit stopped: 0 the evaluation budget ran out, 1 the scaled gradient is below
#: ``gtol``, 2 the cost's relative decrease below ``ftol``, 3 the step below ``xtol``,
#: 4 both 2 and 3 (scipy's ``least_squares`` statuses).
MESSAGES = {
    0: "The maximum number of function evaluations is exceeded.",
    1: "`gtol` termination condition is satisfied.",
    2: "`ftol` termination condition is satisfied.",
    3: "`xtol` termination condition is satisfied.",
    4: "Both `ftol` and `xtol` termination conditions are satisfied.",
}


@dataclass(frozen=True)
class Solution:
    """Where :func:`least_squares` stopped: ``x``, the residuals there and why."""

    x: Vector
    fun: Vector
    cost: float
    status: int
    nfev: int
    njev: int

    @property
    def success(self) -> bool:
        return self.status > 0

    @property
    def message(self) -> str:
        return MESSAGES[self.status]


def least_squares(
    fun: Callable[[Vector], Vector],
    x0: Vector,
    lower: Vector,
    upper: Vector,
    jac: Callable[[Vector], Vector] | None = None,
    *,
    ftol: float = 1e-8,
    xtol: float = 1e-8,
    gtol: float = 1e-8,
    max_nfev: int | None = None,
) -> Solution:
    """Minimise ``0.5 * sum(fun(x)**2)`` with ``lower <= x <= upper``.

    ``jac`` returns d fun / d x (rows, parameters); None: forward differences.
    ``max_nfev`` bounds the evaluations of ``fun`` (default 100 per parameter).
    Raises ValueError when ``x0`` is outside the bounds or its residuals are not finite.
    """
    x0 = np.array(x0, dtype=float)
    lb = np.broadcast_to(np.asarray(lower, dtype=float), x0.shape).copy()
    ub = np.broadcast_to(np.asarray(upper, dtype=float), x0.shape).copy()
    if np.any(lb >= ub):
        raise ValueError("each lower bound must be below its upper bound")
    if not in_bounds(x0, lb, ub):
        raise ValueError("the initial guess is outside the bounds")
    x0 = make_strictly_feasible(x0, lb, ub, rstep=1e-10)
    f0 = np.atleast_1d(np.asarray(fun(x0), dtype=np.float64))
    if not np.all(np.isfinite(f0)):
        raise ValueError("Residuals are not finite in the initial point.")
    if jac is None:
        jacobian = _forward_differences(fun, lb, ub)
    else:
        analytic = jac

        def jacobian(x: Vector, f: Vector) -> Vector:
            return analytic(x)

    J0 = np.asarray(jacobian(x0, f0), dtype=np.float64)
    if J0.shape != (f0.size, x0.size):
        raise ValueError(f"the Jacobian is {J0.shape}, expected {(f0.size, x0.size)}")
    if max_nfev is None:
        max_nfev = 100 * x0.size
    return _trf_bounds(fun, jacobian, x0, f0, J0, lb, ub, ftol, xtol, gtol, max_nfev)


def _forward_differences(
    fun: Callable[[Vector], Vector], lb: Vector, ub: Vector
) -> Callable[[Vector, Vector], Vector]:
    """scipy's ``"2-point"`` Jacobian: one-sided steps, turned back at the bounds."""

    def jacobian(x: Vector, f: Vector) -> Vector:
        sign = np.where(x >= 0, 1.0, -1.0)
        h = EPS**0.5 * sign * np.maximum(1.0, np.abs(x))
        h = np.where((x + h > ub) | (x + h < lb), -h, h)
        h = (x + h) - x
        J = np.empty((f.size, x.size))
        for i in range(x.size):
            step = x.copy()
            step[i] += h[i]
            J[:, i] = (np.asarray(fun(step), dtype=float) - f) / h[i]
        return J

    return jacobian


def _trf_bounds(
    fun: Callable[[Vector], Vector],
    jac: Callable[[Vector, Vector], Vector],
    x0: Vector,
    f0: Vector,
    J0: Vector,
    lb: Vector,
    ub: Vector,
    ftol: float,
    xtol: float,
    gtol: float,
    max_nfev: int,
) -> Solution:
    """scipy's ``trf_bounds`` with ``x_scale="jac"``, no loss, the exact solver."""
    x = x0.copy()
    f = f0
    nfev = njev = 1
    J = J0
    m, n = J.shape
    cost = 0.5 * float(np.dot(f, f))
    g = J.T.dot(f)
    scale, scale_inv = jac_scale(J)

    v, dv = cl_scaling_vector(x, g, lb, ub)
    v[dv != 0] *= scale_inv[dv != 0]
    Delta = float(norm(x0 * scale_inv / v**0.5))
    if Delta == 0:
        Delta = 1.0

    f_augmented = np.zeros(m + n)
    J_augmented = np.empty((m + n, n))
    alpha = 0.0  # the Levenberg-Marquardt parameter
    status: int | None = None

    while True:
        v, dv = cl_scaling_vector(x, g, lb, ub)
        g_norm = float(norm(g * v, ord=np.inf))
        if g_norm < gtol:
            status = 1
        if status is not None or nfev == max_nfev:
            break

        # the "hat" space: x_scale's scaling, then Coleman and Li's in the new variables
        v[dv != 0] *= scale_inv[dv != 0]
        d = v**0.5 * scale
        diag_h = g * dv * scale
        g_h = d * g

        f_augmented[:m] = f
        J_augmented[:m] = J * d
        J_h = J_augmented[:m]
        J_augmented[m:] = np.diag(diag_h**0.5)
        # the SVD of J_augmented by way of its R (Householder QR of [J_augmented | f],
        # Q never formed): the same s, V and Uᵀf as scipy's full SVD, in about half the
        # time (the fit's largest cost; m is ~1700 rows here, n 12-60 parameters)
        R = np.asarray(qr(np.column_stack([J_augmented, f_augmented]), mode="r"))
        U_R, s, VT = svd(R[:n, :n])
        V = VT.T
        uf = U_R.T.dot(R[:n, n])

        theta = max(0.995, 1 - g_norm)  # how far short of a bound a step stops

        tried = TrustRegion(fun, n, m, uf, s, V, d, J_h, diag_h, g_h, lb, ub, theta)
        x_new, f_new, cost_new, actual_reduction, alpha, Delta, nfev, status = tried.step(
            x, f, cost, Delta, alpha, nfev, max_nfev, ftol, xtol
        )

        if actual_reduction > 0:
            x = x_new
            f = f_new
            cost = cost_new
            J = np.asarray(jac(x, f), dtype=float)
            njev += 1
            g = J.T.dot(f)
            scale, scale_inv = jac_scale(J, scale_inv)

    return Solution(
        x=x, fun=f, cost=cost, status=0 if status is None else status, nfev=nfev, njev=njev
    )
