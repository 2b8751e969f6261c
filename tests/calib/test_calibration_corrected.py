"""The model corrected along the grey axis by the greys read (calib.calibration.corrected)."""

from __future__ import annotations

import numpy as np
import pytest

from calib.calibration.corrected import grey_corrected
from calib.calibration.run import CHARACTERISATION_RGB, CURVE_MODEL
from calib.model import fit_display_model
from drivers.sim.display import SimulatedDisplay

# 8-bit code values, as the calibration sends them (the panel shows 8-bit codes)
LEVELS = (
    np.round(np.array([0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1]) * 255) / 255
)
BETWEEN = np.round(np.array([0.125, 0.35, 0.55, 0.85, 0.95]) * 255) / 255


def _greys(v: np.ndarray) -> np.ndarray:
    return np.repeat(np.asarray(v)[:, None], 3, axis=1)


def _share_error(model, display: SimulatedDisplay, v: np.ndarray) -> np.ndarray:
    """The largest |model − truth| per grey, as a share of the truth's Y."""
    truth = display.XYZ_cd_m2(_greys(v))
    return np.max(np.abs(model.XYZ_cd_m2(_greys(v)) - truth), axis=1) / truth[:, 1]


@pytest.mark.parametrize("preset", ["woled", "crosstalk", "ips"])
def test_the_greys_read_correct_the_model_between_them_too(preset: str) -> None:
    display = SimulatedDisplay(preset)
    XYZ = display.XYZ_cd_m2(CHARACTERISATION_RGB)
    base = fit_display_model(CHARACTERISATION_RGB, XYZ, method=CURVE_MODEL)
    read = np.vstack([CHARACTERISATION_RGB, _greys(LEVELS)])
    corrected = grey_corrected(base, read, display.XYZ_cd_m2(read))
    at = np.concatenate([LEVELS, BETWEEN])
    before, after = _share_error(base, display, at), _share_error(corrected, display, at)
    bright = at >= 0.14  # (a WOLED's darkest greys keep some of the model's black error)
    assert np.max(after[: len(LEVELS)][bright[: len(LEVELS)]]) < 0.03  # at the greys read
    assert np.max(after[bright]) < 0.03  # and between them
    assert np.all(after <= np.maximum(before, 0.005))  # never worse than the model alone
    if preset == "woled":  # its white sub-pixel: greys far brighter than the model says
        assert np.max(before) > 0.2
        white = corrected.white_XYZ_cd_m2[1] / display.XYZ_cd_m2(np.ones(3))[1]
        assert white == pytest.approx(1.0, abs=0.03)  # (measured 1.024: the edge of the axis)


def test_noisy_readings_are_averaged_not_followed() -> None:
    display = SimulatedDisplay("ips")
    rng = np.random.default_rng(7)
    base_XYZ = display.XYZ_cd_m2(CHARACTERISATION_RGB)
    base = fit_display_model(CHARACTERISATION_RGB, base_XYZ, method=CURVE_MODEL)
    read = np.vstack([_greys(LEVELS)] * 3)
    truth = display.XYZ_cd_m2(read)
    noisy = truth * (1.0 + 0.002 * rng.standard_normal(truth.shape))
    corrected = grey_corrected(base, read, noisy)
    single = np.abs(noisy - truth) / truth[:, 1:2]
    model = np.abs(corrected.XYZ_cd_m2(read) - truth) / truth[:, 1:2]
    assert np.mean(model) < 0.6 * np.mean(single)


def test_black_alone_leaves_the_model_as_it_is() -> None:
    display = SimulatedDisplay("ips")
    XYZ = display.XYZ_cd_m2(CHARACTERISATION_RGB)
    base = fit_display_model(CHARACTERISATION_RGB, XYZ, method=CURVE_MODEL)
    corrected = grey_corrected(base, np.zeros((1, 3)), XYZ[1:2])
    RGB = np.random.default_rng(1).random((20, 3))
    assert corrected.XYZ_cd_m2(RGB) == pytest.approx(base.XYZ_cd_m2(RGB))
