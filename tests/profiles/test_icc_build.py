"""build_display_profile: adaptation to D50, the tags it writes, and what it refuses."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from profiles.icc import (
    ParametricCurve,
    ProfileError,
    TabulatedCurve,
    build_display_profile,
    matrix_chad_Bradford,
    read_profile,
)
from tests.helpers import TOLERANCE_FLOAT, TOLERANCE_S15F16

#: Bradford D65 → D50 as ICC.1:2010 Annex E and LittleCMS compute it (4 decimals).
BRADFORD_D65_TO_D50 = np.array(
    [
        [1.0478, 0.0229, -0.0502],
        [0.0295, 0.9905, -0.0171],
        [-0.0092, 0.0151, 0.7519],
    ]
)
D65_XYZ = np.array([0.95047, 1.0, 1.08883])
D50_XYZ = np.array([0.9642, 1.0, 0.8249])
# A display measured a little off D65 (relative: Y_white = 1).
COLORANTS_XYZ = np.array(
    [
        [0.4500, 0.3300, 0.1650],
        [0.2300, 0.7000, 0.0700],
        [0.0150, 0.1100, 0.9300],
    ]
)
WHITE_XYZ = COLORANTS_XYZ.sum(axis=1)
CURVES = [ParametricCurve(0, (2.2,))] * 3


def _build(**changes):
    arguments = dict(
        colorants_XYZ=COLORANTS_XYZ,
        white_XYZ=WHITE_XYZ,
        curves=CURVES,
        luminance_cd_m2=180.0,
        description="build test",
        created=dt.datetime(2024, 1, 2, tzinfo=dt.UTC),
    )
    arguments.update(changes)
    return build_display_profile(**arguments)


def test_bradford_reference():
    np.testing.assert_allclose(matrix_chad_Bradford(D65_XYZ), BRADFORD_D65_TO_D50, atol=1e-4)
    np.testing.assert_allclose(
        matrix_chad_Bradford(D65_XYZ) @ D65_XYZ, D50_XYZ, atol=TOLERANCE_FLOAT
    )
    np.testing.assert_allclose(matrix_chad_Bradford(D50_XYZ), np.eye(3), atol=TOLERANCE_FLOAT)


@pytest.mark.parametrize("version", [4, 2])
def test_colorants_are_adapted_with_chad(version):
    profile = read_profile(_build(version=version).to_bytes())
    chad = matrix_chad_Bradford(WHITE_XYZ)
    np.testing.assert_allclose(profile.chad, chad, atol=TOLERANCE_S15F16)
    np.testing.assert_allclose(profile.colorants_D50, chad @ COLORANTS_XYZ, atol=TOLERANCE_S15F16)
    # Un-adapting with the stored chad gives the measured colorants back.
    np.testing.assert_allclose(
        np.linalg.inv(profile.chad) @ profile.colorants_D50, COLORANTS_XYZ, atol=5e-5
    )
    # White in, D50 out.
    np.testing.assert_allclose(profile.RGB_to_XYZ([1.0, 1.0, 1.0]), D50_XYZ, atol=5e-5)


def test_tags_and_header():
    profile = _build()
    assert list(profile.tags) == [
        "desc", "cprt", "wtpt", "chad", "rXYZ", "gXYZ", "bXYZ", "rTRC", "gTRC", "bTRC", "lumi",
    ]  # fmt: skip
    assert profile.version == (4, 3, 0)
    assert (profile.device_class, profile.colour_space, profile.pcs) == ("mntr", "RGB ", "XYZ ")
    assert profile.creator == "trst"
    np.testing.assert_array_equal(profile.tags["lumi"], [0.0, 180.0, 0.0])
    assert profile.tags["rTRC"] is CURVES[0]
    assert _build(version=2).version == (2, 4, 0)


def test_created_defaults_to_now_utc():
    before = dt.datetime.now(dt.UTC).replace(microsecond=0)
    created = _build(created=None).created
    after = dt.datetime.now(dt.UTC)
    assert before <= created <= after
    assert created.tzinfo is dt.UTC
    assert _build(created=dt.datetime(2024, 1, 2, 3, 4, 5, 678)).created == dt.datetime(
        2024, 1, 2, 3, 4, 5, tzinfo=dt.UTC
    )


def test_same_inputs_same_bytes():
    assert _build().to_bytes() == _build().to_bytes()
    assert _build().to_bytes() != _build(luminance_cd_m2=181.0).to_bytes()


def test_tabulated_curves():
    curves = [TabulatedCurve.from_curve(ParametricCurve(0, (g,)), 4096) for g in (2.1, 2.2, 2.3)]
    profile = read_profile(_build(curves=curves).to_bytes())
    assert profile.curves == tuple(curves)


@pytest.mark.parametrize(
    ("changes", "fault"),
    [
        ({"colorants_XYZ": COLORANTS_XYZ * np.nan}, "colorants_XYZ has non-finite"),
        ({"colorants_XYZ": np.ones((3, 3))}, "singular"),
        ({"colorants_XYZ": np.eye(2)}, "shape"),
        ({"white_XYZ": [0.95, np.inf, 1.09]}, "white_XYZ has non-finite"),
        ({"white_XYZ": [95.0, 100.0, 109.0]}, "relative"),
        ({"white_XYZ": [-0.1, 1.0, 1.0]}, "positive"),
        ({"luminance_cd_m2": np.nan}, "luminance_cd_m2"),
        ({"luminance_cd_m2": 0.0}, "luminance_cd_m2"),
        ({"curves": CURVES[:2]}, "three"),
        ({"curves": [lambda x: x] * 3}, "three"),
        ({"version": 3}, "version"),
        ({"version": 2, "copyright": "© someone"}, "ASCII"),
    ],
)
def test_refuses_bad_inputs(changes, fault):
    with pytest.raises(ProfileError, match=fault):
        _build(**changes)
