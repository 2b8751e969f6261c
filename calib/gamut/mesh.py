"""L*a*b* volume of a gamut given as a closed triangle mesh, alone or inside a polytope.

This is the report's ``"mesh"`` method, for any RGB profile and LUT-based
ones in particular: the device cube's surface is sampled
(:func:`cube_surface_mesh`, ``points_per_edge`` per edge, on all six faces),
transformed to L*a*b* by LittleCMS and triangulated. The volume is that of
the closed mesh (divergence theorem, :func:`volume_Lab_mesh`). Coverage
(:func:`volume_Lab_mesh_in_polytope`) integrates along lines of constant L*
and a* (constant X and Y): the display's inside intervals come from ray
crossings of the mesh (winding number), the reference's interval is exact,
and the lengths are summed over a regular (L*, a*) grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import D50_XYZ
from calib.gamut.cielab import f, f_inverse
from calib.gamut.limits import GamutLimitError
from calib.gamut.volume import polytope_halfspaces

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "COLUMN_STEP_LAB",
    "MAX_COLUMN_CANDIDATES",
    "POINTS_PER_EDGE",
    "cube_surface_mesh",
    "volume_Lab_mesh",
    "volume_Lab_mesh_in_polytope",
]

#: Default sampling of the device cube's edges for the mesh method.
POINTS_PER_EDGE = 129
#: Default (L*, a*) grid step of the mesh method's coverage integral.
COLUMN_STEP_LAB = 0.5
#: Most (triangle, column) pairs the coverage integral tries (a display needs ~10⁵).
MAX_COLUMN_CANDIDATES = 20_000_000
#: (triangle, column) pairs tried at once (memory: ~200 bytes each).
_CANDIDATES_PER_CHUNK = 1_000_000

# Irrational offsets keep grid lines off mesh vertices and edges.
_GRID_OFFSET = (0.5 + 0.0518309886, 0.5 + 0.0772156649)


def cube_surface_mesh(points_per_edge: int) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Return a closed, outward-oriented triangle mesh of the RGB cube's surface.

    Parameters
    ----------
    points_per_edge
        Grid points along each cube edge (≥ 2); each face gets
        ``(points_per_edge - 1)² × 2`` triangles.

    Returns
    -------
    RGB : ndarray
        ``(V, 3)`` vertices in [0, 1], each surface point once.
    triangles : ndarray
        ``(T, 3)`` vertex indices, counter-clockwise seen from outside.

    Examples
    --------
    >>> RGB, triangles = cube_surface_mesh(3)
    >>> RGB.shape, triangles.shape, volume_Lab_mesh(RGB, triangles)
    ((26, 3), (48, 3), 1.0)
    """
    n = int(points_per_edge)
    if n < 2:
        raise ValueError(f"points_per_edge must be at least 2, got {points_per_edge}")
    on_surface = np.zeros((n, n, n), dtype=bool)
    on_surface[[0, -1], :, :] = on_surface[:, [0, -1], :] = on_surface[:, :, [0, -1]] = True
    index = np.full((n, n, n), -1, dtype=np.intp)
    index[on_surface] = np.arange(int(on_surface.sum()))
    RGB = np.argwhere(on_surface) / (n - 1.0)
    faces = []
    for axis in range(3):
        # (p, q) in cyclic order after ``axis``, so e_p × e_q = +e_axis.
        p, q = (axis + 1) % 3, (axis + 2) % 3
        for side in (0, n - 1):
            face = np.take(index, side, axis=axis)  # axes: the two others, ascending
            if [a for a in range(3) if a != axis] != [p, q]:
                face = face.T
            v00, v10, v11, v01 = face[:-1, :-1], face[1:, :-1], face[1:, 1:], face[:-1, 1:]
            quads = np.concatenate(
                [
                    np.stack([v00, v10, v11], axis=-1).reshape(-1, 3),
                    np.stack([v00, v11, v01], axis=-1).reshape(-1, 3),
                ]
            )
            faces.append(quads if side else quads[:, [0, 2, 1]])
    return RGB, np.concatenate(faces)


def volume_Lab_mesh(Lab: ArrayLike, triangles: ArrayLike) -> float:
    """Return the volume enclosed by a closed triangle mesh (divergence theorem).

    ``Lab`` is ``(V, 3)`` vertices in any Cartesian space (L*a*b* for a
    gamut: cubic L*a*b* units); ``triangles`` is ``(T, 3)`` indices oriented
    outward (a negative result means inward).
    """
    vertices = np.asarray(Lab, dtype=np.float64)
    corners = vertices[np.asarray(triangles)]
    return float(
        np.einsum("kd,kd->k", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])).sum() / 6.0
    )


@dataclass(frozen=True)
class _Crossings:
    """Where grid columns ``(i, j)`` cross the mesh: at ``b``, entering or leaving."""

    i: NDArray[np.intp]
    j: NDArray[np.intp]
    b: NDArray[np.float64]
    #: +1 where the column, going up in b*, enters the mesh; -1 where it leaves.
    winding_step: NDArray[np.float64]


@dataclass(frozen=True)
class _Boxes:
    """Triangles in grid coordinates, with the box of grid columns each one spans."""

    grid_L: NDArray[np.float64]
    grid_a: NDArray[np.float64]
    b: NDArray[np.float64]
    i_low: NDArray[np.intp]
    j_low: NDArray[np.intp]
    n_j: NDArray[np.intp]
    #: Cumulative (triangle, column) pair counts: triangle k has pairs ends[k-1] to ends[k].
    ends: NDArray[np.intp]
    #: Per triangle, in grid coordinates: its edges from the first vertex (K, 2) each, and
    #: their cross product (twice the projected area, signed).
    edge_1: NDArray[np.float64]
    edge_2: NDArray[np.float64]
    det: NDArray[np.float64]


def _column_crossings(
    vertices: NDArray[np.float64],
    faces: NDArray[np.intp],
    origin: tuple[float, float],
    step: float,
) -> _Crossings:
    """Find each crossing of an outward mesh by the grid's lines of constant (L*, a*).

    Each triangle is tried against the columns of its bounding box, a bounded number
    of (triangle, column) pairs at a time.

    Raises
    ------
    GamutLimitError
        More than :data:`MAX_COLUMN_CANDIDATES` pairs to try (a mesh no display has).
    """
    L, a = vertices[:, 0], vertices[:, 1]
    grid_L = (L[faces] - origin[0]) / step - _GRID_OFFSET[0]
    grid_a = (a[faces] - origin[1]) / step - _GRID_OFFSET[1]
    i_low, i_high = np.ceil(grid_L.min(1)).astype(np.intp), np.floor(grid_L.max(1)).astype(np.intp)
    j_low, j_high = np.ceil(grid_a.min(1)).astype(np.intp), np.floor(grid_a.max(1)).astype(np.intp)
    n_i, n_j = np.maximum(i_high - i_low + 1, 0), np.maximum(j_high - j_low + 1, 0)
    ends = np.cumsum(n_i * n_j)
    total = int(ends[-1]) if len(ends) else 0
    if total > MAX_COLUMN_CANDIDATES:
        raise GamutLimitError(
            f"the gamut surface's {len(faces)} triangles span {total} (L*, a*) columns, "
            f"more than the {MAX_COLUMN_CANDIDATES} a display's surface needs"
        )
    edge_1 = np.column_stack([grid_L[:, 1] - grid_L[:, 0], grid_a[:, 1] - grid_a[:, 0]])
    edge_2 = np.column_stack([grid_L[:, 2] - grid_L[:, 0], grid_a[:, 2] - grid_a[:, 0]])
    det = edge_1[:, 0] * edge_2[:, 1] - edge_2[:, 0] * edge_1[:, 1]
    boxes = _Boxes(
        grid_L, grid_a, vertices[:, 2][faces], i_low, j_low, n_j, ends, edge_1, edge_2, det
    )
    pieces = [
        _crossings_in(boxes, start, min(start + _CANDIDATES_PER_CHUNK, total))
        for start in range(0, max(total, 1), _CANDIDATES_PER_CHUNK)
    ]
    return _Crossings(*(np.concatenate(parts) for parts in zip(*pieces)))


def _crossings_in(
    boxes: _Boxes, start: int, stop: int
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(i, j, b, winding_step)`` of the crossings among pairs ``start`` to ``stop``."""
    pair = np.arange(start, stop)
    triangle = np.searchsorted(boxes.ends, pair, side="right")
    rank = pair - np.r_[0, boxes.ends[:-1]][triangle]
    n_j = boxes.n_j[triangle]
    i = boxes.i_low[triangle] + rank // n_j
    j = boxes.j_low[triangle] + rank % n_j
    x0, y0 = boxes.grid_L[triangle, 0], boxes.grid_a[triangle, 0]
    e1x, e1y = boxes.edge_1[triangle, 0], boxes.edge_1[triangle, 1]
    e2x, e2y = boxes.edge_2[triangle, 0], boxes.edge_2[triangle, 1]
    det = boxes.det[triangle]
    dx, dy = i.astype(np.float64) - x0, j.astype(np.float64) - y0
    with np.errstate(divide="ignore", invalid="ignore"):
        w1 = (dx * e2y - e2x * dy) / det
        w2 = (e1x * dy - dx * e1y) / det
        w0 = 1.0 - w1 - w2
        hit = (det != 0) & (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
    triangle = triangle[hit]
    b = boxes.b[triangle]
    b_hit = b[:, 0] * w0[hit] + b[:, 1] * w1[hit] + b[:, 2] * w2[hit]
    # (L, a, b) is right-handed: a positive projected area means the outward
    # normal points to +b, so moving up in b the line leaves the mesh there.
    return i[hit], j[hit], b_hit, -np.sign(det[hit])


def _inside_intervals(
    crossings: _Crossings,
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(i, j, b_low, b_high)`` of each b* interval of a column inside the mesh."""
    i, j = crossings.i, crossings.j
    column = i * (int(j.max(initial=0)) + 1) + j
    order = np.lexsort((crossings.b, column))
    column, b_hit, winding_step = column[order], crossings.b[order], crossings.winding_step[order]
    i, j = i[order], j[order]
    winding = np.cumsum(winding_step)
    first = np.r_[True, column[1:] != column[:-1]]
    before = np.maximum.accumulate(np.where(first, np.r_[0.0, winding[:-1]], -np.inf))
    winding = winding - before
    inside = (column[1:] == column[:-1]) & (winding[:-1] > 0)
    return i[:-1][inside], j[:-1][inside], b_hit[:-1][inside], b_hit[1:][inside]


def _b_interval_in_polytope(
    L: NDArray[np.float64], a: NDArray[np.float64], polytope_XYZ: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the b* range of a convex PCS XYZ polytope along lines of constant (L*, a*).

    A line of constant L* and a* is one of constant X and Y, along which the
    polytope is an exact interval of Z (empty: low = high).
    """
    f_y = (L + 16.0) / 116.0
    Y = D50_XYZ[1] * f_inverse(f_y)
    X = D50_XYZ[0] * f_inverse(a / 500.0 + f_y)
    halfspaces = polytope_halfspaces(np.asarray(polytope_XYZ, dtype=np.float64).reshape(-1, 3))
    normal_z = halfspaces[:, 2]
    rest = -(halfspaces[:, 3] + np.outer(X, halfspaces[:, 0]) + np.outer(Y, halfspaces[:, 1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = rest / normal_z
    Z_low = np.where(normal_z < 0, bound, -np.inf).max(axis=1)
    Z_high = np.where(normal_z > 0, bound, np.inf).min(axis=1)
    empty = ((normal_z == 0) & (rest < 0)).any(axis=1) | (Z_high < Z_low)
    Z_high = np.where(empty, Z_low, Z_high)
    # b* decreases as Z grows.
    return 200.0 * (f_y - f(Z_high / D50_XYZ[2])), 200.0 * (f_y - f(Z_low / D50_XYZ[2]))


def volume_Lab_mesh_in_polytope(
    Lab: ArrayLike,
    triangles: ArrayLike,
    polytope_XYZ: ArrayLike | None,
    step: float = COLUMN_STEP_LAB,
    *,
    outward: bool = False,
) -> float:
    """Return the L*a*b* volume of a closed mesh, inside a convex PCS XYZ polytope.

    Parameters
    ----------
    Lab
        ``(V, 3)`` mesh vertices, L*a*b* (D50 PCS white).
    triangles
        ``(T, 3)`` vertex indices of a closed mesh (either orientation).
    polytope_XYZ
        Points whose convex hull, in PCS XYZ (Y = 1), bounds the region
        counted; None counts the whole mesh.
    step
        Grid step in L* and a* of the outer integral.
    outward
        The triangles are known to be oriented outward (their volume is not taken again
        to tell).

    Returns
    -------
    float
        Volume in cubic L*a*b* units.

    Notes
    -----
    A line of constant L* and a* is a line of constant X and Y, so along it
    the polytope is an exact interval of Z, hence of b*. The mesh is inside
    where the winding number of its crossings is positive. The inside length
    is summed over the midpoints of an (L*, a*) grid of spacing ``step``.
    """
    vertices = np.asarray(Lab, dtype=np.float64)
    faces = np.asarray(triangles, dtype=np.intp)
    if not outward and volume_Lab_mesh(vertices, faces) < 0:
        faces = faces[:, [0, 2, 1]]
    origin = (float(vertices[:, 0].min()) - step, float(vertices[:, 1].min()) - step)
    i, j, b_low, b_high = _inside_intervals(_column_crossings(vertices, faces, origin, step))
    if polytope_XYZ is not None:
        L_column = np.asarray(origin[0] + (i + _GRID_OFFSET[0]) * step, dtype=np.float64)
        a_column = np.asarray(origin[1] + (j + _GRID_OFFSET[1]) * step, dtype=np.float64)
        reference_low, reference_high = _b_interval_in_polytope(L_column, a_column, polytope_XYZ)
        b_low, b_high = np.maximum(b_low, reference_low), np.minimum(b_high, reference_high)
    return float(np.clip(b_high - b_low, 0.0, None).sum() * step * step)
