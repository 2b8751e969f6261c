"""Verification figures, criteria, charts and expected colours on literal inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from calib.colorimetry import D50_XYZ
from calib.errors import CalibError
from calib.verification.charts import chart_named, load_chart
from calib.verification.criteria import CRITERIA_PRESETS, judge
from calib.verification.expected import reference_RGB_to_PCS
from calib.verification.figures import (
    Figures,
    delta_E_statistics,
    gamma_statistics,
    grey_balance,
    measured_to_PCS,
    parse_delta_E,
    white_delta_E2000,
)


def test_delta_E_statistics_by_hand():
    stats = delta_E_statistics(np.arange(1.0, 101.0))  # 1 … 100
    assert stats["mean"] == 50.5
    assert stats["max"] == 100.0
    assert stats["p95"] == pytest.approx(95.05)  # numpy's linear percentile
    assert stats["p99"] == pytest.approx(99.01)
    assert stats["count"] == 100
    assert delta_E_statistics([])["count"] == 0


def test_grey_balance_ignores_colours_and_greys_below_one_percent():
    RGB = [[0.5] * 3, [0.2] * 3, [0.05] * 3, [1.0, 0.0, 0.0], [1.0] * 3]
    Lab = [[76.0, 3.0, -4.0], [50.0, 0.0, 1.0], [5.0, 9.0, 9.0], [50.0, 70.0, 60.0], [100, 0, 0]]
    Y = [0.5, 0.2, 0.009, 0.2, 1.0]  # the 5 % grey is below 1 % of white
    result = grey_balance(RGB, Lab, Y)
    assert result == {"mean_dC": 2.0, "max_dC": 5.0, "ab_range": 3.0 + 5.0, "count": 3}
    assert grey_balance([[1.0, 0.0, 0.0]], [[50.0, 70.0, 60.0]], [0.2]) is None


def test_gamma_is_black_corrected_and_interpolated():
    V = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    black, white = 0.5, 100.5
    Y = black + (white - black) * V**2.4
    stats = gamma_statistics(V, Y, white, black)
    assert stats is not None
    for key in ("min", "mean", "max", "at_50"):
        assert stats[key] == pytest.approx(2.4, abs=1e-12)
    assert stats["at_10"] is None and stats["at_90"] is None  # outside 25-75 %
    assert stats["count"] == 3
    # gamma 2.0 below mid-grey, 3.0 above: 50 % reads 2.5 by linear interpolation
    Y = np.array([0.25**2.0, 0.75**3.0])
    stats = gamma_statistics([0.25, 0.75], Y, 1.0, 0.0)
    assert stats is not None and stats["at_50"] == pytest.approx(2.5)
    assert gamma_statistics([0.5], [0.2], 1.0, 0.0) is None


def test_white_delta_E_is_zero_for_the_expected_white_and_grows_with_a_tint():
    d65 = np.array([0.95047, 1.0, 1.08883])
    assert white_delta_E2000(d65 * 120, d65) == pytest.approx(0.0, abs=1e-9)
    warm = white_delta_E2000(np.array([0.98, 1.0, 1.0]), d65)
    assert 2.0 < warm < 10.0


def test_measured_white_maps_to_D50():
    white = np.array([180.0, 190.0, 220.0])
    assert measured_to_PCS(white, white) == pytest.approx(np.asarray(D50_XYZ), abs=1e-12)


def test_parse_delta_E():
    assert parse_delta_E("94,76") == ("2000", "94", "76")
    with pytest.raises(CalibError, match="unknown formula 2001"):
        parse_delta_E("2001")


def _figures(**changes: object) -> Figures:
    values: dict[str, object] = {
        "delta_E": {
            "2000": {"mean": 1.5, "p95": 3.0, "p99": 4.5, "max": 4.0, "count": 10},
            "76": {"mean": 3.0, "p95": 5.0, "p99": 6.0, "max": 7.0, "count": 10},
        },
        "white_delta_E2000": 2.0,
        "white_xy": (0.3127, 0.329),
        "white_Y_cd_m2": 120.0,
        "black_Y_cd_m2": 0.1,
        "contrast": 1200.0,
        "grey_balance": {"mean_dC": 1.0, "max_dC": 1.5, "ab_range": 2.0, "count": 5},
        "gamma": None,
    }
    values.update(changes)
    return Figures(**values)  # type: ignore[arg-type]


def test_displaycal_nominal_passes_at_its_limits_and_fails_just_past_them():
    at_limits = judge(_figures(), "displaycal")
    assert at_limits.passed and all(r.passed for r in at_limits.results)
    past = judge(_figures(white_delta_E2000=2.01), "displaycal")
    assert not past.passed
    assert [r.criterion.figure for r in past.results if not r.passed] == ["white_dE2000"]
    strict = judge(_figures(), "displaycal-recommended")
    failed = {r.criterion.figure for r in strict.results if r.passed is False}
    assert failed == {"white_dE2000", "mean_dE2000", "max_dE2000", "mean_dE76"} | {
        "grey_mean_dC",
        "grey_ab_range",
    }


def test_iso14861_uses_the_99th_percentile_and_missing_figures_are_not_evaluated():
    iso = judge(_figures(), "iso14861")
    assert [(r.criterion.figure, r.value) for r in iso.results] == [
        ("mean_dE2000", 1.5),
        ("p99_dE2000", 4.5),
    ]
    assert iso.passed
    assert not judge(
        _figures(delta_E={"2000": {"mean": 2.5, "p95": 4, "p99": 4.51, "max": 5, "count": 3}}),
        "iso14861",
    ).passed
    no_greys = judge(_figures(grey_balance=None), "displaycal")
    assert [r.passed for r in no_greys.results][-2:] == [None, None]
    assert no_greys.passed  # the other criteria passed
    with pytest.raises(CalibError, match="unknown --criteria"):
        judge(_figures(), "fogra")


def test_presets_carry_their_source():
    for criteria in CRITERIA_PRESETS.values():
        assert all("DisplayCAL" in c.source or "ISO" in c.source for c in criteria)


def test_chart_sizes_and_contents():
    sizes = {n: len(chart_named(n)) for n in ("greys", "ramps", "colorchecker", "extended")}
    assert sizes == {"greys": 21, "ramps": 62, "colorchecker": 26, "extended": 51}
    iso = chart_named("iso14861")
    assert len(iso) == 318 == len({tuple(rgb) for rgb in iso.RGB.round(9)})
    greys = chart_named("greys").RGB
    assert greys[0].tolist() == [0.0] * 3 and greys[-1].tolist() == [1.0] * 3
    checker = dict(zip(chart_named("colorchecker").patch_names, chart_named("colorchecker").RGB))
    # dark skin is about sRGB (115, 82, 68) (X-Rite's published sRGB values)
    assert np.abs(checker["dark skin"] * 255 - [115, 82, 68]).max() < 4
    one, again, other = (chart_named("random:20", seed=s).RGB for s in (1, 1, 2))
    assert np.array_equal(one, again) and not np.array_equal(one, other)
    assert one[:2].tolist() == [[1.0] * 3, [0.0] * 3]


def test_bad_charts_are_one_line_errors(tmp_path):
    for text, message in (
        ("random:1", "whole number"),
        ("random:many", "whole number"),
        ("nonsense", "unknown chart 'nonsense'"),
        (str(tmp_path / "missing.ti1"), "no such chart file"),
    ):
        with pytest.raises(CalibError, match=message):
            load_chart(text)
    bad = tmp_path / "bad.ti1"
    bad.write_text("CTI1\nBEGIN_DATA\n")
    with pytest.raises(CalibError, match="bad.ti1"):
        load_chart(bad)


def test_ti1_chart_is_read(tmp_path):
    from profiles.argyll import write_ti1

    path = tmp_path / "c.ti1"
    write_ti1(path, [[1.0, 1.0, 1.0], [0.5, 0.25, 0.0]])
    chart = load_chart(path)
    assert len(chart) == 2 and chart.RGB[1].tolist() == [0.5, 0.25, 0.0]


def test_reference_spaces():
    white = reference_RGB_to_PCS("srgb", [1.0, 1.0, 1.0])
    assert white == pytest.approx(np.asarray(D50_XYZ), abs=1e-4)
    # BT.1886 (2.4) is darker at mid-grey than the sRGB curve
    assert reference_RGB_to_PCS("rec709", [0.5] * 3)[1] == pytest.approx(0.5**2.4, rel=1e-4)
    assert reference_RGB_to_PCS("srgb", [0.5] * 3)[1] == pytest.approx(0.21404, rel=1e-4)
    assert math.isclose(reference_RGB_to_PCS("adobe-rgb", [0.5] * 3)[1], 0.5 ** (563 / 256))


def _lut_profile():
    """An RGB → XYZ LUT profile (A2B0 only) of sRGB with a little crosstalk, 17³ nodes."""
    from profiles.icc.clut import CLUT
    from profiles.icc.curves import TabulatedCurve
    from profiles.icc.lut import LutAToB, XYZ_to_PCS_encoded
    from profiles.icc.profile import ICCProfile

    nodes = np.linspace(0.0, 1.0, 17)
    grid = np.stack(np.meshgrid(nodes, nodes, nodes, indexing="ij"), axis=-1)
    mixed = grid + 0.03 * grid[..., [1, 2, 0]] * grid  # not additive: no matrix describes it
    XYZ = reference_RGB_to_PCS("srgb", np.clip(mixed / mixed.max(), 0.0, 1.0))
    identity = (TabulatedCurve.identity(),) * 3
    a2b = LutAToB(b_curves=identity, clut=CLUT(XYZ_to_PCS_encoded(XYZ)), a_curves=identity)
    return ICCProfile(tags={"A2B0": a2b})


def test_lut_profiles_are_inverted_numerically_and_flag_what_they_cannot_show():
    from calib.verification.expected import ProfileColour, expected_patches

    colour = ProfileColour(_lut_profile())
    assert colour.is_lut
    RGB = np.random.default_rng(5).random((300, 3))
    back, outside = colour.PCS_to_RGB(colour.RGB_to_PCS(RGB))
    assert not outside.any()
    from calib.verification.figures import PCS_to_Lab

    residual = np.linalg.norm(
        PCS_to_Lab(colour.RGB_to_PCS(back)) - PCS_to_Lab(colour.RGB_to_PCS(RGB)), axis=1
    )
    assert residual.max() < 0.5
    # Adobe RGB's green is far outside an sRGB-like display: flagged, sent clipped
    patches = expected_patches(colour, [[0.0, 1.0, 0.0], [0.5, 0.5, 0.5]], "adobe-rgb")
    assert patches.out_of_gamut.tolist() == [True, False]
    assert np.all((patches.RGB_sent >= 0) & (patches.RGB_sent <= 1))
