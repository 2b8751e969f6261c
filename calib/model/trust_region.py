"""The trust-region reflective method's steps, for :mod:`calib.model.solve`.

One iteration's trust-region subproblem and the step chosen within the bounds, carried
over from SciPy's ``scipy/optimize/_lsq`` (``trf.py``, ``common.py``; BSD-3-Clause,
Copyright (c) 2001-2002 Enthought, Inc. 2003, SciPy Developers), as :mod:`calib.model.solve`
says.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from math import copysign

import numpy as np
from numpy.linalg import norm
from numpy.typing import NDArray

Vector = NDArray[np.float64]

EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class TrustRegion:
    """One iteration's trust-region problem in the "hat" space (scipy's inner loop)."""

    fun: Callable[[Vector], Vector]
    n: int
    m: int
    uf: Vector
    s: Vector
    V: Vector
    d: Vector
    J_h: Vector
    diag_h: Vector
    g_h: Vector
    lb: Vector
    ub: Vector
    theta: float

    def step(
        self,
        x: Vector,
        f: Vector,
        cost: float,
        Delta: float,
        alpha: float,
        nfev: int,
        max_nfev: int,
        ftol: float,
        xtol: float,
    ) -> tuple[Vector, Vector, float, float, float, float, int, int | None]:
        """Shrink the region until a step reduces the cost (or the evaluations run out);
        return x, f and cost after it, the reduction, alpha, the radius, nfev, status."""
        x_new, f_new, cost_new = x, f, cost
        actual_reduction = -1.0
        status: int | None = None
        while actual_reduction <= 0 and nfev < max_nfev:
            p_h, alpha = _solve_lsq_trust_region(
                self.n, self.m, self.uf, self.s, self.V, Delta, alpha
            )
            p = self.d * p_h
            step, step_h, predicted_reduction = _select_step(
                x, self.J_h, self.diag_h, self.g_h, p, p_h, self.d, Delta, self.lb, self.ub,
                self.theta,
            )  # fmt: skip
            x_new = make_strictly_feasible(x + step, self.lb, self.ub, rstep=0.0)
            f_new = np.atleast_1d(np.asarray(self.fun(x_new), dtype=float))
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
        return x_new, f_new, cost_new, actual_reduction, alpha, Delta, nfev, status


def jac_scale(J: Vector, scale_inv_old: Vector | None = None) -> tuple[Vector, Vector]:
    scale_inv = np.sum(J**2, axis=0) ** 0.5
    if scale_inv_old is None:
        scale_inv[scale_inv == 0] = 1
    else:
        scale_inv = np.maximum(scale_inv, scale_inv_old)
    return 1 / scale_inv, scale_inv


def cl_scaling_vector(x: Vector, g: Vector, lb: Vector, ub: Vector) -> tuple[Vector, Vector]:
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
    if in_bounds(x + p, lb, ub):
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


def in_bounds(x: Vector, lb: Vector, ub: Vector) -> bool:
    return bool(np.all((x >= lb) & (x <= ub)))


def make_strictly_feasible(x: Vector, lb: Vector, ub: Vector, rstep: float) -> Vector:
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
