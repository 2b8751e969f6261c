"""The numerical inverse of a LUT profile: damped Newton on ΔE*ab, inside the RGB cube.

Every patch at once. Each iteration takes one forward pass with its Jacobian
(:mod:`calib.verification.lut_forward`: exact for an ``mft2`` ``A2B0``), chained with
CIELAB's own derivative, and tries one damped Gauss-Newton step from it. Channels on a
face of the RGB cube that the descent would push outward are held there (an active set):
a colour out of gamut settles on the faces instead of bouncing off them.

A patch leaves the iteration once it has converged (its ΔE*ab under
:data:`CONVERGED_DE`), its step inside the cube has shrunk under :data:`SETTLED_STEP` (a
colour out of gamut settles on the cube's faces) or its damping has grown past any useful
step, so a large batch (a 3-D LUT's grid) costs what its hard patches cost.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import D50_XYZ
from calib.verification.lut_forward import Forward

__all__ = ["CHUNK", "CONVERGED_DE", "ITERATIONS", "SETTLED_STEP", "Lab_and_jacobian", "solve"]

#: Damped Newton steps at most (each one forward pass with its Jacobian).
ITERATIONS = 30

#: Patches solved together (their arrays stay in the processor's cache).
CHUNK = 32768

#: A patch this close (ΔE*ab) has converged and stops iterating.
CONVERGED_DE = 1e-6

#: A patch whose next step (inside the RGB cube) moves it less than this stops iterating:
#: it has settled, on the cube's faces for a colour out of gamut (a 16-bit code is 1.5e-5).
SETTLED_STEP = 1e-7

#: ... while its damping is at most this (a heavily damped step is short whatever).
_SETTLED_DAMPING = 1e-2

#: Damping past which a step no longer moves a patch (it stops iterating).
_GIVE_UP_DAMPING = 1e12

#: A patch held on a face of the cube farther than this (ΔE*ab) from its colour ...
_FAR_DE = 0.01

#: ... and stops once a step taken brings it less than this closer (ΔE*ab).
_CREEP_DE = 1e-5

#: The damping a patch starts with, and its factors after a step taken and one refused.
_DAMPING = (1e-3, 0.3, 10.0)

#: Longer steps (channel units) of a secant where a channel's column of the Jacobian is
#: zero (a flat stretch of a 16-bit table near black: several codes give one colour), so
#: that the solver still sees which way the colour moves.
_FLAT_STEPS = (1e-3, 1e-2)

_WHITE = np.asarray(D50_XYZ, dtype=np.float64)
_EPSILON = (6.0 / 29.0) ** 3
_KAPPA_SLOPE = 1.0 / (3.0 * (6.0 / 29.0) ** 2)


def Lab_and_jacobian(
    XYZ: NDArray[np.float64], XYZ_jacobian: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return CIELAB (3, N) of PCS XYZ (3, N) and ∂Lab/∂RGB (3, 3, N) from ∂XYZ/∂RGB.

    CIE 15's formula with the PCS white D50, as :func:`~calib.colorimetry.XYZ_to_Lab_fast`.
    """
    t = XYZ / _WHITE[:, None]
    root = np.cbrt(t)
    linear = t > _EPSILON
    f = np.where(linear, root, t * _KAPPA_SLOPE + 4.0 / 29.0)
    with np.errstate(divide="ignore", invalid="ignore"):  # t = 0 is on the linear part
        slope = np.where(linear, root / (3.0 * t), _KAPPA_SLOPE) / _WHITE[:, None]
    Lab = np.empty_like(f)
    np.multiply(f[1], 116.0, out=Lab[0])
    Lab[0] -= 16.0
    np.subtract(f[0], f[1], out=Lab[1])
    Lab[1] *= 500.0
    np.subtract(f[1], f[2], out=Lab[2])
    Lab[2] *= 200.0
    f_jacobian = XYZ_jacobian * slope[:, None, :]
    Lab_jacobian = np.empty_like(f_jacobian)
    np.multiply(f_jacobian[1], 116.0, out=Lab_jacobian[0])
    np.subtract(f_jacobian[0], f_jacobian[1], out=Lab_jacobian[1])
    Lab_jacobian[1] *= 500.0
    np.subtract(f_jacobian[1], f_jacobian[2], out=Lab_jacobian[2])
    Lab_jacobian[2] *= 200.0
    return Lab, Lab_jacobian


def _unflatten(
    forward: Forward,
    RGB: NDArray[np.float64],
    XYZ: NDArray[np.float64],
    jacobian: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Replace zero columns of ∂XYZ/∂RGB by secants over :data:`_FLAT_STEPS`, inward."""
    for channel in range(3):
        flat = ~np.any(jacobian[:, channel] != 0, axis=0)
        for h in _FLAT_STEPS:
            if not np.any(flat):
                break
            step = np.where(RGB[channel, flat] > 1 - h, -h, h)
            moved = RGB[:, flat].copy()
            moved[channel] += step
            column = (forward(moved)[0] - XYZ[:, flat]) / step
            jacobian[:, channel, flat] = column
            flat[flat] = ~np.any(column != 0, axis=0)
    return jacobian


def _evaluate(
    forward: Forward, RGB: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    XYZ, jacobian = forward(RGB)
    return Lab_and_jacobian(XYZ, _unflatten(forward, RGB, XYZ, jacobian))


def _step(
    jacobian: NDArray[np.float64], gradient: NDArray[np.float64], damping: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Return the damped Gauss-Newton steps (3, N): (JᵀJ + λI) s = −g, by Cramer's rule."""
    normal = np.einsum("kin,kjn->ijn", jacobian, jacobian)
    (a, b, c), (d, e), f = normal[0], normal[1, 1:], normal[2, 2]
    a, d, f = a + damping, d + damping, f + damping
    co_a, co_b, co_c = d * f - e * e, c * e - b * f, b * e - c * d
    co_d, co_e, co_f = a * f - c * c, b * c - a * e, a * d - b * b
    x, y, z = gradient
    scale = -1.0 / (a * co_a + b * co_b + c * co_c)
    return np.stack(
        [
            (co_a * x + co_b * y + co_c * z) * scale,
            (co_b * x + co_d * y + co_e * z) * scale,
            (co_c * x + co_e * y + co_f * z) * scale,
        ]
    )


def _solve_general(matrix: NDArray[np.float64], right: NDArray[np.float64]) -> NDArray[np.float64]:
    """Solve the systems (3, 3, N) x = (3, N) by Cramer's rule; NaN where singular."""
    (a, b, c), (d, e, f), (g, h, i) = matrix
    co_a, co_b, co_c = e * i - f * h, f * g - d * i, d * h - e * g
    determinant = a * co_a + b * co_b + c * co_c
    x, y, z = right
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.stack(
            [
                co_a * x + (c * h - b * i) * y + (b * f - c * e) * z,
                co_b * x + (a * i - c * g) * y + (c * d - a * f) * z,
                co_c * x + (b * g - a * h) * y + (a * e - b * d) * z,
            ]
        ) / np.where(determinant != 0, determinant, np.nan)


def _trial(
    jacobian: NDArray[np.float64],
    error: NDArray[np.float64],
    gradient: NDArray[np.float64],
    free: NDArray[np.bool_],
    here: NDArray[np.float64],
    damping: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Return the next RGB to try (3, n): the damped step, kept inside the cube.

    Channels the step would take out of the cube stop on its face, and the others are
    solved again for that (the same linear model, no new evaluation): a colour out of
    gamut then lands where the model puts its nearest point on the face, not where
    clipping the first step left it.
    """
    step = _step(jacobian * free[None], gradient * free, damping)
    trial = here + step
    hit = (trial < 0.0) | (trial > 1.0)
    rows = np.flatnonzero(np.any(hit, axis=0))
    if len(rows) == 0:
        return trial
    J, hit_rows = jacobian[:, :, rows], hit[:, rows]
    fixed = np.where(hit_rows, np.clip(trial[:, rows], 0.0, 1.0) - here[:, rows], 0.0)
    moved_error = error[:, rows] + np.einsum("kin,in->kn", J, fixed)
    rest = free[:, rows] & ~hit_rows
    again = _step(J * rest[None], np.einsum("kin,kn->in", J, moved_error) * rest, damping[rows])
    trial[:, rows] = here[:, rows] + fixed + again * rest
    return np.clip(trial, 0.0, 1.0)


def solve(
    forward: Forward, XYZ: NDArray[np.float64], RGB: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the RGB (N, 3) in the cube nearest (ΔE*ab) to PCS XYZ (N, 3), and its CIELAB.

    From ``RGB`` (N, 3); in chunks of :data:`CHUNK` patches (the arrays of one stay in
    the processor's cache).
    """
    result = np.clip(np.asarray(RGB, dtype=np.float64), 0.0, 1.0).reshape(-1, 3)
    XYZ = np.asarray(XYZ, dtype=np.float64).reshape(-1, 3)
    Lab = np.empty_like(result)
    for start in range(0, len(result), CHUNK):
        rows = slice(start, start + CHUNK)
        found, found_Lab = _solve_chunk(
            forward, np.ascontiguousarray(XYZ[rows].T), np.ascontiguousarray(result[rows].T)
        )
        result[rows], Lab[rows] = found.T, found_Lab.T
    return result, Lab


def _solve_chunk(
    forward: Forward, XYZ: NDArray[np.float64], RGB: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the RGB (3, n) nearest to PCS XYZ (3, n) from RGB (3, n), and its CIELAB."""
    goal = Lab_and_jacobian(XYZ, np.zeros((3, 3, XYZ.shape[1])))[0]
    result = RGB.copy()
    result_Lab = np.empty_like(goal)
    index = np.arange(RGB.shape[1])
    here = RGB
    here_XYZ, XYZ_jacobian = forward(here)
    XYZ_jacobian = _unflatten(forward, here, here_XYZ, XYZ_jacobian)
    Lab, jacobian = Lab_and_jacobian(here_XYZ, XYZ_jacobian)
    # the first step straight for the colour, in XYZ (where the profile is piecewise
    # affine: exact when the start lies on the solution's piece), if that stays in the cube
    newton = here + _solve_general(XYZ_jacobian, XYZ - here_XYZ)
    newton_inside = np.all((newton >= 0.0) & (newton <= 1.0), axis=0)
    damping = np.full(RGB.shape[1], _DAMPING[0])
    for iteration in range(ITERATIONS):
        if len(index) == 0:
            break
        error = Lab - goal
        cost = np.sum(error**2, axis=0)
        gradient = np.einsum("kin,kn->in", jacobian, error)
        # channels on a face of the cube that the descent pushes outward are held
        free = ~(((here <= 0.0) & (gradient > 0.0)) | ((here >= 1.0) & (gradient < 0.0)))
        trial = _trial(jacobian, error, gradient, free, here, damping)
        if iteration == 0:
            trial = np.where(newton_inside, newton, trial)
        trial_Lab, trial_jacobian = _evaluate(forward, trial)
        trial_cost = np.sum((trial_Lab - goal) ** 2, axis=0)
        better = trial_cost < cost
        moved = np.max(np.abs(trial - here), axis=0)
        here = np.where(better, trial, here)
        Lab = np.where(better, trial_Lab, Lab)
        jacobian = np.where(better, trial_jacobian, jacobian)
        damping = damping * np.where(better, _DAMPING[1], _DAMPING[2])
        # a small step only counts while the damping is low (a damped step is short)
        # a patch held on a face of the cube, far from its colour (out of gamut), whose
        # step gained almost nothing is creeping along a crease of the piecewise-affine
        # profile: it has settled
        crept = (
            better
            & ~np.all(free, axis=0)
            & (cost > _FAR_DE**2)
            & (np.sqrt(cost) - np.sqrt(trial_cost) < _CREEP_DE)
        )
        done = (
            (np.where(better, trial_cost, cost) < CONVERGED_DE**2)
            | ((moved < SETTLED_STEP) & (damping <= _SETTLED_DAMPING))
            | (damping > _GIVE_UP_DAMPING)
            | crept
        )
        result[:, index[done]] = here[:, done]
        result_Lab[:, index[done]] = Lab[:, done]
        keep = ~done
        index, here, goal, Lab = index[keep], here[:, keep], goal[:, keep], Lab[:, keep]
        jacobian, damping = jacobian[:, :, keep], damping[keep]
    result[:, index] = here
    result_Lab[:, index] = Lab
    return result, result_Lab
