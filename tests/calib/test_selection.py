"""``auto``'s choice: the simplest model not measurably worse on the same held-out patches.

The rule on made-up held-out errors (a tie under noise, a small but consistent gain, a
gain below notice), then on simulated displays where it must pick each family: an
additive display keeps a matrix model, a mildly non-additive one gets the LUT once the
chart shows it is better.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from calib.verify import AUTO_FLOOR_DE, select_model, simplest_not_worse
from drivers.sim import SimulatedDisplay
from drivers.sim.presets import DISPLAY_PRESETS


def standardised(rng, count):
    """``count`` numbers of mean exactly 0 and sample standard deviation exactly 1."""
    z = rng.normal(size=count)
    return (z - z.mean()) / z.std(ddof=1)


def held_out(rng, count, *, excess_mean, excess_sd):
    """Two candidates' per-patch errors: ``complex`` and ``simple`` = complex + an excess."""
    complex_ = 0.3 + 0.15 * np.abs(rng.normal(size=count))
    simple = complex_ + excess_mean + excess_sd * standardised(rng, count)
    return {"simple": simple, "complex": complex_}


def test_a_tie_under_noise_keeps_the_simpler_model(rng):
    # 0.03 worse on average, but ± 0.2 patch to patch: 0.032 standard error on 40 patches
    heldout = held_out(rng, 40, excess_mean=0.03, excess_sd=0.2)
    chosen, why = simplest_not_worse(heldout)
    assert chosen == "simple"
    assert "not measurably worse" in why and "+0.030 ± 0.032" in why and "40 held-out" in why


def test_a_small_consistent_gain_takes_the_better_model(rng):
    # issue 13's file: the shared curve 0.037 worse than the LUT; the old fixed 0.05
    # tolerance kept the curve, but patch by patch the excess is 0.037 ± 0.008
    heldout = held_out(rng, 40, excess_mean=0.037, excess_sd=0.05)
    chosen, why = simplest_not_worse(heldout)
    assert chosen == "complex"
    assert why.startswith("lowest 5-fold cross-validated mean")


def test_the_margin_shrinks_as_the_chart_grows(rng):
    # the same excess and spread: a tie on 20 patches, measurably worse on 400
    assert simplest_not_worse(held_out(rng, 20, excess_mean=0.03, excess_sd=0.15))[0] == "simple"
    assert simplest_not_worse(held_out(rng, 400, excess_mean=0.03, excess_sd=0.15))[0] == (
        "complex"
    )


def test_a_gain_nobody_sees_keeps_the_simpler_model(rng):
    # consistent, so many standard errors, but below the floor
    heldout = held_out(rng, 200, excess_mean=AUTO_FLOOR_DE / 2, excess_sd=0.001)
    assert simplest_not_worse(heldout)[0] == "simple"


def test_the_simplest_of_several_ties_is_chosen(rng):
    best = 0.3 + 0.1 * np.abs(rng.normal(size=60))
    heldout = {
        "a": best + 0.2,  # measurably worse
        "b": best + 0.01 + 0.1 * standardised(rng, 60),  # a tie
        "c": best + 0.005,
        "d": best,
    }
    assert simplest_not_worse(heldout)[0] == "b"


def chart(rng, count):
    """A targen-like chart: 4 whites, 4 blacks, the primaries, random colours."""
    return np.vstack([np.ones((4, 3)), np.zeros((4, 3)), np.eye(3), rng.random((count - 11, 3))])


def measured(preset, RGB, rng, noise=0.003):
    return SimulatedDisplay(preset).XYZ_cd_m2(RGB) * (1 + rng.normal(0, noise, RGB.shape))


@pytest.mark.parametrize("preset", ["ips", "wide"])
def test_an_additive_display_keeps_a_matrix_model(preset, rng):
    RGB = chart(rng, 100)
    choice = select_model(
        RGB,
        measured(preset, RGB, rng),
        candidates=("matrix-gog-shared", "matrix-gog", "matrix-shaper", "lut"),
    )
    assert choice.method in ("matrix-gog-shared", "matrix-gog"), choice.reason


def test_a_mildly_non_additive_display_gets_the_lut_once_it_is_measurably_better():
    # the crosstalk preset's pattern at 0.3 of its strength (a few % on the secondaries)
    base = DISPLAY_PRESETS["crosstalk"]
    mild = replace(base, crosstalk=tuple(tuple(0.3 * k for k in row) for row in base.crosstalk))
    candidates = ("matrix-gog-shared", "matrix-gog", "lut")
    for count, expected in ((30, "matrix-gog-shared"), (250, "lut")):
        rng = np.random.default_rng(1)
        RGB = chart(rng, count)
        choice = select_model(RGB, measured(mild, RGB, rng), candidates=candidates)
        # 30 patches: the LUT is 0.03 better, ± 0.04: a tie, so the simplest;
        # 250: 0.016 better, measurably
        assert choice.method == expected, choice.reason


def test_a_candidate_without_a_finite_score_is_never_the_best(rng):
    heldout = held_out(rng, 30, excess_mean=0.2, excess_sd=0.05)
    heldout = {"broken": np.full(30, np.nan), **heldout}
    assert simplest_not_worse(heldout)[0] == "complex"
