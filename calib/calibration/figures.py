"""What a calibration report says about the display, before and after: from measured greys.

As ``dispcal -R`` (uncalibrated) and ``-r`` (calibrated) report: the white's chromaticity,
CCT and ΔE2000 to the target white, luminance, black, contrast, the effective gamma at
10, 50 and 90 % input, grey balance and how far each grey is from its target. Every
figure comes from readings; nothing is predicted.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from calib.calibration.curves import ResolvedTarget, white_direction

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["grey_figures"]

#: Greys darker than this share of the white are left out of grey balance (as DisplayCAL).
GREY_BALANCE_MIN_Y = 0.01


def _effective_gamma(v: NDArray[np.float64], Y_rel: NDArray[np.float64], at: float) -> float | None:
    """log(Y_rel)/log(v) at the level nearest ``at`` (within 0.03); Y_rel black-corrected."""
    near = np.abs(v - at)
    index = int(np.argmin(near))
    if near[index] > 0.03 or not 0.0 < Y_rel[index] < 1.0:
        return None
    return float(np.log(Y_rel[index]) / np.log(v[index]))


def grey_figures(
    v: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    black_XYZ_cd_m2: ArrayLike,
    resolved: ResolvedTarget,
    target_XYZ_cd_m2: ArrayLike | None = None,
) -> dict[str, Any]:
    """Return the report's figures from greys ``v`` (K,) read as ``XYZ_cd_m2`` (K, 3).

    The greys must include white (v = 1). Lab is relative to the target white's
    chromaticity at the measured white's luminance, so grey balance is the chroma of each
    grey seen against the white aimed at. ``target_XYZ_cd_m2`` (K, 3), the XYZ each grey
    was aimed at, adds the tone-curve ΔE2000 per grey.
    """
    from calib.colorimetry import CCT_K, XYZ_to_Lab_relative, delta_E2000, xy_from_XYZ

    v = np.asarray(v, dtype=np.float64)
    XYZ = np.asarray(XYZ_cd_m2, dtype=np.float64).reshape(-1, 3)
    black = np.asarray(black_XYZ_cd_m2, dtype=np.float64).reshape(3)
    white = XYZ[int(np.argmax(v))]
    reference = white_direction(resolved.white_xy) * white[1]
    Lab = XYZ_to_Lab_relative(XYZ, reference)
    white_dE = float(delta_E2000(Lab[int(np.argmax(v))], XYZ_to_Lab_relative(reference, reference)))
    Y_rel = (XYZ[:, 1] - black[1]) / (white[1] - black[1])
    bright = XYZ[:, 1] >= GREY_BALANCE_MIN_Y * white[1]
    chroma = np.hypot(Lab[:, 1], Lab[:, 2])[bright]
    xy = xy_from_XYZ(white)
    figures: dict[str, Any] = {
        "white_xy": [round(float(xy[0]), 5), round(float(xy[1]), 5)],
        "white_CCT_K": round(CCT_K(white), 1),
        "white_delta_E2000": round(white_dE, 3),
        "white_cd_m2": round(float(white[1]), 3),
        "black_cd_m2": round(float(black[1]), 4),
        "contrast": round(float(white[1] / black[1]), 1) if black[1] > 0 else None,
        "gamma": {
            f"{int(at * 100)}%": _rounded(_effective_gamma(v, Y_rel, at)) for at in (0.1, 0.5, 0.9)
        },
        "grey_balance_dC": {
            "mean": round(float(chroma.mean()), 3) if len(chroma) else None,
            "max": round(float(chroma.max()), 3) if len(chroma) else None,
        },
        "greys": int(len(v)),
    }
    if target_XYZ_cd_m2 is not None:
        target = np.asarray(target_XYZ_cd_m2, dtype=np.float64).reshape(-1, 3)
        tone = delta_E2000(Lab, XYZ_to_Lab_relative(target, reference))[bright]
        figures["tone_delta_E2000"] = {
            "mean": round(float(tone.mean()), 3) if len(tone) else None,
            "max": round(float(tone.max()), 3) if len(tone) else None,
        }
    return figures


def _rounded(value: float | None) -> float | None:
    return None if value is None else round(value, 3)
