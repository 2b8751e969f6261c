"""Per-channel calibration curves: checking, applying and resampling them.

Curves are a float array of shape (N, 3) on [0, 1]: the output of R, G and B at N evenly
spaced inputs 0, 1/(N-1), ..., 1, non-decreasing (a video LUT, a ``.cal``, a ``vcgt``).
Between entries they are linearly interpolated, as a GPU gamma table is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from drivers.base import DriverError

__all__ = [
    "CurvesError",
    "apply_curves",
    "check_curves",
    "curves_to_ramp",
    "identity_curves",
    "is_identity",
    "ramp_to_curves",
    "resample_curves",
]

#: Most entries a curve may have (a 16-bit ramp has 65536).
MAX_ENTRIES = 65536


class CurvesError(DriverError, ValueError):
    """Calibration curves that are not (N, 3), finite, on [0, 1] and non-decreasing."""


def check_curves(curves: ArrayLike, what: str = "calibration curves") -> NDArray[np.float64]:
    """Return ``curves`` as a float array (N, 3), checked.

    Parameters
    ----------
    curves
        Outputs on [0, 1] at N evenly spaced inputs, N in 2..65536.
    what
        What to call them in the error (a file name).

    Raises
    ------
    CurvesError
        For another shape, a value outside [0, 1] or not finite, or a falling curve,
        naming the channel and the entry.

    Examples
    --------
    >>> check_curves([[0, 0, 0], [1, 1, 1]]).shape
    (2, 3)
    >>> check_curves([[0, 0, 0], [1, 0.5, 0.2], [1, 0.4, 1]])
    Traceback (most recent call last):
    ...
    drivers.curves.CurvesError: calibration curves: the G curve falls at entry 2 (0.5 to 0.4)
    """
    try:
        values = np.array(curves, dtype=np.float64)
    except (TypeError, ValueError):
        raise CurvesError(f"{what}: not an array of numbers") from None
    if values.ndim != 2 or values.shape[1] != 3 or not 2 <= len(values) <= MAX_ENTRIES:
        raise CurvesError(
            f"{what}: need shape (N, 3) with N in 2..{MAX_ENTRIES}, got {values.shape}"
        )
    bad = ~np.isfinite(values) | (values < 0.0) | (values > 1.0)
    if bad.any():
        row, column = (int(i) for i in np.argwhere(bad)[0])
        raise CurvesError(
            f"{what}: entry {row} of the {'RGB'[column]} curve is {values[row, column]!r}, "
            "not in [0, 1]"
        )
    falls = np.diff(values, axis=0) < 0.0
    if falls.any():
        row, column = (int(i) for i in np.argwhere(falls)[0])
        raise CurvesError(
            f"{what}: the {'RGB'[column]} curve falls at entry {row + 1} "
            f"({values[row, column]:.6g} to {values[row + 1, column]:.6g})"
        )
    return values


def identity_curves(entries: int = 1024) -> NDArray[np.float64]:
    """Return the identity: every channel ``linspace(0, 1, entries)``."""
    return np.repeat(np.linspace(0.0, 1.0, entries)[:, np.newaxis], 3, axis=1)


def apply_curves(curves: NDArray[np.float64], RGB: ArrayLike) -> NDArray[np.float64]:
    """Return the curves at normalised code values ``(..., 3)``, linearly interpolated.

    Examples
    --------
    >>> halve_red = [[0.0, 0.0, 0.0], [0.5, 1.0, 1.0]]
    >>> apply_curves(np.array(halve_red), [0.5, 0.5, 1.0]).tolist()
    [0.25, 0.5, 1.0]
    """
    values = np.asarray(RGB, dtype=np.float64)
    inputs = np.linspace(0.0, 1.0, len(curves))
    out = np.empty(np.broadcast_shapes(values.shape, (3,)), dtype=np.float64)
    for channel in range(3):
        out[..., channel] = np.interp(values[..., channel], inputs, curves[:, channel])
    return out


def resample_curves(curves: NDArray[np.float64], entries: int) -> NDArray[np.float64]:
    """Return the curves at ``entries`` evenly spaced inputs (linear interpolation)."""
    if len(curves) == entries:
        return np.array(curves, dtype=np.float64)
    grid = np.linspace(0.0, 1.0, entries)
    return apply_curves(curves, np.repeat(grid[:, np.newaxis], 3, axis=1))


def curves_to_ramp(curves: NDArray[np.float64], size: int) -> NDArray[np.uint16]:
    """Return 16-bit gamma ramps ``(size, 3)``: the curves resampled, times 65535, rounded.

    Examples
    --------
    >>> curves_to_ramp(identity_curves(2), 3)[:, 0].tolist()
    [0, 32768, 65535]
    """
    ramp = np.rint(resample_curves(curves, size) * 65535.0)
    return np.clip(ramp, 0, 65535).astype(np.uint16)


def ramp_to_curves(ramp: ArrayLike) -> NDArray[np.float64]:
    """Return 16-bit gamma ramps ``(size, 3)`` as curves on [0, 1]."""
    return np.asarray(ramp, dtype=np.float64) / 65535.0


def is_identity(curves: NDArray[np.float64], tolerance: float = 2.0 / 65535.0) -> bool:
    """Return whether every curve is within ``tolerance`` of the identity."""
    return bool(np.all(np.abs(curves - identity_curves(len(curves))) <= tolerance))
