"""One-dimensional tone curves as ICC.1 defines them (``para`` and ``curv``).

These classes are the single definition of a tone curve shared by the display
model in :mod:`calib` and the ICC profile: what the model evaluates is what the
profile stores and what a CMM (LittleCMS) evaluates.

Both are frozen dataclasses holding tuples, so ``==`` and ``hash`` work.

Domain and range: input ``x`` in [0, 1] (normalised device code value),
output in [0, 1] (normalised linear light relative to the channel's maximum).
Inputs outside [0, 1] are clipped to the domain first, outputs to the range
(ICC.1:2010 10.18: "any function value outside the range shall be clipped").
NaN propagates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PARAMETRIC_PARAMETER_COUNTS",
    "Curve",
    "ParametricCurve",
    "TabulatedCurve",
    "effective_gamma",
]

#: ICC ``para`` function type → number of parameters (ICC.1:2010 Table 65).
PARAMETRIC_PARAMETER_COUNTS: dict[int, int] = {0: 1, 1: 3, 2: 4, 3: 5, 4: 7}

#: Below this |a| the types 1 and 2 are degenerate; LittleCMS then returns 0
#: (its ``MATRIX_DET_TOLERANCE``).
_DEGENERATE_SLOPE = 1e-4


def _domain(x: ArrayLike) -> NDArray[np.float64]:
    return np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)


def _power(base: NDArray[np.float64], gamma: float) -> NDArray[np.float64]:
    """Return ``base ** gamma`` where ``base > 0`` and 0 elsewhere (as LittleCMS)."""
    positive = base > 0
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        powered = np.power(np.where(positive, base, 1.0), gamma)
    return np.where(positive, powered, 0.0)


@dataclass(frozen=True)
class ParametricCurve:
    """An ICC ``parametricCurveType`` (``para``) function of type 0 to 4.

    ============  ==============  ===============================================
    type          params          Y
    ============  ==============  ===============================================
    0             g               X^g
    1             g a b           (aX + b)^g for X ≥ −b/a, else 0
    2             g a b c         (aX + b)^g + c for X ≥ −b/a, else c
    3             g a b c d       (aX + b)^g for X ≥ d, else cX
    4             g a b c d e f   (aX + b)^g + e for X ≥ d, else cX + f
    ============  ==============  ===============================================

    ``(aX + b)^g`` is taken as 0 where ``aX + b ≤ 0``; types 1 and 2 with
    ``|a| < 1e-4`` are degenerate and give 0, and for type 2 the threshold
    −b/a is taken no lower than 0; these follow LittleCMS 2.14. X is clipped to
    [0, 1] before and Y after.

    Parameters
    ----------
    function_type
        ICC function type, 0 to 4.
    params
        The parameters in ICC order (g, a, b, c, d, e, f), as many as the type
        takes; finite. Stored as a tuple of floats.

    References
    ----------
    ICC.1:2010 10.18 parametricCurveType.

    Examples
    --------
    >>> curve = ParametricCurve(0, (2.2,))
    >>> float(curve.evaluate(0.5))  # doctest: +ELLIPSIS
    0.2176...
    """

    function_type: int
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        if isinstance(self.function_type, bool) or self.function_type not in (
            PARAMETRIC_PARAMETER_COUNTS
        ):
            raise ValueError(f"para function type must be one of 0-4, got {self.function_type!r}")
        params = tuple(float(p) for p in np.asarray(self.params, dtype=np.float64).reshape(-1))
        expected = PARAMETRIC_PARAMETER_COUNTS[self.function_type]
        if len(params) != expected:
            raise ValueError(
                f"para function type {self.function_type} takes {expected} parameters, "
                f"got {len(params)}"
            )
        if not all(math.isfinite(p) for p in params):
            raise ValueError(f"para parameters must be finite, got {params}")
        object.__setattr__(self, "function_type", int(self.function_type))
        object.__setattr__(self, "params", params)

    @property
    def gamma(self) -> float:
        """Get the exponent g."""
        return self.params[0]

    def evaluate(self, x: ArrayLike) -> NDArray[np.float64]:
        """Evaluate the curve.

        Parameters
        ----------
        x
            Normalised code values, any shape; [0, 1] (clipped).

        Returns
        -------
        ndarray
            Normalised linear values, same shape; [0, 1].
        """
        X = _domain(x)
        p = self.params
        kind = self.function_type
        if kind == 0:
            Y = _power(X, p[0])
        elif kind in (1, 2):
            g, a, b = p[0], p[1], p[2]
            c = p[3] if kind == 2 else 0.0
            if abs(a) < _DEGENERATE_SLOPE:
                Y = np.zeros_like(X)
            else:
                threshold = -b / a
                if kind == 2:
                    threshold = max(threshold, 0.0)
                Y = np.where(threshold <= X, _power(a * X + b, g) + c, c)
        else:
            g, a, b, c, d = p[:5]
            e, f = (p[5], p[6]) if kind == 4 else (0.0, 0.0)
            Y = np.where(d <= X, _power(a * X + b, g) + e, c * X + f)
        Y = np.where(np.isnan(X), np.nan, Y)
        return np.clip(Y, 0.0, 1.0)


@dataclass(frozen=True, init=False)
class TabulatedCurve:
    """An ICC ``curveType`` (``curv``): a table, the identity or a pure gamma.

    With two or more ``values`` the curve interpolates linearly between
    entries at equally spaced inputs ``i / (n - 1)``. The entries are stored
    quantised to uInt16 (``round(v * 65535) / 65535``), which is what the
    profile holds and what LittleCMS interpolates. With no values and no
    ``gamma`` it is the identity (a ``curv`` with 0 entries); with ``gamma``
    it is ``X^gamma`` (a ``curv`` with one u8Fixed8Number entry, the gamma
    stored quantised to 1/256).

    Parameters
    ----------
    values
        Table entries, shape (n,) with n = 0 or n ≥ 2; [0, 1]. Values within
        1e-6 outside [0, 1] are clipped, others raise ``ValueError``.
    gamma
        Exponent of a single-entry ``curv``, [0, 255.99]; only with no values.

    References
    ----------
    ICC.1:2010 10.5 curveType.

    Examples
    --------
    >>> curve = TabulatedCurve([0.0, 0.25, 1.0])
    >>> curve.evaluate([0.25, 0.75]).round(4).tolist()
    [0.125, 0.625]
    """

    values: tuple[float, ...] = ()
    gamma: float | None = None
    _table: NDArray[np.float64] = field(init=False, repr=False, compare=False, hash=False)

    def __init__(self, values: ArrayLike = (), gamma: float | None = None) -> None:
        table = np.asarray(values, dtype=np.float64).reshape(-1)
        if table.size == 1:
            raise ValueError(
                "a tabulated curve needs 0 or at least 2 entries (one entry means a gamma: "
                "use TabulatedCurve(gamma=...))"
            )
        if not np.all(np.isfinite(table)):
            raise ValueError("tabulated curve entries must be finite")
        if table.size and (table.min() < -1e-6 or table.max() > 1.0 + 1e-6):
            raise ValueError(
                f"tabulated curve entries must be in [0, 1], got [{table.min()}, {table.max()}]"
            )
        codes = np.round(np.clip(table, 0.0, 1.0) * 65535.0)
        table = codes / 65535.0
        if gamma is not None:
            if table.size:
                raise ValueError("give either values or gamma, not both")
            gamma = float(gamma)
            if not (math.isfinite(gamma) and 0.0 <= gamma <= 255.0 + 255.0 / 256.0):
                raise ValueError(f"curv gamma must be in [0, 255.996], got {gamma}")
            gamma = math.floor(gamma * 256.0 + 0.5) / 256.0
        object.__setattr__(self, "values", tuple(table.tolist()))
        object.__setattr__(self, "gamma", gamma)
        table.setflags(write=False)
        object.__setattr__(self, "_table", table)

    def __repr__(self) -> str:
        if self.gamma is not None:
            return f"TabulatedCurve(gamma={self.gamma!r})"
        if not self.values:
            return "TabulatedCurve(values=())"
        first, last = self.values[0], self.values[-1]
        return f"TabulatedCurve(<{len(self.values)} entries, {first:.4g}..{last:.4g}>)"

    @classmethod
    def identity(cls) -> TabulatedCurve:
        """Return the identity curve (a ``curv`` with 0 entries)."""
        return cls()

    @classmethod
    def from_gamma(cls, gamma: float) -> TabulatedCurve:
        """Return the single-entry ``curv`` ``X^gamma`` (gamma quantised to 1/256)."""
        return cls(gamma=gamma)

    @classmethod
    def from_curve(cls, curve: Curve, n_entries: int = 4096) -> TabulatedCurve:
        """Sample any curve at ``n_entries`` equally spaced inputs in [0, 1]."""
        if n_entries < 2:
            raise ValueError(f"n_entries must be at least 2, got {n_entries}")
        return cls(curve.evaluate(np.linspace(0.0, 1.0, n_entries)))

    @classmethod
    def from_curve_increasing(
        cls, curve: Curve, n_entries: int = 4096, min_entries: int = 1024
    ) -> TabulatedCurve:
        """Sample a curve into a table that rises wherever the curve rises.

        Rounded to uInt16 independently, a linear-light curve near black rises by less
        than a code per entry, so runs of equal entries make many code values one
        colour (no inverse can give them back). Here each entry where the curve rises is
        at least one code above the last; the table has the most entries, halving from
        ``n_entries`` down to ``min_entries``, for which that keeps every entry within
        one code of the curve and the interpolation between entries within half a code
        of it; else it is :meth:`from_curve`'s. Flat stretches of the curve itself stay.
        """
        n = n_entries
        while True:
            x = np.linspace(0.0, 1.0, n)
            y = np.clip(curve.evaluate(x), 0.0, 1.0) * 65535.0
            rises = np.concatenate(([0], np.cumsum(np.diff(y) > 0)))
            codes = np.maximum.accumulate(np.round(y) - rises) + rises
            middle = 0.5 * (x[1:] + x[:-1])
            between = 0.5 * (codes[1:] + codes[:-1]) - curve.evaluate(middle) * 65535.0
            if (
                codes[-1] <= 65535.0
                and np.abs(codes - y).max() <= 1.0
                and np.abs(between).max() <= 0.5 + 1.0
            ):
                return cls(codes / 65535.0)
            if n // 2 < min_entries:
                return cls.from_curve(curve, n_entries)
            n //= 2

    @property
    def codes(self) -> NDArray[np.uint16]:
        """Get the table as the uInt16 codes stored in the profile, shape (n,)."""
        return np.round(self._table * 65535.0).astype(np.uint16)

    @property
    def is_identity(self) -> bool:
        """Get whether this is the 0-entry identity ``curv``."""
        return self.gamma is None and not self.values

    def evaluate(self, x: ArrayLike) -> NDArray[np.float64]:
        """Evaluate the curve.

        Parameters
        ----------
        x
            Normalised code values, any shape; [0, 1] (clipped).

        Returns
        -------
        ndarray
            Normalised linear values, same shape; [0, 1].
        """
        X = _domain(x)
        if self.gamma is not None:
            Y = _power(X, self.gamma)
        elif not self.values:
            Y = X.copy()
        else:
            grid = np.linspace(0.0, 1.0, self._table.size)
            Y = np.interp(X, grid, self._table)
        Y = np.where(np.isnan(X), np.nan, Y)
        return np.clip(Y, 0.0, 1.0)

    def evaluate_inverse(self, y: ArrayLike) -> NDArray[np.float64]:
        """Invert the curve where it is monotonically non-decreasing.

        Parameters
        ----------
        y
            Normalised linear values, any shape; [0, 1] (clipped).

        Returns
        -------
        ndarray
            Normalised code values, same shape; [0, 1]. On a flat stretch of
            the table the lowest input is returned.

        Raises
        ------
        ValueError
            If the table decreases anywhere, or the gamma is 0.
        """
        Y = _domain(y)
        if self.gamma is not None:
            if self.gamma == 0.0:
                raise ValueError("a curve of gamma 0 is constant and has no inverse")
            X = _power(Y, 1.0 / self.gamma)
        elif not self.values:
            X = Y.copy()
        else:
            table = self._table
            if np.any(np.diff(table) < 0):
                raise ValueError("the table is not monotonically non-decreasing")
            grid = np.linspace(0.0, 1.0, table.size)
            # np.interp needs strictly increasing abscissae: keep the first of
            # each run of equal entries so flat stretches map to their start.
            keep = np.concatenate(([True], np.diff(table) > 0))
            X = np.interp(Y, table[keep], grid[keep])
        X = np.where(np.isnan(Y), np.nan, X)
        return np.clip(X, 0.0, 1.0)


Curve: TypeAlias = ParametricCurve | TabulatedCurve


def effective_gamma(curve: Curve, x: float = 0.5) -> float:
    """Return the exponent of the power law through the curve's value at ``x``.

    ``log Y(x) / log x``, by default at mid-scale (x = 0.5), the "effective
    gamma" display calibration tools report. For a pure power law it is the
    exponent at any ``x``; for sRGB it is about 2.22.

    Parameters
    ----------
    curve
        Any curve.
    x
        Normalised code value, in (0, 1).

    Returns
    -------
    float
        The effective gamma, or NaN where Y(x) is 0 or 1.
    """
    if not 0.0 < x < 1.0:
        raise ValueError(f"x must be in (0, 1), got {x}")
    Y = float(curve.evaluate(x))
    if not 0.0 < Y < 1.0:
        return math.nan
    return math.log(Y) / math.log(x)
