"""An approximate gamut predicate of a LUT profile: Oklab chroma under a table over (L, h).

The RGB cube's surface is taken through the profile; the most chroma found in each
(lightness, hue) bin is the boundary there (:func:`surface_table_boundary`). Along lines
of constant hue through the neutral axis (:mod:`calib.lut3d.gamut_map`'s clip) what stays
the same along a line is worked out once, and where the line leaves the gamut is found
exactly on a straight piece of the table.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from calib.lut3d.oklab import PCS_to_Oklab

__all__ = ["surface_table_boundary"]

#: A predicate: which PCS XYZ colours (N, 3) lie inside a gamut.
Inside = Callable[[NDArray[np.float64]], NDArray[np.bool_]]


class _SurfaceTable:
    """The gamut predicate of :func:`surface_table_boundary` (Oklab chroma under a table).

    Called on PCS XYZ as any :data:`Inside`; :meth:`line` tests points along lines of
    constant hue through the neutral axis for :func:`_largest_inside`, with what stays
    the same along a line (its hue's place in the table, its chroma per unit) worked out
    once instead of at every bisection step.
    """

    def __init__(self, table: NDArray[np.float64], L_low: float, L_high: float) -> None:
        self.table = table
        self.L_low, self.L_high = L_low, L_high
        L_bins = table.shape[0]
        self.L_centres = L_low + (np.arange(L_bins) + 0.5) * (L_high - L_low) / L_bins

    def __call__(self, XYZ: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Return which PCS XYZ colours (..., 3) lie inside."""
        return self.inside_Oklab(PCS_to_Oklab(XYZ))

    def inside_Oklab(self, lab: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Return which Oklab colours (..., 3) lie inside."""
        return self._inside(
            lab[..., 0], lab[..., 1], lab[..., 2], np.hypot(lab[..., 1], lab[..., 2])
        )

    def _hue(
        self, a: NDArray[np.float64], b: NDArray[np.float64]
    ) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
        h_bins = self.table.shape[1]
        hue = np.mod(np.arctan2(b, a), 2 * np.pi) / (2 * np.pi) * h_bins
        j0 = np.floor(hue - 0.5).astype(int)
        t = hue - 0.5 - j0
        return np.mod(j0, h_bins), np.mod(j0 + 1, h_bins), t

    def _limit(
        self,
        L: NDArray[np.float64],
        j0: NDArray[np.intp],
        j1: NDArray[np.intp],
        t: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        L_bins, h_bins = self.table.shape
        rows = np.interp(L, self.L_centres, np.arange(L_bins, dtype=np.float64))
        i0 = np.clip(np.floor(rows).astype(int), 0, L_bins - 2)
        u = np.clip(rows - i0, 0.0, 1.0)
        flat = self.table.ravel()
        below, above = i0 * h_bins, (i0 + 1) * h_bins
        return (1 - u) * ((1 - t) * flat[below + j0] + t * flat[below + j1]) + u * (
            (1 - t) * flat[above + j0] + t * flat[above + j1]
        )

    def _inside(
        self,
        L: NDArray[np.float64],
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        chroma: NDArray[np.float64],
    ) -> NDArray[np.bool_]:
        limit = self._limit(L, *self._hue(a, b))
        in_L = (L >= self.L_low - 1e-9) & (L <= self.L_high + 1e-9)
        return in_L & (chroma <= limit + 1e-9)

    def line(self, anchor_L: NDArray[np.float64], offset: NDArray[np.float64]) -> _Line:
        """Return the test of the points anchor + s·offset (anchor neutral at ``anchor_L``)."""
        return _Line(self, anchor_L, offset)

    def largest_at_own_lightness(
        self, Lab: NDArray[np.float64], low: NDArray[np.float64], high: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Return the largest s in [low, high] with (L, s·a, s·b) inside, else ``low``.

        At a colour's own lightness the table's limit does not move with s: s is the
        limit over the chroma, exactly (what bisection finds to 2^-30).
        """
        L, C = Lab[:, 0], np.hypot(Lab[:, 1], Lab[:, 2])
        limit = self._limit(L, *self._hue(Lab[:, 1], Lab[:, 2])) + 1e-9
        in_L = (L >= self.L_low - 1e-9) & (L <= self.L_high + 1e-9)
        with np.errstate(divide="ignore"):
            s = np.where(C > 0, limit / np.where(C > 0, C, 1.0), np.inf)
        return np.where(in_L, np.clip(s, low, high), low)


class _Line:
    """Points anchor + s·offset of constant hue, tested against a :class:`_SurfaceTable`.

    Called on s, the test; :meth:`crossing` finds where the line leaves the gamut inside
    a bracket where the table's limit is one straight piece.
    """

    def __init__(
        self, table: _SurfaceTable, anchor_L: NDArray[np.float64], offset: NDArray[np.float64]
    ) -> None:
        self.table = table
        self.anchor_L, self.L_offset = anchor_L, offset[:, 0]
        self.hue = table._hue(offset[:, 1], offset[:, 2])
        self.C = np.hypot(offset[:, 1], offset[:, 2])

    def _margin(
        self, s: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """Return the lightness at s, the chroma to spare there, and whether L is in range."""
        table = self.table
        L = self.anchor_L + s * self.L_offset
        in_L = (L >= table.L_low - 1e-9) & (L <= table.L_high + 1e-9)
        return L, table._limit(L, *self.hue) + 1e-9 - s * self.C, in_L

    def __call__(self, s: NDArray[np.float64]) -> NDArray[np.bool_]:
        _, spare, in_L = self._margin(s)
        return in_L & (spare >= 0)

    def crossing(
        self, below: NDArray[np.float64], above: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Return where the line leaves the gamut between ``below`` (in) and ``above`` (out).

        Exact where both ends lie on one straight piece of the table's limit (between
        the same two lightness centres) with their lightness in range: the chroma to
        spare is then linear in s. The second array says where that holds.
        """
        L_below, spare_below, in_below = self._margin(below)
        L_above, spare_above, in_above = self._margin(above)
        centres = self.table.L_centres
        same_piece = np.searchsorted(centres, L_below, side="right") == np.searchsorted(
            centres, L_above, side="right"
        )
        straight = same_piece & in_below & in_above & (spare_below >= 0) & (spare_above < 0)
        share = spare_below / np.where(straight, spare_below - spare_above, 1.0)
        return np.clip(below + share * (above - below), below, above), straight


def surface_table_boundary(
    RGB_to_PCS: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    points_per_edge: int = 65,
    L_bins: int = 96,
    h_bins: int = 180,
) -> Inside:
    """Return an approximate gamut predicate: Oklab chroma under the surface's maximum.

    The RGB cube's surface (``points_per_edge`` a side) is taken through ``RGB_to_PCS``;
    the most chroma found in each (L, h) bin is the boundary there, interpolated
    bilinearly (hue wraps round). Lightness outside the surface's range is outside.
    """
    from calib.gamut.mesh import cube_surface_mesh

    RGB, _ = cube_surface_mesh(points_per_edge)
    Lab = PCS_to_Oklab(RGB_to_PCS(RGB))
    L_low, L_high = float(Lab[:, 0].min()), float(Lab[:, 0].max())
    C = np.hypot(Lab[:, 1], Lab[:, 2])
    h = np.mod(np.arctan2(Lab[:, 2], Lab[:, 1]), 2 * np.pi)
    i = np.clip(((Lab[:, 0] - L_low) / (L_high - L_low) * L_bins).astype(int), 0, L_bins - 1)
    j = np.clip((h / (2 * np.pi) * h_bins).astype(int), 0, h_bins - 1)
    table = np.zeros((L_bins, h_bins))
    np.maximum.at(table, (i, j), C)
    for column in range(h_bins):  # bins no surface point fell in: interpolated along L
        filled = table[:, column] > 0
        if 0 < filled.sum() < L_bins:
            rows = np.arange(L_bins)
            table[:, column] = np.interp(rows, rows[filled], table[filled, column])
    return _SurfaceTable(table, L_low, L_high)
