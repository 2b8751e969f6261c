"""The linear-toe tone curves (IEC 61966-2-1 shape) and the ``matrix-para`` models.

The curve against the sRGB formula, its ICC ``para`` against itself, the fit recovering
a simulated sRGB-shaped display's parameters from a small chart, and the written profile
as LittleCMS evaluates it against the model.
"""

from __future__ import annotations

import numpy as np
import pytest

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_relative, delta_E2000
from calib.model import fit_display_model
from calib.model.curves import LinearToeCurve
from calib.model.matrix_families import tangent_toe
from profiles import lcms
from profiles.icc import ParametricCurve, read_profile
from profiles.icc.types import read_para, write_para

SRGB = LinearToeCurve(1 / 1.055, 2.4, 0.04045)
M_SRGB_CD_M2 = 200.0 * np.array(
    [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
)


def srgb_formula(V):
    """IEC 61966-2-1 decoding, written out from the standard."""
    V = np.asarray(V, dtype=float)
    return np.where(V <= 0.04045, V / 12.92, ((V + 0.055) / 1.055) ** 2.4)


def toe_display(RGB, curves, black_cd_m2=0.2):
    """An additive display with linear-toe curves (γ, α, toe) per channel and a black leak."""
    out = np.empty_like(RGB)
    for i, (gamma, alpha, toe) in enumerate(curves):
        slope = ((toe + alpha) / (1 + alpha)) ** gamma / toe
        V = RGB[:, i]
        out[:, i] = np.where(V >= toe, ((V + alpha) / (1 + alpha)) ** gamma, V * slope)
    return out @ M_SRGB_CD_M2.T + black_cd_m2 * np.array([0.95, 1.0, 1.09])


def small_chart(rng, count):
    """A targen-like chart: 4 whites, 4 blacks, the primaries, random colours."""
    return np.vstack([np.ones((4, 3)), np.zeros((4, 3)), np.eye(3), rng.random((count - 11, 3))])


def test_srgb_parameters_give_the_srgb_curve():
    x = np.linspace(0, 1, 2001)
    # the line meets the power segment at the toe (continuity defines its slope)
    assert SRGB.toe_slope == pytest.approx(1 / 12.92, rel=3e-4)
    np.testing.assert_allclose(SRGB.evaluate(x), srgb_formula(x), atol=2e-6)


@pytest.mark.parametrize("black_share", [0.0, 0.004])
def test_the_icc_para_is_the_curve(black_share):
    curve = LinearToeCurve(0.93, 2.3, 0.05, black_share)
    icc = curve.to_icc()
    assert icc.function_type == (3 if black_share == 0.0 else 4)
    # the parameters are what the profile stores (s15Fixed16): read back the same
    assert read_para(write_para(icc)).params == icc.params
    x = np.linspace(0, 1, 4001)
    # ... so the curve to the parameters' precision (a step of 1.5e-5)
    np.testing.assert_allclose(icc.evaluate(x), curve.evaluate(x), atol=1e-5)
    assert np.diff(icc.evaluate(np.arange(65536) / 65535)).min() > 0.0
    assert float(curve.evaluate(0.0)) == pytest.approx(black_share)
    assert float(curve.evaluate(1.0)) == pytest.approx(1.0)


def test_the_toe_prior_points_at_the_smooth_join():
    # sRGB's line is nearly tangent: d* = 0.055 / 1.4 = 0.0393 against its 0.04045
    d = tangent_toe(np.array([1 / 1.055]), np.array([2.4]))
    assert d[0] == pytest.approx(0.055 / 1.4, rel=1e-9)


def test_one_shared_para_recovers_an_srgb_display_from_24_patches(rng):
    RGB = small_chart(rng, 24)
    XYZ = toe_display(RGB, [(2.4, 0.055, 0.04045)] * 3)
    XYZ *= 1 + rng.normal(0, 0.001, XYZ.shape)
    model = fit_display_model(RGB, XYZ, method="matrix-para-shared")
    for curve in model.curves:
        assert curve.gamma == pytest.approx(2.4, abs=0.02)
        assert curve.gain == pytest.approx(1 / 1.055, abs=0.004)
        assert curve.toe == pytest.approx(0.04045, abs=0.004)
    E = np.random.default_rng(5).random((500, 3))
    truth = toe_display(E, [(2.4, 0.055, 0.04045)] * 3)
    error = delta_E2000(
        XYZ_to_Lab_relative(model.XYZ_cd_m2(E) / 200.0, D50_XYZ),
        XYZ_to_Lab_relative(truth / 200.0, D50_XYZ),
    )
    assert error.mean() < 0.05, error.mean()
    # a gain-offset-gamma curve cannot bend so: the same chart, several times the error
    gog = fit_display_model(RGB, XYZ, method="matrix-gog-shared")
    gog_error = delta_E2000(
        XYZ_to_Lab_relative(gog.XYZ_cd_m2(E) / 200.0, D50_XYZ),
        XYZ_to_Lab_relative(truth / 200.0, D50_XYZ),
    )
    assert gog_error.mean() > 2 * error.mean(), (gog_error.mean(), error.mean())


def test_per_channel_para_recovers_unequal_channels(rng):
    curves = [(2.2, 0.04, 0.03), (2.4, 0.055, 0.04045), (2.6, 0.07, 0.05)]
    RGB = small_chart(rng, 100)
    XYZ = toe_display(RGB, curves) * (1 + rng.normal(0, 0.001, RGB.shape))
    model = fit_display_model(RGB, XYZ, method="matrix-para")
    x = np.linspace(0, 1, 1001)
    for curve, (gamma, alpha, toe) in zip(model.curves, curves, strict=True):
        assert curve.gamma == pytest.approx(gamma, abs=0.03)
        assert curve.gain == pytest.approx(1 / (1 + alpha), abs=0.005)
        # the toe's end is barely seen (a few patches below it), the curve is
        slope = ((toe + alpha) / (1 + alpha)) ** gamma / toe
        true = np.where(x >= toe, ((x + alpha) / (1 + alpha)) ** gamma, x * slope)
        assert np.abs(curve.evaluate(x) - curve.black_share - true).max() < 2e-3


@pytest.mark.lcms
def test_littlecms_evaluates_the_written_para_profile_as_the_model(rng):
    RGB = small_chart(rng, 50)
    XYZ = toe_display(RGB, [(2.35, 0.05, 0.04), (2.4, 0.055, 0.04045), (2.45, 0.06, 0.045)])
    model = fit_display_model(RGB, XYZ, method="matrix-para")
    profile = model.to_icc_profile(description="para test", version=4)
    data = profile.to_bytes()
    for curve in read_profile(data).curves:  # para type 4: the black share is the offset
        assert isinstance(curve, ParametricCurve) and curve.function_type == 4
    grey = np.repeat(np.linspace(0, 1, 33)[:, None], 3, axis=1)
    E = np.vstack([np.random.default_rng(3).random((300, 3)), grey])
    Lab_lcms = lcms.transform_RGB_to_Lab(data, E)
    XYZ_model = model.XYZ_cd_m2(E) / model.white_XYZ_cd_m2[1]
    Lab_model = XYZ_to_Lab_relative(profile_adapted(XYZ_model, model), D50_XYZ)
    # LittleCMS evaluates the file as our reader does, to its print precision ...
    Lab_read = XYZ_to_Lab_relative(read_profile(data).RGB_to_XYZ(E), D50_XYZ)
    assert delta_E2000(Lab_lcms, Lab_read).max() < 0.005
    # ... and the file is the model but for the s15Fixed16 parameters (near black, ~0.02)
    error = delta_E2000(Lab_lcms, Lab_model)
    assert error.max() < 0.03 and np.median(error) < 0.005, (error.max(), np.median(error))


def profile_adapted(XYZ, model):
    """Bradford-adapt the model's relative XYZ from its white to D50, as the profile does."""
    import colour

    white = model.white_XYZ_cd_m2 / model.white_XYZ_cd_m2[1]
    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white, D50_XYZ, transform="Bradford"
    )
    return XYZ @ cat.T


def toe_crosstalk_display(RGB):
    """sRGB-shaped channels with mild crosstalk: d'_i = d_i·(1 − Σ_j K_ij d_j)."""
    K = np.array([[0.0, 0.02, 0.01], [0.015, 0.0, 0.02], [0.01, 0.025, 0.0]])
    d = (toe_display(RGB, [(2.35, 0.055, 0.04), (2.4, 0.055, 0.04045), (2.45, 0.05, 0.042)], 0.0)
         @ np.linalg.inv(M_SRGB_CD_M2).T)  # fmt: skip
    d = d * (1.0 - d @ K.T)
    return d @ M_SRGB_CD_M2.T + 0.2 * np.array([0.95, 1.0, 1.09])


def relative_Lab(XYZ, white):
    return XYZ_to_Lab_relative(profile_adapted_to(XYZ / white[1], white / white[1]), D50_XYZ)


def profile_adapted_to(XYZ, white):
    import colour

    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white, D50_XYZ, transform="Bradford"
    )
    return XYZ @ cat.T


@pytest.mark.lcms
def test_the_lut_on_linear_toe_curves_wins_on_a_small_chart_of_such_a_panel(rng):
    RGB = small_chart(rng, 24)
    XYZ = toe_crosstalk_display(RGB) * (1 + rng.normal(0, 0.002, RGB.shape))
    E = np.random.default_rng(8).random((1000, 3))
    truth = toe_crosstalk_display(E)
    truth_Lab = relative_Lab(truth, toe_crosstalk_display(np.ones((1, 3)))[0])
    errors = {}
    for method in ("lut", "lut-para"):
        model = fit_display_model(RGB, XYZ, method=method)
        assert model.method == method
        errors[method] = delta_E2000(
            relative_Lab(model.XYZ_cd_m2(E), model.white_XYZ_cd_m2), truth_Lab
        ).mean()
    assert errors["lut-para"] < 0.8 * errors["lut"], errors
    # its profile is the model, as LittleCMS reads it (the same A2B encoding as the lut)
    data = model.to_icc_profile(description="lut-para", version=2).to_bytes()
    Lab_lcms = lcms.transform_RGB_to_Lab(data, E)
    assert (
        delta_E2000(Lab_lcms, relative_Lab(model.XYZ_cd_m2(E), model.white_XYZ_cd_m2)).mean() < 0.02
    )
