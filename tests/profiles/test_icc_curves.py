"""ICC para/curv curves: reference values, n-dimensional input, nan, and LittleCMS."""

from __future__ import annotations

import ctypes
import ctypes.util
import math

import numpy as np
import pytest

from profiles.icc.curves import ParametricCurve, TabulatedCurve, effective_gamma
from tests.helpers import TOLERANCE_ABSOLUTE_TESTS, TOLERANCE_FLOAT

LCMS_PATH = "/usr/lib/x86_64-linux-gnu/liblcms2.so.2"

SRGB = ParametricCurve(3, (2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045))
CURVES = [
    ParametricCurve(0, (2.2,)),
    ParametricCurve(1, (2.4, 1.1, -0.1)),
    ParametricCurve(2, (2.2, 0.95, 0.05, 0.01)),
    SRGB,
    ParametricCurve(4, (2.4, 0.9, 0.08, 0.1, 0.05, 0.002, 0.001)),
    # Type 4 with offsets as calib's gain-offset-gamma writes it (d > 0, f > 0).
    ParametricCurve(4, (2.3, 1.05, -0.05, 0.0, 0.0476, 0.003, 0.003)),
]


class TestParametricCurve:
    def test_reference_values(self):
        x = np.array([0.0, 0.02, 0.04045, 0.5, 1.0])
        expected_srgb = [0.0, 0.02 / 12.92, 0.04045 / 12.92, ((0.5 + 0.055) / 1.055) ** 2.4, 1.0]
        np.testing.assert_allclose(SRGB.evaluate(x), expected_srgb, atol=TOLERANCE_ABSOLUTE_TESTS)
        np.testing.assert_allclose(
            ParametricCurve(0, (2.2,)).evaluate([0.25, 0.5]), [0.25**2.2, 0.5**2.2]
        )
        # Type 1 is 0 below -b/a; type 2 is c there.
        assert ParametricCurve(1, (2.0, 2.0, -1.0)).evaluate(0.25) == 0.0
        np.testing.assert_allclose(ParametricCurve(1, (2.0, 2.0, -1.0)).evaluate(0.75), 0.25)
        np.testing.assert_allclose(ParametricCurve(2, (2.0, 2.0, -1.0, 0.1)).evaluate(0.25), 0.1)
        np.testing.assert_allclose(ParametricCurve(2, (2.0, 2.0, -1.0, 0.1)).evaluate(0.75), 0.35)
        # Type 4 below d is the line cX + f.
        curve = ParametricCurve(4, (2.0, 1.0, 0.0, 0.5, 0.1, 0.0, 0.01))
        np.testing.assert_allclose(curve.evaluate(0.05), 0.035)

    def test_output_clipped_to_range(self):
        # (aX + b)^g + e exceeds 1 at X = 1; ICC.1 10.18 clips to [0, 1].
        curve = ParametricCurve(4, (1.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.0))
        assert curve.evaluate(1.0) == 1.0
        assert ParametricCurve(4, (1.0, 1.0, 0.0, -1.0, 0.5, 0.0, 0.0)).evaluate(0.25) == 0.0

    def test_domain_clipped(self):
        curve = ParametricCurve(0, (2.2,))
        np.testing.assert_array_equal(curve.evaluate([-0.5, 1.5]), [0.0, 1.0])

    def test_n_dimensional(self):
        x = np.linspace(0, 1, 24).reshape(2, 3, 4)
        for curve in CURVES:
            y = curve.evaluate(x)
            assert y.shape == x.shape
            np.testing.assert_array_equal(y.reshape(-1), curve.evaluate(x.reshape(-1)))

    def test_nan(self):
        cases = np.array([-1.0, 0.0, 1.0, -np.inf, np.inf, np.nan])
        for curve in CURVES:
            y = curve.evaluate(cases)
            assert np.isnan(y[-1])
            assert np.all((y[:-1] >= 0) & (y[:-1] <= 1))

    def test_equality_and_hash(self):
        a = ParametricCurve(0, (2.2,))
        b = ParametricCurve(0, [2.2])
        assert a == b and hash(a) == hash(b)
        assert a != ParametricCurve(0, (2.4,))
        assert {a, b} == {a}
        assert isinstance(a.params, tuple)

    def test_invalid(self):
        with pytest.raises(ValueError, match="function type"):
            ParametricCurve(5, (1.0,))
        with pytest.raises(ValueError, match="takes 5 parameters"):
            ParametricCurve(3, (2.4, 1.0))
        with pytest.raises(ValueError, match="finite"):
            ParametricCurve(0, (math.nan,))


class TestTabulatedCurve:
    def test_interpolation(self):
        curve = TabulatedCurve([0.0, 0.25, 1.0])
        np.testing.assert_allclose(
            curve.evaluate([0.0, 0.25, 0.5, 0.75, 1.0]),
            [0.0, 0.125, 0.25, 0.625, 1.0],
            atol=1 / 65535,
        )

    def test_entries_quantised_to_uInt16(self):
        curve = TabulatedCurve([0.0, 0.3, 1.0])
        assert curve.values[1] == round(0.3 * 65535) / 65535
        np.testing.assert_array_equal(curve.codes, [0, 19660, 65535])
        assert curve == TabulatedCurve([0.0, 19660 / 65535, 1.0])

    def test_identity_and_gamma(self):
        identity = TabulatedCurve.identity()
        assert identity.is_identity
        np.testing.assert_array_equal(identity.evaluate([0.0, 0.3, 1.0]), [0.0, 0.3, 1.0])
        gamma = TabulatedCurve.from_gamma(2.2)
        assert gamma.gamma == 563 / 256  # u8Fixed8
        np.testing.assert_allclose(gamma.evaluate(0.5), 0.5 ** (563 / 256))

    def test_from_curve(self):
        curve = TabulatedCurve.from_curve(SRGB, 4096)
        assert len(curve.values) == 4096
        x = np.linspace(0, 1, 1001)
        np.testing.assert_allclose(curve.evaluate(x), SRGB.evaluate(x), atol=2e-5)

    def test_inverse(self):
        curve = TabulatedCurve.from_curve(ParametricCurve(0, (2.2,)), 4096)
        x = np.linspace(0, 1, 101)
        np.testing.assert_allclose(curve.evaluate_inverse(curve.evaluate(x)), x, atol=2e-3)
        np.testing.assert_allclose(
            TabulatedCurve.from_gamma(2.0).evaluate_inverse([0.25]), [0.5], atol=TOLERANCE_FLOAT
        )
        with pytest.raises(ValueError, match="monotonic"):
            TabulatedCurve([0.0, 0.6, 0.4, 1.0]).evaluate_inverse(0.5)

    def test_n_dimensional_and_nan(self):
        curve = TabulatedCurve([0.0, 0.1, 0.5, 1.0])
        x = np.linspace(0, 1, 12).reshape(3, 4)
        assert curve.evaluate(x).shape == (3, 4)
        y = curve.evaluate([-1.0, 2.0, np.nan])
        assert y[0] == 0.0 and y[1] == 1.0 and np.isnan(y[2])

    def test_equality_and_hash(self):
        a = TabulatedCurve(np.linspace(0, 1, 5))
        b = TabulatedCurve(tuple(np.linspace(0, 1, 5)))
        assert a == b and hash(a) == hash(b)
        assert isinstance(a.values, tuple)
        assert a != TabulatedCurve(np.linspace(0, 1, 6))
        assert "5 entries" in repr(a)

    def test_invalid(self):
        with pytest.raises(ValueError, match="0 or at least 2"):
            TabulatedCurve([0.5])
        with pytest.raises(ValueError, match=r"\[0, 1\]"):
            TabulatedCurve([0.0, 1.5])
        with pytest.raises(ValueError, match="finite"):
            TabulatedCurve([0.0, np.nan])
        with pytest.raises(ValueError, match="not both"):
            TabulatedCurve([0.0, 1.0], gamma=2.2)


def test_effective_gamma():
    assert effective_gamma(ParametricCurve(0, (2.4,))) == pytest.approx(2.4, abs=1e-4)
    assert effective_gamma(SRGB) == pytest.approx(2.224, abs=1e-3)
    assert math.isnan(effective_gamma(TabulatedCurve([0.0, 0.0])))


# -- LittleCMS as the referee -----------------------------------------------------


@pytest.fixture(scope="module")
def lcms():
    path = ctypes.util.find_library("lcms2") or LCMS_PATH
    try:
        library = ctypes.CDLL(path)
    except OSError:
        pytest.fail(f"{path} is missing (apt-get install liblcms2-2)")
    library.cmsBuildParametricToneCurve.restype = ctypes.c_void_p
    library.cmsBuildParametricToneCurve.argtypes = [
        ctypes.c_void_p,
        ctypes.c_int32,
        ctypes.POINTER(ctypes.c_double),
    ]
    library.cmsBuildTabulatedToneCurve16.restype = ctypes.c_void_p
    library.cmsBuildTabulatedToneCurve16.argtypes = [
        ctypes.c_void_p,
        ctypes.c_uint32,
        ctypes.POINTER(ctypes.c_uint16),
    ]
    library.cmsEvalToneCurveFloat.restype = ctypes.c_float
    library.cmsEvalToneCurveFloat.argtypes = [ctypes.c_void_p, ctypes.c_float]
    library.cmsFreeToneCurve.argtypes = [ctypes.c_void_p]
    return library


def _lcms_evaluate(lcms, handle: int, x: np.ndarray) -> np.ndarray:
    return np.array([lcms.cmsEvalToneCurveFloat(handle, float(v)) for v in x])


@pytest.mark.lcms
@pytest.mark.parametrize("curve", CURVES, ids=lambda c: f"para{c.function_type}")
def test_para_agrees_with_littlecms(lcms, curve):
    params = (ctypes.c_double * 10)(*curve.params)
    # LittleCMS numbers the ICC para types from 1.
    handle = lcms.cmsBuildParametricToneCurve(None, curve.function_type + 1, params)
    assert handle
    try:
        x = np.linspace(0.0, 1.0, 513)
        # LittleCMS leaves para values unclipped; ICC.1 clips them to [0, 1].
        expected = np.clip(_lcms_evaluate(lcms, handle, x), 0.0, 1.0)
    finally:
        lcms.cmsFreeToneCurve(handle)
    np.testing.assert_allclose(curve.evaluate(x), expected, atol=2e-6)  # float32


@pytest.mark.lcms
def test_curv_agrees_with_littlecms(lcms):
    curve = TabulatedCurve.from_curve(SRGB, 4096)
    codes = curve.codes
    table = (ctypes.c_uint16 * codes.size)(*codes.tolist())
    handle = lcms.cmsBuildTabulatedToneCurve16(None, codes.size, table)
    assert handle
    try:
        # Inputs on the 16-bit grid, where LittleCMS's 16-bit evaluation is exact.
        x = np.arange(0, 65536, 97) / 65535.0
        expected = _lcms_evaluate(lcms, handle, x)
    finally:
        lcms.cmsFreeToneCurve(handle)
    np.testing.assert_allclose(curve.evaluate(x), expected, atol=1.5 / 65535)
