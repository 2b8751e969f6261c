"""Chromaticity coverage: how much of a reference primaries' triangle a display's covers.

The triangles are compared by area in CIE 1931 xy or CIE 1976 u′v′
(CIE 15:2018), by Sutherland-Hodgman clipping.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["polygon_intersection_area", "triangle_coverage"]


def _signed_area(polygon: NDArray[np.float64]) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _clip_by_edge(
    points: list[NDArray[np.float64]], start: NDArray[np.float64], end: NDArray[np.float64]
) -> list[NDArray[np.float64]]:
    """Keep the part of a polygon left of the directed line ``start -> end``."""
    edge = end - start

    def side(point: NDArray[np.float64]) -> float:
        return float(edge[0] * (point[1] - start[1]) - edge[1] * (point[0] - start[0]))

    def crossing(p: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
        sp, sq = side(p), side(q)
        return p + (q - p) * (sp / (sp - sq))

    clipped: list[NDArray[np.float64]] = []
    for index, current in enumerate(points):
        previous = points[index - 1]
        current_in, previous_in = side(current) >= 0, side(previous) >= 0
        if current_in != previous_in:
            clipped.append(crossing(previous, current))
        if current_in:
            clipped.append(current)
    return clipped


def polygon_intersection_area(subject: ArrayLike, clip: ArrayLike) -> float:
    """Return the area of the intersection of a polygon and a convex polygon.

    Sutherland-Hodgman clipping of ``subject`` (``(N, 2)``, any orientation)
    by the convex ``clip`` (``(M, 2)``); the area is in the coordinates'
    units squared.

    Examples
    --------
    >>> polygon_intersection_area([[0, 0], [2, 0], [0, 2]], [[0, 0], [1, 0], [1, 1], [0, 1]])
    1.0
    """
    window = np.asarray(clip, dtype=np.float64).reshape(-1, 2)
    if _signed_area(window) < 0:
        window = window[::-1]
    points = list(np.asarray(subject, dtype=np.float64).reshape(-1, 2))
    for k in range(len(window)):
        if len(points) < 3:
            return 0.0
        points = _clip_by_edge(points, window[k], window[(k + 1) % len(window)])
    if len(points) < 3:
        return 0.0
    return abs(_signed_area(np.array(points)))


def triangle_coverage(primaries: ArrayLike, reference_primaries: ArrayLike) -> float:
    """Return the percentage of the reference triangle's area the display triangle covers.

    Parameters
    ----------
    primaries, reference_primaries
        ``(3, 2)`` chromaticities (xy or u′v′) of red, green, blue.

    Returns
    -------
    float
        ``100 × area(display ∩ reference) / area(reference)``.

    Non-finite chromaticities give NaN.

    Examples
    --------
    >>> triangle_coverage([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]],
    ...                   [[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]])
    100.0
    """
    display = np.asarray(primaries, dtype=np.float64)
    reference = np.asarray(reference_primaries, dtype=np.float64)
    if not (np.all(np.isfinite(display)) and np.all(np.isfinite(reference))):
        return float("nan")
    area = abs(_signed_area(reference))
    if area == 0:
        raise ValueError("the reference primaries are collinear")
    return 100.0 * polygon_intersection_area(display, reference) / area
