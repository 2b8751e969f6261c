"""The matrix models' tone-curve families: how each lays out its curve parameters.

A :class:`Family` tells the fit (:mod:`calib.model.matrix`) how many curve parameters
it has, where they start and are bounded, how they turn code values into drives, which
curves they make, and the prior that keeps sparse data from bending them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib.model.curves import (
    GOGCurve,
    LinearToeCurve,
    PowerCurve,
    ShaperCurve,
    ToneCurve,
    linear_toe_derivatives,
    linear_toe_drive,
    shaper_derivatives,
    shaper_drive,
    shaper_knots,
)

__all__ = [
    "GOG_GAIN_PRIOR",
    "TOE_PRIOR",
    "Family",
    "gamma_family",
    "gog_family",
    "para_family",
    "shaper_family",
]

Vector = NDArray[np.float64]
#: ``drive(RGB (N, 3), black shares (3,), curve parameters)`` → linear drives (N, 3).
DriveFunction = Callable[[Vector, Vector, Vector], Vector]
#: ``curves(black shares (3,), curve parameters)`` → the R, G, B tone curves.
CurvesFunction = Callable[[Vector, Vector], tuple[ToneCurve, ...]]
#: ``derivatives(RGB (N, 3), curve parameters)`` → the drives without black shares
#: g (N, 3) (``drive`` is c + (1 − c)·g) and their derivatives by the curve parameters
#: (N, 3, size).
DerivativesFunction = Callable[[Vector, Vector], tuple[Vector, Vector]]


@dataclass(frozen=True)
class Family:
    """One family of tone curves, as the matrix fit sees it."""

    method: str
    size: int
    initial: Callable[[], Vector]
    lower: Vector
    upper: Vector
    drive: DriveFunction
    curves: CurvesFunction
    penalty: Callable[[Vector], Vector] | None = None
    #: A penalty weighed like √N readings keeps its pull as data grows (a smoothness
    #: prior); one that is not fades as 1/√N (a prior for sparse data only).
    penalty_grows_with_data: bool = True
    #: The drives' derivatives, for the fit's analytic Jacobian (see
    #: :data:`DerivativesFunction`); None: finite differences.
    derivatives: DerivativesFunction | None = None
    #: The penalty's derivative by the curve parameters (rows, size); None: finite
    #: differences.
    penalty_derivative: Callable[[Vector], Vector] | None = None
    #: What else tells two families of one name apart (the shaper's knots, smoothness).
    settings: tuple[float, ...] = ()


def gamma_family() -> Family:
    """Return the family of one power law shared by the three channels."""

    def drive(RGB: Vector, c: Vector, p: Vector) -> Vector:
        return c + (1.0 - c) * RGB ** p[0]

    def curves(c: Vector, p: Vector) -> tuple[ToneCurve, ...]:
        return tuple(PowerCurve(float(p[0]), float(c[i])) for i in range(3))

    def derivatives(RGB: Vector, p: Vector) -> tuple[Vector, Vector]:
        lit = RGB > 0.0
        g = np.where(lit, np.where(lit, RGB, 1.0) ** p[0], 0.0)
        return g, (g * np.log(np.where(lit, RGB, 1.0)))[..., None]

    return Family(
        "matrix-gamma",
        1,
        lambda: np.array([2.2]),
        np.array([0.3]),
        np.array([6.0]),
        drive,
        curves,
        derivatives=derivatives,
    )


def _per_channel_derivatives(d_q: Vector, shared: bool) -> Vector:
    """Lay out derivatives by each channel's own parameters (N, 3, n) as (N, 3, size).

    Channel i's n parameters are i·n … i·n + n − 1 of the family's, or the same n for
    every channel when ``shared``.
    """
    count, _, n = d_q.shape
    if shared:
        return d_q
    out = np.zeros((count, 3, 3 * n))
    for i in range(3):
        out[:, i, i * n : (i + 1) * n] = d_q[:, i, :]
    return out


#: Pull of the gain-offset-gamma gains toward 1 (no toe): worth 8 ΔE-residuals per unit of
#: gain, not growing with the data. On targen charts of 16-26 patches of ``ips`` it takes
#: the truth error of the fit from 0.27-0.45 to 0.18-0.31; from 34 patches on it changes
#: nothing measurable (``wide`` at 26: 0.21 → 0.22).
GOG_GAIN_PRIOR = 8.0


def gog_family(*, shared: bool = False) -> Family:
    """Return per-channel (gain, gamma) pairs, or one pair for the three channels (``shared``)."""
    pairs = 1 if shared else 3

    def per_channel(p: Vector) -> Vector:
        return np.tile(p, 3) if shared else p

    def drive(RGB: Vector, c: Vector, p: Vector) -> Vector:
        q = per_channel(p)
        gain, gamma = q[0::2], q[1::2]
        return c + (1.0 - c) * np.maximum(gain * RGB + 1.0 - gain, 0.0) ** gamma

    def curves(c: Vector, p: Vector) -> tuple[ToneCurve, ...]:
        q = per_channel(p)
        return tuple(GOGCurve(float(q[2 * i]), float(q[2 * i + 1]), float(c[i])) for i in range(3))

    def penalty(p: Vector) -> Vector:
        return GOG_GAIN_PRIOR * (p[0::2] - 1.0)

    def derivatives(RGB: Vector, p: Vector) -> tuple[Vector, Vector]:
        q = per_channel(p)
        gain, gamma = q[0::2], q[1::2]
        base = np.maximum(gain * RGB + 1.0 - gain, 0.0)
        lit = base > 0.0
        safe = np.where(lit, base, 1.0)
        g = np.where(lit, safe**gamma, 0.0)
        d_gain = np.where(lit, gamma * safe ** (gamma - 1.0) * (RGB - 1.0), 0.0)
        d_gamma = g * np.log(safe)
        return g, _per_channel_derivatives(np.stack([d_gain, d_gamma], axis=-1), shared)

    def penalty_derivative(p: Vector) -> Vector:
        out = np.zeros((pairs, 2 * pairs))
        out[np.arange(pairs), 2 * np.arange(pairs)] = GOG_GAIN_PRIOR
        return out

    return Family(
        "matrix-gog-shared" if shared else "matrix-gog",
        2 * pairs,
        lambda: np.tile([1.0, 2.2], pairs),
        np.tile([0.5, 0.3], pairs),
        np.tile([2.0, 6.0], pairs),
        drive,
        curves,
        penalty,
        penalty_grows_with_data=False,
        derivatives=derivatives,
        penalty_derivative=penalty_derivative,
    )


#: Pull of the linear toe's end d toward the point where the line meets the power
#: segment tangentially, d* = (1 − a) / (a·(γ − 1)) (sRGB: 0.0393 against its 0.04045),
#: per unit of d, not growing with the data: a chart with no patch below the toe cannot
#: place it, and then the smooth join is the likeliest.
TOE_PRIOR = 30.0
#: Bounds of the toe's end d, normalised code value.
TOE_BOUNDS = (1e-3, 0.25)


def tangent_toe(gain: Vector, gamma: Vector) -> Vector:
    """Return d* where a line from the origin touches (a·x + 1 − a)^γ, clipped to the bounds."""
    with np.errstate(divide="ignore", invalid="ignore"):
        d = (1.0 - gain) / (gain * (gamma - 1.0))
    return np.clip(np.nan_to_num(d, nan=TOE_BOUNDS[0], posinf=TOE_BOUNDS[1]), *TOE_BOUNDS)


def tangent_toe_derivatives(gain: Vector, gamma: Vector) -> tuple[Vector, Vector]:
    """Return the derivatives of :func:`tangent_toe` by the gain and by gamma (0 where clipped)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        d = (1.0 - gain) / (gain * (gamma - 1.0))
        inside = np.isfinite(d) & (d > TOE_BOUNDS[0]) & (d < TOE_BOUNDS[1])
        d_gain = -1.0 / (gain**2 * (gamma - 1.0))
        d_gamma = -(1.0 - gain) / (gain * (gamma - 1.0) ** 2)
    return np.where(inside, d_gain, 0.0), np.where(inside, d_gamma, 0.0)


def para_family(*, shared: bool = False) -> Family:
    """Return per-channel (gain, gamma, toe) power curves with a linear toe, or one for all.

    The IEC 61966-2-1 shape (:class:`~calib.model.curves.LinearToeCurve`), written as an
    ICC ``para`` type 3 or 4; sRGB-calibrated panels follow it exactly.
    """
    sets = 1 if shared else 3

    def per_channel(p: Vector) -> Vector:
        return np.tile(p, 3) if shared else p

    def drive(RGB: Vector, c: Vector, p: Vector) -> Vector:
        q = per_channel(p)
        return c + (1.0 - c) * linear_toe_drive(RGB, q[0::3], q[1::3], q[2::3])

    def curves(c: Vector, p: Vector) -> tuple[ToneCurve, ...]:
        q = per_channel(p).reshape(3, 3)
        return tuple(
            LinearToeCurve(float(q[i, 0]), float(q[i, 1]), float(q[i, 2]), float(c[i]))
            for i in range(3)
        )

    def penalty(p: Vector) -> Vector:
        return TOE_PRIOR * (p[2::3] - tangent_toe(p[0::3], p[1::3]))

    def derivatives(RGB: Vector, p: Vector) -> tuple[Vector, Vector]:
        q = per_channel(p)
        g, d_q = linear_toe_derivatives(RGB, q[0::3], q[1::3], q[2::3])
        return g, _per_channel_derivatives(d_q, shared)

    def penalty_derivative(p: Vector) -> Vector:
        d_gain, d_gamma = tangent_toe_derivatives(p[0::3], p[1::3])
        out = np.zeros((sets, 3 * sets))
        rows = np.arange(sets)
        out[rows, 3 * rows] = -TOE_PRIOR * d_gain
        out[rows, 3 * rows + 1] = -TOE_PRIOR * d_gamma
        out[rows, 3 * rows + 2] = TOE_PRIOR
        return out

    return Family(
        "matrix-para-shared" if shared else "matrix-para",
        3 * sets,
        lambda: np.tile([0.95, 2.3, 0.04], sets),
        np.tile([0.5, 0.3, TOE_BOUNDS[0]], sets),
        np.tile([1.0, 6.0, TOE_BOUNDS[1]], sets),
        drive,
        curves,
        penalty,
        penalty_grows_with_data=False,
        derivatives=derivatives,
        penalty_derivative=penalty_derivative,
    )


def shaper_family(knot_count: int, smoothness: float) -> Family:
    """Return per-channel monotone shapers of ``knot_count`` local gammas each.

    ``smoothness`` weighs the penalty on changes of the local gamma between neighbouring
    knots.
    """
    knots = shaper_knots(knot_count)
    K = knot_count

    knot_array = np.asarray(knots)

    def drive(RGB: Vector, c: Vector, p: Vector) -> Vector:
        out = np.empty_like(RGB)
        for i in range(3):
            out[:, i] = shaper_drive(
                knot_array, p[i * K : (i + 1) * K], np.clip(RGB[:, i], 0.0, 1.0)
            )
        return c + (1.0 - c) * out

    def curves(c: Vector, p: Vector) -> tuple[ToneCurve, ...]:
        return tuple(
            ShaperCurve(knots, tuple(float(v) for v in p[i * K : (i + 1) * K]), float(c[i]))
            for i in range(3)
        )

    def penalty(p: Vector) -> Vector:
        slopes = p.reshape(3, K)
        return smoothness * np.diff(slopes, axis=1).ravel()

    def derivatives(RGB: Vector, p: Vector) -> tuple[Vector, Vector]:
        g = np.empty_like(RGB)
        d_g = np.zeros((len(RGB), 3, 3 * K))
        for i in range(3):
            x = np.clip(RGB[:, i], 0.0, 1.0)
            g[:, i], d_g[:, i, i * K : (i + 1) * K] = shaper_derivatives(
                knot_array, p[i * K : (i + 1) * K], x
            )
        return g, d_g

    difference = np.diff(np.eye(K), axis=0)  # (K − 1, K): s_{k+1} − s_k
    penalty_matrix = np.asarray(smoothness * np.kron(np.eye(3), difference), dtype=np.float64)

    def penalty_derivative(p: Vector) -> Vector:
        return penalty_matrix

    return Family(
        "matrix-shaper",
        3 * K,
        lambda: np.full(3 * K, 2.2),
        np.full(3 * K, 0.2),
        np.full(3 * K, 8.0),
        drive,
        curves,
        penalty,
        derivatives=derivatives,
        penalty_derivative=penalty_derivative,
        settings=(float(knot_count), float(smoothness)),
    )
