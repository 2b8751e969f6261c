"""The exact gamut volume without scipy (calib/gamut/hull.py) equals the qhull one.

Hulls against ``scipy.spatial.ConvexHull``; volumes and intersections against what the
report computed before (qhull's hull and, for the intersection, qhull's
``HalfspaceIntersection`` about the Chebyshev centre from ``scipy.optimize.linprog``);
and a matrix profile's ``calib profile`` (fit, profile, gamut report) imports no scipy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection

from calib.gamut import hull, volume
from calib.gamut.references import cube_corners, reference_gamut_XYZ
from tests.helpers import packages_imported_by, run_calib_in_process

REFERENCES = ("srgb", "display-p3", "adobe-rgb", "rec2020")
#: The quadrature's tolerance here (the report's is 1e-9, ten times the work): both
#: ways of integrating are held to it.
RTOL = 1e-7


def matrix_gamut(rng: np.random.Generator, fold: float = 0.0) -> np.ndarray:
    """8 corners of a display's gamut (PCS XYZ, white Y = 1), corners moved by ``fold``."""
    M = np.abs(rng.normal(0.3, 0.15, (3, 3))) + 0.3 * np.eye(3)
    M = M / M.sum(axis=1, keepdims=True) * np.array([[0.9642], [1.0], [0.8249]])
    corners = cube_corners() @ M.T + rng.uniform(0.0, 0.003)
    return corners + rng.normal(0.0, fold, corners.shape)


def enclosed(triangles: np.ndarray) -> float:
    return float(
        np.einsum("kd,kd->k", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum() / 6
    )


def qhull_intersection_volume(first: np.ndarray, second: np.ndarray, rtol: float = RTOL) -> float:
    """The report's intersection before: qhull's halfspace intersection, then its volume."""
    halfspaces = np.vstack([ConvexHull(first).equations, ConvexHull(second).equations])
    normals, offsets = halfspaces[:, :3], halfspaces[:, 3]
    centre = linprog(
        c=[0.0, 0.0, 0.0, -1.0],
        A_ub=np.column_stack([normals, np.linalg.norm(normals, axis=1)]),
        b_ub=-offsets,
        bounds=[(None, None)] * 3 + [(0.0, None)],
        method="highs",
    )
    if not centre.success or centre.x[3] < 1e-9:
        return 0.0
    corners = HalfspaceIntersection(halfspaces, centre.x[:3]).intersections
    scale = np.abs(corners).max()
    corners = np.unique(np.round(corners / scale, 12), axis=0) * scale
    triangles = volume._qhull_triangles(corners, scale)
    assert triangles is not None
    for axis in range(3):
        triangles = volume._clip_at_plane(triangles, axis, volume.EPSILON * volume.D50_XYZ[axis])
    return volume._integrate_flux(triangles, rtol)[0]


@pytest.mark.parametrize("count", [5, 8, 20, 40])
def test_the_hull_of_random_points_is_qhulls_and_closed(count):
    rng = np.random.default_rng(count)
    for _ in range(5):
        points = rng.normal(size=(count, 3))
        triangles = hull.hull_triangles(points)
        assert triangles is not None
        assert enclosed(triangles) == pytest.approx(ConvexHull(points).volume, rel=1e-12)
        # outward: every triangle's plane has all the points on its inner side
        normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
        sides = np.einsum("kd,pkd->pk", normals, points[:, None, :] - triangles[None, :, 0])
        assert sides.max() < 1e-9


def test_too_many_points_or_a_flat_set_are_declined():
    assert hull.hull_triangles(np.random.default_rng(0).normal(size=(65, 3))) is None
    flat = np.column_stack([np.random.default_rng(1).normal(size=(10, 2)), np.zeros(10)])
    assert hull.hull_triangles(flat) is not None and len(hull.hull_triangles(flat)) == 0
    assert volume.volume_Lab_polytope(flat) == 0.0
    assert volume.volume_Lab_polytopes_intersection(flat, reference_gamut_XYZ("srgb")) == 0.0


@pytest.mark.parametrize("fold", [0.0, 1e-8, 1e-5])
def test_matrix_gamut_volumes_are_the_qhull_ones(fold):
    rng = np.random.default_rng(7)
    for _ in range(3):
        corners = matrix_gamut(rng, fold)
        scale = np.abs(corners).max()
        qhull_triangles = volume._qhull_triangles(corners, scale)
        assert qhull_triangles is not None
        for axis in range(3):
            qhull_triangles = volume._clip_at_plane(
                qhull_triangles, axis, volume.EPSILON * volume.D50_XYZ[axis]
            )
        before = volume._integrate_flux(qhull_triangles, RTOL)[0]
        assert volume.volume_Lab_polytope(corners, RTOL) == pytest.approx(before, rel=10 * RTOL)


@pytest.mark.parametrize("fold", [0.0, 1e-8, 1e-5])
def test_intersections_are_the_qhull_halfspace_ones(fold):
    rng = np.random.default_rng(11)
    for name in REFERENCES:
        corners = matrix_gamut(rng, fold)
        reference = reference_gamut_XYZ(name)
        assert volume.volume_Lab_polytopes_intersection(corners, reference, RTOL) == pytest.approx(
            qhull_intersection_volume(corners, reference), rel=10 * RTOL, abs=1e-6
        ), name
    inner = corners * 0.5 + 0.2
    assert volume.volume_Lab_polytopes_intersection(corners, inner, RTOL) == pytest.approx(
        qhull_intersection_volume(corners, inner), rel=10 * RTOL
    )


def test_shared_faces_count_once_and_touching_gamuts_have_no_intersection():
    srgb = reference_gamut_XYZ("srgb")
    own = volume.volume_Lab_polytope(srgb, RTOL)
    assert volume.volume_Lab_polytopes_intersection(srgb, srgb, RTOL) == pytest.approx(
        own, rel=10 * RTOL
    )
    # the same blue primary as sRGB: the black-blue edge shared
    p3 = reference_gamut_XYZ("display-p3")
    assert volume.volume_Lab_polytopes_intersection(srgb, p3, RTOL) == pytest.approx(
        qhull_intersection_volume(srgb, p3), rel=10 * RTOL
    )
    box = np.array([[x, y, z] for x in (0, 0.2) for y in (0, 0.2) for z in (0, 0.2)]) + 0.1
    beside = box + np.array([0.2, 0.0, 0.0])  # sharing the face x = 0.3, back to back
    assert volume.volume_Lab_polytopes_intersection(box, beside) == 0.0
    assert volume.volume_Lab_polytopes_intersection(box, box + 5.0) == 0.0
    half = box.copy()
    half[half[:, 0] > 0.2, 0] = 0.2  # inside the box, sharing three of its faces
    assert volume.volume_Lab_polytopes_intersection(box, half, RTOL) == pytest.approx(
        volume.volume_Lab_polytope(half, RTOL), rel=10 * RTOL
    )


def test_a_matrix_profile_imports_no_scipy(tmp_path: Path) -> None:
    made = run_calib_in_process(
        "calibrate", "--no-calibration", "--settle", "0.05", "-o", "p.icc", cwd=tmp_path
    )
    assert made.returncode == 0, made.stderr
    imported = packages_imported_by(
        [
            [
                "profile",
                "p.ti3",
                "--model",
                "matrix-gog",
                "-o",
                "q.icc",
                "--vs",
                "srgb,rec2020,dci-p3",
            ]
        ],
        tmp_path,
    )
    assert "scipy" not in imported
    assert (tmp_path / "q.icc").stat().st_size > 0
