"""Verification figures: ΔE per patch and its statistics, white point, grey balance, gamma.

All colour differences are in relative CIELAB, as DisplayCAL's profile verification
computes them: each measured XYZ is divided by the measured white's luminance and adapted
from the measured white to D50 with Bradford (so the measured white is L* = 100,
a* = b* = 0), the expected colour is PCS XYZ (D50), and CIELAB takes the D50 white.

Definitions (see ``docs/verification.md``):

* grey balance: over the patches whose chart RGB has R = G = B and whose measured
  luminance is at least 1 % of the white's, the mean and the largest C*ab of the measured
  grey, and the combined range (max a* − min a*) + (max b* − min b*);
* effective gamma of a grey at code value V (0 < V < 1): log(Y_rel) / log(V) with the
  black-corrected Y_rel = (Y − Y_black) / (Y_white − Y_black); at 10, 50 and 90 % it is
  interpolated linearly in V between the greys measured;
* contrast: white luminance / black luminance.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_relative, xy_from_XYZ

__all__ = [
    "DELTA_E_METHODS",
    "GREY_MIN_LUMINANCE",
    "Figures",
    "compute_figures",
    "delta_E",
    "delta_E_statistics",
    "gamma_statistics",
    "grey_balance",
    "measured_to_PCS",
    "parse_delta_E",
    "white_delta_E2000",
]

#: ``--delta-e`` names -> colour-science ``delta_E`` methods.
DELTA_E_METHODS = {"2000": "CIE 2000", "94": "CIE 1994", "76": "CIE 1976"}

#: Greys darker than this share of the white's luminance are left out of the grey balance
#: (DisplayCAL's rule: instruments are unreliable in the deepest darks).
GREY_MIN_LUMINANCE = 0.01

#: Code values whose effective gamma is reported besides min, mean and max.
GAMMA_AT = (0.1, 0.5, 0.9)


def parse_delta_E(text: str) -> tuple[str, ...]:
    """Return the ``--delta-e`` formulas, ΔE2000 always first.

    >>> parse_delta_E("76, 2000")
    ('2000', '76')
    """
    from calib.errors import CalibError

    names = [item.strip() for item in text.split(",") if item.strip()]
    unknown = [name for name in names if name not in DELTA_E_METHODS]
    if unknown:
        raise CalibError(
            f"--delta-e: unknown formula {', '.join(unknown)}; choose from 2000, 94, 76"
        )
    return tuple(dict.fromkeys(["2000", *names]))


def measured_to_PCS(XYZ_cd_m2: ArrayLike, white_XYZ_cd_m2: ArrayLike) -> NDArray[np.float64]:
    """Return readings as PCS XYZ: relative to the white's Y, Bradford from the white to D50."""
    import colour

    white = np.asarray(white_XYZ_cd_m2, dtype=np.float64)
    XYZ = np.asarray(XYZ_cd_m2, dtype=np.float64) / white[1]
    adaptation = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], np.asarray(D50_XYZ), transform="Bradford"
    )
    return np.asarray(XYZ @ np.asarray(adaptation).T, dtype=np.float64)


def PCS_to_Lab(XYZ: ArrayLike) -> NDArray[np.float64]:
    """Return CIELAB (D50 white) of PCS XYZ."""
    return XYZ_to_Lab_relative(XYZ, np.asarray(D50_XYZ))


def delta_E(expected_Lab: ArrayLike, measured_Lab: ArrayLike, formula: str) -> NDArray:
    """Return ΔE of each patch by ``formula`` (2000, 94, 76); expected is the reference."""
    import colour

    return np.asarray(
        colour.delta_E(expected_Lab, measured_Lab, method=DELTA_E_METHODS[formula]), dtype=float
    )


def delta_E_statistics(values: ArrayLike) -> dict[str, float]:
    """Return mean, 95th and 99th percentile, maximum and count of ΔE values.

    >>> delta_E_statistics([1.0, 2.0, 3.0, 4.0])["mean"]
    2.5
    """
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        nan = float("nan")
        return {"mean": nan, "p95": nan, "p99": nan, "max": nan, "count": 0}
    return {
        "mean": float(np.mean(values)),
        "p95": float(np.percentile(values, 95)),
        "p99": float(np.percentile(values, 99)),
        "max": float(np.max(values)),
        "count": int(values.size),
    }


def white_delta_E2000(measured_white_XYZ: ArrayLike, expected_white_XYZ: ArrayLike) -> float:
    """Return ΔE2000 of the measured white against the expected one, both at Y = 1.

    CIELAB relative to the expected white, so the expected white is (100, 0, 0).

    >>> round(white_delta_E2000([0.9505, 1.0, 1.089], [0.9505, 1.0, 1.089]), 6)
    0.0
    """
    from calib.colorimetry import delta_E2000

    measured = np.asarray(measured_white_XYZ, dtype=float)
    expected = np.asarray(expected_white_XYZ, dtype=float)
    Lab = XYZ_to_Lab_relative(measured / measured[1], expected / expected[1])
    return float(delta_E2000(np.array([100.0, 0.0, 0.0]), Lab))


def grey_balance(
    chart_RGB: ArrayLike, measured_Lab: ArrayLike, Y_relative: ArrayLike
) -> dict[str, float] | None:
    """Return the grey balance of the chart's greys at ≥ 1 % of white, or None without any.

    ``measured_Lab`` is relative to the measured white (its a*, b* are 0), ``Y_relative``
    the luminance over the white's.

    >>> grey_balance([[0.5] * 3, [1.0] * 3], [[50.0, 3.0, 4.0], [100.0, 0.0, 0.0]], [0.2, 1.0])
    {'mean_dC': 2.5, 'max_dC': 5.0, 'ab_range': 7.0, 'count': 2}
    """
    RGB = np.asarray(chart_RGB, dtype=float).reshape(-1, 3)
    Lab = np.asarray(measured_Lab, dtype=float).reshape(-1, 3)
    Y = np.asarray(Y_relative, dtype=float).ravel()
    grey = (np.ptp(RGB, axis=1) < 1e-6) & (Y >= GREY_MIN_LUMINANCE)
    if not np.any(grey):
        return None
    a, b = Lab[grey, 1], Lab[grey, 2]
    chroma = np.hypot(a, b)
    return {
        "mean_dC": float(np.mean(chroma)),
        "max_dC": float(np.max(chroma)),
        "ab_range": float(np.ptp(a) + np.ptp(b)),
        "count": int(np.sum(grey)),
    }


def gamma_statistics(
    V: ArrayLike, Y_cd_m2: ArrayLike, white_Y_cd_m2: float, black_Y_cd_m2: float
) -> dict[str, float | None] | None:
    """Return the effective gamma of greys: min, mean, max and at 10/50/90 %.

    ``V`` are the greys' code values, ``Y_cd_m2`` their luminances; greys at 0 or 1, or
    no brighter than black, have no effective gamma. None without two such greys.

    >>> stats = gamma_statistics([0.25, 0.5, 0.75], [0.25**2.2, 0.5**2.2, 0.75**2.2], 1.0, 0.0)
    >>> round(stats["min"], 6), round(stats["at_50"], 6), stats["at_10"]
    (2.2, 2.2, None)
    """
    V = np.asarray(V, dtype=float).ravel()
    Y = np.asarray(Y_cd_m2, dtype=float).ravel()
    span = float(white_Y_cd_m2) - float(black_Y_cd_m2)
    Y_rel = (Y - float(black_Y_cd_m2)) / span if span > 0 else np.full_like(Y, np.nan)
    usable = (V > 1e-6) & (V < 1 - 1e-6) & (Y_rel > 0) & np.isfinite(Y_rel)
    if np.sum(usable) < 2:
        return None
    order = np.argsort(V[usable])
    levels = V[usable][order]
    gammas = np.log(Y_rel[usable][order]) / np.log(levels)
    result: dict[str, float | None] = {
        "min": float(np.min(gammas)),
        "mean": float(np.mean(gammas)),
        "max": float(np.max(gammas)),
        "count": int(len(gammas)),
    }
    for at in GAMMA_AT:
        inside = levels[0] - 1e-9 <= at <= levels[-1] + 1e-9
        result[f"at_{round(100 * at)}"] = float(np.interp(at, levels, gammas)) if inside else None
    return result


@dataclass(frozen=True)
class Figures:
    """A verification's figures (see the module docstring for the definitions).

    ``delta_E`` maps each formula computed (``"2000"``, ``"94"``, ``"76"``) to
    :func:`delta_E_statistics` over every patch.
    """

    delta_E: dict[str, dict[str, float]]
    white_delta_E2000: float
    white_xy: tuple[float, float]
    white_Y_cd_m2: float
    black_Y_cd_m2: float
    contrast: float | None
    grey_balance: dict[str, float] | None
    gamma: dict[str, float | None] | None
    out_of_gamut: int = 0

    def to_json(self) -> dict[str, Any]:
        """Return the figures as plain JSON values (NaN and infinity as null)."""

        def clean(value: Any) -> Any:
            if isinstance(value, dict):
                return {key: clean(item) for key, item in value.items()}
            if isinstance(value, tuple | list):
                return [clean(item) for item in value]
            if isinstance(value, float) and not np.isfinite(value):
                return None
            return value

        return {name: clean(getattr(self, name)) for name in self.__dataclass_fields__}


def compute_figures(
    *,
    chart_RGB: ArrayLike,
    measured_XYZ_cd_m2: ArrayLike,
    delta_E_by_formula: dict[str, NDArray[np.float64]],
    measured_Lab: ArrayLike,
    white_XYZ_cd_m2: ArrayLike,
    black_XYZ_cd_m2: ArrayLike,
    expected_white_XYZ: ArrayLike,
    out_of_gamut: Sequence[bool] | NDArray[np.bool_] = (),
) -> Figures:
    """Compute every figure from the patches' ΔE, their readings and white and black."""
    RGB = np.asarray(chart_RGB, dtype=float).reshape(-1, 3)
    XYZ = np.asarray(measured_XYZ_cd_m2, dtype=float).reshape(-1, 3)
    white = np.asarray(white_XYZ_cd_m2, dtype=float)
    black = np.asarray(black_XYZ_cd_m2, dtype=float)
    grey = np.ptp(RGB, axis=1) < 1e-6
    xy = xy_from_XYZ(white)
    return Figures(
        delta_E={name: delta_E_statistics(values) for name, values in delta_E_by_formula.items()},
        white_delta_E2000=white_delta_E2000(white, expected_white_XYZ),
        white_xy=(float(xy[0]), float(xy[1])),
        white_Y_cd_m2=float(white[1]),
        black_Y_cd_m2=float(black[1]),
        contrast=float(white[1] / black[1]) if black[1] > 0 else None,
        grey_balance=grey_balance(RGB, measured_Lab, XYZ[:, 1] / white[1]),
        gamma=gamma_statistics(RGB[grey, 0], XYZ[grey, 1], float(white[1]), float(black[1])),
        out_of_gamut=int(np.sum(np.asarray(out_of_gamut, dtype=bool))),
    )
