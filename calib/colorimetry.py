"""Colour-science glue: CIELAB relative to a white, ΔE2000, chromaticity, CCT.

Every function calls colour-science in its default "Reference" scale.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import ArrayLike, NDArray

from profiles.icc.header import D50_XYZ as PCS_D50_XYZ

__all__ = [
    "D50_XYZ",
    "CCT_K",
    "XYZ_to_Lab_fast",
    "XYZ_to_Lab_relative",
    "delta_E2000",
    "delta_E_statistics",
    "xy_outside_locus",
    "xy_from_XYZ",
]

#: ICC PCS illuminant (ICC.1, 7.2.16), Y = 1: the one definition, the ICC layer's.
D50_XYZ = PCS_D50_XYZ


def XYZ_to_Lab_relative(XYZ: ArrayLike, white_XYZ: ArrayLike) -> NDArray[np.float64]:
    """Convert XYZ to CIELAB with ``white_XYZ`` as the reference white.

    ``XYZ`` and ``white_XYZ`` share one scale (e.g. both cd/m²); the result has
    L* in [0, 100] for colours between black and the white.
    """
    import colour

    XYZ = np.asarray(XYZ, dtype=float)
    white_XYZ = np.asarray(white_XYZ, dtype=float)
    Y_w = white_XYZ[..., 1:2]
    illuminant_xy = colour.XYZ_to_xy(white_XYZ)
    return np.asarray(colour.XYZ_to_Lab(XYZ / Y_w, illuminant_xy), dtype=np.float64)


_EPSILON = (6.0 / 29.0) ** 3
_KAPPA_SLOPE = 1.0 / (3.0 * (6.0 / 29.0) ** 2)


def XYZ_to_Lab_fast(XYZ: NDArray[np.float64], white_XYZ: NDArray[np.float64]) -> NDArray:
    """CIELAB as :func:`XYZ_to_Lab_relative`, in plain numpy for inner loops.

    colour's ``XYZ_to_Lab`` costs ~0.5 ms a call in argument handling, which
    dominates a least-squares fit that calls it thousands of times; this is
    the same CIE 15 formula (tested equal to colour's to 1e-9).
    """
    t = XYZ / white_XYZ
    f = np.where(t > _EPSILON, np.cbrt(t), t * _KAPPA_SLOPE + 4.0 / 29.0)
    L = 116.0 * f[..., 1] - 16.0
    a = 500.0 * (f[..., 0] - f[..., 1])
    b = 200.0 * (f[..., 1] - f[..., 2])
    return np.stack([L, a, b], axis=-1)


def delta_E2000(Lab_1: ArrayLike, Lab_2: ArrayLike) -> NDArray[np.float64]:
    """Return CIEDE2000 differences between two CIELAB arrays (..., 3)."""
    import colour

    return np.asarray(colour.delta_E(Lab_1, Lab_2, method="CIE 2000"), dtype=float)


def delta_E_statistics(delta_E: ArrayLike) -> dict[str, float]:
    """Return mean, 95th percentile and maximum of a set of ΔE values."""
    values = np.asarray(delta_E, dtype=float).ravel()
    if values.size == 0:
        return {"mean": float("nan"), "p95": float("nan"), "max": float("nan"), "count": 0}
    return {
        "mean": float(np.mean(values)),
        "p95": float(np.percentile(values, 95)),
        "max": float(np.max(values)),
        "count": int(values.size),
    }


def xy_from_XYZ(XYZ: ArrayLike) -> NDArray[np.float64]:
    """Return CIE 1931 xy chromaticity of XYZ (..., 3)."""
    XYZ = np.asarray(XYZ, dtype=float)
    total = np.sum(XYZ, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = XYZ[..., :2] / total
    return np.where(np.isfinite(xy), xy, np.nan)


@functools.lru_cache(maxsize=1)
def _locus_facets() -> NDArray[np.float64]:
    """Return the facets (a, b, c) of the spectral locus's convex hull in CIE 1931 xy.

    The locus of colour's CIE 1931 2° observer, 360-830 nm, closed by the purple line;
    (a, b) is each facet's outward unit normal, so a·x + b·y + c is the distance
    outside it.
    """
    import colour
    from scipy.spatial import ConvexHull

    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    locus = np.asarray(colour.XYZ_to_xy(cmfs.values), dtype=np.float64)
    facets = ConvexHull(locus).equations
    facets.setflags(write=False)
    return facets


def xy_outside_locus(xy: ArrayLike) -> NDArray[np.float64]:
    """Return how far CIE 1931 chromaticities (..., 2) lie outside the spectral locus.

    The distance in xy to the locus closed by the purple line (to its convex hull,
    which it nearly is); 0 on or inside it, where every real light falls. NaN stays NaN.

    Examples
    --------
    >>> xy_outside_locus([[0.3127, 0.3290], [0.03, 0.06]]).round(3).tolist()  # D65; no light
    [0.0, 0.084]
    """
    xy = np.asarray(xy, dtype=float)
    facets = _locus_facets()
    distances = xy @ facets[:, :2].T + facets[:, 2]
    return np.maximum(np.max(distances, axis=-1), 0.0)


def CCT_K(XYZ: ArrayLike) -> float:
    """Return the correlated colour temperature of XYZ, K (Ohno 2013)."""
    import colour

    xy = xy_from_XYZ(XYZ)
    uv = colour.xy_to_UCS_uv(xy)
    return float(colour.temperature.uv_to_CCT_Ohno2013(uv)[0])
