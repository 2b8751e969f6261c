"""The linear-toe (``para``) curves as a profile stores them rise everywhere (issue 11).

Each parameter rounded to s15Fixed16 on its own, the fitted curve of the simulated
``crosstalk`` display (a toe at its lowest bound, d ≈ 0.001, a line of slope 1e-4) fell
at the toe: codes 66-68 gave the colour of lower codes and ``calib lookup``'s round trip
missed by up to 5.2 codes there. The stored curve is checked over every 16-bit code, and
the round trip through a fitted v4 profile at the codes around the toe.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from calib.model.curves import LinearToeCurve
from profiles.icc import ParametricCurve
from profiles.icc.types import read_para, write_para
from tests.helpers import simulated_round_trip_readings

#: Every 16-bit code on [0, 1].
CODES = np.arange(65536) / 65535.0
#: ``matrix-para``'s red curve fitted to ``crosstalk``'s 273 readings (seed 0), before.
CROSSTALK_RED = LinearToeCurve(1.0, 2.3300423238600394, 0.0010001553906640972, 2.4715213596369e-4)


def stored(curve: ParametricCurve) -> ParametricCurve:
    """Return the curve as a profile holds it (written and read back)."""
    return read_para(write_para(curve))


def test_the_stored_crosstalk_curve_rises_at_its_toe():
    icc = CROSSTALK_RED.to_icc()
    assert stored(icc).params == icc.params
    assert np.diff(stored(icc).evaluate(CODES)).min() > 0.0
    # the parameters of the model's own curve, rounded each on its own, fall there
    c = CROSSTALK_RED.black_share
    scale = (1.0 - c) ** (1.0 / CROSSTALK_RED.gamma)
    g, a, d = CROSSTALK_RED.gamma, CROSSTALK_RED.gain * scale, CROSSTALK_RED.toe
    rounded = stored(ParametricCurve(4, (g, a, 0.0, CROSSTALK_RED.toe_slope * (1 - c), d, c, c)))
    assert np.diff(rounded.evaluate(CODES)).min() < 0.0


@pytest.mark.parametrize("seed", range(4))
def test_stored_linear_toe_curves_rise_and_stay_within_a_code_of_the_curve(seed):
    rng = np.random.default_rng(seed)
    for _ in range(25):
        curve = LinearToeCurve(
            rng.uniform(0.5, 1.0),
            rng.uniform(1.2, 3.5),
            float(np.exp(rng.uniform(np.log(1e-3), np.log(0.25)))),
            float(rng.choice([0.0, rng.uniform(0.0, 0.01)])),
        )
        values = stored(curve.to_icc()).evaluate(CODES)
        assert np.diff(values).min() >= 0.0, curve
        # each code's value is the curve's within a code of it (the toe's place is
        # stored to a code), to the precision of the parameters (a step of 1.5e-5)
        exact = curve.evaluate(CODES)
        below = np.concatenate([exact[:1], exact[:-1]])
        above = np.concatenate([exact[1:], exact[-1:]])
        assert np.all(values >= below - 1e-5) and np.all(values <= above + 1e-5), curve


@pytest.fixture(scope="module")
def crosstalk_readings() -> tuple[np.ndarray, np.ndarray]:
    """Readings of the simulated ``crosstalk`` display, as bench/lookup_round_trip.py takes them."""
    return simulated_round_trip_readings("crosstalk")


@pytest.mark.parametrize("method", ["matrix-para", "matrix-para-shared"])
def test_a_fitted_para_profile_round_trips_the_codes_around_its_toe(
    method, tmp_path, crosstalk_readings
):
    from calib.lookup import read_lookup
    from calib.model import fit_display_model
    from profiles.icc import write_profile

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fit_display_model(*crosstalk_readings, method=method)
    if method == "matrix-para":
        # its toes are at their lowest bound, near code 66, where the stored curve fell
        # (its v4 profile gave code 67 back as 63.7)
        assert all(curve.toe < 1.1e-3 for curve in model.curves)
    for curve in model.curves:
        assert np.diff(curve.evaluate(CODES)).min() >= 0.0
        assert np.diff(stored(curve.to_icc()).evaluate(CODES)).min() > 0.0
    path = write_profile(model.to_icc_profile(description=method, version=4), tmp_path / "p.icc")
    lookup = read_lookup(str(path))
    codes = np.arange(60, 71)
    RGB = np.zeros((3 * len(codes) + len(codes), 3))
    for channel in range(3):
        RGB[channel * len(codes) : (channel + 1) * len(codes), channel] = codes
    RGB[3 * len(codes) :] = codes[:, None]
    RGB /= 65535.0
    back, outside = lookup.colour.PCS_to_RGB(lookup.colour.RGB_to_PCS(RGB))
    assert not outside.any()
    off = np.abs(np.clip(back, 0, 1) - RGB) * 65535.0
    assert off.max() <= 1.0, (off.max(), RGB[np.argmax(off.max(axis=1))] * 65535)
