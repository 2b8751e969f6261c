"""``select_model(screen=True)``: candidates ruled out by their self-fit, before their folds.

A candidate whose self-fit errors are already measurably worse than the best held-out
errors is ruled out; the others are cross-validated exactly as without the screen, and the
choice is the same. ``calib profile`` screens by default and its report says which
candidates were ruled out; ``--all-candidates`` cross-validates them all.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from calib.fit import fit_readings
from calib.report import _display_lines, format_display_report
from calib.verify import (
    SCREEN_MIN_PATCHES,
    SCREEN_STANDARD_ERRORS,
    _cross_validated,
    select_model,
)
from drivers.sim import SimulatedDisplay
from profiles.argyll import write_ti3
from tests.helpers import run_calib_in_process

CANDIDATES = ("matrix-gamma", "matrix-gog", "lut")


def chart(rng, count):
    """A targen-like chart: 4 whites, 4 blacks, the primaries, random colours."""
    return np.vstack([np.ones((4, 3)), np.zeros((4, 3)), np.eye(3), rng.random((count - 11, 3))])


def measured(preset, RGB, rng, noise=0.003):
    return SimulatedDisplay(preset).XYZ_cd_m2(RGB) * (1 + rng.normal(0, noise, RGB.shape))


def both(RGB, XYZ, candidates=CANDIDATES):
    return (
        select_model(RGB, XYZ, candidates=candidates),
        select_model(RGB, XYZ, candidates=candidates, screen=True),
    )


def assert_the_same_for_the_cross_validated(full, screened):
    assert screened.method == full.method
    assert screened.reason == full.reason
    assert list(screened.candidates) == [n for n in full.candidates if n in screened.candidates]
    assert set(screened.candidates) | set(screened.ruled_out) == set(full.candidates)
    for name in screened.candidates:
        np.testing.assert_array_equal(screened.heldout[name], full.heldout[name])
        assert screened.candidates[name] == full.candidates[name]


def test_matrix_models_on_woled_are_ruled_out_by_their_self_fit(rng):
    RGB = chart(rng, 150)
    full, screened = both(RGB, measured("woled", RGB, rng))
    assert full.method == "lut" and full.ruled_out == {}
    assert_the_same_for_the_cross_validated(full, screened)
    assert set(screened.ruled_out) == {"matrix-gamma", "matrix-gog"}
    for name, out in screened.ruled_out.items():
        assert out.against == "lut"
        assert out.excess > SCREEN_STANDARD_ERRORS * out.standard_error
        # ruled out on figures that are worse than the lut's held-out, and its
        # cross-validated figure (without the screen) is worse still
        assert out.folds == 0 and out.patches == len(full.heldout["lut"])
        assert out.mean > full.candidates["lut"]["mean"]
        assert full.candidates[name]["mean"] >= out.mean - 0.02


def test_an_additive_display_keeps_its_matrix_model_through_the_screen(rng):
    RGB = chart(rng, 120)
    full, screened = both(RGB, measured("ips", RGB, rng))
    assert full.method == "matrix-gog"
    assert_the_same_for_the_cross_validated(full, screened)
    assert "matrix-gog" in screened.candidates and "lut" in screened.candidates
    assert set(screened.ruled_out) <= {"matrix-gamma"}


def test_a_small_chart_is_not_screened(rng):
    for count in (16, 11 + SCREEN_MIN_PATCHES - 1):  # 5 and 49 patches scored
        RGB = chart(rng, count)
        XYZ = measured("woled", RGB, rng)
        full, screened = both(RGB, XYZ)
        assert screened.ruled_out == {}
        assert screened.method == full.method and screened.reason == full.reason
        assert list(screened.candidates) == list(full.candidates) == list(CANDIDATES)
    assert screened.reason.startswith("lowest") or "not measurably worse" in screened.reason


def test_the_folds_stop_once_measurably_worse_than_the_best(rng):
    RGB = chart(rng, 150)
    XYZ = measured("woled", RGB, rng)
    plain = _cross_validated(RGB, XYZ, "matrix-gog", 5, 0, None)
    assert plain.ruled_out is None and np.all(np.isfinite(plain.heldout))
    # against its own errors: never measurably worse, every fold, the same errors
    same = _cross_validated(RGB, XYZ, "matrix-gog", 5, 0, None, against=("it", plain.heldout))
    assert same.ruled_out is None
    np.testing.assert_array_equal(same.heldout, plain.heldout)
    # against errors far lower: out once SCREEN_MIN_PATCHES are held out (the first
    # fold's 28 of the 139 scored patches are too few), on those folds' patches only
    better = np.full_like(plain.heldout, 0.1)
    out = _cross_validated(RGB, XYZ, "matrix-gog", 5, 0, None, against=("oracle", better))
    assert out.ruled_out is not None
    assert out.ruled_out.folds == 2 and out.ruled_out.against == "oracle"
    first = np.isfinite(out.heldout)
    assert out.ruled_out.patches == int(first.sum()) == 56 >= SCREEN_MIN_PATCHES
    np.testing.assert_array_equal(out.heldout[first], plain.heldout[first])
    assert out.ruled_out.mean == pytest.approx(plain.heldout[first].mean())
    assert out.ruled_out.excess == pytest.approx(plain.heldout[first].mean() - 0.1)


def test_the_report_lists_the_ruled_out(rng):
    RGB = chart(rng, 80)
    result = fit_readings(RGB, measured("woled", RGB, rng), screen=True)
    choice = result.report.to_json()["model_choice"]
    ruled_out = choice["candidates_ruled_out"]
    matrix = {
        "matrix-gamma",
        "matrix-gog-shared",
        "matrix-para-shared",
        "matrix-gog",
        "matrix-para",
        "matrix-shaper",
    }
    assert matrix <= set(ruled_out)
    assert "lut" in choice["candidates_cv_dE2000"]
    assert set(ruled_out) | set(choice["candidates_cv_dE2000"]) == matrix | {"lut-para", "lut"}
    assert all(ruled_out[name]["folds"] == 0 for name in matrix)
    assert ruled_out["matrix-gog"]["against"] in ("lut-para", "lut")
    lines = format_display_report(result.report).splitlines()
    line = next(text for text in lines if text.strip().startswith("matrix-gog "))
    out = ruled_out["matrix-gog"]
    assert line.split() == [
        "matrix-gog",
        "ruled",
        "out,",
        "not",
        "cross-validated:",
        "self-fit",
        "ΔE2000",
        "mean",
        f"{out['mean']:.3f}",
        "on",
        f"{out['patches']}",
        "patches,",
        f"{out['excess']:+.3f}",
        "±",
        f"{out['standard_error']:.3f}",
        "per",
        "patch",
        "over",
        f"{out['against']}'s",
        "held-out",
    ]


def test_a_candidate_ruled_out_after_its_folds_is_reported_so(rng):
    RGB = chart(rng, 40)
    report = fit_readings(RGB, measured("woled", RGB, rng), screen=True).report.to_json()
    report["model_choice"].setdefault("candidates_ruled_out", {})["lut-para"] = {
        "mean": 0.988,
        "excess": 0.135,
        "standard_error": 0.04,
        "against": "lut",
        "folds": 2,
        "patches": 223,
    }
    lines = [line.strip() for line in _display_lines(report, ())]
    assert (
        "lut-para           ruled out after 2 folds: held-out ΔE2000 mean 0.988 on 223 "
        "patches, +0.135 ± 0.040 per patch over lut's held-out"
    ) in lines


def test_calib_profile_screens_and_all_candidates_does_not(rng, tmp_path: Path):
    RGB = chart(rng, 80)
    write_ti3(tmp_path / "w.ti3", RGB, measured("woled", RGB, rng), description="woled")
    reports = {}
    for label, extra in (("screened", ()), ("all", ("--all-candidates",))):
        done = run_calib_in_process(
            "profile",
            "w.ti3",
            "-o",
            f"{label}.icc",
            "--json",
            "--description",
            "w",
            *extra,
            cwd=tmp_path,
        )
        assert done.returncode == 0, done.stderr
        reports[label] = json.loads(done.stdout)["model_choice"]
    screened, every = reports["screened"], reports["all"]
    assert "candidates_ruled_out" not in every
    ruled_out = screened["candidates_ruled_out"]
    assert {"matrix-gamma", "matrix-shaper"} <= set(ruled_out)
    cross_validated = screened["candidates_cv_dE2000"]
    assert set(ruled_out) | set(cross_validated) == set(every["candidates_cv_dE2000"])
    for name, stats in cross_validated.items():
        assert stats == every["candidates_cv_dE2000"][name]
    assert screened["reason"] == every["reason"]
    # the same profile, but for the header's date and ID
    assert (tmp_path / "screened.icc").read_bytes()[128:] == (tmp_path / "all.icc").read_bytes()[
        128:
    ]
