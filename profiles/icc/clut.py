"""The colour lookup table (CLUT) of the ICC LUT tags, and its tetrahedral interpolation.

:class:`CLUT` holds the output values at the nodes of a regular grid as the file stores
them; :func:`tetrahedral_weights` is the interpolation LittleCMS uses for three inputs,
written as node indices and weights, so a fit in :mod:`calib` can use exactly the
arithmetic the profile is evaluated with. The tags that hold a CLUT
(``mft2``, ``mAB ``, ``mBA ``) are in :mod:`profiles.icc.lut`.

Encoding (ICC.1:2010 lutAToBType, lutBToAType; ICC.1:2001-04 6.5.7 lut16Type): grid
points per input (2-255), then the output values at each node, first input varying
slowest; 1- or 2-byte precision (``mft2``: 2 bytes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from profiles.icc.binary import ProfileError

__all__ = ["CLUT", "MAX_CHANNELS", "tetrahedral_weights"]

#: Most inputs or outputs a CLUT, and so a LUT tag, may have.
MAX_CHANNELS = 15


def tetrahedral_weights(
    u: ArrayLike, grid_points: int
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Return the nodes and weights of tetrahedral interpolation in a 3-input CLUT.

    Parameters
    ----------
    u
        CLUT inputs, shape (N, 3); [0, 1] (clipped). Rows with NaN get the
        weights NaN.
    grid_points
        Nodes per axis, g ≥ 2; node (i, j, k) is at (i, j, k) / (g − 1) and
        has the flat index ``(i·g + j)·g + k`` (first input slowest).

    Returns
    -------
    tuple
        ``(indices, weights)``, both shape (N, 4): the four vertices of the
        tetrahedron holding each point and their barycentric weights (sum 1).

    Notes
    -----
    The cell containing the point is cut into six tetrahedra along its
    (0, 0, 0)–(1, 1, 1) diagonal; the one chosen follows the order of the
    fractional coordinates, walking from the cell's lowest corner one axis at
    a time, largest fraction first. This is the tetrahedral interpolation of
    LittleCMS (``TetrahedralInterp16``/``TetrahedralInterpFloat``). Affine
    functions of ``u`` are reproduced exactly.

    Examples
    --------
    >>> indices, weights = tetrahedral_weights([[0.25, 0.5, 0.0]], 2)
    >>> indices.tolist(), weights.tolist()
    ([[0, 2, 6, 7]], [[0.5, 0.25, 0.25, 0.0]])
    """
    if grid_points < 2:
        raise ValueError(f"a CLUT needs at least 2 grid points per axis, got {grid_points}")
    u = np.asarray(u, dtype=np.float64).reshape(-1, 3)
    bad = np.any(np.isnan(u), axis=1)
    scaled = np.clip(np.where(bad[:, None], 0.0, u), 0.0, 1.0) * (grid_points - 1)
    low = np.minimum(np.floor(scaled).astype(np.intp), grid_points - 2)
    fraction = scaled - low
    order = np.argsort(-fraction, axis=1, kind="stable")
    sorted_fraction = np.take_along_axis(fraction, order, axis=1)
    weights = np.column_stack(
        [
            1.0 - sorted_fraction[:, 0],
            sorted_fraction[:, 0] - sorted_fraction[:, 1],
            sorted_fraction[:, 1] - sorted_fraction[:, 2],
            sorted_fraction[:, 2],
        ]
    )
    strides = np.array([grid_points * grid_points, grid_points, 1], dtype=np.intp)
    steps = strides[order]
    base = low @ strides
    indices = np.column_stack(
        [base, base + steps[:, 0], base + steps[:, 0] + steps[:, 1], base + steps.sum(axis=1)]
    )
    weights[bad] = np.nan
    return indices, weights


def _quantise_unit(values: ArrayLike, code_max: int, what: str) -> NDArray[np.float64]:
    array = np.asarray(values, dtype=np.float64)
    if not np.all(np.isfinite(array)):
        raise ProfileError(f"{what} has non-finite values")
    if array.size and (array.min() < -1e-6 or array.max() > 1.0 + 1e-6):
        raise ProfileError(f"{what} must be in [0, 1], got [{array.min():g}, {array.max():g}]")
    return np.round(np.clip(array, 0.0, 1.0) * code_max) / code_max


@dataclass(frozen=True, eq=False)
class CLUT:
    """A colour lookup table: output values at the nodes of a regular grid.

    Parameters
    ----------
    table
        Shape (g_1, …, g_i, o): i inputs with g_k ≥ 2 nodes each, o outputs;
        values normalised to [0, 1], stored quantised to ``precision``
        (``round(v · 65535) / 65535`` for 2 bytes, ``/ 255`` for 1).
    precision
        Bytes per value in the file, 1 or 2.
    """

    table: NDArray[np.float64]
    precision: int = 2

    def __post_init__(self) -> None:
        if self.precision not in (1, 2):
            raise ProfileError(f"CLUT precision must be 1 or 2 bytes, got {self.precision!r}")
        table = np.asarray(self.table, dtype=np.float64)
        if table.ndim < 2 or not 1 <= table.ndim - 1 <= MAX_CHANNELS:
            raise ProfileError(f"a CLUT table needs shape (g_1, ..., g_i, o), got {table.shape}")
        if min(table.shape[:-1]) < 2 or max(table.shape[:-1]) > 255:
            raise ProfileError(f"CLUT grid points must be 2-255 per input, got {table.shape[:-1]}")
        if not 1 <= table.shape[-1] <= MAX_CHANNELS:
            raise ProfileError(f"a CLUT needs 1-{MAX_CHANNELS} outputs, got {table.shape[-1]}")
        code_max = 65535 if self.precision == 2 else 255
        table = _quantise_unit(table, code_max, "CLUT table")
        table.setflags(write=False)
        object.__setattr__(self, "table", table)

    @property
    def grid_points(self) -> tuple[int, ...]:
        """Get the number of nodes along each input."""
        return tuple(int(g) for g in self.table.shape[:-1])

    @property
    def input_channels(self) -> int:
        """Get the number of inputs."""
        return self.table.ndim - 1

    @property
    def output_channels(self) -> int:
        """Get the number of outputs."""
        return int(self.table.shape[-1])

    @property
    def codes(self) -> NDArray[np.uint16]:
        """Get the stored integer codes, same shape as :attr:`table`."""
        code_max = 65535 if self.precision == 2 else 255
        return np.round(self.table * code_max).astype(np.uint16)

    def evaluate(self, u: ArrayLike) -> NDArray[np.float64]:
        """Interpolate the table (tetrahedral; 3 inputs only).

        Parameters
        ----------
        u
            Inputs, shape (..., 3); [0, 1] (clipped).

        Returns
        -------
        ndarray
            Outputs, shape (..., o); [0, 1].
        """
        grid = self.grid_points
        if len(grid) != 3 or len(set(grid)) != 1:
            raise ProfileError(f"only 3-input CLUTs with equal sides are evaluated, got {grid}")
        u = np.asarray(u, dtype=np.float64)
        if u.shape[-1:] != (3,):
            raise ValueError(f"CLUT input must have shape (..., 3), got {u.shape}")
        indices, weights = tetrahedral_weights(u.reshape(-1, 3), grid[0])
        flat = self.table.reshape(-1, self.output_channels)
        out = np.einsum("nk,nko->no", weights, flat[indices])
        return out.reshape(*u.shape[:-1], self.output_channels)
