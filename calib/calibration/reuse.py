"""Readings of the calibration that the profile's plan takes as they are.

The last refinement pass measured greys through the final curves, the curves the profile
is then measured through: the same code values through the same curves are the same
patch. So a calibrating run's plan has its grey ramp at the refinement's levels
(:func:`plan_for_calibration`), and :func:`reused_readings` hands the plan the last
pass's readings of those greys and of its first white, and the characterisation's black
(the curves send black as it is; a black whose hue the calibration moved is the last
pass's reading of it). They are written to the journal under the plan's
sample ids too, so a resumed run and the ``.ti3`` see them as any other reading. The
plan's second black and its closing white are still measured: they show drift.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from calib.calibration.refine import REFINE_LEVELS

if TYPE_CHECKING:
    from collections.abc import Callable

    from calib.calibration.run import CalibrationResult
    from calib.patches import Plan, PlanSpec
    from calib.sequence import MeasuredPatch

__all__ = ["CALIBRATION_GREY_LEVELS", "plan_for_calibration", "reused_readings"]

#: The grey ramp of a calibrating run's plan: the refinement's levels below white.
CALIBRATION_GREY_LEVELS = tuple(sorted({v for v in REFINE_LEVELS if 0.0 < v < 1.0}))

#: The characterisation's black (:data:`calib.calibration.run.CHARACTERISATION_RGB`).
_BLACK_ID = "cal-c02"


def plan_for_calibration(spec: PlanSpec) -> PlanSpec:
    """Return the plan spec with its grey ramp at the refinement's levels (not for a chart)."""
    if spec.chart is not None:
        return spec
    return dataclasses.replace(spec, grey_levels=CALIBRATION_GREY_LEVELS)


def _calibration_patch(result: CalibrationResult, code: int) -> MeasuredPatch | None:
    """The reading of 8-bit grey ``code`` through the final curves, if there is one."""
    if code == 0 and np.all(result.curves[0] == 0.0):
        return result.patches.get(_BLACK_ID)
    if not result.refinement.passes:
        return None
    last = result.refinement.passes[-1].index
    return result.patches.get(f"cal-p{last}-{code:03d}a")


def reused_readings(
    result: CalibrationResult,
    plan: Plan,
    done: dict[str, MeasuredPatch],
    record: Callable[[MeasuredPatch], None],
) -> dict[str, MeasuredPatch]:
    """Return plan sample id → the calibration's reading of that patch (see the module
    notes), for fitting patches not in ``done``; each is passed to ``record`` (the journal)."""
    from calib.sequence import MeasuredPatch

    out: dict[str, MeasuredPatch] = {}
    taken: set[int] = set()
    for index, (sample_id, RGB) in enumerate(zip(plan.sample_ids, plan.RGB, strict=True)):
        code = round(float(RGB[0]) * 255)
        if (
            sample_id in done
            or plan.roles[index] != "fit"
            or np.ptp(RGB) != 0.0
            or abs(float(RGB[0]) * 255 - code) > 1e-6
            or (code in (0, 255) and code in taken)
        ):
            continue
        patch = _calibration_patch(result, code)
        if patch is None:
            continue
        taken.add(code)
        out[sample_id] = MeasuredPatch(index, sample_id, np.array(RGB, dtype=float), patch.reading)
        record(out[sample_id])
    return out
