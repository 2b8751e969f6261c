"""``--dry-run``: the plan and the measuring time it should take, without measuring.

With the built-in simulator the estimate is exact for the simulated display: the same
plan is run on a fresh copy of it in simulated time (instantly), settle measurement and
adaptive choices included. With a real meter nothing is opened; the time is the patch
count times the settle wait plus a nominal reading time per meter (stated in the output),
so it is only as good as those assumptions.
"""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

from calib.adaptive import start_set
from calib.estimate import nominal_estimate_line
from calib.patches import (
    CALIBRATING_LUT_PLAN_FIT_PATCHES,
    LUT_PLAN_FIT_PATCHES,
    MILD_LUT_PLAN_FIT_PATCHES,
    make_plan,
)
from calib.progress import quiet
from calib.specs import JournalSpec, RunSpecs

__all__ = ["EXACT_TRIAL_MAX_PATCHES", "dry_run_lines"]

#: Plans up to this size are run on the simulator to estimate their time exactly; a larger
#: one (a big chart) from a run of this many of its patches, scaled, so that the estimate
#: takes seconds whatever the size.
EXACT_TRIAL_MAX_PATCHES = 1000


def _fixed_plan_lines(specs: RunSpecs) -> tuple[list[str], int]:
    plan = make_plan(specs.plan.plan_spec())
    fit, verify = int(plan.mask("fit").sum()), int(plan.mask("verify").sum())
    if specs.plan.chart is not None:
        return [f"Plan           the {len(plan)} patches of {specs.plan.chart}"], len(plan)
    spec = plan.spec
    lines = [
        f"Plan           {len(plan)} patches: {fit} to fit (white ×{spec.white_repeats}, "
        f"black ×{spec.black_repeats}, primary ramps 3×{spec.ramp_steps}, grey ramp "
        f"{len(spec.grey_levels) or spec.grey_steps}, space filling {spec.space_filling}) "
        f"and {verify} held out for verification"
    ]
    if spec.grow_for_lut and fit < MILD_LUT_PLAN_FIT_PATCHES and specs.calibration.active:
        lines.append(
            f"               if the channels do not add, the fit set grows to "
            f"{MILD_LUT_PLAN_FIT_PATCHES} (under 10 % off) or "
            f"{CALIBRATING_LUT_PLAN_FIT_PATCHES} for the LUT model, measured through the "
            f"curves (--patches N keeps it as planned)"
        )
    elif spec.grow_for_lut and fit < LUT_PLAN_FIT_PATCHES:
        lines.append(
            f"               if the channels do not add, the fit set grows to "
            f"{MILD_LUT_PLAN_FIT_PATCHES} (under 10 % off) or {LUT_PLAN_FIT_PATCHES} "
            f"for the LUT model (--patches N keeps it as planned)"
        )
    return lines, len(plan)


def _adaptive_lines(specs: RunSpecs) -> tuple[list[str], int, int]:
    spec = specs.plan.adaptive_spec()
    first = len(start_set(spec.seed))
    target = (
        "none"
        if spec.accuracy_dE is None
        else f"{spec.accuracy_dE:g} ΔE2000 (mean, cross-validated)"
    )
    budget = f"{spec.max_patches} patches"
    if spec.time_budget_s is not None:
        budget += f" or {spec.time_budget_s:g} s"
    return (
        [
            f"Plan           adaptive: a start set of {first} patches (white, black, primaries, "
            "secondaries, greys, half primaries, mixes), then rounds of about 30 % more",
            f"Target         {target}; budget {budget}; then {spec.verification} verification "
            "patches",
        ],
        first + spec.verification,
        spec.max_patches + spec.verification,
    )


def dry_run_lines(specs: RunSpecs) -> list[str]:
    """Return the lines ``--dry-run`` prints for these specs."""
    if specs.plan.adaptive:
        lines, low, high = _adaptive_lines(specs)
    else:
        lines, count = _fixed_plan_lines(specs)
        low = high = count
    if specs.devices.meter != "sim":
        meter = specs.devices.meter
        return [*lines, nominal_estimate_line(meter, specs.devices.settle_time_s, low, high)]
    if high > EXACT_TRIAL_MAX_PATCHES:
        return [*lines, _sampled_estimate_line(specs)]
    from calib.calibrate import measure

    with tempfile.TemporaryDirectory(prefix="tristim-dry-run-") as folder:
        trial = dataclasses.replace(
            specs,
            journal=JournalSpec(output=Path(folder) / "dry.icc"),
            devices=dataclasses.replace(specs.devices, stop_after=None),
        )
        with quiet():  # the trial's notices are not this run's
            result = measure(trial)
    fit = int(result.plan.mask("fit").sum())
    lines.append(
        f"Estimate       {result.measuring_time_s:.0f} s of measuring for {len(result.plan)} "
        f"patches ({fit} fitted): the same run on the simulated display "
        f"'{specs.devices.preset}'"
    )
    return lines


def _sampled_estimate_line(specs: RunSpecs) -> str:
    """Estimate a large fixed plan from a simulated run of a random sample of its patches.

    The sample is measured as the real run would measure it (settle measurement, order,
    dark readings taking longer), and its time scaled by the plan's size: jumps between
    a sample's patches are larger than between the plan's, so this errs long.
    """
    import numpy as np

    from calib.calibrate import measure
    from profiles.argyll import write_ti1

    plan = make_plan(specs.plan.plan_spec())
    rng = np.random.default_rng(specs.plan.seed)
    sample = plan.RGB[np.sort(rng.choice(len(plan), EXACT_TRIAL_MAX_PATCHES, replace=False))]
    with tempfile.TemporaryDirectory(prefix="tristim-dry-run-") as folder:
        chart = Path(folder) / "sample.ti1"
        write_ti1(chart, sample)
        trial = dataclasses.replace(
            specs,
            journal=JournalSpec(output=Path(folder) / "dry.icc"),
            devices=dataclasses.replace(specs.devices, stop_after=None),
            plan=dataclasses.replace(specs.plan, chart=chart),
        )
        with quiet():
            result = measure(trial)
    total_s = result.measuring_time_s * len(plan) / len(sample)
    return (
        f"Estimate       about {total_s:.0f} s of measuring for {len(plan)} patches: "
        f"{len(sample)} of them, chosen at random, run on the simulated display "
        f"'{specs.devices.preset}' and scaled"
    )
