"""calib.gamut: exact volumes, the mesh method, chromaticity triangles, the report."""

from __future__ import annotations

import json
from pathlib import Path

import colour
import numpy as np
import pytest

from calib import gamut
from calib.errors import CalibError
from profiles.errors import FileFormatError
from tests.helpers import TOLERANCE_FLOAT

pytestmark = pytest.mark.lcms

REF = Path("/usr/share/color/argyll/ref")
D50 = np.array([0.9642, 1.0, 0.8249])
#: Coverage and relative volume agree to this many percentage points when a
#: result is exact (quadrature converged; quantised profile colorants aside).
TOLERANCE_EXACT_PP = 1e-6


def _box(low, high) -> np.ndarray:
    low, high = np.asarray(low, float), np.asarray(high, float)
    return np.array([low + (high - low) * np.array(c) for c in np.ndindex(2, 2, 2)])


def _f(t):
    t = np.asarray(t, float)
    return np.where(t > (6 / 29) ** 3, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)


def _box_volume_analytic(low, high) -> float:
    # For an axis-aligned XYZ box, Lab is separable: vol = 116·500·200·Π Δf.
    low, high = np.asarray(low, float) / D50, np.asarray(high, float) / D50
    return float(116 * 500 * 200 * np.prod(_f(high) - _f(low)))


def _area(triangle) -> float:
    (x1, y1), (x2, y2), (x3, y3) = np.asarray(triangle, float)
    return abs((x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)) / 2


def _reference_profile(name: str) -> Path:
    path = REF / name
    if not path.exists():
        pytest.fail(f"{path} is missing (apt-get install argyll)")
    return path


def _synthetic_profile(primaries_xy, white_xy, curves, version=4) -> bytes:
    from profiles.icc import build_display_profile

    colorants = colour.normalised_primary_matrix(np.asarray(primaries_xy), np.asarray(white_xy))
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colour.xy_to_XYZ(white_xy),
        curves=curves,
        luminance_cd_m2=160.0,
        description="synthetic",
        version=version,
    )
    return profile.to_bytes()


def _gamma(value: float):
    from profiles.icc import ParametricCurve

    return ParametricCurve(0, (value,))


WIDE_PRIMARIES = [[0.680, 0.310], [0.205, 0.725], [0.150, 0.045]]
WHITE = [0.3130, 0.3290]


# --------------------------------------------------------------------------- exact method


@pytest.mark.parametrize(
    ("low", "high"),
    [
        ([0.0, 0.0, 0.0], [0.005, 0.006, 0.004]),  # inside the linear toe
        ([0.2, 0.3, 0.1], [0.6, 0.7, 0.5]),  # cube-root part only
        ([0.0, 0.0, 0.0], [0.9642, 1.0, 0.8249]),  # straddles the toe on every axis
        ([0.004, 0.02, 0.001], [0.3, 0.05, 0.9]),
    ],
)
def test_box_volume_is_exact(low, high):
    value, error = gamut.volume_Lab_polytope(_box(low, high), return_error=True)
    expected = _box_volume_analytic(low, high)
    assert value == pytest.approx(expected, rel=1e-9)
    assert error < 1e-8 * expected


def test_exact_method_converges():
    for name in ("srgb", "rec2020"):
        vertices = gamut.reference_gamut_XYZ(name)
        loose = gamut.volume_Lab_polytope(vertices, rtol=1e-6)
        default, error = gamut.volume_Lab_polytope(vertices, return_error=True)
        tight = gamut.volume_Lab_polytope(vertices, rtol=TOLERANCE_FLOAT)
        assert abs(default - tight) < 1e-8 * tight
        assert abs(loose - tight) < 1e-5 * tight
        assert error < 1e-8 * tight
    assert gamut.volume_Lab_polytope(gamut.reference_gamut_XYZ("srgb")) == pytest.approx(
        833136.0473, abs=1e-3
    )


def test_intersection_volume():
    srgb, p3 = gamut.reference_gamut_XYZ("srgb"), gamut.reference_gamut_XYZ("display-p3")
    # sRGB lies inside Display P3 (same white and blue, red and green inside).
    inside = gamut.volume_Lab_polytopes_intersection(srgb, p3)
    assert inside == pytest.approx(gamut.volume_Lab_polytope(srgb), rel=1e-9)
    # Two overlapping boxes: the intersection is a box.
    first, second = _box([0.1, 0.1, 0.1], [0.5, 0.6, 0.7]), _box([0.3, 0.2, 0.0], [0.9, 0.9, 0.4])
    assert gamut.volume_Lab_polytopes_intersection(first, second) == pytest.approx(
        _box_volume_analytic([0.3, 0.2, 0.1], [0.5, 0.6, 0.4]), rel=1e-9
    )
    far = _box([0.6, 0.7, 0.75], [0.9, 0.9, 0.8])
    assert gamut.volume_Lab_polytopes_intersection(first, far) == 0.0


def test_degenerate_and_non_finite_polytopes():
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    assert gamut.volume_Lab_polytope(flat) == 0.0
    with pytest.raises(ValueError, match="non-finite"):
        gamut.volume_Lab_polytope(np.full((8, 3), np.nan))


@pytest.mark.parametrize(
    ("name", "profile"),
    [
        ("srgb", "sRGB.icm"),
        ("display-p3", "DisplayP3.icm"),
        ("rec2020", "Rec2020.icm"),
        ("adobe-rgb", "ClayRGB1998.icm"),
        ("dci-p3", "SMPTE431_P3.icm"),
    ],
)
def test_reference_gamuts_match_argyll_profiles(name, profile):
    from profiles.lcms import open_profile

    matrix = gamut.matrix_reference_RGB_to_PCS(name)
    np.testing.assert_allclose(matrix.sum(axis=1), D50, atol=TOLERANCE_FLOAT)
    with open_profile(_reference_profile(profile)) as opened:
        # Same within the s15Fixed16 quantisation of the stored colorants.
        np.testing.assert_allclose(opened.read_colorants_XYZ(), matrix, atol=5e-5)


# --------------------------------------------------------------------------- mesh method


def test_cube_mesh_is_closed_and_outward():
    RGB, triangles = gamut.cube_surface_mesh(9)
    assert len(RGB) == 9**3 - 7**3
    assert len(triangles) == 6 * 8 * 8 * 2
    assert gamut.volume_Lab_mesh(RGB, triangles) == pytest.approx(1.0, rel=1e-12)
    edges = np.sort(
        np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1
    )
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert set(counts.tolist()) == {2}  # every edge shared by exactly two triangles
    with pytest.raises(ValueError):
        gamut.cube_surface_mesh(1)


def test_column_integral_of_a_cube():
    RGB, triangles = gamut.cube_surface_mesh(5)
    Lab = RGB * [100.0, 80.0, 60.0] + [0.0, -40.0, -30.0]
    assert gamut.volume_Lab_mesh_in_polytope(Lab, triangles, None) == pytest.approx(
        100 * 80 * 60, rel=1e-12
    )


def test_mesh_method_converges_to_the_exact_value():
    from profiles.lcms import transform_RGB_to_Lab, transform_RGB_to_XYZ

    srgb_icm = _reference_profile("sRGB.icm")
    corners = transform_RGB_to_XYZ(srgb_icm, np.array(list(np.ndindex(2, 2, 2)), float))
    p3 = gamut.reference_gamut_XYZ("display-p3")
    exact_volume = gamut.volume_Lab_polytope(corners)
    exact_inside = gamut.volume_Lab_polytopes_intersection(corners, p3)
    volume_errors, inside_errors = [], []
    for points in (33, 65, 129):
        RGB, triangles = gamut.cube_surface_mesh(points)
        Lab = transform_RGB_to_Lab(srgb_icm, RGB)
        volume_errors.append(abs(gamut.volume_Lab_mesh(Lab, triangles) / exact_volume - 1))
        whole = gamut.volume_Lab_mesh_in_polytope(Lab, triangles, None)
        assert whole == pytest.approx(gamut.volume_Lab_mesh(Lab, triangles), rel=2e-5)
        inside = gamut.volume_Lab_mesh_in_polytope(Lab, triangles, p3)
        inside_errors.append(abs(inside / exact_inside - 1))
    # Second order in the mesh spacing: halving it divides the error by ~4.
    assert volume_errors[0] > 3 * volume_errors[1] > 9 * volume_errors[2]
    assert inside_errors[0] > 3 * inside_errors[1] > 9 * inside_errors[2]
    assert volume_errors[2] < 2e-5 and inside_errors[2] < 2e-5


# --------------------------------------------------------------------------- chromaticity


def test_triangle_inside_triangle_is_exact():
    large = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    small = [[0.1, 0.1], [0.5, 0.1], [0.1, 0.5]]
    expected = 100 * _area(small) / _area(large)
    assert expected == pytest.approx(16.0)
    assert gamut.triangle_coverage(small, large) == pytest.approx(expected, abs=TOLERANCE_FLOAT)
    assert gamut.triangle_coverage(small[::-1], large[::-1]) == pytest.approx(
        expected, abs=TOLERANCE_FLOAT
    )
    assert gamut.triangle_coverage(large, small) == pytest.approx(100.0, abs=TOLERANCE_FLOAT)
    # u'v' is a projective map of xy: containment survives, the ratio changes.
    small_uv, large_uv = colour.xy_to_Luv_uv(small), colour.xy_to_Luv_uv(large)
    assert gamut.triangle_coverage(small_uv, large_uv) == pytest.approx(
        100 * _area(small_uv) / _area(large_uv), abs=TOLERANCE_FLOAT
    )


def test_partial_and_disjoint_triangles():
    unit = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    shifted = [[0.5, 0.0], [1.5, 0.0], [0.5, 1.0]]
    # Overlap is the triangle (0.5, 0) (1, 0) (0.5, 0.5): area 1/8 of the unit's 1/2.
    assert gamut.triangle_coverage(shifted, unit) == pytest.approx(25.0, abs=TOLERANCE_FLOAT)
    assert gamut.polygon_intersection_area(shifted, unit) == pytest.approx(0.125, abs=1e-15)
    far = [[2.0, 2.0], [3.0, 2.0], [2.0, 3.0]]
    assert gamut.triangle_coverage(far, unit) == 0.0
    assert np.isnan(gamut.triangle_coverage([[np.nan, 0], [1, 0], [0, 1]], unit))
    with pytest.raises(ValueError, match="collinear"):
        gamut.triangle_coverage(unit, [[0, 0], [1, 1], [2, 2]])


# --------------------------------------------------------------------------- references


def test_parse_references():
    assert gamut.parse_references("srgb") == ("srgb",)
    assert gamut.parse_references(" sRGB, Display-P3 ,srgb") == ("srgb", "display-p3")
    assert gamut.parse_references(["rec2020", "dci-p3"]) == ("rec2020", "dci-p3")
    with pytest.raises(CalibError, match="srgb, display-p3, adobe-rgb, rec2020, dci-p3") as caught:
        gamut.parse_references("srgb,p3")
    assert "p3" in str(caught.value) and "\n" not in str(caught.value)
    with pytest.raises(CalibError):
        gamut.parse_references("")


# --------------------------------------------------------------------------- reports


def test_srgb_profile_against_srgb():
    report = gamut.gamut_report(_reference_profile("sRGB.icm"))
    assert report["method"] == "matrix"
    (row,) = report["references"]
    assert row["name"] == "srgb"
    assert row["coverage_percent"] == pytest.approx(100.0, abs=0.05)
    assert row["relative_volume_percent"] == pytest.approx(100.0, abs=0.05)
    assert row["xy_coverage_percent"] == pytest.approx(100.0, abs=0.05)
    assert row["upvp_coverage_percent"] == pytest.approx(100.0, abs=0.05)
    assert report["volume_relative_to_srgb"] == pytest.approx(1.0, abs=5e-4)
    np.testing.assert_allclose(
        list(report["primaries_xy"].values()), [[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]], atol=1e-4
    )
    np.testing.assert_allclose(report["white_xy"], [0.3127, 0.3290], atol=1e-4)
    json.dumps(report, allow_nan=False)


@pytest.mark.parametrize("profile", ["DisplayP3.icm", "Rec2020.icm", "ClayRGB1998.icm"])
def test_reference_profiles_against_srgb_converged(profile):
    path = _reference_profile(profile)
    names = ("srgb", "adobe-rgb", "rec2020")
    default = gamut.gamut_report(path, names)
    tight = gamut.gamut_report(path, names, rtol=TOLERANCE_FLOAT)
    mesh = gamut.gamut_report(path, names, method="mesh", points_per_edge=129)
    assert default["method"] == tight["method"] == "matrix"
    for ours, fine, sampled in zip(default["references"], tight["references"], mesh["references"]):
        for key in ("coverage_percent", "relative_volume_percent"):
            assert ours[key] == pytest.approx(fine[key], abs=TOLERANCE_EXACT_PP)
            assert ours[key] == pytest.approx(sampled[key], abs=0.01)
    srgb = default["references"][0]
    assert srgb["coverage_percent"] == pytest.approx(100.0, abs=0.01)
    assert srgb["relative_volume_percent"] > 140


@pytest.mark.parametrize("profile", ["Rec709.icm", "EBU3213_PAL.icm", "ProPhoto.icm"])
def test_report_tolerance_prints_what_the_exact_one_does(profile):
    # the report's looser quadrature (RTOL_REPORT) against RTOL_EXACT: the same text, the
    # floats within 1e-8 relative, the reference volumes the stored (exact) ones
    names = ("srgb", "display-p3", "adobe-rgb", "rec2020", "dci-p3")
    path = _reference_profile(profile)
    report = gamut.gamut_report(path, names)
    exact = gamut.gamut_report(path, names, rtol=gamut.RTOL_EXACT)
    assert gamut.RTOL_REPORT > gamut.RTOL_EXACT
    assert gamut.format_gamut_report(report) == gamut.format_gamut_report(exact)
    assert report["volume_cubic_lab"] == pytest.approx(exact["volume_cubic_lab"], rel=1e-8)
    for row, row_exact in zip(report["references"], exact["references"], strict=True):
        assert row["volume_cubic_lab"] == row_exact["volume_cubic_lab"]
        for key in ("coverage_percent", "relative_volume_percent"):
            assert row[key] == pytest.approx(row_exact[key], rel=1e-8)


def test_synthetic_profile_primaries_and_trc_independence():
    from profiles.icc import ParametricCurve, TabulatedCurve

    s_curve = TabulatedCurve(list(np.linspace(0, 1, 256) ** 3 * (3 - 2 * np.linspace(0, 1, 256))))
    curves = {
        "gamma 2.2": [_gamma(2.2)] * 3,
        "per channel": [
            _gamma(1.8),
            _gamma(2.4),
            ParametricCurve(3, (2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045)),
        ],
        "S-shaped table": [s_curve] * 3,
    }
    reports = {
        label: gamut.gamut_report(
            _synthetic_profile(WIDE_PRIMARIES, WHITE, trc, version=2 if "table" in label else 4),
            ("srgb", "display-p3"),
        )
        for label, trc in curves.items()
    }
    first = reports["gamma 2.2"]
    assert first["profile"] is None
    for report in reports.values():
        assert report["method"] == "matrix"
        # Absolute primaries: the colorant tags un-adapted through chad.
        np.testing.assert_allclose(list(report["primaries_xy"].values()), WIDE_PRIMARIES, atol=1e-4)
        np.testing.assert_allclose(report["white_xy"], WHITE, atol=1e-4)
        # The gamut of a matrix/TRC profile does not depend on the curves.
        assert report["volume_cubic_lab"] == pytest.approx(first["volume_cubic_lab"], rel=1e-6)
        for row, row_first in zip(report["references"], first["references"]):
            assert row["coverage_percent"] == pytest.approx(row_first["coverage_percent"], abs=1e-4)
    # And the sampled surface agrees, curves and all.
    mesh = gamut.gamut_report(
        _synthetic_profile(WIDE_PRIMARIES, WHITE, curves["S-shaped table"]),
        ("srgb",),
        method="mesh",
    )
    assert mesh["references"][0]["coverage_percent"] == pytest.approx(
        first["references"][0]["coverage_percent"], abs=0.01
    )
    assert mesh["volume_cubic_lab"] == pytest.approx(first["volume_cubic_lab"], rel=1e-4)


def test_synthetic_profile_with_black_offset():
    from profiles.icc import TabulatedCurve

    black = 0.004
    lifted = TabulatedCurve(list(black + (1 - black) * np.linspace(0, 1, 1024) ** 2.2))
    data = _synthetic_profile(WIDE_PRIMARIES, WHITE, [lifted] * 3)
    exact = gamut.gamut_report(data, ("srgb",))
    mesh = gamut.gamut_report(data, ("srgb",), method="mesh")
    plain = gamut.gamut_report(_synthetic_profile(WIDE_PRIMARIES, WHITE, [_gamma(2.2)] * 3))
    assert exact["method"] == "matrix"
    assert exact["volume_cubic_lab"] < 0.97 * plain["volume_cubic_lab"]
    assert mesh["volume_cubic_lab"] == pytest.approx(exact["volume_cubic_lab"], rel=1e-4)
    assert mesh["references"][0]["coverage_percent"] == pytest.approx(
        exact["references"][0]["coverage_percent"], abs=0.01
    )


def test_xy_coverage_of_a_display_inside_srgb():
    inner = [[0.60, 0.33], [0.31, 0.55], [0.16, 0.08]]
    report = gamut.gamut_report(_synthetic_profile(inner, [0.3127, 0.3290], [_gamma(2.2)] * 3))
    row = report["references"][0]
    srgb = colour.RGB_COLOURSPACES["sRGB"].primaries
    primaries = np.array(list(report["primaries_xy"].values()))
    assert row["xy_coverage_percent"] == pytest.approx(
        100 * _area(primaries) / _area(srgb), abs=1e-9
    )
    assert row["xy_coverage_percent"] == pytest.approx(100 * _area(inner) / _area(srgb), abs=0.02)
    uv = colour.xy_to_Luv_uv(primaries)
    assert row["upvp_coverage_percent"] == pytest.approx(
        100 * _area(uv) / _area(colour.xy_to_Luv_uv(srgb)), abs=1e-9
    )
    assert row["coverage_percent"] < 100.0
    assert row["coverage_percent"] == pytest.approx(row["relative_volume_percent"], abs=1e-6)


def test_report_from_path_equals_report_from_bytes():
    path = _reference_profile("DisplayP3.icm")
    from_path = gamut.gamut_report(path, ("srgb", "dci-p3"))
    from_bytes = gamut.gamut_report(path.read_bytes(), "srgb,dci-p3")
    assert from_path["profile"] == str(path)
    assert from_bytes["profile"] is None
    assert from_path["references"] == from_bytes["references"]
    assert [row["name"] for row in from_path["references"]] == ["srgb", "dci-p3"]


def test_report_errors(tmp_path):
    with pytest.raises(CalibError, match="missing.icc"):
        gamut.gamut_report(tmp_path / "missing.icc")
    text = tmp_path / "notes.icc"
    text.write_text("hello\n" * 40)
    with pytest.raises(FileFormatError, match="notes.icc"):
        gamut.gamut_report(text)
    with pytest.raises(CalibError, match="not an RGB display profile"):
        gamut.gamut_report(_reference_profile("lab2lab.icm"))
    with pytest.raises(CalibError, match="valid: srgb"):
        gamut.gamut_report(_reference_profile("sRGB.icm"), ("srgb", "prophoto"))
    with pytest.raises(CalibError, match="matrix, mesh"):
        gamut.gamut_report(_reference_profile("sRGB.icm"), method="hull")


def test_format_gamut_report():
    report = gamut.gamut_report(_reference_profile("DisplayP3.icm"), ("srgb", "adobe-rgb"))
    text = gamut.format_gamut_report(report)
    assert "DisplayP3 color profile" in text
    assert "sRGB" in text and "Adobe RGB (1998)" in text
    assert f"{report['references'][1]['coverage_percent']:.2f}%" in text
    assert "1.48 × sRGB" in text
    assert "Traceback" not in text


def test_the_quadratures_gauss_legendre_rule_is_numpys():
    from calib.gamut.volume import GAUSS_LEGENDRE_6

    nodes, weights = np.polynomial.legendre.leggauss(6)
    np.testing.assert_array_equal(GAUSS_LEGENDRE_6[0], nodes)
    np.testing.assert_array_equal(GAUSS_LEGENDRE_6[1], weights)
