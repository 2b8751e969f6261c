"""Trilinear and tetrahedral interpolation in a ``(N, N, N, 3)`` table, vectorised.

Both take grid coordinates (input scaled so that the grid points sit at 0, 1, ... N-1,
already clamped to [0, N-1]) of any leading shape ``(..., 3)``. At grid points both
return the table's values exactly.

Tetrahedral interpolation splits each grid cell into six tetrahedra that share the
cell's main diagonal (from the black corner to the white corner). With the fractional
position ``f`` sorted so that ``f_a >= f_b >= f_c`` (``a, b, c`` a permutation of the
axes), the result is

    (1 - f_a) C_000 + (f_a - f_b) C_a + (f_b - f_c) C_ab + f_c C_111

where ``C_a`` is the corner one step along ``a`` and ``C_ab`` one step along ``a`` and
``b``: Kasson, Nin, Plouffe and Hafner, "Performing color space conversions with
three-dimensional linear interpolation", J. Electronic Imaging 4(3), 1995.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["INTERPOLATORS", "tetrahedral", "trilinear"]


def _cell(grid: NDArray[np.float64], size: int) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Return the cell's lower corner index and the fractional position in it."""
    lower = np.minimum(np.floor(grid), size - 2).astype(np.intp)
    return lower, grid - lower


def trilinear(table: NDArray[np.float64], grid: NDArray[np.float64]) -> NDArray[np.float64]:
    """Interpolate between the eight corners of the cell holding each point."""
    lower, fraction = _cell(grid, table.shape[0])
    r, g, b = lower[..., 0], lower[..., 1], lower[..., 2]
    fr, fg, fb = (fraction[..., i, None] for i in range(3))
    result = np.zeros(grid.shape, dtype=np.float64)
    for dr, wr in ((0, 1 - fr), (1, fr)):
        for dg, wg in ((0, 1 - fg), (1, fg)):
            for db, wb in ((0, 1 - fb), (1, fb)):
                result += wr * wg * wb * table[r + dr, g + dg, b + db]
    return result


def tetrahedral(table: NDArray[np.float64], grid: NDArray[np.float64]) -> NDArray[np.float64]:
    """Interpolate between the four corners of the tetrahedron holding each point."""
    lower, fraction = _cell(grid, table.shape[0])
    # Axes in order of decreasing fraction (a stable sort keeps ties in R, G, B order).
    order = np.argsort(-fraction, axis=-1, kind="stable")
    f_sorted = np.take_along_axis(fraction, order, axis=-1)
    weights = np.stack(
        [
            1 - f_sorted[..., 0],
            f_sorted[..., 0] - f_sorted[..., 1],
            f_sorted[..., 1] - f_sorted[..., 2],
            f_sorted[..., 2],
        ],
        axis=-1,
    )
    corner = lower.copy()
    result = weights[..., 0, None] * table[corner[..., 0], corner[..., 1], corner[..., 2]]
    for step in range(3):
        np.put_along_axis(
            corner,
            order[..., step, None],
            np.take_along_axis(lower, order[..., step, None], axis=-1) + 1,
            axis=-1,
        )
        vertex = table[corner[..., 0], corner[..., 1], corner[..., 2]]
        result = result + weights[..., step + 1, None] * vertex
    return result


#: Interpolation methods by name, for :meth:`profiles.lut3d.LUT3D.apply`.
INTERPOLATORS: dict[str, Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]]
INTERPOLATORS = {"trilinear": trilinear, "tetrahedral": tetrahedral}
