"""CIELAB relative to a white, ΔE2000, chromaticity, CCT: in plain numpy, no colour-science.

These run in every fit and every report, and importing colour-science (which imports
matplotlib) costs about as much as the rest of ``calib profile``'s start-up; each function
is tested equal to colour-science's (``tests/calib/test_colorimetry_fast.py``), in its
default "Reference" scale.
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
    L* in [0, 100] for colours between black and the white. As colour-science's
    ``XYZ_to_Lab(XYZ / Y_w, XYZ_to_xy(white_XYZ))``.
    """
    XYZ = np.asarray(XYZ, dtype=np.float64)
    white_XYZ = np.asarray(white_XYZ, dtype=np.float64)
    Y_w = white_XYZ[..., 1:2]
    return np.asarray(XYZ_to_Lab_fast(XYZ / Y_w, white_XYZ / Y_w), dtype=np.float64)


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
    """Return CIEDE2000 differences between two CIELAB arrays (..., 3).

    The formula of CIE 142-2001 as Sharma, Wu and Dalal (2005) state it, with their hue
    conventions where a chroma is 0 (as colour-science's ``delta_E_CIE2000``).

    >>> round(float(delta_E2000([50.0, 2.6772, -79.7751], [50.0, 0.0, -82.7485])), 4)
    2.0425
    """
    Lab_1 = np.asarray(Lab_1, dtype=np.float64)
    Lab_2 = np.asarray(Lab_2, dtype=np.float64)
    L_1, a_1, b_1 = Lab_1[..., 0], Lab_1[..., 1], Lab_1[..., 2]
    L_2, a_2, b_2 = Lab_2[..., 0], Lab_2[..., 1], Lab_2[..., 2]
    C_bar_7 = (0.5 * (np.hypot(a_1, b_1) + np.hypot(a_2, b_2))) ** 7
    G = 0.5 * (1.0 - np.sqrt(C_bar_7 / (C_bar_7 + 25.0**7)))
    a_p_1, a_p_2 = (1.0 + G) * a_1, (1.0 + G) * a_2
    C_p_1, C_p_2 = np.hypot(a_p_1, b_1), np.hypot(a_p_2, b_2)
    h_p_1 = np.where((b_1 == 0) & (a_p_1 == 0), 0.0, np.degrees(np.arctan2(b_1, a_p_1)) % 360)
    h_p_2 = np.where((b_2 == 0) & (a_p_2 == 0), 0.0, np.degrees(np.arctan2(b_2, a_p_2)) % 360)
    C_p_product = C_p_1 * C_p_2
    delta_h = h_p_2 - h_p_1
    delta_h = np.where(
        delta_h > 180, delta_h - 360, np.where(delta_h < -180, delta_h + 360, delta_h)
    )
    delta_h = np.where(C_p_product == 0, 0.0, delta_h)
    delta_H = 2.0 * np.sqrt(C_p_product) * np.sin(np.radians(delta_h / 2.0))
    h_sum, h_gap = h_p_1 + h_p_2, np.abs(h_p_1 - h_p_2)
    h_bar = np.where(
        C_p_product == 0,
        h_sum,
        np.where(h_gap <= 180, h_sum / 2, np.where(h_sum < 360, h_sum + 360, h_sum - 360) / 2),
    )
    T = (
        1.0
        - 0.17 * np.cos(np.radians(h_bar - 30))
        + 0.24 * np.cos(np.radians(2 * h_bar))
        + 0.32 * np.cos(np.radians(3 * h_bar + 6))
        - 0.20 * np.cos(np.radians(4 * h_bar - 63))
    )
    C_bar_p = 0.5 * (C_p_1 + C_p_2)
    R_C = 2.0 * np.sqrt(C_bar_p**7 / (C_bar_p**7 + 25.0**7))
    L_bar_2 = (0.5 * (L_1 + L_2) - 50.0) ** 2
    S_L = 1.0 + 0.015 * L_bar_2 / np.sqrt(20.0 + L_bar_2)
    S_C = 1.0 + 0.045 * C_bar_p
    S_H = 1.0 + 0.015 * C_bar_p * T
    R_T = -np.sin(np.radians(60.0 * np.exp(-(((h_bar - 275.0) / 25.0) ** 2)))) * R_C
    dL, dC, dH = (L_2 - L_1) / S_L, (C_p_2 - C_p_1) / S_C, delta_H / S_H
    return np.asarray(np.sqrt(dL**2 + dC**2 + dH**2 + R_T * dC * dH), dtype=np.float64)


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
    outside it. Built from the hull's corners, stored counter-clockwise in
    :mod:`calib.locus` (generated from colour-science's observer, and tested against
    it): one facet per edge, so no scipy.spatial import (its ``ConvexHull`` gives the
    same facets to 1e-16).
    """
    from calib.locus import LOCUS_HULL_xy

    corners = np.array(LOCUS_HULL_xy, dtype=np.float64)
    edges = np.roll(corners, -1, axis=0) - corners
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward, counter-clockwise
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    facets = np.column_stack([normals, -np.sum(normals * corners, axis=1)])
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
    """Return the correlated colour temperature of XYZ, K (Robertson 1968; NaN off its table).

    Robertson's isotemperature lines (:func:`calib.commands.read.xy_to_CCT_Robertson1968`)
    agree with colour-science's Ohno (2013) to about 1 K at display whites, and need no
    Planckian table computed from the observer at every report.
    """
    from calib.commands.read import xy_to_CCT_Robertson1968

    x, y = (float(v) for v in xy_from_XYZ(XYZ))
    value = xy_to_CCT_Robertson1968(x, y)
    return float("nan") if value is None else float(value)
