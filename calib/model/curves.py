"""Tone-curve families for matrix display models.

Every curve maps a normalised code value x in [0, 1] to a channel's relative
linear drive T(x) in [0, 1], with T(1) = 1 and T(0) = ``black_share`` ≥ 0: the
part of the channel that still shines at code 0. The form is chosen so each
curve is exactly an ICC ``para`` (type 4) or a ``curv`` table, so the profile
and the model are the same function (to the precision of the ``para``'s s15Fixed16
parameters: a linear toe's is stored rising, :func:`joined_para`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from profiles.icc.curves import ParametricCurve, TabulatedCurve

__all__ = [
    "GOGCurve",
    "LinearToeCurve",
    "PowerCurve",
    "ShaperCurve",
    "ToneCurve",
    "joined_para",
    "linear_toe_derivatives",
    "linear_toe_drive",
    "shaper_derivatives",
    "shaper_drive",
    "shaper_knots",
]


def _clip_unit(x: ArrayLike) -> NDArray[np.float64]:
    return np.clip(np.asarray(x, dtype=float), 0.0, 1.0)


@dataclass(frozen=True)
class PowerCurve:
    """T(x) = c + (1 − c)·x^γ: one power law with an output black offset c."""

    gamma: float
    black_share: float = 0.0

    def evaluate(self, x: ArrayLike) -> NDArray[np.float64]:
        x = _clip_unit(x)
        c = self.black_share
        return c + (1.0 - c) * x**self.gamma

    def to_icc(self) -> ParametricCurve:
        """Return the equivalent ICC curve (``para`` type 0 or 4)."""
        from profiles.icc.curves import ParametricCurve

        c = self.black_share
        if c == 0.0:
            return ParametricCurve(0, (self.gamma,))
        a = (1.0 - c) ** (1.0 / self.gamma)
        # type 4: Y = (aX + b)^g + e for X >= d, else cX + f
        return ParametricCurve(4, (self.gamma, a, 0.0, 0.0, 0.0, c, c))

    def describe(self) -> str:
        return f"power γ {self.gamma:.3f}, black share {self.black_share:.2e}"


@dataclass(frozen=True)
class GOGCurve:
    """Gain-offset-gamma: T(x) = c + (1 − c)·max(0, a·x + 1 − a)^γ.

    ``gain`` a > 1 gives a toe (the channel is dark below (a − 1)/a); a < 1 an
    input offset as in BT.1886; c is an output black offset.
    """

    gain: float
    gamma: float
    black_share: float = 0.0

    def evaluate(self, x: ArrayLike) -> NDArray[np.float64]:
        x = _clip_unit(x)
        base = np.maximum(self.gain * x + 1.0 - self.gain, 0.0)
        c = self.black_share
        return c + (1.0 - c) * base**self.gamma

    def to_icc(self) -> ParametricCurve:
        """Return the equivalent ICC ``para`` type 4 curve."""
        from profiles.icc.curves import ParametricCurve

        c = self.black_share
        scale = (1.0 - c) ** (1.0 / self.gamma)
        a = self.gain * scale
        b = (1.0 - self.gain) * scale
        d = max(0.0, (self.gain - 1.0) / self.gain)
        return ParametricCurve(4, (self.gamma, a, b, 0.0, d, c, c))

    def describe(self) -> str:
        return (
            f"gain-offset-gamma γ {self.gamma:.3f}, gain {self.gain:.4f}, "
            f"black share {self.black_share:.2e}"
        )


def linear_toe_drive(
    x: NDArray[np.float64], gain: ArrayLike, gamma: ArrayLike, toe: ArrayLike
) -> NDArray[np.float64]:
    """Return (a·x + 1 − a)^γ for x ≥ d, else s·x with s = (a·d + 1 − a)^γ / d.

    The IEC 61966-2-1 (sRGB) shape: a power segment through (1, 1) and a straight
    line from the origin meeting it at the toe d, so the curve is continuous. ``gain``
    a, ``gamma`` γ and ``toe`` d broadcast against ``x`` (per channel on (N, 3)).
    """
    a = np.asarray(gain, dtype=float)
    d = np.asarray(toe, dtype=float)
    base = np.maximum(a * x + 1.0 - a, 0.0) ** gamma
    slope = np.maximum(a * d + 1.0 - a, 0.0) ** gamma / d
    return np.where(x >= d, base, slope * x)


def linear_toe_derivatives(
    x: NDArray[np.float64], gain: ArrayLike, gamma: ArrayLike, toe: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return :func:`linear_toe_drive` and its derivatives by (gain, gamma, toe): (..., 3).

    Per branch (the power segment above the toe, the line below it); the curve is
    continuous at the toe, so these are its derivatives wherever x ≠ d.
    """
    a = np.asarray(gain, dtype=float)
    g = np.asarray(gamma, dtype=float)
    d = np.asarray(toe, dtype=float)
    base = np.maximum(a * x + 1.0 - a, 0.0)
    lit = base > 0.0
    safe = np.where(lit, base, 1.0)
    power = np.where(lit, safe**g, 0.0)
    d_power_d_gain = np.where(lit, g * safe ** (g - 1.0) * (x - 1.0), 0.0)
    d_power_d_gamma = np.where(lit, power * np.log(safe), 0.0)
    toe_base = np.maximum(a * d + 1.0 - a, 0.0)
    toe_lit = toe_base > 0.0
    toe_safe = np.where(toe_lit, toe_base, 1.0)
    toe_power = np.where(toe_lit, toe_safe**g, 0.0)
    slope = toe_power / d
    d_slope_d_gain = np.where(toe_lit, g * toe_safe ** (g - 1.0) * (d - 1.0), 0.0) / d
    d_slope_d_gamma = np.where(toe_lit, toe_power * np.log(toe_safe), 0.0) / d
    d_slope_d_toe = np.where(toe_lit, g * toe_safe ** (g - 1.0) * a, 0.0) / d - toe_power / d**2
    above = x >= d
    value = np.where(above, power, slope * x)
    derivatives = np.stack(
        [
            np.where(above, d_power_d_gain, d_slope_d_gain * x),
            np.where(above, d_power_d_gamma, d_slope_d_gamma * x),
            np.where(above, 0.0, d_slope_d_toe * x),
        ],
        axis=-1,
    )
    return value, derivatives


@dataclass(frozen=True)
class LinearToeCurve:
    """A power segment with a linear toe (IEC 61966-2-1 shape), plus a black share c.

    T(x) = c + (1 − c)·T₀(x), T₀ of :func:`linear_toe_drive`. sRGB is ``gain`` 1/1.055,
    ``gamma`` 2.4, ``toe`` 0.04045 and c = 0. Exactly an ICC ``para`` type 3 (c = 0)
    or 4.
    """

    gain: float
    gamma: float
    toe: float
    black_share: float = 0.0

    @property
    def toe_slope(self) -> float:
        """Get the slope s of the linear segment (of T₀)."""
        base = max(self.gain * self.toe + 1.0 - self.gain, 0.0)
        return float(base**self.gamma / self.toe)

    def evaluate(self, x: ArrayLike) -> NDArray[np.float64]:
        c = self.black_share
        return c + (1.0 - c) * linear_toe_drive(_clip_unit(x), self.gain, self.gamma, self.toe)

    def to_icc(self) -> ParametricCurve:
        """Return the ICC ``para`` (type 3 without a black share, else 4) as a profile holds it.

        The parameters are s15Fixed16 numbers (what the profile stores, so it holds this
        curve exactly), and the stored curve rises everywhere: see :func:`joined_para`.
        """
        from profiles.icc.curves import ParametricCurve

        c = self.black_share
        scale = (1.0 - c) ** (1.0 / self.gamma)
        a = self.gain * scale
        b = (1.0 - self.gain) * scale
        params = joined_para(self.gamma, a, b, self.toe_slope * (1.0 - c), self.toe, c)
        if c == 0.0:
            return ParametricCurve(3, params[:5])
        return ParametricCurve(4, params)

    def describe(self) -> str:
        return (
            f"power γ {self.gamma:.3f} with a linear toe below {self.toe:.4f} "
            f"(gain {self.gain:.4f}), black share {self.black_share:.2e}"
        )


#: The step of an s15Fixed16Number, what an ICC ``para`` stores each parameter to.
S15FIXED16_STEP = 1.0 / 65536.0


def _s15Fixed16(value: float) -> float:
    """Round ``value`` to the nearest s15Fixed16Number (as the profile writer does)."""
    return round(value / S15FIXED16_STEP) * S15FIXED16_STEP


#: How many s15Fixed16 steps either side of the toe and of the slope :func:`joined_para`
#: tries.
_JOIN_STEPS = 8


def _power_segment(x: ArrayLike, g: float, a: float, b: float, e: float) -> NDArray[np.float64]:
    """Return a ``para``'s (a·x + b)^g + e, the power 0 where a·x + b ≤ 0 (as a reader does)."""
    base = a * np.asarray(x, dtype=float) + b
    return np.where(base > 0.0, np.maximum(base, 0.0) ** g, 0.0) + e


def _para_type4(
    x: NDArray[np.float64],
    g: float,
    a: float,
    b: float,
    c: NDArray[np.float64],
    d: NDArray[np.float64],
    e: float,
) -> NDArray[np.float64]:
    """Evaluate type 4 ``para`` curves (f = e) of slopes ``c`` and toes ``d`` (K,) at x: (K, N)."""
    return np.where(x >= d[:, None], _power_segment(x, g, a, b, e), c[:, None] * x + e)


def joined_para(
    gamma: float, a: float, b: float, slope: float, toe: float, black: float
) -> tuple[float, float, float, float, float, float, float]:
    """Return ``para`` type 4 parameters (g, a, b, c, d, e, f) as stored, rising at the toe.

    The curve Y = (a·X + b)^g + e for X ≥ d, else c·X + f (the line of ``slope`` c and
    f = e = ``black`` meets the power segment at the ``toe`` d) with every parameter an
    s15Fixed16 number, as the profile stores it. Rounded each on its own, the line's
    end moves against the power segment's start (the slope by up to 7 % on a toe at
    its lowest bound, d = 0.001, slope 1e-4; d by 8e-6), and where the line ends above,
    the stored curve falls at d (``crosstalk``'s fit: by 2-3 input codes' worth, so two
    codes gave one colour). Here g, a, b and e are rounded, and of the toes and slopes
    within :data:`_JOIN_STEPS` steps of theirs, the pair whose line ends at or below the
    power segment's start (the stored curve non-decreasing) and that keeps the curve
    nearest the exact line and the stored power segment near the toe.
    """
    g, a_q, b_q, e = (_s15Fixed16(v) for v in (gamma, a, b, black))
    step = S15FIXED16_STEP
    offsets = np.arange(-_JOIN_STEPS, _JOIN_STEPS + 1)
    d_grid = (round(toe / step) + offsets) * step
    d_grid = d_grid[d_grid > 0.0]
    c_grid = np.maximum(round(slope / step) + offsets, 0) * step
    d_q, c_q = (v.ravel() for v in np.meshgrid(d_grid, np.unique(c_grid)))
    # where the line ends at or below the power segment's start, as a reader computes it
    rises = c_q * d_q + e <= _power_segment(d_q, g, a_q, b_q, e)
    # the fall-back: the toe rounded, the largest slope that keeps the line below
    d_r = max(round(toe / step), 1) * step
    top = float(_power_segment(d_r, g, a_q, b_q, e))
    steps = math.floor(max(top - e, 0.0) / d_r / step)
    while steps > 0 and steps * step * d_r + e > top:
        steps -= 1
    d_q = np.append(d_q[rises], d_r)
    c_q = np.append(c_q[rises], steps * step)
    x = np.unique(np.concatenate([np.linspace(0.0, d_grid[-1] + step, 257), d_q, [toe]]))
    # against the exact curve's line and the stored power segment (what every pair shares)
    exact = _para_type4(x, g, a_q, b_q, np.array([slope]), np.array([toe]), e)[0]
    error = np.abs(_para_type4(x, g, a_q, b_q, c_q, d_q, e) - exact).max(axis=1)
    best = int(np.argmin(error + 1e-3 * step * np.abs(d_q - toe)))
    return (g, a_q, b_q, float(c_q[best]), float(d_q[best]), e, e)


def shaper_knots(count: int = 12, power: float = 1.7) -> tuple[float, ...]:
    """Return knot positions x_1 … x_K = 1, denser toward black."""
    return tuple(float((k / count) ** power) for k in range(1, count + 1))


def shaper_drive(
    knots: NDArray[np.float64], slopes: NDArray[np.float64], x: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Return the shaper of ``knots`` and log–log ``slopes`` (without black) at x in [0, 1]."""
    log_knots = np.log(knots)
    # log g at each knot, anchored at g(1) = 1
    seg_len = np.diff(log_knots)
    log_u = np.concatenate([-np.cumsum((slopes[1:] * seg_len)[::-1])[::-1], [0.0]])
    with np.errstate(divide="ignore"):
        log_x = np.log(x)
    seg = np.searchsorted(knots, x, side="left")  # 0 → below first knot
    seg = np.clip(seg, 0, len(knots) - 1)
    anchor = np.where(seg == 0, 0, seg - 1)
    log_g = log_u[anchor] + slopes[seg] * (log_x - log_knots[anchor])
    return np.where(x > 0, np.exp(np.minimum(log_g, 0.0)), 0.0)


def shaper_derivatives(
    knots: NDArray[np.float64], slopes: NDArray[np.float64], x: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return :meth:`ShaperCurve._g` at x in [0, 1] (N,) and its derivatives by the slopes (N, K).

    log g(x) = log u[j] + s_k·(log x − log x_j) on segment k (anchor j), with
    log u[j] = −Σ_{m>j} s_m·(log x_m − log x_{m−1}), so each derivative of log g is
    −(log x_m − log x_{m−1}) for the segments above the anchor plus
    (log x − log x_j) for the segment itself; g's are g times those.
    """
    log_knots = np.log(knots)
    seg_len = np.diff(log_knots)
    log_u = np.concatenate([-np.cumsum((slopes[1:] * seg_len)[::-1])[::-1], [0.0]])
    lit = x > 0.0
    log_x = np.log(np.where(lit, x, 1.0))
    seg = np.clip(np.searchsorted(knots, x, side="left"), 0, len(knots) - 1)
    anchor = np.where(seg == 0, 0, seg - 1)
    offset = log_x - log_knots[anchor]
    log_g = log_u[anchor] + slopes[seg] * offset
    value = np.where(lit, np.exp(np.minimum(log_g, 0.0)), 0.0)
    k = np.arange(len(knots))
    below = np.concatenate([[0.0], -seg_len])  # d log u[j] / d s_m for m > j
    d_log_g = np.where(k[None, :] > anchor[:, None], below[None, :], 0.0)
    d_log_g[np.arange(len(x)), seg] += offset
    active = lit & (log_g < 0.0)
    return value, np.where(active[:, None], value[:, None] * d_log_g, 0.0)


@dataclass(frozen=True)
class ShaperCurve:
    """A monotone tabulated shaper: piecewise power law between knots.

    ``slopes[j]`` is the log–log slope (local gamma) of segment j: segment 0
    runs from 0 to ``knots[0]``, segment j from ``knots[j-1]`` to ``knots[j]``.
    Positive slopes make the curve strictly increasing; T(1) = 1 by
    construction. Written to ICC as a 4096-entry ``curv``.
    """

    knots: tuple[float, ...]
    slopes: tuple[float, ...]
    black_share: float = 0.0
    table_size: int = 4096

    def _g(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return shaper_drive(np.asarray(self.knots), np.asarray(self.slopes), x)

    def evaluate(self, x: ArrayLike) -> NDArray[np.float64]:
        x = _clip_unit(x)
        c = self.black_share
        return c + (1.0 - c) * self._g(x)

    def to_icc(self) -> TabulatedCurve:
        """Return the equivalent ICC ``curv`` table."""
        from profiles.icc.curves import TabulatedCurve

        grid = np.linspace(0.0, 1.0, self.table_size)
        return TabulatedCurve(self.evaluate(grid))

    def describe(self) -> str:
        mid = float(np.log(self._g(np.array([0.5]))[0]) / np.log(0.5))
        return (
            f"shaper, {len(self.knots)} knots, local γ at 50 % {mid:.3f}, "
            f"black share {self.black_share:.2e}"
        )


#: Any of the tone curves a matrix model holds, one per channel.
ToneCurve = PowerCurve | GOGCurve | LinearToeCurve | ShaperCurve
