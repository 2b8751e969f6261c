"""The numpy trust-region reflective solver (calib/model/solve.py) against scipy's.

Every matrix family, alone and with the lut bases' interaction terms, is solved from
the fit's own starting point by both; they take the same steps, so they stop at the same
optimum (parameters, cost, the colours it predicts) after the same evaluations.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares as scipy_least_squares

from calib.model.matrix import _start
from calib.model.matrix_objective import fit_objective
from calib.model.solve import least_squares
from tests.calib.test_model_jacobian import CASES, FAMILIES, readings


def problem(name: str, K: int, preset: str):
    family = FAMILIES[name]()
    RGB, XYZ = readings(preset)
    XYZ = XYZ * (1 + np.random.default_rng(3).normal(0.0, 0.003, XYZ.shape))
    objective, XYZ_n, _ = fit_objective(family, RGB, XYZ, None, K)
    x0, lower, upper = _start(family, objective.RGB, XYZ_n, K)
    return objective, x0, lower, upper


@pytest.mark.parametrize("preset", ["ips", "crosstalk"])
@pytest.mark.parametrize(("name", "K"), CASES)
def test_every_family_reaches_scipys_optimum(name, K, preset):
    objective, x0, lower, upper = problem(name, K, preset)
    ours = least_squares(objective.residuals, x0, lower, upper, objective.jacobian, max_nfev=300)
    theirs = scipy_least_squares(
        objective.residuals,
        x0,
        jac=objective.jacobian,
        bounds=(lower, upper),
        method="trf",
        x_scale="jac",
        max_nfev=300,
    )
    assert ours.success and theirs.success
    assert ours.status == theirs.status
    assert ours.nfev == theirs.nfev
    assert abs(ours.cost - theirs.cost) <= 1e-9 * theirs.cost
    np.testing.assert_allclose(ours.x, theirs.x, rtol=1e-6, atol=1e-9)
    # the same colours: residuals are CIELAB differences
    assert np.abs(ours.fun - theirs.fun).max() < 1e-6
    assert np.all((ours.x >= lower) & (ours.x <= upper))


def test_forward_differences_reach_scipys_2_point_optimum():
    objective, x0, lower, upper = problem("matrix-gog", 0, "ips")
    ours = least_squares(objective.residuals, x0, lower, upper, None, max_nfev=300)
    theirs = scipy_least_squares(
        objective.residuals,
        x0,
        bounds=(lower, upper),
        method="trf",
        x_scale="jac",
        max_nfev=300,
    )
    assert ours.success and theirs.success
    assert abs(ours.cost - theirs.cost) <= 1e-6 * theirs.cost
    assert np.abs(ours.fun - theirs.fun).max() < 1e-4


def test_an_active_bound_is_held_as_scipy_holds_it():
    # min (x0 - 2)^2 + (x1 + 1)^2 + (x0 x1)^2 with x1 >= 0: the optimum is on x1's bound
    def residuals(x):
        return np.array([x[0] - 2.0, x[1] + 1.0, x[0] * x[1]])

    def jacobian(x):
        return np.array([[1.0, 0.0], [0.0, 1.0], [x[1], x[0]]])

    lower, upper = np.array([-np.inf, 0.0]), np.array([np.inf, 5.0])
    ours = least_squares(residuals, np.array([0.5, 3.0]), lower, upper, jacobian)
    theirs = scipy_least_squares(
        residuals, [0.5, 3.0], jac=jacobian, bounds=(lower, upper), x_scale="jac"
    )
    np.testing.assert_allclose(ours.x, theirs.x, rtol=1e-9, atol=1e-12)
    assert ours.x[0] == pytest.approx(2.0, abs=1e-6) and ours.x[1] < 1e-6


def test_the_evaluation_budget_stops_the_fit_with_status_0():
    objective, x0, lower, upper = problem("matrix-shaper", 4, "crosstalk")
    ours = least_squares(objective.residuals, x0, lower, upper, objective.jacobian, max_nfev=3)
    assert ours.status == 0 and not ours.success and ours.nfev == 3
    assert "maximum number of function evaluations" in ours.message


def test_a_start_outside_the_bounds_or_with_non_finite_residuals_is_refused():
    with pytest.raises(ValueError, match="outside the bounds"):
        least_squares(lambda x: x, np.array([-1.0]), np.array([0.0]), np.array([1.0]))
    with pytest.raises(ValueError, match="not finite"):
        least_squares(
            lambda x: np.array([np.nan]), np.array([0.5]), np.array([0.0]), np.array([1.0])
        )
