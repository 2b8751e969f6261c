"""Where the matrix models fail or are ill-posed: no NaN, no crash, a named warning.

And ``auto`` falls back to a model that holds. Property test: any finite
input gives a finite, monotone model or a clear :class:`CalibError`.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from calib.errors import CalibError
from calib.fit import fit_readings
from calib.model import DISPLAY_MODEL_METHODS, fit_display_model
from calib.model.checks import (
    IllConditionedWarning,
    MissingPatchWarning,
    NegativeReadingWarning,
    NonAdditiveWarning,
    NonMonotoneWarning,
)
from calib.verify import select_model
from drivers.sim import SimulatedDisplay

MATRIX_METHODS = [m for m in DISPLAY_MODEL_METHODS if m.startswith("matrix")]
M_SRGB = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])


def chart(rng, count=50):
    ramps = np.vstack([np.eye(3) * level for level in (0.25, 0.5, 0.75)])
    return np.vstack([np.ones((1, 3)), np.zeros((1, 3)), np.eye(3), ramps, rng.random((count, 3))])


def assert_sound(model):
    assert np.all(np.isfinite(model.matrix_cd_m2))
    x = np.linspace(0, 1, 1001)
    for curve in model.curves:
        y = curve.evaluate(x)
        assert np.all(np.isfinite(y)) and np.all(np.diff(y) >= -1e-12)
    assert np.all(np.isfinite(model.XYZ_cd_m2(np.random.default_rng(0).random((50, 3)))))


def warning_names(report):
    return " ".join(report.warnings)


def test_one_gamma_on_a_display_with_a_black_offset_loses_to_gog(rng):
    def display(RGB):  # BT.1886-like: the black offset is in the input
        return (0.95 * np.clip(RGB, 0, 1) + 0.05) ** 2.4 @ (M_SRGB * 150).T

    RGB = chart(rng)
    result = fit_readings(RGB, display(RGB))
    candidates = result.report.to_json()["model_choice"]["candidates_cv_dE2000"]
    assert candidates["matrix-gamma"]["mean"] > 2 * candidates["matrix-gog"]["mean"]
    assert result.report.to_json()["model"] != "matrix-gamma"
    assert_sound(result.model)


@pytest.mark.parametrize("method", MATRIX_METHODS)
def test_a_matrix_on_woled_warns_and_stays_finite(rng, method):
    display = SimulatedDisplay("woled")
    RGB = chart(rng)
    with pytest.warns(NonAdditiveWarning, match="sum of the primaries"):
        result = fit_readings(RGB, display.XYZ_cd_m2(RGB), model=method)
    assert "NonAdditiveWarning" in warning_names(result.report)
    assert_sound(result.model)


def test_noise_dominated_near_black_and_negative_readings(rng):
    RGB = chart(rng)
    RGB[10:30] *= 0.02  # a cluster of near-black patches
    XYZ = np.clip(RGB, 0, 1) ** 2.2 @ (M_SRGB * 100).T + rng.normal(0, 0.05, RGB.shape)
    with pytest.warns(NegativeReadingWarning):
        result = fit_readings(RGB, XYZ)
    assert_sound(result.model)
    assert np.isfinite(result.report.heldout_dE2000["mean"])


def test_a_clipped_channel(rng):
    def display(RGB):
        drive = np.clip(RGB, 0, 1) ** 2.2
        drive[:, 0] = np.minimum(drive[:, 0], 0.7**2.2)  # red saturates at 70 % drive
        return drive @ (M_SRGB * 100).T + 0.1

    RGB = chart(rng)
    for method in MATRIX_METHODS:
        assert_sound(fit_display_model(RGB, display(RGB), method=method))


def test_a_non_monotone_ramp_warns_and_the_curve_stays_monotone(rng):
    RGB = chart(rng)
    XYZ = np.clip(RGB, 0, 1) ** 2.2 @ (M_SRGB * 100).T + 0.1
    red_75 = np.flatnonzero(np.all(np.isclose(RGB, [0.75, 0, 0]), axis=1))[0]
    XYZ[red_75] *= 0.3  # a glitch: the 75 % red reads darker than the 50 % red
    with pytest.warns(NonMonotoneWarning, match="red ramp"):
        result = fit_readings(RGB, XYZ, model="matrix-shaper")
    assert_sound(result.model)


def test_nearly_collinear_primaries(rng):
    M = np.array([[0.40, 0.39, 0.18], [0.21, 0.20, 0.07], [0.02, 0.021, 0.95]]) * 100
    RGB = chart(rng)
    XYZ = np.clip(RGB, 0, 1) ** 2.2 @ M.T + 0.05
    with pytest.warns(IllConditionedWarning):
        result = fit_readings(RGB, XYZ)
    assert_sound(result.model)


def test_duplicated_and_missing_patches(rng):
    RGB = rng.random((40, 3)) * 0.9 + 0.05  # no black or primaries at all
    RGB = np.vstack([np.ones((1, 3)), RGB, RGB])  # the white, then every patch twice
    XYZ = np.clip(RGB, 0, 1) ** 2.2 @ (M_SRGB * 100).T + 0.1
    with pytest.warns(MissingPatchWarning, match="black, red, green, blue"):
        result = fit_readings(RGB, XYZ)
    assert_sound(result.model)
    with pytest.raises(CalibError, match="no white patch"):  # tests/calib/test_fit_bounds.py
        fit_readings(RGB[1:], XYZ[1:])


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
@given(
    RGB=arrays(np.float64, (12, 3), elements=st.floats(0, 1)),
    XYZ=arrays(np.float64, (12, 3), elements=st.floats(-5, 500)),
    method=st.sampled_from(MATRIX_METHODS),
)
def test_any_finite_input_gives_a_finite_monotone_model_or_a_clear_error(RGB, XYZ, method):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            model = fit_display_model(RGB, XYZ, method=method)
        except CalibError as exc:
            assert str(exc)
            return
    assert_sound(model)


def test_auto_on_a_chart_too_small_to_cross_validate_takes_gog(rng):
    # as a 16-patch targen chart: 4 white, 4 black, the primaries and 5 mixes
    RGB = np.vstack([np.ones((4, 3)), np.zeros((4, 3)), np.eye(3), rng.random((5, 3))])
    XYZ = SimulatedDisplay("ips").XYZ_cd_m2(RGB)
    choice = select_model(RGB, XYZ)
    assert choice.method == "matrix-gog"
    assert choice.reason.startswith("only 5 patches to cross-validate (fewer than 8)")
    more = np.vstack([RGB, rng.random((10, 3))])  # 15 to score: cross-validation decides
    assert not select_model(more, SimulatedDisplay("ips").XYZ_cd_m2(more)).reason.startswith("only")


def test_auto_on_a_tiny_chart_takes_one_shared_curve_where_the_channels_share_it(rng):
    RGB = np.vstack([np.ones((4, 3)), np.zeros((4, 3)), np.eye(3), rng.random((5, 3))])
    for preset, expected, why in (
        ("wide", "matrix-gog-shared", "one shared curve fits the readings nearly as well"),
        ("ips", "matrix-gog", "three curves fit the readings much better than one"),
    ):
        display = SimulatedDisplay(preset)
        XYZ = display.XYZ_cd_m2(RGB) * (1 + rng.normal(0, 0.002, RGB.shape))
        choice = select_model(RGB, XYZ)
        assert choice.method == expected and why in choice.reason, choice.reason


def test_auto_on_a_tiny_chart_of_a_display_whose_channels_do_not_add_takes_the_lut(rng):
    # the same 16-patch shape, with the secondaries: the mixes say the matrix cannot hold
    mixes = np.vstack([[0.0, 1.0, 1.0], [1.0, 1.0, 0.0], rng.random((3, 3))])
    RGB = np.vstack([np.ones((4, 3)), np.zeros((4, 3)), np.eye(3), mixes])
    XYZ = SimulatedDisplay("woled").XYZ_cd_m2(RGB)
    choice = select_model(RGB, XYZ)
    assert choice.method == "lut"
    assert "takes lut, as the mixes differ from the sum of their parts by up to" in choice.reason
