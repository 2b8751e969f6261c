"""What makes ``auto`` fast keeps its results: the matrix fits' analytic Jacobians against
finite differences, folds started from the fit to every patch, fits made once.

Each family's Jacobian (the chain through CIELAB, M, the black shares, the curve
parameters, the interaction terms and the priors) is compared with central differences of
its own residuals, at points away from the optimum where every term matters; the fits
with it are compared with fits by finite differences (what the fit used before).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from calib.errors import FitWarning
from calib.model import fit_display_model, matrix
from calib.model.matrix import _fit, _start, fit_matrix_gog, remembered_fits
from calib.model.matrix_families import (
    gamma_family,
    gog_family,
    para_family,
    shaper_family,
    tangent_toe,
    tangent_toe_derivatives,
)
from calib.model.matrix_objective import fit_objective
from calib.patches import make_patch_set
from calib.verify import anchor_mask, cross_validate, model_delta_E, select_model
from drivers.sim import SimulatedDisplay

FAMILIES = {
    "matrix-gamma": lambda: gamma_family(),
    "matrix-gog": lambda: gog_family(),
    "matrix-gog-shared": lambda: gog_family(shared=True),
    "matrix-para": lambda: para_family(),
    "matrix-para-shared": lambda: para_family(shared=True),
    "matrix-shaper": lambda: shaper_family(12, 0.5),
}
#: (family, interaction terms): every family alone, and the two the lut bases use with them.
CASES = [(name, 0) for name in FAMILIES] + [("matrix-shaper", 4), ("matrix-para", 4)]


def readings(preset: str) -> tuple[np.ndarray, np.ndarray]:
    """A chart with black, the primaries, white, a red ramp (codes near black) and Sobol."""
    ramp = np.linspace(0.0, 1.0, 17)[:, None] * np.array([1.0, 0.0, 0.0])
    RGB = np.vstack([np.eye(3), np.ones((1, 3)), ramp, make_patch_set("space-filling", 80)])
    return RGB, SimulatedDisplay(preset).XYZ_cd_m2(RGB)


def parameters(model: object) -> np.ndarray:
    found = getattr(model, "fit_parameters", None)
    assert found is not None, "the model keeps its fit's parameters"
    return np.asarray(found)


def central_differences(function, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
    columns = []
    for i in range(len(x)):
        h = step * max(1.0, abs(x[i]))
        up, down = x.copy(), x.copy()
        up[i] += h
        down[i] -= h
        columns.append((function(up) - function(down)) / (2 * h))
    return np.stack(columns, axis=1)


@pytest.mark.parametrize("preset", ["ips", "crosstalk"])
@pytest.mark.parametrize(("name", "K"), CASES)
def test_the_analytic_jacobian_is_the_finite_difference_one(name, K, preset):
    family = FAMILIES[name]()
    RGB, XYZ = readings(preset)
    objective, XYZ_n, _ = fit_objective(family, RGB, XYZ, None, K)
    x0, lower, upper = _start(family, objective.RGB, XYZ_n, K)
    rng = np.random.default_rng(3)
    x = x0 + rng.normal(0.0, 0.03, x0.shape) * np.maximum(np.abs(x0), 0.1)
    x = np.clip(x, lower + 1e-3, upper - 1e-3)
    assert objective.has_jacobian
    analytic = objective.jacobian(x)
    numeric = central_differences(objective.residuals, x)
    assert analytic.shape == numeric.shape == (len(objective.residuals(x)), len(x))
    assert np.abs(analytic - numeric).max() <= 1e-5 * np.abs(numeric).max()
    # every parameter moves some residual (a column left at zero would pass the above)
    assert np.all(np.abs(analytic).max(axis=0) > 0)


def test_the_toe_priors_derivative_vanishes_only_where_it_is_clipped():
    gain = np.array([0.95, 0.9, 0.999999, 0.5])
    gamma = np.array([2.4, 2.2, 2.2, 1.05])
    d_gain, d_gamma = tangent_toe_derivatives(gain, gamma)
    h = 1e-7
    numeric_gain = (tangent_toe(gain + h, gamma) - tangent_toe(gain - h, gamma)) / (2 * h)
    numeric_gamma = (tangent_toe(gain, gamma + h) - tangent_toe(gain, gamma - h)) / (2 * h)
    np.testing.assert_allclose(d_gain, numeric_gain, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(d_gamma, numeric_gamma, rtol=1e-5, atol=1e-6)
    assert d_gain[0] != 0.0 and d_gain[2] == 0.0 and d_gain[3] == 0.0  # inside, below, above


@pytest.mark.parametrize(("name", "K"), CASES)
def test_the_fit_with_the_jacobian_is_the_fit_by_finite_differences(name, K, monkeypatch):
    RGB, XYZ = readings("crosstalk")
    noise = np.random.default_rng(5).normal(0.0, 0.003, XYZ.shape) * XYZ
    XYZ = XYZ + noise
    analytic, N_analytic = _fit(FAMILIES[name](), RGB, XYZ, None, interactions=bool(K))
    monkeypatch.setattr(
        "calib.model.matrix_objective.Objective.has_jacobian", property(lambda self: False)
    )
    numeric, N_numeric = _fit(FAMILIES[name](), RGB, XYZ, None, interactions=bool(K))
    test = make_patch_set("space-filling", 200)
    # the two optima predict the same colours (to well under what anyone sees)
    assert (
        model_delta_E(analytic, test, numeric.XYZ_cd_m2(test), numeric.white_XYZ_cd_m2).max() < 0.01
    )
    assert np.abs(N_analytic - N_numeric).max() < 1e-3


@pytest.mark.parametrize("method", ["matrix-para", "matrix-shaper", "lut"])
def test_a_fold_started_from_the_full_fit_reaches_the_cold_starts_optimum(method):
    RGB, XYZ = readings("crosstalk")
    white = XYZ[3]
    train = np.ones(len(RGB), dtype=bool)
    train[np.arange(25, len(RGB), 5)] = False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = fit_display_model(RGB, XYZ, method=method, white_XYZ_cd_m2=white)
        cold = fit_display_model(RGB[train], XYZ[train], method=method, white_XYZ_cd_m2=white)
        warm = fit_display_model(
            RGB[train],
            XYZ[train],
            method=method,
            white_XYZ_cd_m2=white,
            initial_parameters=parameters(full),
        )
    held = RGB[~train]
    assert not np.array_equal(parameters(warm), parameters(full))  # it was refitted
    assert model_delta_E(warm, held, cold.XYZ_cd_m2(held), cold.white_XYZ_cd_m2).max() < 0.02


def test_unusable_initial_parameters_are_ignored():
    RGB, XYZ = readings("ips")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cold = fit_display_model(RGB, XYZ, method="matrix-gog")
        for initial in (np.zeros(5), np.full(18, np.nan)):
            again = fit_display_model(RGB, XYZ, method="matrix-gog", initial_parameters=initial)
            np.testing.assert_array_equal(parameters(again), parameters(cold))


def test_cross_validation_given_the_full_fit_matches_the_one_it_makes():
    RGB, XYZ = readings("crosstalk")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = fit_display_model(RGB, XYZ, method="matrix-gog", white_XYZ_cd_m2=XYZ[3])
        given = cross_validate(RGB, XYZ, method="matrix-gog", full_fit=full)
    made = cross_validate(RGB, XYZ, method="matrix-gog")
    np.testing.assert_array_equal(given, made)
    assert len(made) == int(np.sum(~anchor_mask(RGB))) and np.all(np.isfinite(made))


def test_remembered_fits_fit_once_and_warn_again(monkeypatch):
    calls = []
    real = matrix._fit_once

    def counting(*args, **kwargs):
        calls.append(args[0].method)
        warnings.warn("the fit did not converge", FitWarning, stacklevel=2)
        return real(*args, **kwargs)

    monkeypatch.setattr(matrix, "_fit_once", counting)
    RGB, XYZ = readings("ips")
    with remembered_fits():
        with pytest.warns(FitWarning, match="did not converge"):
            first = fit_matrix_gog(RGB, XYZ)
        with pytest.warns(FitWarning, match="did not converge"):
            again = fit_matrix_gog(RGB, XYZ)
        with pytest.warns(FitWarning):
            other = fit_matrix_gog(RGB, XYZ * 1.01)
    assert again is first and other is not first and len(calls) == 2
    with pytest.warns(FitWarning):
        outside = fit_matrix_gog(RGB, XYZ)
    assert outside is not first and len(calls) == 3


def test_auto_fits_the_lut_base_of_an_additive_display_with_matrix_shapers_fits(monkeypatch):
    calls = []
    real = matrix._fit_once

    def counting(*args, **kwargs):
        calls.append(args[0].method)
        return real(*args, **kwargs)

    monkeypatch.setattr(matrix, "_fit_once", counting)
    RGB, XYZ = readings("ips")  # additive: the lut's base is a matrix-shaper
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        choice = select_model(RGB, XYZ, candidates=("matrix-shaper", "lut"))
    assert calls == ["matrix-shaper"] * 6  # the fit to every patch and 5 folds, once each
    assert set(choice.fits) == {"matrix-shaper", "lut"}
    assert getattr(choice.fits["lut"], "shaper", None) is choice.fits["matrix-shaper"]
