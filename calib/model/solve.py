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
from math import copysign

import numpy as np
from numpy.linalg import norm, qr, svd
from numpy.typing import NDArray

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
    if not _in_bounds(x0, lb, ub):
        raise ValueError("the initial guess is outside the bounds")
    x0 = _make_strictly_feasible(x0, lb, ub, rstep=1e-10)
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
    scale, scale_inv = _jac_scale(J)

    v, dv = _cl_scaling_vector(x, g, lb, ub)
    v[dv != 0] *= scale_inv[dv != 0]
    Delta = float(norm(x0 * scale_inv / v**0.5))
    if Delta == 0:
        Delta = 1.0

    f_augmented = np.zeros(m + n)
    J_augmented = np.empty((m + n, n))
    alpha = 0.0  # the Levenberg-Marquardt parameter
    status: int | None = None

    while True:
        v, dv = _cl_scaling_vector(x, g, lb, ub)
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

        actual_reduction = -1.0
        while actual_reduction <= 0 and nfev < max_nfev:
            p_h, alpha = _solve_lsq_trust_region(n, m, uf, s, V, Delta, alpha)
            p = d * p_h
            step, step_h, predicted_reduction = _select_step(
                x, J_h, diag_h, g_h, p, p_h, d, Delta, lb, ub, theta
            )
            x_new = _make_strictly_feasible(x + step, lb, ub, rstep=0.0)
            f_new = np.atleast_1d(np.asarray(fun(x_new), dtype=float))
            nfev += 1
            step_h_norm = float(norm(step_h))
            if not np.all(np.isfinite(f_new)):
                Delta = 0.25 * step_h_norm
                continue

            cost_new = 0.5 * float(np.dot(f_new, f_new))
            actual_reduction = cost - cost_new
            Delta_new, ratio = _update_tr_radius(
                Delta,
                actual_reduction,
                predicted_reduction,
                step_h_norm,
                step_h_norm > 0.95 * Delta,
            )
            step_norm = float(norm(step))
            status = _check_termination(
                actual_reduction, cost, step_norm, float(norm(x)), ratio, ftol, xtol
            )
            if status is not None:
                break
            alpha *= Delta / Delta_new
            Delta = Delta_new

        if actual_reduction > 0:
            x = x_new
            f = f_new
            cost = cost_new
            J = np.asarray(jac(x, f), dtype=float)
            njev += 1
            g = J.T.dot(f)
            scale, scale_inv = _jac_scale(J, scale_inv)

    return Solution(
        x=x, fun=f, cost=cost, status=0 if status is None else status, nfev=nfev, njev=njev
    )


def _jac_scale(J: Vector, scale_inv_old: Vector | None = None) -> tuple[Vector, Vector]:
    scale_inv = np.sum(J**2, axis=0) ** 0.5
    if scale_inv_old is None:
        scale_inv[scale_inv == 0] = 1
    else:
        scale_inv = np.maximum(scale_inv, scale_inv_old)
    return 1 / scale_inv, scale_inv


def _cl_scaling_vector(x: Vector, g: Vector, lb: Vector, ub: Vector) -> tuple[Vector, Vector]:
    """Coleman and Li's scaling vector v and its derivative's diagonal dv."""
    v = np.ones_like(x)
    dv = np.zeros_like(x)
    mask = (g < 0) & np.isfinite(ub)
    v[mask] = ub[mask] - x[mask]
    dv[mask] = -1
    mask = (g > 0) & np.isfinite(lb)
    v[mask] = x[mask] - lb[mask]
    dv[mask] = 1
    return v, dv


def _solve_lsq_trust_region(
    n: int,
    m: int,
    uf: Vector,
    s: Vector,
    V: Vector,
    Delta: float,
    initial_alpha: float,
    rtol: float = 0.01,
    max_iter: int = 10,
) -> tuple[Vector, float]:
    """The trust-region subproblem by one SVD (Moré 1977): the step and alpha."""

    def phi_and_derivative(alpha: float) -> tuple[float, float]:
        denom = s**2 + alpha
        p_norm = float(norm(suf / denom))
        return p_norm - Delta, -float(np.sum(suf**2 / denom**3)) / p_norm

    suf = s * uf
    full_rank = bool(s[-1] > EPS * m * s[0]) if m >= n else False
    if full_rank:
        p = -V.dot(uf / s)
        if norm(p) <= Delta:
            return p, 0.0

    alpha_upper = float(norm(suf)) / Delta
    if full_rank:
        phi, phi_prime = phi_and_derivative(0.0)
        alpha_lower = -phi / phi_prime
    else:
        alpha_lower = 0.0

    if not full_rank and initial_alpha == 0:
        alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
    else:
        alpha = initial_alpha

    for _ in range(max_iter):
        if alpha < alpha_lower or alpha > alpha_upper:
            alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
        phi, phi_prime = phi_and_derivative(alpha)
        if phi < 0:
            alpha_upper = alpha
        ratio = phi / phi_prime
        alpha_lower = max(alpha_lower, alpha - ratio)
        alpha -= (phi + Delta) * ratio / Delta
        if abs(phi) < rtol * Delta:
            break

    p = -V.dot(suf / (s**2 + alpha))
    p *= Delta / norm(p)  # on the region's edge, not a rounding outside it
    return p, alpha


def _select_step(
    x: Vector,
    J_h: Vector,
    diag_h: Vector,
    g_h: Vector,
    p: Vector,
    p_h: Vector,
    d: Vector,
    Delta: float,
    lb: Vector,
    ub: Vector,
    theta: float,
) -> tuple[Vector, Vector, float]:
    """The best of the trust-region step, its reflection at a bound and the gradient's."""
    if _in_bounds(x + p, lb, ub):
        return p, p_h, -_evaluate_quadratic(J_h, g_h, p_h, diag_h)

    p_stride, hits = _step_size_to_bound(x, p, lb, ub)
    r_h = np.copy(p_h)
    r_h[hits.astype(bool)] *= -1
    r = d * r_h

    p = p * p_stride
    p_h = p_h * p_stride
    x_on_bound = x + p

    _, to_tr = _intersect_trust_region(p_h, r_h, Delta)
    to_bound, _ = _step_size_to_bound(x_on_bound, r, lb, ub)

    r_stride = min(to_bound, to_tr)
    if r_stride > 0:
        r_stride_l = (1 - theta) * p_stride / r_stride
        r_stride_u = theta * to_bound if r_stride == to_bound else to_tr
    else:
        r_stride_l = 0.0
        r_stride_u = -1.0

    if r_stride_l <= r_stride_u:
        a, b, c = _quadratic_1d(J_h, g_h, r_h, diag_h, s0=p_h)
        r_stride, r_value = _minimize_quadratic_1d(a, b, r_stride_l, r_stride_u, c)
        r_h = r_h * r_stride + p_h
        r = r_h * d
    else:
        r_value = np.inf

    p *= theta
    p_h *= theta
    p_value = _evaluate_quadratic(J_h, g_h, p_h, diag_h)

    ag_h = -g_h
    ag = d * ag_h
    to_tr = Delta / float(norm(ag_h))
    to_bound, _ = _step_size_to_bound(x, ag, lb, ub)
    ag_stride = theta * to_bound if to_bound < to_tr else to_tr
    a, b, _ = _quadratic_1d(J_h, g_h, ag_h, diag_h)
    ag_stride, ag_value = _minimize_quadratic_1d(a, b, 0.0, ag_stride)
    ag_h = ag_h * ag_stride
    ag = ag * ag_stride

    if p_value < r_value and p_value < ag_value:
        return p, p_h, -p_value
    if r_value < p_value and r_value < ag_value:
        return r, r_h, -r_value
    return ag, ag_h, -ag_value


def _intersect_trust_region(x: Vector, s: Vector, Delta: float) -> tuple[float, float]:
    """The roots t of ``||x + s t|| = Delta``, the negative one first."""
    a = float(np.dot(s, s))
    if a == 0:
        raise ValueError("`s` is zero.")
    b = float(np.dot(x, s))
    c = float(np.dot(x, x)) - Delta**2
    if c > 0:
        raise ValueError("`x` is not within the trust region.")
    q = -(b + copysign(np.sqrt(b * b - a * c), b))
    t1, t2 = q / a, c / q
    return (t1, t2) if t1 < t2 else (t2, t1)


def _quadratic_1d(
    J: Vector, g: Vector, s: Vector, diag: Vector, s0: Vector | None = None
) -> tuple[float, float, float]:
    """``0.5 (s0 + s t)ᵀ (JᵀJ + diag) (s0 + s t) + gᵀ(s0 + s t)`` as ``a t² + b t + c``."""
    v = J.dot(s)
    a = 0.5 * (float(np.dot(v, v)) + float(np.dot(s * diag, s)))
    b = float(np.dot(g, s))
    if s0 is None:
        return a, b, 0.0
    u = J.dot(s0)
    b += float(np.dot(u, v)) + float(np.dot(s0 * diag, s))
    c = 0.5 * float(np.dot(u, u)) + float(np.dot(g, s0)) + 0.5 * float(np.dot(s0 * diag, s0))
    return a, b, c


def _minimize_quadratic_1d(
    a: float, b: float, lb: float, ub: float, c: float = 0.0
) -> tuple[float, float]:
    t = [lb, ub]
    if a != 0:
        extremum = -0.5 * b / a
        if lb < extremum < ub:
            t.append(extremum)
    ts = np.asarray(t)
    y = ts * (a * ts + b) + c
    i = int(np.argmin(y))
    return float(ts[i]), float(y[i])


def _evaluate_quadratic(J: Vector, g: Vector, s: Vector, diag: Vector) -> float:
    Js = J.dot(s)
    return 0.5 * (float(np.dot(Js, Js)) + float(np.dot(s * diag, s))) + float(np.dot(s, g))


def _step_size_to_bound(x: Vector, s: Vector, lb: Vector, ub: Vector) -> tuple[float, Vector]:
    """The step t ≥ 0 along ``s`` to the first bound, and which bounds it hits (±1)."""
    non_zero = np.nonzero(s)
    steps = np.full_like(x, np.inf)
    with np.errstate(over="ignore"):
        steps[non_zero] = np.maximum(
            (lb - x)[non_zero] / s[non_zero], (ub - x)[non_zero] / s[non_zero]
        )
    min_step = float(np.min(steps))
    return min_step, np.equal(steps, min_step) * np.sign(s).astype(int)


def _in_bounds(x: Vector, lb: Vector, ub: Vector) -> bool:
    return bool(np.all((x >= lb) & (x <= ub)))


def _make_strictly_feasible(x: Vector, lb: Vector, ub: Vector, rstep: float) -> Vector:
    """Move ``x`` inside the bounds: ``rstep`` relative, or the next float for 0."""
    x_new = x.copy()
    if rstep == 0:
        lower_mask = x <= lb
        upper_mask = x >= ub
        x_new[lower_mask & ~upper_mask] = np.nextafter(lb, ub)[lower_mask & ~upper_mask]
        x_new[upper_mask] = np.nextafter(ub[upper_mask], lb[upper_mask])
    else:
        lower_dist, upper_dist = x - lb, ub - x
        lower_mask = np.isfinite(lb) & (
            lower_dist <= np.minimum(upper_dist, rstep * np.maximum(1, np.abs(lb)))
        )
        upper_mask = np.isfinite(ub) & (
            upper_dist <= np.minimum(lower_dist, rstep * np.maximum(1, np.abs(ub)))
        )
        lower_mask &= ~upper_mask  # scipy's order: an upper bound overrides
        x_new[lower_mask] = lb[lower_mask] + rstep * np.maximum(1, np.abs(lb[lower_mask]))
        x_new[upper_mask] = ub[upper_mask] - rstep * np.maximum(1, np.abs(ub[upper_mask]))
    tight = (x_new < lb) | (x_new > ub)
    x_new[tight] = 0.5 * (lb[tight] + ub[tight])
    return x_new


def _update_tr_radius(
    Delta: float,
    actual_reduction: float,
    predicted_reduction: float,
    step_norm: float,
    bound_hit: bool,
) -> tuple[float, float]:
    if predicted_reduction > 0:
        ratio = actual_reduction / predicted_reduction
    elif predicted_reduction == actual_reduction == 0:
        ratio = 1.0
    else:
        ratio = 0.0
    if ratio < 0.25:
        Delta = 0.25 * step_norm
    elif ratio > 0.75 and bound_hit:
        Delta *= 2.0
    return Delta, ratio


def _check_termination(
    dF: float, F: float, dx_norm: float, x_norm: float, ratio: float, ftol: float, xtol: float
) -> int | None:
    ftol_satisfied = dF < ftol * F and ratio > 0.25
    xtol_satisfied = dx_norm < xtol * (xtol + x_norm)
    if ftol_satisfied and xtol_satisfied:
        return 4
    if ftol_satisfied:
        return 2
    if xtol_satisfied:
        return 3
    return None
