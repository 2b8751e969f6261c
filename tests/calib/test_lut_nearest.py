"""calib.model.lut.nearest: the numpy k-d tree of the lut inverse's starts, exact as a search
of every point; and the lut profile's command without scipy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from calib.gamut.references import reference_gamut_XYZ
from calib.gamut.volume import polytope_halfspaces
from calib.model.lut.nearest import KDTree
from tests.helpers import packages_imported_by, run_calib_in_process


def every_point(points: np.ndarray, queries: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nearest by measuring every pair; of equally near points the lowest index."""
    difference = queries[:, None, :] - points[None, :, :]
    squared = difference[..., 0] ** 2 + difference[..., 1] ** 2 + difference[..., 2] ** 2
    index = np.argmin(squared, axis=1)  # the first of equal minima
    return np.sqrt(squared[np.arange(len(queries)), index]), index


@pytest.mark.parametrize("count", [1, 2, 7, 300, 1000])
def test_kd_tree_finds_what_every_pair_does(count: int) -> None:
    rng = np.random.default_rng(count)
    points = rng.normal(size=(count, 3)) * [40.0, 60.0, 50.0] + [100.0, 0.0, 0.0]
    # queries inside the cloud, on its points, and far outside it
    queries = np.vstack(
        [
            rng.normal(size=(500, 3)) * [60.0, 90.0, 80.0] + [100.0, 0.0, 0.0],
            points[: min(count, 20)],
            rng.normal(size=(50, 3)) * 1000.0,
        ]
    )
    distance, index = KDTree.build(points).query(queries)
    expected_distance, expected_index = every_point(points, queries)
    np.testing.assert_array_equal(index, expected_index)
    np.testing.assert_array_equal(distance, expected_distance)


def test_kd_tree_ties_go_to_the_lowest_index() -> None:
    rng = np.random.default_rng(5)
    points = np.round(rng.random((400, 3)) * 6.0)  # many equal points and equal distances
    queries = np.round(rng.random((2000, 3)) * 8.0 - 1.0)
    distance, index = KDTree.build(points).query(queries)
    expected_distance, expected_index = every_point(points, queries)
    np.testing.assert_array_equal(distance, expected_distance)
    np.testing.assert_array_equal(index, expected_index)
    with pytest.raises(ValueError, match="at least one point"):
        KDTree.build(np.zeros((0, 3)))


@pytest.mark.parametrize("name", ["srgb", "rec2020", "dci-p3"])
def test_reference_halfspaces_in_numpy_are_qhulls_planes(name: str) -> None:
    from scipy.spatial import ConvexHull

    corners = reference_gamut_XYZ(name)
    planes = polytope_halfspaces(corners)
    assert len(planes) == 6  # one a face of the parallelepiped (qhull: one a triangle)
    np.testing.assert_allclose(np.linalg.norm(planes[:, :3], axis=1), 1.0, rtol=1e-12)
    assert np.all(corners @ planes[:, :3].T + planes[:, 3] <= 1e-12)
    for equation in ConvexHull(corners).equations:
        assert np.min(np.abs(planes - equation).max(axis=1)) < 1e-12


def test_a_lut_profile_imports_no_scipy(tmp_path: Path) -> None:
    # a few seconds: a lut fit and its inverse table in a fresh interpreter, to see its imports
    made = run_calib_in_process(
        "calibrate",
        "--no-calibration",
        "--patches",
        "40",
        "--settle",
        "0.05",
        "-o",
        "p.icc",
        cwd=tmp_path,
    )
    assert made.returncode == 0, made.stderr
    imported = packages_imported_by(
        [["profile", "p.ti3", "--model", "lut", "-o", "q.icc"]], tmp_path
    )
    assert "scipy" not in imported
    assert (tmp_path / "q.icc").stat().st_size > 0
