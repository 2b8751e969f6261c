"""Per-jump settle waits: the fitted response, the waits it gives, and the measuring order."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from calib.calibrate import measure
from calib.patches import PlanSpec, make_plan
from calib.sequence import Runner
from calib.specs import run_specs
from calib.timing.latency import measure_latency
from calib.timing.order import measuring_order, order_for_settling
from calib.timing.settle import LuminanceGuess, SettleModel, mean_step_response
from drivers.sim import make_simulation
from profiles.argyll import read_ti3

TOLERANCE = 0.002
JUMPS = [(1.0, 0.0), (0.0, 1.0), (1.0, 0.5), (0.5, 0.1), (0.2, 0.25), (0.0, 0.05), (0.9, 0.02)]


def test_mean_step_response_is_the_exact_mean_of_the_exponential() -> None:
    tau, delay = 0.05, 0.02
    start, end = np.array([0.0, 0.01, 0.03, 0.2]), np.array([0.01, 0.05, 0.2, 0.4])
    expected = []
    for a, b in zip(start, end):
        t = np.linspace(a, b, 200_001)
        f = np.where(t < delay, 0.0, 1.0 - np.exp(-(t - delay) / tau))
        expected.append(np.trapezoid(f, t) / (b - a))
    assert mean_step_response(start, end, delay, tau) == pytest.approx(expected, abs=1e-6)
    # tau 0 is a step at the delay
    assert mean_step_response([0.0], [0.04], delay, 0.0).tolist() == pytest.approx([0.5])


def test_wait_follows_the_jump() -> None:
    model = SettleModel(0.05, 0.02, 0.03, tolerance=0.002, margin_s=0.01)
    # down from 100 to 1: the fall constant, ln(99 / 0.002)
    assert model.wait_s(100.0, 1.0) == pytest.approx(0.05 + 0.03 * math.log(99 / 0.002) + 0.01)
    assert model.wait_s(1.0, 100.0) == pytest.approx(0.05 + 0.02 * math.log(0.99 / 0.002) + 0.01)
    # a step already within tolerance waits only the delay
    assert model.wait_s(100.0, 100.1) == pytest.approx(0.06)
    assert model.wait_s(None, 5.0) == model.worst_wait_s > model.wait_s(100.0, 1.0)
    # a guessed step in units of white
    assert model.wait_for_step_s((0.99, 0.01, False)) == pytest.approx(model.wait_s(100.0, 1.0))
    assert model.wait_for_step_s(None) == model.worst_wait_s
    assert SettleModel.from_dict(json.loads(json.dumps(model.as_dict()))) == model


def test_luminance_guess_learns_white_and_black_and_sees_colour_changes() -> None:
    guess = LuminanceGuess(factor=1.0, floor=0.0)
    grey, red, green = np.full(3, 0.5), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    assert guess.step(grey, red) is None
    guess.note(np.ones(3), 200.0)
    assert guess.step(grey, red) is None
    guess.note(np.zeros(3), 0.2)
    assert guess.step(None, red) is None  # nothing shown before
    jump, level, rising = guess.step(np.zeros(3), grey)
    assert level == pytest.approx(0.001 + 0.999 * 0.5**2.2) and rising
    assert jump == pytest.approx(0.999 * 0.5**2.2)
    # red to green: the luminance rises by 0.5, but both sub-pixels change
    jump, level, rising = guess.step(red, green)
    assert jump == pytest.approx(0.999 * (0.2126 + 0.7152)) and rising


@pytest.mark.parametrize(
    "options",
    [{}, {"pipeline_delay_s": 0.1}, {"response_time_s": 0.08}, {"response_time_s": 0.3}],
    ids=["preset", "delay", "slow", "very-slow"],
)
@pytest.mark.parametrize("preset", ["ips", "wide"])
def test_fitted_waits_settle_the_simulated_display_without_waiting_far_too_long(
    preset: str, options: dict[str, float]
) -> None:
    display, meter, generator = make_simulation(preset, seed=1, **options)
    model = measure_latency(generator, meter, display.clock).settle_model(TOLERANCE)
    for before, after in JUMPS:
        display.show((before,) * 3)
        display.clock.sleep(10.0)
        Y_before = display.XYZ_cd_m2(np.full(3, before))[1]
        Y_after = display.XYZ_cd_m2(np.full(3, after))[1]
        shown_s = display.clock.monotonic()
        display.show((after,) * 3)
        wait_s = model.wait_s(Y_before, Y_after)
        left = abs(display.emitted_XYZ_cd_m2(shown_s + wait_s)[1] - Y_after) / Y_after
        assert left <= TOLERANCE, (before, after, wait_s)
        tau = display.fall_time_constant_s if Y_after < Y_before else display.rise_time_constant_s
        ratio = max(abs(Y_after - Y_before) / (TOLERANCE * Y_after), 1.0)
        true_s = display.pipeline_delay_s + tau * math.log(ratio)
        # readings of 0.2 s cannot tell a 0.1 s delay from a slower response: allow 3 x
        assert wait_s < 3.0 * true_s + 0.1, (before, after, wait_s, true_s)


def test_order_walks_gently_and_keeps_the_drift_anchors() -> None:
    plan = make_plan(PlanSpec(space_filling=64, verification=32))
    order = measuring_order(plan.RGB, plan.roles)
    assert sorted(order.tolist()) == list(range(len(plan)))
    fit = int(plan.mask("fit").sum())
    # the fitting set first, then the verification set
    assert set(order[:fit].tolist()) == set(range(fit))
    # white and blacks open the fitting set; white closes it
    assert order[:3].tolist() == [0, 1, 2] and order[fit - 1] == fit - 1
    luma = np.clip(plan.RGB, 0, 1) ** 2.2 @ [0.2126, 0.7152, 0.0722]
    walked = np.abs(np.diff(luma[order])).sum()
    assert walked < 0.25 * np.abs(np.diff(luma)).sum()
    assert order_for_settling(plan.RGB[:5], after=[1.0, 1.0, 1.0])[0] == 0  # nearest to white


def test_runner_waits_less_in_the_settling_order_than_in_plan_order() -> None:
    plan = make_plan(PlanSpec(space_filling=32, verification=16))
    totals = {}
    for name, order in (("plan", None), ("walk", measuring_order(plan.RGB, plan.roles))):
        display, meter, generator = make_simulation("ips", seed=3)
        latency = measure_latency(generator, meter, display.clock)
        model = latency.settle_model()
        runner = Runner(generator, meter, display.clock, settle_model=model)
        measured = runner.run(plan.RGB, plan.sample_ids, order=order)
        assert sorted(p.index for p in measured) == list(range(len(plan)))
        totals[name] = runner.settle_total_s
        # the first wait, before white and black are known, is the worst jump's
        assert runner.settle_total_s >= model.worst_wait_s
    # waits grow with the log of the jump, so the walk saves a little (about a tenth here)...
    assert totals["walk"] < 0.95 * totals["plan"]
    # ...and sizing each wait by its jump saves much against one wait for a grey step
    assert totals["walk"] < 0.7 * len(plan) * latency.settle_time_s


def test_measured_settle_model_goes_to_the_journal_and_a_resume_keeps_it(tmp_path: Path) -> None:
    settings = run_specs(
        output=tmp_path / "d.icc",
        settle_time_s=None,
        patches=16,
        verify=8,
        grey_steps=3,
        ramp_steps=2,
        sim_stop_after=10,
    )
    with pytest.raises(Exception, match="Resume with"):
        measure(settings)
    journal = tmp_path / "d.journal.ti3"
    setup = json.loads(read_ti3(journal, allow_incomplete=True).keywords["TRISTIM_SETUP"])
    model = SettleModel.from_dict(setup["settle_model"])
    assert 0.0 < model.rise_time_constant_s < 0.2 and 0.0 < model.fall_time_constant_s < 0.2
    done = read_ti3(journal, allow_incomplete=True)
    plan = make_plan(settings.plan.plan_spec())
    order = measuring_order(plan.RGB, plan.roles)
    # the journal holds the first readings of the settling order, not of the plan order
    assert [int(i) - 1 for i in done.sample_ids] == order[: len(done.sample_ids)].tolist()
    resumed = measure(run_specs(output=tmp_path / "d.icc", resume=journal))
    assert resumed.from_journal == len(done.sample_ids)
    assert resumed.measured == len(plan) - len(done.sample_ids)


def test_planned_waits_estimate_what_the_runner_waits() -> None:
    plan = make_plan(PlanSpec(space_filling=32, verification=16))
    order = measuring_order(plan.RGB, plan.roles)
    display, meter, generator = make_simulation("ips", seed=3)
    model = measure_latency(generator, meter, display.clock).settle_model()
    planned = model.planned_waits_s(plan.RGB[order], black_to_white=1e-3)
    assert planned[0] == model.worst_wait_s
    runner = Runner(generator, meter, display.clock, settle_model=model)
    runner.run(plan.RGB, plan.sample_ids, order=order)
    # ips has a contrast near 1000:1, so the guess is the runner's own
    assert planned.sum() == pytest.approx(runner.settle_total_s, rel=0.05)
    assert model.planned_waits_s(plan.RGB).sum() > planned.sum()
