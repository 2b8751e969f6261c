"""calib lut3d's numpy colour maths equal colour-science's; its path imports none of it."""

from __future__ import annotations

from pathlib import Path

import colour
import numpy as np
from colour.models.oklab import MATRIX_1_XYZ_TO_LMS, MATRIX_2_LMS_TO_LAB

from calib.colorimetry import D50_XYZ
from calib.lut3d.oklab import (
    _OKLAB_LMS_TO_LAB,
    _OKLAB_XYZ_TO_LMS,
    Oklab_to_PCS,
    PCS_to_Oklab,
)
from calib.lut3d.spaces import SOURCE_SPACES, adaptation_to_PCS, parse_source
from calib.lut3d.tone import eotf_inverse_ST2084, eotf_sRGB, eotf_ST2084
from tests.helpers import packages_imported_by, run_calib_in_process


def test_the_source_spaces_are_colour_sciences() -> None:
    for name, key in SOURCE_SPACES.items():
        space = colour.RGB_COLOURSPACES[key]
        source = parse_source(name)
        expected = colour.normalised_primary_matrix(space.primaries, space.whitepoint)
        assert source.RGB_to_XYZ is not None
        assert np.abs(source.RGB_to_XYZ - expected).max() < 1e-12, name
        assert np.abs(source.white_XYZ - colour.xy_to_XYZ(space.whitepoint)).max() < 1e-12


def test_the_adaptation_is_colour_sciences_bradford() -> None:
    white = colour.xy_to_XYZ(np.array([0.3127, 0.3290]))
    expected = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white, np.asarray(D50_XYZ), transform="Bradford"
    )
    assert np.abs(adaptation_to_PCS(white) - expected).max() < 1e-12


def test_oklab_is_colour_sciences_of_the_pcs_adapted_to_D65() -> None:
    rng = np.random.default_rng(3)
    XYZ = rng.random((2000, 3)) * np.asarray(D50_XYZ)
    D65 = colour.xy_to_XYZ(colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"])
    adapted = colour.adaptation.chromatic_adaptation_VonKries(
        XYZ, np.asarray(D50_XYZ), D65, transform="Bradford"
    )
    expected = colour.XYZ_to_Oklab(adapted)
    assert np.abs(PCS_to_Oklab(XYZ) - expected).max() < 1e-9
    assert np.abs(Oklab_to_PCS(PCS_to_Oklab(XYZ)) - XYZ).max() < 1e-12
    # the stored matrices are colour-science's, digit for digit
    assert np.array_equal(np.asarray(_OKLAB_XYZ_TO_LMS), MATRIX_1_XYZ_TO_LMS)
    assert np.array_equal(np.asarray(_OKLAB_LMS_TO_LAB), MATRIX_2_LMS_TO_LAB)


def test_st2084_and_srgb_are_colour_sciences() -> None:
    E = np.linspace(0.0, 1.0, 1001)
    assert np.allclose(eotf_ST2084(E), colour.models.eotf_ST2084(E), rtol=1e-12, atol=1e-9)
    L = np.geomspace(1e-4, 10000.0, 500)
    assert np.allclose(
        eotf_inverse_ST2084(L), colour.models.eotf_inverse_ST2084(L), rtol=1e-12, atol=1e-12
    )
    assert np.abs(eotf_inverse_ST2084(eotf_ST2084(E[1:])) - E[1:]).max() < 1e-9  # 0 → c1^m2
    V = np.linspace(0.0, 1.0, 1001)
    assert np.abs(eotf_sRGB(V) - colour.models.eotf_sRGB(V)).max() < 1e-7


def test_calib_lut3d_imports_no_colour_science(tmp_path: Path) -> None:
    made = run_calib_in_process(
        "calibrate", "--no-calibration", "--settle", "0.05", "-o", "p.icc", cwd=tmp_path
    )
    assert made.returncode == 0, made.stderr
    lut3d = ["lut3d", "p.icc", "-o", "o.cube", "--size", "9", "--source", "rec2020"]
    imported = packages_imported_by(
        [
            [*lut3d, "--tone", tone, "--gamut", "compress"]
            for tone in ("bt1886", "pq:rolloff", "srgb")
        ],
        tmp_path,
    )
    assert not imported & {"colour", "matplotlib"}
    assert (tmp_path / "o.cube").stat().st_size > 0
