"""The lut inverse: its damped Gauss-Newton step in closed form, its seeds' bounded search."""

from __future__ import annotations

import numpy as np

from calib.model.lut.inverse import _damped_step


def test_the_closed_form_step_solves_the_damped_normal_equations() -> None:
    rng = np.random.default_rng(3)
    J = rng.normal(size=(500, 3, 3)) * rng.uniform(0.01, 100.0, size=(500, 1, 3))
    r = rng.normal(size=(500, 3))
    damping = 10.0 ** rng.uniform(-4.0, 6.0, size=500)
    JtJ = np.einsum("nij,nik->njk", J, J)
    diagonal = np.einsum("nii->ni", JtJ)
    system = JtJ + (damping[:, None] * diagonal + 1e-12)[:, :, None] * np.eye(3)
    expected = -np.linalg.solve(system, np.einsum("nij,ni->nj", J, r)[:, :, None])[:, :, 0]
    step = _damped_step(J, r, damping)
    assert step.shape == (500, 3)
    np.testing.assert_allclose(step, expected, rtol=1e-8, atol=1e-12 * np.abs(expected).max())


def test_a_bounded_query_finds_exactly_the_points_nearer_than_the_bound() -> None:
    from calib.model.lut.nearest import KDTree

    rng = np.random.default_rng(5)
    points = rng.normal(size=(700, 3)) * [30.0, 20.0, 10.0]
    queries = rng.normal(size=(3000, 3)) * [35.0, 25.0, 15.0]
    squared = np.sum((queries[:, None, :] - points[None, :, :]) ** 2, axis=-1)
    nearest_squared = squared.min(axis=1)
    bound = np.sqrt(nearest_squared) * rng.uniform(0.5, 1.5, size=len(queries))
    distance, index = KDTree.build(points).query(queries, bound=bound)
    inside = nearest_squared < bound**2
    assert 0.2 < inside.mean() < 0.8  # both cases are tried
    np.testing.assert_array_equal(index[inside], squared[inside].argmin(axis=1))
    np.testing.assert_allclose(distance[inside], np.sqrt(nearest_squared[inside]), rtol=1e-12)
    assert np.all(index[~inside] == len(points))
    np.testing.assert_allclose(distance[~inside], bound[~inside], rtol=1e-15)
    # without a bound, the plain nearest
    plain_distance, plain_index = KDTree.build(points).query(queries)
    np.testing.assert_array_equal(plain_index, squared.argmin(axis=1))
