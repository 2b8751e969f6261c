"""The lut inverse's damped Gauss-Newton step in closed form equals a linear solve."""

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
