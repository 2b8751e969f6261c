"""Display models: curves, fits on known data, bad input, the registry, the contract."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

import calib.model
from calib.colorimetry import XYZ_to_Lab_relative, delta_E2000
from calib.errors import CalibError
from calib.model import (
    DISPLAY_MODEL_METHODS,
    MODEL_CHOICES,
    DisplayModel,
    FitWarning,
    fit_display_model,
    fit_function,
)
from calib.model.base import XYZPredictor
from calib.model.checks import is_additive, worst_mixing_error
from calib.model.curves import GOGCurve, PowerCurve, ShaperCurve, shaper_knots
from profiles.icc.profile import ICCProfile
from tests.helpers import TOLERANCE_FLOAT

SRGB_MATRIX = np.array(
    [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
)


def additive_display(gammas=(2.15, 2.22, 2.30), black=(0.18, 0.2, 0.3), white_Y=160.0):
    M = SRGB_MATRIX * white_Y

    def XYZ_cd_m2(RGB):
        return np.clip(RGB, 0, 1) ** np.asarray(gammas) @ M.T + np.asarray(black)

    return XYZ_cd_m2


def training_set(rng, count=60):
    return np.vstack([np.eye(3), np.ones((1, 3)), np.zeros((1, 3)), rng.random((count, 3))])


def truth_error(model, display, rng):
    RGB = rng.random((2000, 3))
    white = display(np.ones(3))
    Lab_m = XYZ_to_Lab_relative(model.XYZ_cd_m2(RGB), white)
    Lab_t = XYZ_to_Lab_relative(display(RGB), white)
    return delta_E2000(Lab_m, Lab_t)


class TestCurves:
    def test_power_curve_reference_values(self):
        curve = PowerCurve(2.2, 0.01)
        np.testing.assert_allclose(
            curve.evaluate([0.0, 0.5, 1.0]), [0.01, 0.01 + 0.99 * 0.5**2.2, 1]
        )

    def test_gog_toe_is_zero_below_the_offset(self):
        curve = GOGCurve(1.1, 2.4, 0.0)
        toe = (1.1 - 1.0) / 1.1
        assert curve.evaluate(toe * 0.9) == 0.0
        assert curve.evaluate(toe * 1.1) > 0.0
        assert curve.evaluate(1.0) == pytest.approx(1.0)

    def test_shaper_is_monotone_and_ends_at_one(self):
        knots = shaper_knots(12)
        curve = ShaperCurve(knots, tuple(np.linspace(1.2, 2.6, 12)), 0.002)
        x = np.linspace(0, 1, 5001)
        y = curve.evaluate(x)
        assert np.all(np.diff(y) > 0)
        assert y[0] == pytest.approx(0.002) and y[-1] == pytest.approx(1.0)

    def test_shaper_with_constant_slope_is_a_power_law(self):
        curve = ShaperCurve(shaper_knots(12), (2.2,) * 12, 0.0)
        x = np.linspace(0.001, 1, 101)
        np.testing.assert_allclose(curve.evaluate(x), x**2.2, rtol=TOLERANCE_FLOAT)

    def test_n_dimensional_evaluation(self):
        curve = GOGCurve(1.05, 2.3, 0.001)
        x = np.random.default_rng(0).random((4, 5, 6))
        assert curve.evaluate(x).shape == (4, 5, 6)
        np.testing.assert_allclose(curve.evaluate(x)[1, 2], curve.evaluate(x[1, 2]))

    def test_input_outside_unit_range_is_clipped(self):
        curve = PowerCurve(2.2)
        np.testing.assert_allclose(curve.evaluate([-0.5, 1.5]), [0.0, 1.0])


class TestFits:
    def test_gog_recovers_an_additive_display(self, rng):
        display = additive_display()
        RGB = training_set(rng)
        XYZ = display(RGB) * (1 + 0.001 * rng.standard_normal(RGB.shape))
        model = fit_display_model(RGB, XYZ, method="matrix-gog")
        dE = truth_error(model, display, rng)
        assert dE.mean() < 0.15 and dE.max() < 0.8
        np.testing.assert_allclose(model.black_XYZ_cd_m2, [0.18, 0.2, 0.3], atol=0.03)
        np.testing.assert_allclose(model.white_XYZ_cd_m2, display(np.ones(3)), rtol=0.005)

    def test_shaper_fits_a_curve_no_parametric_family_has(self, rng):
        def display(RGB):
            RGB = np.clip(RGB, 0, 1)
            T = 0.6 * RGB**2.6 + 0.4 * RGB**1.6  # not a GOG
            return T @ (SRGB_MATRIX * 120).T + 0.1

        RGB = training_set(rng, 120)
        XYZ = display(RGB)
        shaper = fit_display_model(RGB, XYZ, method="matrix-shaper")
        gamma = fit_display_model(RGB, XYZ, method="matrix-gamma")
        assert (
            truth_error(shaper, display, rng).mean() < 0.5 * truth_error(gamma, display, rng).mean()
        )

    def test_single_gamma_cannot_follow_different_channel_gammas(self, rng):
        display = additive_display(gammas=(1.9, 2.2, 2.6))
        RGB = training_set(rng)
        XYZ = display(RGB)
        one = truth_error(fit_display_model(RGB, XYZ, method="matrix-gamma"), display, rng)
        per_channel = truth_error(fit_display_model(RGB, XYZ, method="matrix-gog"), display, rng)
        assert one.mean() > 3 * per_channel.mean()

    def test_one_shared_curve_with_an_offset_on_a_sparse_chart_of_a_shared_curve_display(self):
        # BT.1886 on every channel (the simulated "wide"), a chart of 14 colours, as targen's 20
        from drivers.sim import SimulatedDisplay

        display = SimulatedDisplay("wide")
        rng = np.random.default_rng(5)
        RGB = np.vstack([np.ones((2, 3)), np.zeros((2, 3)), np.eye(3), rng.random((9, 3))])
        XYZ = display.XYZ_cd_m2(RGB) * (1 + rng.normal(0, 0.002, RGB.shape))
        shared = fit_display_model(RGB, XYZ, method="matrix-gog-shared")
        per_channel = fit_display_model(RGB, XYZ, method="matrix-gog")
        curve = shared.curves[0]
        assert all((c.gain, c.gamma) == (curve.gain, curve.gamma) for c in shared.curves)
        assert curve.gamma == pytest.approx(2.4, abs=0.1)  # BT.1886: γ 2.4, gain 1/(1 + b)
        assert curve.gain == pytest.approx(0.968, abs=0.02)

        def truth(model):
            return truth_error(model, display.XYZ_cd_m2, np.random.default_rng(1)).mean()

        assert truth(shared) < truth(per_channel) + 0.01  # four parameters fewer, no loss
        ips = SimulatedDisplay("ips")  # 2.15, 2.22, 2.30: one curve cannot follow
        ips_XYZ = ips.XYZ_cd_m2(RGB)
        one = fit_display_model(RGB, ips_XYZ, method="matrix-gog-shared")
        three = fit_display_model(RGB, ips_XYZ, method="matrix-gog")
        rng_truth = np.random.default_rng(1)
        assert truth_error(one, ips.XYZ_cd_m2, rng_truth).mean() > 2 * (
            truth_error(three, ips.XYZ_cd_m2, rng_truth).mean()
        )

    @pytest.mark.parametrize("method", list(DISPLAY_MODEL_METHODS))
    def test_every_model_is_finite_on_noisy_negative_dark_readings(self, method, rng):
        display = additive_display(black=(0.0, 0.0, 0.0))
        RGB = training_set(rng, 40)
        XYZ = display(RGB) + rng.normal(0, 0.05, RGB.shape)  # noise floor → negative darks
        model = fit_display_model(RGB, XYZ, method=method)
        prediction = model.XYZ_cd_m2(rng.random((100, 3)))
        assert np.all(np.isfinite(prediction))
        assert np.all(np.isfinite(model.matrix_cd_m2))

    def test_nan_reading_is_a_clear_error(self, rng):
        RGB = training_set(rng, 10)
        XYZ = additive_display()(RGB)
        XYZ[7, 1] = np.nan
        with pytest.raises(CalibError, match="reading 8 is not a finite number"):
            fit_display_model(RGB, XYZ, method="matrix-gog")

    def test_unknown_model_lists_the_valid_ones(self, rng):
        with pytest.raises(CalibError, match="matrix-shaper"):
            fit_display_model(np.zeros((5, 3)), np.zeros((5, 3)), method="lut-of-doom")

    def test_too_few_readings(self):
        with pytest.raises(CalibError, match="too few readings"):
            fit_display_model(np.eye(3), np.eye(3), method="matrix-gog")


def test_fast_lab_equals_colour_science(rng):
    from calib.colorimetry import XYZ_to_Lab_fast, XYZ_to_Lab_relative

    XYZ = np.vstack([rng.random((500, 3)) * [0.95, 1.0, 1.09], [[0, 0, 0], [1e-5, 1e-5, 1e-5]]])
    white = np.array([0.9505, 1.0, 1.089])
    np.testing.assert_allclose(
        XYZ_to_Lab_fast(XYZ, white), XYZ_to_Lab_relative(XYZ, white), atol=1e-9
    )


@pytest.mark.parametrize("preset, expected", [("wide", "matrix-gog-shared"), ("ips", "matrix-gog")])
def test_auto_takes_one_shared_curve_only_where_the_channels_share_it(preset, expected):
    from calib.verify import select_model
    from drivers.sim import SimulatedDisplay

    rng = np.random.default_rng(3)
    RGB = training_set(rng, 60)
    XYZ = SimulatedDisplay(preset).XYZ_cd_m2(RGB) * (1 + rng.normal(0, 0.002, RGB.shape))
    choice = select_model(RGB, XYZ)
    assert choice.method == expected, choice.reason


def test_the_report_lines_up_every_candidate_of_auto(rng):
    from calib.fit import fit_readings
    from calib.report import format_display_report

    display = additive_display()
    RGB = training_set(rng, 40)
    result = fit_readings(RGB, display(RGB))
    lines = [line for line in format_display_report(result.report).splitlines()]
    rows = [line for line in lines if "cross-validated ΔE2000 mean" in line]
    assert len(rows) == len(DISPLAY_MODEL_METHODS)
    assert len({row.index("cross-validated") for row in rows}) == 1, rows


# -- the contract and the registry ----------------------------------------------------


@pytest.fixture(scope="module")
def fitted_models():
    """One model of each method, fitted to 125 readings of a display whose channels add."""
    rng = np.random.default_rng(5)
    display = additive_display()
    RGB = training_set(rng, 120)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        return {
            method: fit_display_model(RGB, display(RGB), method=method)
            for method in DISPLAY_MODEL_METHODS
        }


@pytest.mark.parametrize("method", list(DISPLAY_MODEL_METHODS))
def test_every_fitted_model_meets_the_display_model_contract(fitted_models, method):
    model = fitted_models[method]
    lut = method.startswith("lut")
    expected = calib.model.LutDisplayModel if lut else calib.model.MatrixDisplayModel
    assert type(model) is expected
    assert isinstance(model, DisplayModel) and isinstance(model, XYZPredictor)
    assert model.method == method
    assert isinstance(model.parameter_count, int) and model.parameter_count > 0
    assert isinstance(model.notes, tuple) and all(isinstance(n, str) for n in model.notes)
    white, black = model.white_XYZ_cd_m2, model.black_XYZ_cd_m2
    assert white.shape == black.shape == (3,) and 0 <= black[1] < white[1]
    assert white[1] == pytest.approx(additive_display()(np.ones(3))[1], rel=0.02)
    assert model.matrix_cd_m2.shape == (3, 3)
    np.testing.assert_allclose(model.matrix_cd_m2.sum(axis=1), white, rtol=0.02)  # it adds
    RGB = np.random.default_rng(6).random((4, 5, 3))
    XYZ = model.XYZ_cd_m2(RGB.reshape(-1, 3))
    assert XYZ.shape == (20, 3) and np.all(np.isfinite(XYZ))
    np.testing.assert_allclose(model.XYZ_cd_m2(np.ones(3)), white)
    lines = model.describe_curves()
    assert len(lines) == 3 and all(isinstance(line, str) and line for line in lines)
    for version in (4, 2):
        profile = model.to_icc_profile(description="contract", version=version)
        assert isinstance(profile, ICCProfile) and profile.to_bytes()


def test_matrix_models_take_any_leading_shape(fitted_models):
    model = fitted_models["matrix-shaper"]
    RGB = np.random.default_rng(7).random((4, 5, 3))
    np.testing.assert_allclose(
        model.XYZ_cd_m2(RGB).reshape(-1, 3), model.XYZ_cd_m2(RGB.reshape(-1, 3))
    )


def test_the_registry_names_every_method_lazily():
    assert MODEL_CHOICES == ("auto", *DISPLAY_MODEL_METHODS)
    assert all(
        isinstance(target, str) and ":" in target for target in DISPLAY_MODEL_METHODS.values()
    )
    for method in DISPLAY_MODEL_METHODS:
        assert callable(fit_function(method))
    with pytest.raises(CalibError, match="choose one of matrix-gamma"):
        fit_function("auto")
    from calib.model.lut import LutDisplayModel
    from calib.model.matrix import MatrixDisplayModel

    assert calib.model.LutDisplayModel is LutDisplayModel
    assert calib.model.MatrixDisplayModel is MatrixDisplayModel
    with pytest.raises(AttributeError):
        calib.model.NoSuchModel  # noqa: B018


def test_importing_the_registry_imports_no_numerics():
    code = (
        "import sys, calib.model; "
        "print(sorted(m for m in ('numpy', 'scipy', 'colour') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_one_additivity_rule_over_white_and_the_secondaries():
    RGB = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    XYZ = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0, 0.98, 0.98]])
    assert worst_mixing_error(RGB, XYZ) == pytest.approx(0.02 / 0.98)
    assert is_additive(RGB, XYZ)
    XYZ[5] = [0, 0.9, 0.9]  # cyan 10 % short of green + blue, white still adds
    assert worst_mixing_error(RGB, XYZ) == pytest.approx(0.1 / 0.9)
    assert not is_additive(RGB, XYZ)
    assert worst_mixing_error(RGB[1:], XYZ[1:]) is None  # no black: cannot tell
    assert is_additive(RGB[1:], XYZ[1:]) and not is_additive(RGB[1:], XYZ[1:], unknown=False)


def test_the_non_additive_warning_names_the_worst_mix():
    from calib.model.checks import NonAdditiveWarning, check_readings

    RGB = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    XYZ = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0, 0.9, 0.9]])
    with pytest.warns(NonAdditiveWarning, match=r"cyan \(green \+ blue\) differs from the sum"):
        check_readings(RGB, XYZ)
    XYZ[4] = [0.5, 0.5, 0.5]  # white now the worst, as on the simulated WOLED
    with pytest.warns(NonAdditiveWarning, match="white differs from the sum of the primaries by"):
        check_readings(RGB, XYZ)
