"""Convex hulls of a few points, and intersections of two, in numpy.

The exact (matrix) gamut volume needs the boundary of a parallelepiped of 8 corners and
of its intersection with a reference gamut's (a few dozen vertices at most). For so few
points the supporting planes are found by trying every triple, and the intersection's
vertices by solving every triple of the two hulls' planes, which is as exact as qhull
and does not import scipy (scipy.spatial and scipy.optimize's imports cost a matrix
profile more than its fit). More points than :data:`MAX_POINTS`: None, and the caller
uses qhull.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Above this many (distinct) points, :func:`hull_planes` declines (C(N, 3) triples).
MAX_POINTS = 64
#: Distances below this share of the points' scale count as on a plane.
PLANE_TOLERANCE = 1e-10


def _triples(count: int) -> NDArray[np.intp]:
    return np.array(list(combinations(range(count), 3)), dtype=np.intp).reshape(-1, 3)


def hull_planes(points: Array) -> Array | None:
    """The hull's facet planes, ``(K, 4)`` rows ``(n, c)``, unit ``n``, inside ``n·x + c <= 0``.

    One row per facet (coplanar points make one facet). None when the points are more than
    :data:`MAX_POINTS`; an empty array when they span no volume.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(points) > MAX_POINTS:
        return None
    if len(points) < 4:
        return np.zeros((0, 4))
    scale = max(float(np.abs(points).max()), 1e-300)
    tolerance = PLANE_TOLERANCE * scale
    i, j, k = _triples(len(points)).T
    normals = np.cross(points[j] - points[i], points[k] - points[i])
    lengths = np.linalg.norm(normals, axis=1)
    usable = lengths > 1e-12 * scale**2
    normals, lengths = normals[usable] / lengths[usable, None], lengths[usable]
    offsets = -np.einsum("kd,kd->k", normals, points[i[usable]])
    distances = points @ normals.T + offsets  # (points, planes)
    below = np.all(distances <= tolerance, axis=0)
    above = np.all(distances >= -tolerance, axis=0)
    if np.any(below & above):  # every point on one plane: flat
        return np.zeros((0, 4))
    planes = np.vstack(
        [np.column_stack([normals, offsets])[below], -np.column_stack([normals, offsets])[above]]
    )
    # a facet is the set of points on its plane: one plane per set (the best-conditioned
    # triple's), and none whose set lies within another's
    on_plane = np.abs(distances) <= tolerance
    members = np.vstack([on_plane[:, below].T, on_plane[:, above].T])
    conditioning = np.concatenate([lengths[below], lengths[above]])
    sets, first_of, group = np.unique(members, axis=0, return_index=True, return_inverse=True)
    group = group.ravel()
    best = np.array(
        [np.flatnonzero(group == g)[np.argmax(conditioning[group == g])] for g in range(len(sets))]
    )
    counts = sets.sum(axis=1)
    shared = sets.astype(np.int64) @ sets.T.astype(np.int64)
    larger = counts[None, :] > counts[:, None]
    within_another = np.any((shared == counts[:, None]) & larger, axis=1)
    return planes[best[~within_another]]


def hull_triangles(points: Array) -> Array | None:
    """Outward-oriented boundary triangles ``(T, 3, 3)`` of the points' hull.

    Each facet is its vertices' convex polygon, fanned from one corner. None when the
    points are more than :data:`MAX_POINTS`, or when the triangles do not close (every
    edge once each way: near-duplicate points can defeat the plane test), so that the
    caller uses qhull; an empty array when the points span no volume.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    planes = hull_planes(points)
    if planes is None or len(planes) == 0:
        return planes if planes is None else np.zeros((0, 3, 3))
    scale = max(float(np.abs(points).max()), 1e-300)
    tolerance = PLANE_TOLERANCE * scale
    corners: list[list[int]] = []
    for plane in planes:
        face = np.flatnonzero(np.abs(points @ plane[:3] + plane[3]) <= tolerance)
        polygon = face[_convex_polygon(points[face], plane[:3], tolerance)]
        corners.extend(
            [int(polygon[0]), int(polygon[m]), int(polygon[m + 1])]
            for m in range(1, len(polygon) - 1)
        )
    edges = [(t[a], t[(a + 1) % 3]) for t in corners for a in range(3)]
    if len(set(edges)) != len(edges) or any((b, a) not in set(edges) for a, b in edges):
        return None
    return points[np.array(corners, dtype=np.intp)].reshape(-1, 3, 3)


def intersection_boundary(first: Array, second: Array) -> Array:
    """The boundary triangles of the intersection of two closed convex surfaces.

    ``first`` and ``second`` are outward-oriented triangles ``(T, 3, 3)``; the result is
    each one's triangles clipped to the other's inside (Sutherland and Hodgman's polygon
    clipping at each triangle's plane), a face the two share counted once, faces that
    touch back to back not at all. Empty when they do not overlap.
    """
    scale = max(float(np.abs(first).max()), float(np.abs(second).max()), 1e-300)
    tolerance = PLANE_TOLERANCE * scale
    pieces: list[Array] = []
    for own, other, keep_shared in ((first, second, True), (second, first, False)):
        planes = _triangle_planes(other)
        for triangle in own:
            polygon = _clipped(triangle, planes, keep_shared, tolerance)
            if polygon is not None:
                pieces.extend(
                    np.array([polygon[0], polygon[m], polygon[m + 1]])
                    for m in range(1, len(polygon) - 1)
                )
    return np.array(pieces).reshape(-1, 3, 3)


def _clipped(triangle: Array, planes: Array, keep_shared: bool, tolerance: float) -> Array | None:
    """The triangle's part inside every plane; on a plane: kept once if facing its way."""
    normal = _triangle_planes(triangle[None])[0, :3]
    polygon = triangle
    for plane in planes:
        distance = polygon @ plane[:3] + plane[3]
        if np.all(np.abs(distance) <= tolerance):  # on this plane of the other
            if keep_shared and float(normal @ plane[:3]) > 0:
                continue
            return None
        clipped = _clip(polygon, distance)
        if clipped is None:
            return None
        polygon = clipped
    return polygon


def _triangle_planes(triangles: Array) -> Array:
    """Each triangle's plane ``(n, c)``, unit ``n`` along its orientation."""
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1), 1e-300)[:, None]
    return np.column_stack([normals, -np.einsum("kd,kd->k", normals, triangles[:, 0])])


def _clip(polygon: Array, distance: Array) -> Array | None:
    """The part of a convex polygon where ``distance <= 0`` (None: nothing left)."""
    if np.all(distance <= 0):
        return polygon
    if np.all(distance >= 0):
        return None
    kept: list[Array] = []
    count = len(polygon)
    for a in range(count):
        b = (a + 1) % count
        if distance[a] <= 0:
            kept.append(polygon[a])
        if (distance[a] < 0 < distance[b]) or (distance[b] < 0 < distance[a]):
            share = distance[a] / (distance[a] - distance[b])
            kept.append(polygon[a] + (polygon[b] - polygon[a]) * share)
    return np.array(kept) if len(kept) >= 3 else None


def _convex_polygon(face: Array, normal: Array, tolerance: float) -> NDArray[np.intp]:
    """The indices of coplanar points' hull corners, counter-clockwise seen from ``normal``."""
    u = face[np.argmax(np.linalg.norm(face - face[0], axis=1))] - face[0]
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    flat = np.column_stack([face @ u, face @ w])
    order = np.lexsort((flat[:, 1], flat[:, 0]))

    def chain(indices: NDArray[np.intp]) -> list[int]:
        kept: list[int] = []
        for index in indices:
            while len(kept) >= 2:
                a, b = flat[kept[-2]], flat[kept[-1]]
                turn = (b[0] - a[0]) * (flat[index, 1] - a[1]) - (b[1] - a[1]) * (
                    flat[index, 0] - a[0]
                )
                if turn > tolerance * max(float(np.abs(b - a).max()), tolerance):
                    break
                kept.pop()
            kept.append(int(index))
        return kept

    lower, upper = chain(order), chain(order[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=np.intp)
