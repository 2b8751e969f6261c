"""What every fit does to its readings first: check their shape and pick the white."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import CalibError

__all__ = ["finite_readings", "reference_white"]


def finite_readings(
    RGB: ArrayLike, XYZ_cd_m2: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the readings as float arrays, checked to be (N, 3) and finite.

    ``RGB`` are normalised code values, nominally in [0, 1] (not clipped here); the
    readings ``XYZ_cd_m2`` are absolute, cd/m².

    Raises
    ------
    CalibError
        For arrays of another shape, or a reading that is NaN or infinite (naming it,
        counting from 1).
    """
    RGB = np.asarray(RGB, dtype=float)
    XYZ = np.asarray(XYZ_cd_m2, dtype=float)
    if RGB.ndim != 2 or RGB.shape[1] != 3 or XYZ.shape != RGB.shape:
        raise CalibError(
            f"readings must be (N, 3) RGB and XYZ arrays, got {RGB.shape} and {XYZ.shape}"
        )
    finite = np.all(np.isfinite(RGB), axis=1) & np.all(np.isfinite(XYZ), axis=1)
    if not np.all(finite):
        bad = int(np.flatnonzero(~finite)[0])
        raise CalibError(f"reading {bad + 1} is not a finite number (NaN or inf)")
    return RGB, XYZ


def reference_white(
    RGB: NDArray[np.float64], XYZ_cd_m2: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Return the measured white: the brightest RGB = 1 reading, else the brightest reading.

    The brightest, not the mean, because ArgyllCMS normalises a measurement
    file so: with the same white, ``profcheck`` and our figures agree.

    ``RGB`` (N, 3) are normalised code values in [0, 1], ``XYZ_cd_m2`` (N, 3) the
    readings in cd/m²; returns the white reading's XYZ (3,), cd/m².
    """
    white = np.all(RGB >= 1.0 - 1e-6, axis=1)
    candidates = XYZ_cd_m2[white] if np.any(white) else XYZ_cd_m2
    return candidates[np.argmax(candidates[:, 1])]
