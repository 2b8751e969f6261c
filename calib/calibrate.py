"""A calibration run, start to end: specs → plan → runner → readings → fit → profile → report.

:func:`measure` opens the devices (:mod:`calib.devices`), lays out the plan
(:mod:`calib.patches`, or the adaptive run of :mod:`calib.adaptive`), measures it through
the :class:`calib.sequence.Runner` into the journal (:mod:`calib.journal`) and returns the
:class:`calib.records.Measurements`. :func:`run_calibration` fits them (:mod:`calib.fit`),
writes the profile and the ``.ti3`` and returns the :class:`calib.records.CalibrationReport`.
This module only orchestrates: each step lives in the module named.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from calib.devices import Devices, open_devices
from calib.errors import CalibError
from calib.journal import (
    calibration_json,
    check_journal_matches,
    create_journal,
    finishing_hint,
    fit_json,
    journalled,
    read_resume_state,
    resumed_specs,
    setup_json,
)
from calib.patches import Plan, PlanSpec, grown_plan, make_plan, plan_readings
from calib.profiling import profile_file, written_profile
from calib.records import CalibrationReport, Measurements, PatchCounts, Timing
from calib.sequence import MeasuredPatch, Runner
from calib.specs import DEFAULT_SETTLE_S, FitSpec, RunSpecs

if TYPE_CHECKING:
    from calib.adaptive import AdaptiveSpec
    from calib.progress import Progress
    from profiles.argyll import Ti3Journal

__all__ = ["measure", "profile_file", "run_calibration"]

log = logging.getLogger(__name__)


def measure(
    specs: RunSpecs,
    *,
    devices: Devices | None = None,
    progress: Progress | None = None,
    ask: Callable[[str], None] | None = None,
) -> Measurements:
    """Measure the whole plan, journalling each reading; resume when the specs say so.

    ``devices`` are opened from ``specs.devices`` unless given (tests pass a real driver
    against a served simulator); given devices are driven with ``--settle`` (or the
    journal's timing), without a latency measurement.
    """
    specs.calibration.check()
    if specs.journal.resume is not None and _finished(specs.journal.resume):
        return _from_finished_journal(specs)
    with contextlib.ExitStack() as cleanup:  # until measuring takes over the closing
        journal = _locked_for_resume(specs)
        if journal is not None:
            cleanup.callback(journal.close)
        start = _starting_point(specs)
        timing = start.timing
        if devices is None:
            devices, timing = open_devices(start.specs.devices, ask=ask, timing=timing)
        cleanup.callback(devices.close)
        if timing is None:
            timing = Timing(settle_time_s=specs.devices.settle_time_s or DEFAULT_SETTLE_S)
        if journal is None:
            journal = _new_journal(start, devices, timing)
        cleanup.pop_all()
    specs = start.specs
    calibration = None
    if specs.calibration.active:
        from calib.calibration.phase import calibrate_devices, reuse_in_plan

        with journalled(journal, devices, specs.journal, finish=False):
            calibration = calibrate_devices(
                specs, devices, _runner(specs, devices, timing, journal), start.calibration_done
            )
        if start.adaptive is None:  # the last pass's greys are the plan's greys
            start.done.update(reuse_in_plan(calibration, start.plan, start.done, journal))
    if start.adaptive is not None:
        taken = _measure_adaptive(
            specs, devices, timing, start.adaptive, start.plan.spec, journal, start.done
        )
    else:
        taken = _measure_plan(specs, devices, timing, start.plan, journal, start.done, progress)
    with_latency = calibration and calibration.with_latency(timing.latency_readings)
    return dataclasses.replace(taken, calibration=with_latency)


@dataclass(frozen=True)
class _Start:
    """Where a run starts: its specs (a resume's from the journal), plan and readings."""

    specs: RunSpecs
    plan: Plan
    adaptive: AdaptiveSpec | None
    timing: Timing | None
    done: dict[str, MeasuredPatch]
    calibration_done: dict[str, MeasuredPatch] = dataclasses.field(default_factory=dict)


def _starting_point(specs: RunSpecs) -> _Start:
    """Return the plan to measure: a new one, or the journal's with its readings."""
    done: dict[str, MeasuredPatch] = {}
    timing = None
    adaptive = specs.plan.adaptive_spec() if specs.plan.adaptive else None
    plan_spec: PlanSpec = specs.plan.plan_spec(calibrating=specs.calibration.active)
    if specs.journal.resume is not None:
        state = read_resume_state(specs.journal.resume)
        specs = resumed_specs(specs, state, specs.journal.resume)
        plan_spec, adaptive, timing, done = state.plan, state.adaptive, state.timing, state.done
    from calib.calibration.run import is_calibration_id

    calibration_done = {k: v for k, v in done.items() if is_calibration_id(k)}
    done = {k: v for k, v in done.items() if not is_calibration_id(k)}
    plan = make_plan(plan_spec)
    if adaptive is None:
        plan = grown_plan(plan, done)
        check_journal_matches(plan, done, specs.journal.path)
    else:
        adaptive.check()  # before anything opens or is written
    return _Start(specs, plan, adaptive, timing, done, calibration_done)


def _new_journal(start: _Start, devices: Devices, timing: Timing) -> Ti3Journal:
    keywords = {
        "TRISTIM_PLAN": start.plan.spec.to_json(),
        "TRISTIM_SETUP": setup_json(start.specs.devices, timing),
        "TRISTIM_FIT": fit_json(start.specs.fit),
    }
    if start.adaptive is not None:
        keywords["TRISTIM_ADAPTIVE"] = start.adaptive.to_json()
    if start.specs.calibration.active:
        keywords["TRISTIM_CALIBRATION"] = calibration_json(start.specs.calibration)
    meter = devices.meter.identity
    return create_journal(start.specs.journal, instrument=meter, keywords=keywords)


def _finished(journal: Path) -> bool:
    from profiles.argyll import read_ti3

    return read_ti3(journal, allow_incomplete=True).complete


def _from_finished_journal(specs: RunSpecs) -> Measurements:
    """Take every reading from a finished journal (a run that stopped after measuring:
    a full disk, a kill during the fit): nothing is opened or measured."""
    from calib.adaptive import replay_adaptive

    path = specs.journal.path
    start = _starting_point(specs)
    plan, done = start.plan, start.done
    if start.adaptive is not None:
        name = str(path)
        result = replay_adaptive(
            start.adaptive, done, model=start.specs.fit.model, journal_name=name
        )
        plan = Plan(plan.spec, result.RGB, result.roles)
        XYZ = result.XYZ_cd_m2
    else:
        missing = [i for i in plan.sample_ids if i not in done]
        if missing:
            raise CalibError(f"{path}: the finished journal lacks patches {', '.join(missing[:5])}")
        XYZ = np.array([done[i].reading.XYZ_cd_m2 for i in plan.sample_ids])
        result = None
    log.info("%s holds every reading: nothing to measure", path)
    calibration = None
    if start.specs.calibration.active:
        from calib.calibration.phase import replay_calibration

        calibration = replay_calibration(start.specs, start.calibration_done)
    return Measurements(
        calibration=calibration,
        plan=plan,
        XYZ_cd_m2=XYZ,
        instrument=_instrument_of(path),
        journal=path,
        measured=0,
        from_journal=len(plan),
        measuring_time_s=0.0,
        adaptive=result,
        fit=start.specs.fit,
    )


def _instrument_of(journal: Path) -> str:
    from profiles.argyll import read_ti3

    keywords = read_ti3(journal).keywords
    return str(keywords.get("TARGET_INSTRUMENT", keywords.get("INSTRUMENT", "journal")))


def _locked_for_resume(specs: RunSpecs) -> Ti3Journal | None:
    """Open (and lock) the journal to resume before anything reads it or opens a device, so
    that a second run on the same journal stops at once with "in use by PID …"."""
    if specs.journal.resume is None:
        return None
    from profiles.argyll import Ti3Journal

    return Ti3Journal.open_existing(specs.journal.resume)


def _runner(
    specs: RunSpecs,
    devices: Devices,
    timing: Timing,
    journal: Ti3Journal | None = None,
    on_reading: Callable[[MeasuredPatch], None] | None = None,
) -> Runner:
    if journal is not None:
        record_in = journal

        def on_reading(patch: MeasuredPatch) -> None:
            record_in.append(patch.sample_id, patch.RGB, patch.reading.XYZ_cd_m2)

    return Runner(
        devices.generator,
        devices.meter,
        devices.clock,
        settle_time_s=timing.settle_time_s,
        settle_model=timing.settle_model,
        on_reading=on_reading,
        bit_depth=specs.devices.bit_depth,
    )


def _notice_level(specs: RunSpecs) -> int:
    """People see the time estimates of a real meter; the simulator's are instant."""
    return logging.DEBUG if specs.devices.meter == "sim" else logging.INFO


def _measure_plan(
    specs: RunSpecs,
    devices: Devices,
    timing: Timing,
    plan: Plan,
    journal: Ti3Journal,
    done: dict[str, MeasuredPatch],
    progress: Progress | None,
) -> Measurements:
    from calib.estimate import plan_estimate
    from calib.model.checks import worst_mixing_error
    from calib.timing.order import measuring_order

    def record(patch: MeasuredPatch) -> None:
        journal.append(patch.sample_id, patch.RGB, patch.reading.XYZ_cd_m2)

    runner = _runner(specs, devices, timing, on_reading=record)
    ordered = runner.settle_model is not None
    order = measuring_order(plan.RGB, plan.roles) if ordered else None
    for patch in done.values():
        runner.guess.note(patch.RGB, patch.reading.XYZ_cd_m2[1])
    walk = range(len(plan)) if order is None else order
    left = [i for i in walk if plan.sample_ids[i] not in done]
    estimate = plan_estimate(plan.RGB[left], timing)
    if estimate is not None:
        log.log(_notice_level(specs), "%s", estimate.line())
    start_s = devices.clock.monotonic()
    by_id = dict(done)
    with journalled(journal, devices, specs.journal):
        while True:
            remaining = len(plan) - len(by_id)
            if progress is not None and remaining:
                with progress(remaining) as update:
                    measured = runner.run(
                        plan.RGB, plan.sample_ids, skip=by_id, progress=update, order=order
                    )
            else:
                measured = runner.run(plan.RGB, plan.sample_ids, skip=by_id, order=order)
            by_id.update({p.sample_id: p for p in measured})
            grown = grown_plan(plan, by_id)
            if len(grown) == len(plan):
                break
            log.info(
                "the channels do not add (%.1f %% at white or a secondary): measuring %d "
                "more patches for the LUT model (give --patches N to keep the plan as it is)",
                100 * (worst_mixing_error(*plan_readings(plan, by_id)) or 0.0),
                len(grown) - len(plan),
            )
            plan = grown
            order = measuring_order(plan.RGB, plan.roles) if ordered else None
    return Measurements(
        plan=plan,
        XYZ_cd_m2=np.array([by_id[i].reading.XYZ_cd_m2 for i in plan.sample_ids]),
        instrument=devices.meter.identity,
        journal=specs.journal.path,
        measured=len(by_id) - len(done),
        from_journal=len(done),
        measuring_time_s=float(devices.clock.monotonic() - start_s),
        fit=specs.fit,
    )


def _measure_adaptive(
    specs: RunSpecs,
    devices: Devices,
    timing: Timing,
    adaptive: AdaptiveSpec,
    plan_spec: PlanSpec,
    journal: Ti3Journal,
    done: dict[str, MeasuredPatch],
) -> Measurements:
    from calib.adaptive import run_adaptive, start_set
    from calib.estimate import adaptive_estimate

    runner = _runner(specs, devices, timing)
    # a calibrating run measures its plan through curves the latency did not see
    settled = () if specs.calibration.active else timing.settled_readings
    line = adaptive_estimate(
        start_set(adaptive.seed),
        adaptive.verification,
        adaptive.max_patches,
        timing,
        settled=[reading.RGB for reading in settled],
    )
    if line is not None:
        log.log(_notice_level(specs), "%s", line)
    start_s = devices.clock.monotonic()
    with journalled(journal, devices, specs.journal):
        result, recorder = run_adaptive(
            adaptive,
            runner,
            journal.append,
            done,
            model=specs.fit.model,
            order_patches=runner.settle_model is not None,
            journal_name=str(specs.journal.path),
            settled=settled,
        )
    return Measurements(
        plan=Plan(plan_spec, result.RGB, result.roles),
        XYZ_cd_m2=result.XYZ_cd_m2,
        instrument=devices.meter.identity,
        journal=specs.journal.path,
        measured=recorder.measured,
        from_journal=recorder.from_journal,
        measuring_time_s=float(devices.clock.monotonic() - start_s),
        adaptive=result,
        fit=specs.fit,
    )


def run_calibration(
    specs: RunSpecs,
    *,
    devices: Devices | None = None,
    progress: Progress | None = None,
    ask: Callable[[str], None] | None = None,
) -> CalibrationReport:
    """Run a whole calibration, write the profile and the ``.ti3``, return the report.

    A failure after the measurement (a full disk, a folder that cannot be written) says
    how to finish from the journal, which holds every reading by then.
    """
    taken = measure(specs, devices=devices, progress=progress, ask=ask)
    with finishing_hint(specs.journal):
        return _profiled(taken, taken.fit or specs.fit, specs.journal.output)


def _profiled(taken: Measurements, fit: FitSpec, output: Path) -> CalibrationReport:
    """Write the ``.ti3``, fit, write the profile: what follows the measurement."""
    from calib.fit import fit_readings
    from profiles.argyll import write_ti3

    plan, XYZ = taken.plan, taken.XYZ_cd_m2
    fit_mask, verify_mask = plan.mask("fit"), plan.mask("verify")
    measurements = output.with_suffix(".ti3")
    curves = None if taken.calibration is None else taken.calibration.curves
    write_ti3(
        measurements,
        plan.RGB,
        XYZ,
        sample_ids=plan.sample_ids,
        instrument=taken.instrument,
        description="tristim calibration measurements",
        calibration=None if curves is None else _cal_rows(curves),
    )
    result = fit_readings(
        plan.RGB[fit_mask],
        XYZ[fit_mask],
        model=fit.model,
        verify_RGB=plan.RGB[verify_mask],
        verify_XYZ_cd_m2=XYZ[verify_mask],
        seed=fit.seed,
        description=fit.description or f"tristim {{model}} ({taken.instrument})",
        icc_version=fit.icc_version,
    )
    return written_profile(
        result,
        fit,
        output,
        measurements=measurements,
        journal=taken.journal,
        meter=taken.instrument,
        patches=PatchCounts(
            fit=int(fit_mask.sum()),
            verify=int(verify_mask.sum()),
            measured=taken.measured,
            from_journal=taken.from_journal,
        ),
        measuring_time_s=taken.measuring_time_s,
        adaptive=None if taken.adaptive is None else taken.adaptive.summary(),
        calibration=taken.calibration,
        verification=(
            plan.RGB[verify_mask],
            XYZ[verify_mask],
            tuple(np.asarray(plan.sample_ids)[verify_mask].tolist()),
        ),
        white_black=_white_black(plan.RGB, XYZ),
    )


def _white_black(RGB: NDArray[np.float64], XYZ: NDArray[np.float64]) -> tuple[Any, Any]:
    """The mean readings of white (RGB 1) and black (RGB 0), None where not measured."""
    out = []
    for level in (1.0, 0.0):
        rows = np.all(np.isclose(RGB, level), axis=1)
        out.append(XYZ[rows].mean(axis=0) if rows.any() else None)
    return out[0], out[1]


def _cal_rows(curves: NDArray[np.float64]) -> NDArray[np.float64]:
    """The curves as a ``CAL`` table's rows: the input, then R, G, B."""
    return np.column_stack([np.linspace(0.0, 1.0, len(curves)), curves])
