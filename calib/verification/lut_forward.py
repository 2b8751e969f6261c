"""A LUT profile's ``A2B0`` with its derivative: PCS XYZ and ∂XYZ/∂RGB in one pass.

An ``mft2`` (:class:`~profiles.icc.lut.Lut16`) tag without a matrix is piecewise affine in
RGB: its input and output tables interpolate linearly between entries, and the CLUT's
tetrahedral interpolation is affine inside each of the six tetrahedra of a cell. So each
tetrahedron's affine map is tabulated once (its 3×3 slope and its value at the cell's
corner), and a colour and its exact Jacobian cost one gather and a 3×3 product: the
numerical inverse (:mod:`calib.verification.lut_inverse`) takes a Newton step per
forward pass instead of differencing three more.

:class:`DifferencedA2B` does the same for any other ``A2B0`` (an ``mAB``, an ``mft2``
with a matrix): its own evaluation and forward differences.
"""

from __future__ import annotations

from typing import Any, Protocol, TypeGuard

import numpy as np
from numpy.typing import NDArray

from profiles.icc.lut import PCS_XYZ_SCALE, Lut16

__all__ = ["DifferencedA2B", "Forward", "TetrahedralA2B", "forward_of", "is_piecewise"]

#: Index of the tetrahedron (the order of the fractional coordinates, largest first) by
#: ``4·(f0 ≥ f1) + 2·(f0 ≥ f2) + (f1 ≥ f2)``; codes 5 and 2 cannot occur. Ties go to the
#: lower axis first, as the stable sort of the CMM's interpolation
#: (:func:`~profiles.icc.clut.tetrahedral_weights`) orders them.
_ORDERS = ((2, 1, 0), (1, 2, 0), (0, 0, 0), (1, 0, 2), (2, 0, 1), (0, 0, 0), (0, 2, 1), (0, 1, 2))

#: Steps of the forward differences (channel units): the first, then longer ones where a
#: channel's column is zero (a flat stretch of a 16-bit table near black).
_STEPS = (1e-4, 1e-3, 1e-2)


class Forward(Protocol):
    """RGB (3, N) on [0, 1] → PCS XYZ (3, N) and ∂XYZ/∂RGB (3, 3, N), [xyz, rgb, n].

    Channels first and patches last: numpy's loops then run along the patches.
    """

    def __call__(self, RGB: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return the colours and their Jacobians."""
        ...


def _table_of(curve: Any) -> NDArray[np.float64]:
    """Return a table curve's entries as it evaluates them (its nodes, clipped)."""
    size = len(curve.values)
    return np.asarray(curve.evaluate(np.linspace(0.0, 1.0, size)), dtype=np.float64)


def _linear(
    tables: NDArray[np.float64], x: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the tables (3, n) interpolated at x (3, N) per channel, and their slopes."""
    size = tables.shape[1]
    scaled = np.clip(x, 0.0, 1.0) * (size - 1)
    low = np.minimum(scaled.astype(np.intp), size - 2)
    flat = low + (np.arange(3) * size)[:, None]
    start = np.take(tables, flat)
    rise = np.take(tables, flat + 1) - start
    return start + (scaled - low) * rise, rise * (size - 1)


def _tetrahedra(nodes: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return each cell's affine maps, (12, cells · 8): 3×3 slope (row-major), corner.

    Column ``cell · 8 + code`` is the tetrahedron :data:`_ORDERS` names by ``code``.
    """
    cells = nodes.shape[0] - 1

    def shifted(corner: tuple[int, int, int]) -> NDArray[np.float64]:
        """Return each cell's node at ``corner`` (0 or 1 along each axis), (cells³, 3)."""
        i, j, k = corner
        return nodes[i : i + cells, j : j + cells, k : k + cells].reshape(-1, 3)

    maps = np.zeros((12, cells**3, len(_ORDERS)))
    origin = shifted((0, 0, 0)).T
    for code, order in enumerate(_ORDERS):
        if len(set(order)) < 3:
            continue
        maps[9:, :, code] = origin
        corner, previous = [0, 0, 0], origin
        for axis in order:
            corner[axis] = 1
            here = shifted((corner[0], corner[1], corner[2])).T
            maps[axis:9:3, :, code] = here - previous  # rows 3·k + axis: output k
            previous = here
    return maps.reshape(12, -1)


class TetrahedralA2B:
    """An ``mft2`` tag with three inputs, evaluated in pieces: with its exact Jacobian
    (:meth:`__call__`, an ``A2B0`` without a matrix) or its values alone
    (:meth:`evaluate`, any such tag: a ``B2A0`` too).
    """

    def __init__(self, lut: Lut16) -> None:
        self._inputs = np.stack([_table_of(c) for c in lut.input_tables])
        self._outputs = np.stack([_table_of(c) for c in lut.output_tables])
        nodes = np.asarray(lut.clut.table, dtype=np.float64)
        self._cells = nodes.shape[0] - 1
        self._maps = _tetrahedra(nodes)
        self._matrix = None if np.array_equal(lut.matrix, np.eye(3)) else lut.matrix

    def _pieces(
        self, values: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return the output, its slope per output table, the CLUT's slope and the input's."""
        u, input_slope = _linear(self._inputs, values)
        cells = self._cells
        scaled = np.clip(u, 0.0, 1.0) * cells
        low = np.minimum(scaled.astype(np.intp), cells - 1)
        fraction = scaled - low
        f0, f1, f2 = fraction
        code = 4 * (f0 >= f1) + 2 * (f0 >= f2) + (f1 >= f2)
        cell = (low[0] * cells + low[1]) * cells + low[2]
        maps = np.take(self._maps, cell * len(_ORDERS) + code, axis=1)
        slope = maps[:9].reshape(3, 3, -1)
        clut = maps[9:] + np.sum(slope * fraction[None], axis=1)
        if self._outputs.shape[1] == 2:  # straight output tables: one multiply-add
            start = self._outputs[:, :1]
            rise = self._outputs[:, 1:] - start
            out = start + np.clip(clut, 0.0, 1.0) * rise
            return out, np.broadcast_to(rise, clut.shape), slope, input_slope
        out, output_slope = _linear(self._outputs, clut)
        return out, output_slope, slope, input_slope

    def evaluate(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return the tag's outputs (3, N) of its inputs (3, N), as the tag evaluates them."""
        if self._matrix is not None:
            values = np.clip(self._matrix @ values, 0.0, 1.0)
        return self._pieces(values)[0]

    def __call__(self, RGB: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return PCS XYZ (3, N) of RGB (3, N) and ∂XYZ/∂RGB (3, 3, N) (no matrix)."""
        assert self._matrix is None
        out, output_slope, slope, input_slope = self._pieces(RGB)
        jacobian = slope * (output_slope * (self._cells * PCS_XYZ_SCALE))[:, None, :]
        return out * PCS_XYZ_SCALE, jacobian * input_slope[None, :, :]


def is_piecewise(lut: Any) -> TypeGuard[Lut16]:
    """Return whether :class:`TetrahedralA2B` evaluates ``lut`` (a 3-input ``mft2``)."""
    return (
        isinstance(lut, Lut16)
        and len(lut.input_tables) == 3
        and lut.clut.output_channels == 3
        and all(len(c.values) >= 2 for c in (*lut.input_tables, *lut.output_tables))
    )


class DifferencedA2B:
    """Any ``A2B0``: its own evaluation, the Jacobian by forward differences.

    Inward at the cube's faces; where a channel's column is zero (a flat stretch of a
    16-bit table near black: several codes give one colour), steps 10 and 100 times
    longer, so that the solver still sees which way the colour moves.
    """

    def __init__(self, a2b: Any) -> None:
        self._a2b = a2b

    def colour(self, RGB: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return PCS XYZ (3, N) of RGB (3, N)."""
        XYZ = self._a2b.evaluate(np.clip(RGB.T, 0.0, 1.0)) * PCS_XYZ_SCALE
        return np.ascontiguousarray(np.asarray(XYZ, dtype=np.float64).T)

    def __call__(self, RGB: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return PCS XYZ (3, N) of RGB (3, N) and ∂XYZ/∂RGB (3, 3, N)."""
        XYZ = self.colour(RGB)
        jacobian = np.zeros((3, 3, RGB.shape[1]))
        for channel in range(3):
            todo = np.ones(RGB.shape[1], dtype=bool)
            for h in _STEPS:
                if not np.any(todo):
                    break
                step = np.where(RGB[channel, todo] > 1 - h, -h, h)
                moved = RGB[:, todo].copy()
                moved[channel] += step
                column = (self.colour(moved) - XYZ[:, todo]) / step
                jacobian[:, channel, todo] = column
                todo[todo] = ~np.any(column != 0, axis=0)
        return XYZ, jacobian


def forward_of(a2b: Any) -> Forward:
    """Return the fastest exact evaluation with a Jacobian ``a2b`` allows."""
    if is_piecewise(a2b) and np.array_equal(a2b.matrix, np.eye(3)):
        return TetrahedralA2B(a2b)
    return DifferencedA2B(a2b)
