"""The profile path's numpy colour maths equal colour-science's; the path imports none of it."""

from __future__ import annotations

from pathlib import Path

import colour
import numpy as np
import pytest
from scipy.spatial import ConvexHull

from calib.colorimetry import CCT_K, XYZ_to_Lab_relative, delta_E2000, xy_outside_locus
from calib.gamut.references import (
    REFERENCE_COLOURSPACES,
    REFERENCE_SPACES,
    matrix_reference_RGB_to_PCS,
    reference_colourspace,
)
from calib.gamut.report import REFERENCE_VOLUMES_EXACT
from calib.locus import LOCUS_HULL_xy
from profiles.icc.build import matrix_adaptation_Bradford, matrix_chad_Bradford
from tests.helpers import packages_imported_by, run_calib_in_process

# Sharma, Wu and Dalal (2005), table 1: pairs chosen to exercise the formula's corners.
SHARMA_PAIRS = [
    ((50.0, 2.6772, -79.7751), (50.0, 0.0, -82.7485), 2.0425),
    ((50.0, 0.0, 0.0), (50.0, -1.0, 2.0), 2.3669),
    ((50.0, 2.49, -0.001), (50.0, -2.49, 0.0011), 7.2195),
    ((50.0, 2.5, 0.0), (73.0, 25.0, -18.0), 27.1492),
    ((60.2574, -34.0099, 36.2677), (60.4626, -34.1751, 39.4387), 1.2644),
    ((2.0776, 0.0795, -1.135), (0.9033, -0.0636, -0.5514), 0.9082),
]


def test_delta_E2000_is_colour_sciences_and_sharmas() -> None:
    rng = np.random.default_rng(5)
    Lab_1 = rng.uniform([0, -120, -120], [100, 120, 120], (5000, 3))
    Lab_2 = Lab_1 + rng.normal(0.0, 4.0, Lab_1.shape)
    Lab_1[:50, 1:] = 0.0  # neutral: zero chroma, hue undefined
    Lab_2[25:75, 1:] = 0.0
    Lab_1[100:150], Lab_2[100:150] = [50, 10, -1e-6], [50, 10, 1e-6]  # hue across 0°
    expected = colour.delta_E(Lab_1, Lab_2, method="CIE 2000")
    assert np.abs(delta_E2000(Lab_1, Lab_2) - expected).max() < 1e-9
    for one, two, value in SHARMA_PAIRS:
        assert float(delta_E2000(one, two)) == pytest.approx(value, abs=5e-5)
        assert float(delta_E2000(two, one)) == pytest.approx(value, abs=5e-5)


def test_lab_relative_to_a_white_is_colour_sciences() -> None:
    rng = np.random.default_rng(6)
    white = np.array([152.0, 160.0, 171.0])
    XYZ = rng.random((500, 3)) * white
    XYZ[:20] *= 1e-4  # the linear segment near black
    expected = colour.XYZ_to_Lab(XYZ / white[1], colour.XYZ_to_xy(white))
    assert np.abs(XYZ_to_Lab_relative(XYZ, white) - expected).max() < 1e-9


def test_the_stored_locus_is_colour_sciences_observer() -> None:
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    locus = np.asarray(colour.XYZ_to_xy(cmfs.values))
    hull = ConvexHull(locus)
    assert np.array_equal(np.array(LOCUS_HULL_xy), locus[hull.vertices])
    xy = np.random.default_rng(7).random((2000, 2))
    facets = hull.equations
    expected = np.maximum(np.max(xy @ facets[:, :2].T + facets[:, 2], axis=-1), 0.0)
    assert np.abs(xy_outside_locus(xy) - expected).max() < 1e-12
    assert np.count_nonzero(expected) > 100 and np.count_nonzero(expected == 0) > 100


def test_bradford_and_the_reference_spaces_are_colour_sciences() -> None:
    rng = np.random.default_rng(8)
    for _ in range(20):
        source, target = rng.uniform(0.5, 1.2, 3), rng.uniform(0.5, 1.2, 3)
        expected = colour.adaptation.matrix_chromatic_adaptation_VonKries(
            source, target, transform="Bradford"
        )
        assert np.abs(matrix_adaptation_Bradford(source, target) - expected).max() < 1e-12
    white = np.array([0.95, 1.0, 1.09])
    assert matrix_chad_Bradford(white) @ white == pytest.approx([0.9642, 1.0, 0.8249], abs=1e-4)
    assert set(REFERENCE_SPACES) == set(REFERENCE_COLOURSPACES)
    for name, space in REFERENCE_SPACES.items():
        theirs = reference_colourspace(name)
        assert space.name == theirs.name
        assert np.array_equal(np.array(space.primaries), theirs.primaries)
        assert np.array_equal(np.array(space.whitepoint), theirs.whitepoint)
        expected = colour.adaptation.matrix_chromatic_adaptation_VonKries(
            colour.xy_to_XYZ(theirs.whitepoint), [0.9642, 1.0, 0.8249], transform="Bradford"
        ) @ colour.normalised_primary_matrix(theirs.primaries, theirs.whitepoint)
        assert np.abs(matrix_reference_RGB_to_PCS(name) - expected).max() < 1e-12


def test_the_stored_reference_volumes_are_the_integrals() -> None:
    from calib.gamut.references import reference_gamut_XYZ
    from calib.gamut.volume import RTOL_EXACT, volume_Lab_polytope

    assert set(REFERENCE_VOLUMES_EXACT) == set(REFERENCE_COLOURSPACES)
    for name, volume in REFERENCE_VOLUMES_EXACT.items():
        integrated = volume_Lab_polytope(reference_gamut_XYZ(name), RTOL_EXACT)
        assert volume == pytest.approx(integrated, rel=1e-12), name


@pytest.mark.parametrize("CCT", [2700, 4000, 5000, 6500, 7500, 9300])
def test_cct_is_within_a_few_kelvin_of_ohno(CCT: int) -> None:
    xy = colour.temperature.CCT_to_xy_Kang2002(CCT)
    XYZ = colour.xy_to_XYZ(xy)
    ohno = float(colour.temperature.uv_to_CCT_Ohno2013(colour.xy_to_UCS_uv(xy))[0])
    assert CCT_K(XYZ) == pytest.approx(ohno, abs=max(2.0, 4e-4 * CCT))


def test_calib_profile_imports_no_colour_science(tmp_path: Path) -> None:
    made = run_calib_in_process(
        "calibrate", "--no-calibration", "--settle", "0.05", "-o", "p.icc", cwd=tmp_path
    )
    assert made.returncode == 0, made.stderr
    imported = packages_imported_by(
        [["profile", "p.ti3", "-o", "q.icc", "--vs", "srgb,rec2020,dci-p3"]], tmp_path
    )
    assert not imported & {"colour", "matplotlib"}
    assert (tmp_path / "q.icc").stat().st_size > 0
