"""The ``lut`` model as its profile stores it: the A curves and the 16-bit A2B table."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import CalibError
from calib.model.curves import ToneCurve
from calib.model.matrix import MatrixDisplayModel
from profiles.icc.clut import CLUT
from profiles.icc.curves import TabulatedCurve
from profiles.icc.lut import PCS_XYZ_SCALE, LutAToB, XYZ_to_PCS_encoded

__all__ = ["A_CURVE_ENTRY_CHOICES", "EncodedTable", "a_curves", "encode_a2b", "rising_table"]

#: Entry counts the A curves may have (the ICC ``mft2`` limit is 4096): near black a
#: table that rises a code an entry departs from linear light by fewer codes the fewer
#: entries it has, elsewhere it follows the curve more closely the more it has.
A_CURVE_ENTRY_CHOICES = (4096, 2048, 1024, 768, 512, 384, 256, 192, 128)

#: Node values this far outside the PCS range (share of white) are clipped silently.
_CLIP_TOLERANCE = 1e-3


def a_curves(shaper: MatrixDisplayModel) -> tuple[TabulatedCurve, ...]:
    """Return the shaper's curves normalised to run from 0 to 1: the profile's A curves.

    Tables of :func:`rising_table`, all three with the entry count (of
    :data:`A_CURVE_ENTRY_CHOICES`) that keeps the worst of them nearest its curve at
    every 16-bit code.
    """
    codes = np.arange(65536) / 65535.0
    shapes = [_normalised(curve) for curve in shaper.curves]
    exact = [shape(codes) for shape in shapes]
    best: tuple[float, list[NDArray[np.float64]]] | None = None
    for entries in A_CURVE_ENTRY_CHOICES:
        x = np.linspace(0.0, 1.0, entries)
        tables: list[NDArray[np.float64]] = []
        worst = 0.0
        for shape, values in zip(shapes, exact, strict=True):
            tables.append(_rising_codes(shape(x)) / 65535.0)
            # the table's TabulatedCurve.evaluate at codes in [0, 1]: np.interp on its entries
            worst = max(worst, float(np.abs(np.interp(codes, x, tables[-1]) - values).max()))
            if best is not None and worst >= best[0]:
                break  # this entry count cannot win: the other curves need not be tried
        if best is None or worst < best[0]:
            best = (worst, tables)
    assert best is not None
    return tuple(TabulatedCurve(table) for table in best[1])


def _normalised(curve: ToneCurve) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """Return the curve with its black taken out, running from 0 to 1."""
    black = float(getattr(curve, "black_share", 0.0))
    return lambda x: np.clip((curve.evaluate(x) - black) / (1.0 - black), 0.0, 1.0)


def rising_table(values: ArrayLike) -> TabulatedCurve:
    """Return the table of a curve's values at its entries that rises wherever they do.

    Each entry above the last value is at least one code (1/65535) above the last
    entry, so the table, interpolated between its entries, rises strictly there too:
    every input code gives its own CLUT input. (Entries rounded one by one are equal
    for many entries near black, where linear light rises by less than a code an
    entry, and all the codes across such a run give one colour.) Where the values are
    flat the table is.

    >>> table = rising_table(np.linspace(0.0, 1.0, 256) ** 2.4)
    >>> table.codes[:6].tolist(), int(np.diff(table.codes.astype(int)).min())
    ([0, 1, 2, 3, 4, 5], 1)
    """
    return TabulatedCurve(_rising_codes(values) / 65535.0)


def _rising_codes(values: ArrayLike) -> NDArray[np.float64]:
    """The codes (0 … 65535, as floats) of :func:`rising_table`'s entries."""
    y = np.clip(np.asarray(values, dtype=np.float64), 0.0, 1.0) * 65535.0
    rises = np.concatenate(([0], np.cumsum(np.diff(y) > 0)))
    codes = np.maximum.accumulate(np.round(y) - rises) + rises
    return np.minimum(codes, 65535.0)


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
