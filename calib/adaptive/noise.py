"""The meter's repeatability, from patches of the start set read twice, and its ΔE2000 share.

White and a mid grey are read a second time right after the start set (two readings). The
pairs give the proportional noise of one reading, ``relative_sigma``: the standard deviation
of each of X, Y, Z as a fraction of its value (the simulated meter's ``noise_fraction``).
From it, :func:`noise_floor_dE` gives the mean ΔE2000 that this noise alone puts between a
reading and the truth over the patches cross-validation scores: the part of the held-out
error that no model can remove. :func:`model_error_dE` takes it out of the held-out mean in
quadrature (the held-out reading's noise is independent of the model's error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import XYZ_to_Lab_fast, delta_E2000

__all__ = [
    "REPEATED_RGB",
    "Repeatability",
    "estimate_repeatability",
    "model_error_dE",
    "noise_floor_dE",
]

#: The patches read twice: white and a mid grey (both in the start set).
REPEATED_RGB = np.array([[1.0, 1.0, 1.0], [0.5, 0.5, 0.5]])

#: Noise draws per patch for the floor (fixed seed: a resumed run decides the same).
_DRAWS = 24


@dataclass(frozen=True)
class Repeatability:
    """The meter's proportional noise as the repeated readings show it."""

    relative_sigma: float
    pairs: int

    def as_dict(self) -> dict[str, float | int]:
        return {"relative_sigma": round(self.relative_sigma, 6), "pairs": self.pairs}


def estimate_repeatability(
    first_XYZ_cd_m2: NDArray[np.float64], second_XYZ_cd_m2: NDArray[np.float64]
) -> Repeatability:
    """Return the proportional noise of one reading from pairs of readings of one patch each.

    Each component of a pair differs by noise of variance ``2 σ² v²`` (``v`` its value), so
    ``σ² = mean(((a − b) / mean(a, b))²) / 2`` over every component of every pair; components
    under 0.1 % of the pair's luminance (a black) are left out.

    >>> a = np.array([[100.0, 100.0, 100.0]])
    >>> round(estimate_repeatability(a, a * 1.002).relative_sigma, 5)
    0.00141
    """
    first = np.asarray(first_XYZ_cd_m2, dtype=np.float64).reshape(-1, 3)
    second = np.asarray(second_XYZ_cd_m2, dtype=np.float64).reshape(-1, 3)
    mean = 0.5 * (first + second)
    usable = mean > 1e-3 * np.maximum(mean[:, 1:2], 1e-12)
    relative = (first - second)[usable] / mean[usable]
    if relative.size == 0 or not np.all(np.isfinite(relative)):
        return Repeatability(relative_sigma=math.nan, pairs=len(first))
    return Repeatability(
        relative_sigma=float(np.sqrt(np.mean(relative**2) / 2.0)), pairs=len(first)
    )


def noise_floor_dE(
    XYZ_cd_m2: NDArray[np.float64],
    white_XYZ_cd_m2: NDArray[np.float64],
    relative_sigma: float,
    seed: int = 0,
) -> float:
    """Return the mean ΔE2000 that proportional noise alone puts on readings like these.

    Monte Carlo: each reading is perturbed ``_DRAWS`` times by independent Gaussian noise of
    ``relative_sigma`` per component, and the ΔE2000 to the unperturbed reading averaged.
    """
    XYZ = np.asarray(XYZ_cd_m2, dtype=np.float64).reshape(-1, 3)
    if len(XYZ) == 0 or not math.isfinite(relative_sigma):
        return math.nan
    white = np.asarray(white_XYZ_cd_m2, dtype=np.float64)
    draws = np.random.default_rng(40_000 + seed).standard_normal((_DRAWS, *XYZ.shape))
    noisy = np.maximum(XYZ * (1.0 + relative_sigma * draws), 0.0)
    Lab = XYZ_to_Lab_fast(XYZ, white)
    Lab_noisy = XYZ_to_Lab_fast(noisy, white)
    return float(np.mean(delta_E2000(np.broadcast_to(Lab, Lab_noisy.shape), Lab_noisy)))


def model_error_dE(heldout_dE: float, floor_dE: float) -> float:
    """Return the held-out mean with the noise's share taken out (in quadrature), ΔE2000.

    >>> round(model_error_dE(0.5, 0.3), 3)
    0.4
    >>> model_error_dE(0.2, 0.3)
    0.0
    """
    if not math.isfinite(floor_dE):
        return heldout_dE
    return math.sqrt(max(heldout_dE**2 - floor_dE**2, 0.0))
