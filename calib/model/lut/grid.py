"""What the ``lut`` model's fit and inverse share: the grid and the opponent space."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["A_CURVE_ENTRIES", "OPPONENT", "Lab_slope", "grid_nodes"]

#: Entries of each A (and M) curve table.
A_CURVE_ENTRIES = 4096
#: CIELAB from XYZ relative to the white: rows L (less 16), a, b.
OPPONENT = np.array([[0.0, 116.0, 0.0], [500.0, -500.0, 0.0], [0.0, 200.0, -200.0]])
_LAB_EPSILON = (6.0 / 29.0) ** 3


def Lab_slope(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return f′(t) of the CIELAB function f, t = X/X_n (≥ 0)."""
    t = np.maximum(t, 0.0)
    return np.where(
        t > _LAB_EPSILON,
        np.cbrt(np.maximum(t, _LAB_EPSILON)) ** -2 / 3.0,
        1.0 / (3.0 * (6.0 / 29.0) ** 2),
    )


def grid_nodes(grid_points: int) -> NDArray[np.float64]:
    """Return the nodes of a ``grid_points``³ grid on [0, 1]³, (g³, 3), last axis fastest."""
    axis = np.linspace(0.0, 1.0, grid_points)
    return np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
