"""The ``lut`` model as its profile stores it: the A curves and the 16-bit A2B table."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError
from calib.model.lut.grid import A_CURVE_ENTRIES
from calib.model.matrix import MatrixDisplayModel
from profiles.icc.clut import CLUT
from profiles.icc.curves import TabulatedCurve
from profiles.icc.lut import PCS_XYZ_SCALE, LutAToB, XYZ_to_PCS_encoded

__all__ = ["EncodedTable", "a_curves", "encode_a2b"]

#: Node values this far outside the PCS range (share of white) are clipped silently.
_CLIP_TOLERANCE = 1e-3


def a_curves(shaper: MatrixDisplayModel) -> tuple[TabulatedCurve, ...]:
    """Return the shaper's curves normalised to run from 0 to 1: the profile's A curves."""
    x = np.linspace(0.0, 1.0, A_CURVE_ENTRIES)
    curves = []
    for curve in shaper.curves:
        black = float(getattr(curve, "black_share", 0.0))
        shape = (curve.evaluate(x) - black) / (1.0 - black)
        curves.append(TabulatedCurve(np.clip(shape, 0.0, 1.0)))
    return tuple(curves)


@dataclass(frozen=True)
class EncodedTable:
    """The A2B0 of a ``lut`` profile, with what encoding it needed."""

    a2b: LutAToB
    #: Bradford matrix from the model's white (relative) to D50.
    chad: NDArray[np.float64]
    #: Luminance of the model's white in the units of the node values.
    white_Y: float
    #: What the encoding clipped, if anything (for the model's notes).
    note: str | None


def encode_a2b(
    values: NDArray[np.float64], curves: tuple[TabulatedCurve, ...], grid_points: int
) -> EncodedTable:
    """Encode the node values as the profile's A2B0 table.

    Parameters
    ----------
    values
        XYZ at the ``grid_points``³ nodes (g³, 3), any scale, the last node white.
    curves
        The A curves (:func:`a_curves`), which index the CLUT.
    grid_points
        Nodes per axis.

    Returns
    -------
    EncodedTable
        The nodes adapted to D50 (Bradford), relative to the model's white, quantised
        to 16 bits in the PCS; nodes outside what the PCS encodes are clipped (and noted
        when by more than a thousandth of white).
    """
    model_white = values[-1]
    if not model_white[1] > 0:
        raise CalibError(f"lut: the fitted white has no luminance (Y = {model_white[1]:g})")
    from profiles.icc.build import matrix_chad_Bradford

    chad = matrix_chad_Bradford(model_white / model_white[1])
    PCS = values @ chad.T / model_white[1]
    beyond = np.maximum(-PCS, PCS - PCS_XYZ_SCALE).max(axis=1)
    clipped = int(np.sum(beyond > _CLIP_TOLERANCE))
    note = (
        f"lut: {clipped} CLUT nodes clipped to the PCS XYZ range [0, 2), by up to "
        f"{beyond.max():.2g} of white"
        if clipped
        else None
    )
    table = XYZ_to_PCS_encoded(PCS).reshape(grid_points, grid_points, grid_points, 3)
    identity = (TabulatedCurve.identity(),) * 3
    a2b = LutAToB(identity, None, None, CLUT(table, precision=2), curves)
    return EncodedTable(a2b, chad, float(model_white[1]), note)
