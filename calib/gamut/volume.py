"""Exact CIE L*a*b* volume of convex polytopes in PCS XYZ, and of their intersections.

Through the PCS, a matrix/TRC profile's gamut in XYZ is the parallelepiped
spanned by the images of the device cube's corners (the TRCs are monotone),
whatever the curves' shapes. Its L*a*b* volume is ``∫ ρ dXYZ`` with the
Jacobian ``ρ = |det ∂Lab/∂XYZ|``, which is separable, so by the divergence
theorem it equals the flux of ``F = (0, 0, Φ)``, ``∂Φ/∂Z = ρ``, through the
polytope's boundary. The boundary triangles are split where the CIELAB
function changes from its linear toe to the cube root, and the flux is
integrated by adaptive Gauss quadrature on triangles until the estimated
error is below ``rtol``. Coverage uses the same integral over the
intersection's boundary: each hull's triangles clipped to the other's inside. The hulls
of the few points a matrix gamut has are found in numpy (:mod:`calib.gamut.hull`), of
more by qhull (``scipy.spatial``), so a matrix profile's report imports no scipy.

This is the report's ``"matrix"`` method.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal, overload

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import D50_XYZ
from calib.gamut.cielab import EPSILON, LAB_JACOBIAN, f, f_prime
from calib.gamut.hull import hull_planes, hull_triangles, intersection_boundary
from calib.gamut.limits import GamutLimitError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "RTOL_EXACT",
    "polytope_halfspaces",
    "volume_Lab_polytope",
    "volume_Lab_polytopes_intersection",
]

#: Default relative tolerance of the exact (matrix) method.
RTOL_EXACT = 1e-9

_MAX_LEVELS = 16
#: Work budget of one integral: triangles refined at one level, and in all (a display
#: gamut needs a few thousand, and some 10⁵ in all; memory is ~4 kB per triangle).
_MAX_TRIANGLES_PER_LEVEL = 20_000
_MAX_TRIANGLES = 1_000_000


#: The 6-point Gauss-Legendre rule on [-1, 1] (``numpy.polynomial.legendre.leggauss(6)``,
#: whose import a matrix profile's report does not need otherwise).
GAUSS_LEGENDRE_6 = (
    (-0.9324695142031519, -0.6612093864662645, -0.2386191860831969)
    + (0.2386191860831969, 0.6612093864662645, 0.9324695142031519),
    (0.17132449237917027, 0.3607615730481387, 0.46791393457269104)
    + (0.46791393457269104, 0.3607615730481387, 0.17132449237917027),
)


def _triangle_rule(order: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Collapsed Gauss-Legendre rule on the unit triangle: barycentrics, weights (sum 1)."""
    if order == 6:
        nodes, weights = (np.array(values) for values in GAUSS_LEGENDRE_6)
    else:
        nodes, weights = np.polynomial.legendre.leggauss(order)
    nodes, weights = (nodes + 1.0) / 2.0, weights / 2.0
    u, v = (grid.ravel() for grid in np.meshgrid(nodes, nodes, indexing="ij"))
    w = np.outer(weights, weights).ravel() * (1.0 - u) * 2.0
    a, b = u, v * (1.0 - u)
    return np.stack([1.0 - a - b, a, b], axis=-1), w


_RULE_BARYCENTRIC, _RULE_WEIGHTS = _triangle_rule(6)
_DENSITY_SCALE = LAB_JACOBIAN / (D50_XYZ[0] * D50_XYZ[1])


def _flux_density(t: NDArray[np.float64], toe: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``Φ`` with ``∂Φ/∂Z = |det ∂Lab/∂XYZ|``, at ``t = XYZ / XYZn``, shape ``(K, points, 3)``.

    ``Φ = J f′(x) f′(y) f(z) / (Xn Yn)``; above the toe, where ``f = ∛t`` and ``f′ = 1 / (3
    ∛t²)``, that is ``J ∛(z / (x y)²) / (9 Xn Yn)``: one cube root a point (the cube root is
    most of the integral's time). The triangles with ``toe`` (K,) true, some coordinate in
    a toe, take :mod:`calib.gamut.cielab`'s ``f`` and ``f′``.
    """
    x, y, z = t[..., 0], t[..., 1], t[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):  # a toe's zeros, replaced below
        density = np.cbrt(z / np.square(x * y))
    density *= _DENSITY_SCALE / 9.0
    if toe.any():
        x, y, z = x[toe], y[toe], z[toe]
        density[toe] = f_prime(x) * f_prime(y) * f(z) * _DENSITY_SCALE
    return density


def _flux_triangles(triangles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Flux of ``(0, 0, Φ)`` through each oriented triangle, shape (K,).

    The triangles are split at the toe planes (:func:`_clip_at_plane`): each lies on one
    side of each (its vertices on the plane within rounding), so a triangle is in a toe when
    its centroid is.
    """
    normal_z = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])[:, 2]
    t = triangles / D50_XYZ
    toe = np.any(t.sum(axis=1) <= 3.0 * EPSILON, axis=-1)  # by the centroid
    points = np.matmul(_RULE_BARYCENTRIC, t)  # (K, points, 3)
    return (_flux_density(points, toe) @ _RULE_WEIGHTS) * normal_z / 2.0


def _split4(triangles: NDArray[np.float64]) -> NDArray[np.float64]:
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    ab, bc, ca = (a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0
    children = [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    return np.stack([np.stack(child, axis=1) for child in children], axis=1).reshape(-1, 3, 3)


def _clip_at_plane(triangles: NDArray[np.float64], axis: int, level: float) -> NDArray[np.float64]:
    """Split triangles where they cross ``XYZ[axis] = level``, keeping orientation."""
    pieces: list[NDArray[np.float64]] = []
    for triangle in triangles:
        side = triangle[:, axis] - level
        if np.all(side >= 0) or np.all(side <= 0):
            pieces.append(triangle)
            continue
        for sign in (1.0, -1.0):
            polygon = []
            for i in range(3):
                p, q, sp, sq = triangle[i], triangle[(i + 1) % 3], side[i], side[(i + 1) % 3]
                if sign * sp >= 0:
                    polygon.append(p)
                if sp * sq < 0:
                    polygon.append(p + (q - p) * (sp / (sp - sq)))
            pieces.extend(
                np.array([polygon[0], polygon[k], polygon[k + 1]])
                for k in range(1, len(polygon) - 1)
            )
    return np.array(pieces).reshape(-1, 3, 3)


def _integrate_flux(triangles: NDArray[np.float64], rtol: float) -> tuple[float, float]:
    """Adaptive flux integral; returns (value, error estimate)."""
    coarse = _flux_triangles(triangles)
    scale = max(abs(float(np.sum(np.abs(coarse)))), 1e-300)
    area = np.linalg.norm(
        np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1
    )
    area_total = max(float(area.sum()), 1e-300)
    value = error = 0.0
    refined = 0
    for level in range(_MAX_LEVELS + 1):
        if len(triangles) == 0:
            break
        refined += len(triangles)
        if len(triangles) > _MAX_TRIANGLES_PER_LEVEL or refined > _MAX_TRIANGLES:
            raise GamutLimitError(
                f"the L*a*b* volume integral does not converge within its budget "
                f"({refined} triangles refined, {len(triangles)} at level {level})"
            )
        children = _split4(triangles)
        children_flux = _flux_triangles(children).reshape(-1, 4)
        fine = children_flux.sum(axis=1)
        difference = np.abs(fine - coarse)
        area = np.linalg.norm(
            np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1
        )
        # Error budget by area, with a floor so slivers (from near-duplicate
        # vertices) are accepted once their contribution is negligible.
        tolerance = rtol * scale * (area / area_total + 1e-6)
        done = (difference <= tolerance) | (level == _MAX_LEVELS)
        value += float(fine[done].sum())
        error += float(difference[done].sum())
        keep = ~done
        triangles = children.reshape(-1, 4, 3, 3)[keep].reshape(-1, 3, 3)
        coarse = children_flux[keep].ravel()
    return value, error


def _hull_triangles(vertices_XYZ: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Outward-oriented boundary triangles of the convex hull, or None if flat.

    Up to :data:`calib.gamut.hull.MAX_POINTS` distinct points in numpy (a matrix
    profile's gamut), more (or points the numpy hull does not close on) by qhull.
    """
    scale = max(float(np.abs(vertices_XYZ).max()), 1e-300)
    vertices = np.unique(np.round(vertices_XYZ / scale, 12), axis=0) * scale
    if len(vertices) < 4:
        return None
    found = hull_triangles(vertices)
    if found is not None:
        return found if _enclosed_volume(found) > 1e-15 * scale**3 else None
    return _qhull_triangles(vertices, scale)


def _qhull_triangles(vertices: NDArray[np.float64], scale: float) -> NDArray[np.float64] | None:
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(vertices)
    except QhullError:
        return None
    if hull.volume <= 1e-15 * scale**3:
        return None
    triangles = vertices[hull.simplices]
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    flip = np.einsum("kd,kd->k", normals, hull.equations[:, :3]) < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    return triangles


@overload
def volume_Lab_polytope(
    vertices_XYZ: ArrayLike, rtol: float = ..., *, return_error: Literal[False] = ...
) -> float: ...
@overload
def volume_Lab_polytope(
    vertices_XYZ: ArrayLike, rtol: float = ..., *, return_error: Literal[True]
) -> tuple[float, float]: ...
@overload
def volume_Lab_polytope(
    vertices_XYZ: ArrayLike, rtol: float = ..., *, return_error: bool
) -> float | tuple[float, float]: ...
def volume_Lab_polytope(
    vertices_XYZ: ArrayLike, rtol: float = RTOL_EXACT, *, return_error: bool = False
) -> float | tuple[float, float]:
    """Return the CIE L*a*b* volume of the convex hull of PCS XYZ points.

    Parameters
    ----------
    vertices_XYZ
        Shape ``(N, 3)``, PCS XYZ (D50, white Y = 1); the convex hull of these
        points is the region measured (e.g. the 8 corners of a matrix/TRC
        gamut).
    rtol
        Relative tolerance of the adaptive quadrature.
    return_error
        Also return the quadrature's error estimate (same units).

    Returns
    -------
    float or (float, float)
        Volume in cubic L*a*b* units (ΔE*ab³), L*a*b* with the D50 white.

    Notes
    -----
    Exact up to the quadrature tolerance: the integrand is smooth on each
    piece after the split at the CIELAB toe planes ``X/Xn = Y/Yn = Z/Zn =
    (6/29)³``.

    Examples
    --------
    >>> from calib.gamut.references import reference_gamut_XYZ
    >>> round(volume_Lab_polytope(reference_gamut_XYZ("srgb")), 1)
    833136.0
    """
    vertices = np.asarray(vertices_XYZ, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(vertices)):
        raise ValueError("vertices_XYZ has non-finite values")
    triangles = _hull_triangles(vertices)
    if triangles is None:
        return (0.0, 0.0) if return_error else 0.0
    for axis in range(3):
        triangles = _clip_at_plane(triangles, axis, EPSILON * D50_XYZ[axis])
    value, error = _integrate_flux(triangles, rtol)
    return (value, error) if return_error else value


def polytope_halfspaces(vertices_XYZ: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the ``(K, 4)`` rows ``(n, c)`` of a convex hull, inside where ``n·x + c <= 0``.

    In numpy (:func:`calib.gamut.hull.hull_planes`, one row a facet) for the few points of
    a reference gamut, when its facets close; by qhull otherwise (a row a triangle).
    """
    vertices = np.asarray(vertices_XYZ, dtype=np.float64).reshape(-1, 3)
    closed = hull_triangles(vertices)
    planes = hull_planes(vertices) if closed is not None and len(closed) else None
    if planes is not None:
        return planes
    from scipy.spatial import ConvexHull

    return np.asarray(ConvexHull(vertices).equations, dtype=np.float64)


def volume_Lab_polytopes_intersection(
    first_XYZ: ArrayLike, second_XYZ: ArrayLike, rtol: float = RTOL_EXACT
) -> float:
    """Return the L*a*b* volume of the intersection of two convex hulls of PCS XYZ points.

    Parameters are as for :func:`volume_Lab_polytope`; the result is in
    cubic L*a*b* units, 0 when the hulls do not overlap.
    """
    first = _hull_triangles(np.asarray(first_XYZ, dtype=np.float64).reshape(-1, 3))
    second = _hull_triangles(np.asarray(second_XYZ, dtype=np.float64).reshape(-1, 3))
    if first is None or second is None:  # a flat polytope: no intersection volume
        return 0.0
    triangles = intersection_boundary(first, second)
    scale = max(float(np.abs(first).max()), float(np.abs(second).max()))
    if len(triangles) == 0 or _enclosed_volume(triangles) <= 1e-15 * scale**3:
        return 0.0
    for axis in range(3):
        triangles = _clip_at_plane(triangles, axis, EPSILON * D50_XYZ[axis])
    return _integrate_flux(triangles, rtol)[0]


def _enclosed_volume(triangles: NDArray[np.float64]) -> float:
    """The XYZ volume a closed, outward-oriented surface encloses."""
    return float(
        np.einsum("kd,kd->k", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum()
        / 6.0
    )
