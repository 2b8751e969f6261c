"""What a pattern generator sends the simulated display: code values and the patch shown.

Normalised code values are clipped to [0, 1] (with a :class:`CodeValueClippedWarning`)
and quantised to the bit depth they are sent with; :class:`ShownPatch` records the patch,
its window and background.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "CodeValueClippedWarning",
    "ShownPatch",
    "as_code_values",
    "as_triple",
    "check_bit_depth",
    "check_window_percent",
    "quantise_code_values",
]

_CLIP_TOLERANCE = 1e-9
_MAX_BIT_DEPTH = 16


class CodeValueClippedWarning(UserWarning):
    """Normalised code values outside [0, 1] were clipped to the displayable range."""


@dataclass(frozen=True)
class ShownPatch:
    """What a pattern generator last asked the display to show.

    Attributes
    ----------
    RGB
        Normalised code values of the patch in [0, 1], after the generator's quantisation.
    bit_depth
        Bit depth the generator sent the codes with.
    window_percent
        Patch area, percent of the screen (100 = full field).
    background
        Normalised code values of the area around the patch, in [0, 1].
    """

    RGB: tuple[float, float, float]
    bit_depth: int = 8
    window_percent: float = 100.0
    background: tuple[float, float, float] = (0.0, 0.0, 0.0)


def as_code_values(RGB: ArrayLike, name: str = "RGB") -> np.ndarray:
    """Return normalised code values as a float array ``(..., 3)`` clipped to [0, 1].

    Parameters
    ----------
    RGB
        Normalised code values ``(..., 3)``; nominally in [0, 1].
    name
        Name used in error messages.

    Returns
    -------
    numpy.ndarray
        Float64 array, same shape, in [0, 1].

    Raises
    ------
    ValueError
        If the last axis is not 3 long or any value is NaN or infinite.

    Warns
    -----
    CodeValueClippedWarning
        If any value lies outside [0, 1] by more than 1e-9 (it is clipped).
    """
    values = np.asarray(RGB, dtype=np.float64)
    if values.ndim == 0 or values.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got shape {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name} must be finite, got {values!r}")
    clipped = np.clip(values, 0.0, 1.0)
    if np.any(np.abs(clipped - values) > _CLIP_TOLERANCE):
        warnings.warn(
            f"{name} outside [0, 1] clipped (min {values.min():g}, max {values.max():g})",
            CodeValueClippedWarning,
            stacklevel=3,
        )
    return clipped


def quantise_code_values(RGB: ArrayLike, bit_depth: int) -> np.ndarray:
    """Round normalised code values to the nearest code of ``bit_depth`` bits.

    Parameters
    ----------
    RGB
        Normalised code values in [0, 1], any shape.
    bit_depth
        Bits per channel; codes are ``round(RGB * (2**bit_depth - 1))``.

    Returns
    -------
    numpy.ndarray
        The quantised normalised code values, in [0, 1].
    """
    check_bit_depth(bit_depth)
    code_max = float(2**bit_depth - 1)
    return np.round(np.asarray(RGB, dtype=np.float64) * code_max) / code_max


def check_bit_depth(bit_depth: int) -> None:
    if isinstance(bit_depth, bool) or not isinstance(bit_depth, int | np.integer):
        raise ValueError(f"bit_depth must be an int, got {bit_depth!r}")
    if not 1 <= bit_depth <= _MAX_BIT_DEPTH:
        raise ValueError(f"bit_depth must be in [1, {_MAX_BIT_DEPTH}], got {bit_depth}")


def check_window_percent(window_percent: float) -> float:
    window_percent = float(window_percent)
    if not (math.isfinite(window_percent) and 0.0 < window_percent <= 100.0):
        raise ValueError(f"window_percent must be in (0, 100], got {window_percent}")
    return window_percent


def as_triple(values: np.ndarray) -> tuple[float, float, float]:
    flat = np.asarray(values, dtype=np.float64).reshape(-1)
    if flat.shape != (3,):
        raise ValueError(f"expected 3 values, got shape {np.shape(values)}")
    return (float(flat[0]), float(flat[1]), float(flat[2]))
