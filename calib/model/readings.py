"""What every fit does to its readings first: check their shape and sense, and pick the white."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import CalibError

__all__ = ["LOCUS_MARGIN_XY", "finite_readings", "reference_white", "validate_readings"]

#: How far outside the spectral locus (CIE 1931 xy distance) the white or a primary may
#: read before it is refused. Every light is inside; a colorimeter's matrix errs most on
#: narrow-band primaries (a laser projector's BT.2020 green lies on the locus), by well
#: under this. A reading further out is not of light (a negative X or Z, a mutated file).
LOCUS_MARGIN_XY = 0.03

#: The patches whose readings every fit rests on, by name (RGB, normalised).
_PRIMARIES = {"red": (1.0, 0.0, 0.0), "green": (0.0, 1.0, 0.0), "blue": (0.0, 0.0, 1.0)}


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


def _check_patch(name: str, XYZ_cd_m2: NDArray[np.float64]) -> None:
    """Refuse a white or primary reading without a positive luminance or outside the locus."""
    from calib.colorimetry import xy_from_XYZ, xy_outside_locus

    Y = float(XYZ_cd_m2[1])
    if not np.isfinite(Y) or not Y > 0:
        raise CalibError(f"the {name} patch has no positive luminance (Y = {Y:.4g} cd/m²)")
    if not np.all(np.isfinite(XYZ_cd_m2)) or not float(np.sum(XYZ_cd_m2)) > 0:
        shown = ", ".join(f"{v:.4g}" for v in XYZ_cd_m2)
        raise CalibError(f"the {name} patch's XYZ ({shown} cd/m²) has no chromaticity")
    xy = xy_from_XYZ(XYZ_cd_m2)
    outside = float(xy_outside_locus(xy))
    if outside > LOCUS_MARGIN_XY:
        raise CalibError(
            f"the {name} patch's chromaticity xy ({xy[0]:.4f}, {xy[1]:.4f}) is {outside:.3f} "
            "outside the spectral locus: no light has it"
        )


def validate_readings(
    RGB: ArrayLike, XYZ_cd_m2: ArrayLike, *, white_XYZ_cd_m2: ArrayLike | None = None
) -> None:
    """Refuse readings no display model can be fitted to, before any fit runs.

    Checks, in this order: the arrays are (N, 3) and finite (:func:`finite_readings`);
    there is a white patch (RGB 1, 1, 1); the white (``white_XYZ_cd_m2``, else
    :func:`reference_white`) has a positive, finite luminance and a chromaticity inside
    the spectral locus (within :data:`LOCUS_MARGIN_XY`) and is brighter than every black
    (RGB 0, 0, 0) reading; each full primary measured has a positive luminance and a
    chromaticity inside the locus. ``RGB`` are normalised code values, ``XYZ_cd_m2`` and
    ``white_XYZ_cd_m2`` cd/m² (any one scale).

    ArgyllCMS's ``colprof`` refuses a chart without a white patch ("can't handle test
    points without a white patch"); the other cases it fits, to NaN or nonsense.

    Raises
    ------
    CalibError
        Naming the first problem found, in one line.
    """
    RGB, XYZ = finite_readings(RGB, XYZ_cd_m2)
    if not np.any(np.all(RGB >= 1.0 - 1e-6, axis=1)):
        raise CalibError(
            f"no white patch (RGB 1, 1, 1) among the {len(RGB)} readings; every fit is "
            "relative to the display's white"
        )
    white = reference_white(RGB, XYZ) if white_XYZ_cd_m2 is None else white_XYZ_cd_m2
    white = np.asarray(white, dtype=float).reshape(3)
    _check_patch("white", white)
    black = np.all(RGB <= 1e-6, axis=1)
    if np.any(black) and not white[1] > float(XYZ[black, 1].max()):
        raise CalibError(
            f"the white patch (Y = {white[1]:.4g} cd/m²) is not brighter than the black "
            f"patch (Y = {float(XYZ[black, 1].max()):.4g} cd/m²)"
        )
    for name, target in _PRIMARIES.items():
        rows = np.all(np.abs(RGB - np.asarray(target)) < 1e-6, axis=1)
        if np.any(rows):
            _check_patch(name, XYZ[rows].mean(axis=0))
