"""A calibration session: plan → measure (journalled) → fit → profile → report.

:func:`measure` runs the plan through a pattern generator and a meter and
journals every reading; :func:`run_calibration` adds the fit, the profile and
the report. Devices come from :func:`open_devices` (the simulator by default,
any driver of :mod:`drivers.registry` with ``--meter/--port``) or are passed
in, which is how tests drive a real driver against a served simulator.
"""

from __future__ import annotations

import contextlib
import json
import logging
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError
from calib.patches import Plan, PlanSpec, make_plan
from calib.sequence import MeasuredPatch, Runner
from drivers.base import Clock, Colorimeter, DriverError, PatternGenerator, Reading

if TYPE_CHECKING:
    from calib.adaptive import AdaptiveResult, AdaptiveSpec

__all__ = [
    "CalibrateSettings",
    "Devices",
    "Measurements",
    "journal_path_for",
    "measure",
    "open_devices",
    "run_calibration",
]

log = logging.getLogger(__name__)

#: Adaptive runs: the patch budget and verification set when not given.
ADAPTIVE_BUDGET = 300
ADAPTIVE_VERIFY = 16

#: "auto" plus the keys of drivers.generators.registry.GENERATORS (a test keeps them equal).
PATTERN_CHOICES = ("auto", "manual", "pgenerator", "resolve", "sim", "window")


@dataclass
class CalibrateSettings:
    """Everything ``calib calibrate`` / ``calib measure`` was asked to do."""

    output: Path = Path("display.icc")
    meter: str = "sim"
    port: str | None = None
    pattern: str = "auto"
    preset: str = "ips"
    seed: int = 0
    model: str = "auto"
    icc_version: int = 4
    as_json: bool = False
    references: tuple[str, ...] = ("srgb",)
    patches: int | None = None
    ramp_steps: int = 6
    grey_steps: int = 9
    verify: int | None = None
    accuracy: float | None = None
    time_budget_s: float | None = None
    settle_time_s: float = 0.2
    bit_depth: int = 8
    journal: Path | None = None
    resume: Path | None = None
    description: str | None = None
    chart: Path | None = None
    sim_stop_after: int | None = None
    sim_stop_kind: str = "unplug"
    listen: str | None = None
    connect: str | None = None
    window_percent: float = 100.0
    background: float = 0.0
    windowed: bool = False
    window_screen: str | None = None
    window_geometry: str | None = None
    generator_timeout_s: float = 30.0
    measure_settle: bool = False
    settle_model: dict[str, float] | None = None
    reading_time_s: float | None = None
    #: The command running (``calibrate`` or ``measure``): what a resume hint tells to run.
    command: str = "calibrate"

    def __post_init__(self) -> None:
        # ``settle_time_s=None`` (no --settle on the command line): measure it when the
        # devices open (see open_devices); 0.2 s stands until then.
        if self.settle_time_s is None:
            self.settle_time_s = 0.2
            self.measure_settle = True

    @classmethod
    def from_options(cls, options: dict[str, Any]) -> CalibrateSettings:
        """Build settings from CLI options, ignoring those that are not settings."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in options.items() if k in names})

    def setup(self) -> dict[str, Any]:
        """The parts of the settings a resumed run must keep."""
        return {
            "meter": self.meter,
            "port": self.port,
            "pattern": self.pattern,
            "preset": self.preset,
            "seed": self.seed,
            "settle_time_s": self.settle_time_s,
            "settle_model": self.settle_model,
            "bit_depth": self.bit_depth,
            "listen": self.listen,
            "connect": self.connect,
            "window_percent": self.window_percent,
            "background": self.background,
            "windowed": self.windowed,
            "window_screen": self.window_screen,
            "window_geometry": self.window_geometry,
        }

    @property
    def adaptive(self) -> bool:
        """Whether the run measures adaptively (``--accuracy`` or ``--time-budget``)."""
        return (self.accuracy is not None or self.time_budget_s is not None) and not self.chart

    def adaptive_spec(self) -> AdaptiveSpec:
        from calib.adaptive import AdaptiveSpec

        return AdaptiveSpec(
            accuracy_dE=self.accuracy,
            max_patches=ADAPTIVE_BUDGET if self.patches is None else self.patches,
            time_budget_s=self.time_budget_s,
            verification=ADAPTIVE_VERIFY if self.verify is None else self.verify,
            seed=self.seed,
        )

    def plan_spec(self) -> PlanSpec:
        return PlanSpec(
            grey_steps=self.grey_steps,
            ramp_steps=self.ramp_steps,
            space_filling=32 if self.patches is None else self.patches,
            verification=32 if self.verify is None else self.verify,
            grow_for_lut=self.patches is None and self.chart is None,
            seed=self.seed,
            chart=None if self.chart is None else str(self.chart),
        )


@dataclass
class Devices:
    """An open pattern generator, meter and the clock the runner waits on."""

    generator: PatternGenerator
    meter: Colorimeter
    clock: Clock

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.generator.close()
        with contextlib.suppress(Exception):
            self.meter.close()


@dataclass(frozen=True)
class Measurements:
    """The readings of a whole plan, in plan order."""

    plan: Plan
    XYZ_cd_m2: NDArray[np.float64]
    instrument: str
    journal: Path
    measured: int
    from_journal: int
    measuring_time_s: float
    adaptive: AdaptiveResult | None = None


def journal_path_for(settings: CalibrateSettings) -> Path:
    """Return where the journal of a run goes."""
    if settings.resume is not None:
        return settings.resume
    if settings.journal is not None:
        return settings.journal
    return settings.output.with_name(settings.output.stem + ".journal.ti3")


def open_devices(
    settings: CalibrateSettings, *, ask: Callable[[str], None] | None = None
) -> Devices:
    """Open the meter and pattern generator the settings name.

    ``--meter sim`` reads the built-in simulated display, shown by ``--pattern sim``. A
    real meter reads what ``resolve``, ``pgenerator``, ``window`` or ``manual`` shows
    (``auto``: resolve with ``--listen``, pgenerator with ``--connect``, else manual).
    When the settings ask for it (no ``--settle``, not resuming) and the generator is
    automatic, the settle time is measured here (:func:`calib.timing.latency.measure_latency`)
    and stored in the settings, so the journal records it.
    """
    pattern = _pattern_for(settings)
    if settings.meter == "sim":
        if pattern != "sim":
            raise CalibError(
                "the simulated meter reads only the simulated display: use --pattern sim, or "
                "serve a simulated meter that a network generator drives (calib sim serve "
                "--meter k10 --generator resolve --connect HOST:PORT) and calibrate with "
                "--meter k10 --port <its pty>"
            )
        from drivers.sim import make_simulation

        display, meter, generator = make_simulation(
            settings.preset, seed=settings.seed, bit_depth=settings.bit_depth
        )
        devices = Devices(generator, meter, display.clock)
    else:
        if settings.port is None:
            raise CalibError(f"--meter {settings.meter} needs --port (see: calib devices)")
        if pattern == "sim":
            raise CalibError(
                "a real meter cannot read the simulated display: use --pattern window, "
                "resolve, pgenerator or manual, or --meter sim"
            )
        if pattern == "manual" and ask is None:
            raise CalibError(
                "--pattern manual needs someone at the terminal to show each patch; "
                "no terminal is attached"
            )
        from drivers.clock import SystemClock
        from drivers.registry import open_colorimeter

        meter = open_colorimeter(settings.meter, settings.port)
        try:
            generator = _open_generator(settings, pattern, ask)
        except BaseException:
            with contextlib.suppress(Exception):
                meter.close()
            raise
        devices = Devices(generator, meter, SystemClock())
    if settings.window_percent != 100.0 or settings.background != 0.0:
        from drivers.generators.registry import PatchLayout

        try:
            devices.generator = PatchLayout(
                devices.generator,
                window_percent=settings.window_percent,
                background=(settings.background,) * 3,
            )
        except BaseException:
            devices.close()
            raise
    if settings.measure_settle and settings.resume is None and pattern != "manual":
        _measure_settle(settings, devices, pattern)
    if settings.sim_stop_after is not None:
        from drivers.sim.unplug import StopAfter

        devices.meter = StopAfter(devices.meter, settings.sim_stop_after, settings.sim_stop_kind)
    return devices


def _pattern_for(settings: CalibrateSettings) -> str:
    pattern = settings.pattern
    if pattern == "auto":
        if settings.meter == "sim":
            pattern = "sim"
        elif settings.listen is not None:
            pattern = "resolve"
        elif settings.connect is not None:
            pattern = "pgenerator"
        else:
            pattern = "manual"
    if pattern not in PATTERN_CHOICES:
        raise CalibError(
            f"unknown pattern generator {pattern!r}: choose one of {', '.join(PATTERN_CHOICES)}"
        )
    if settings.listen is not None and pattern != "resolve":
        raise CalibError("--listen is for --pattern resolve (the generator connects to us)")
    if settings.connect is not None and pattern != "pgenerator":
        raise CalibError("--connect is for --pattern pgenerator (we connect to the PGenerator)")
    return pattern


def _open_generator(
    settings: CalibrateSettings, pattern: str, ask: Callable[[str], None] | None
) -> PatternGenerator:
    from drivers.generators.registry import open_generator

    if pattern == "manual":
        return open_generator("manual", ask=ask)
    if pattern == "resolve":
        return open_generator(
            "resolve",
            listen=settings.listen or "127.0.0.1:20002",
            wait_timeout_s=settings.generator_timeout_s,
        )
    if pattern == "pgenerator":
        host = settings.connect or _discover_pgenerator()
        return open_generator("pgenerator", host=host, timeout_s=settings.generator_timeout_s)
    return open_generator(
        "window",
        fullscreen=not settings.windowed,
        screen=settings.window_screen,
        geometry=settings.window_geometry,
    )


def _discover_pgenerator() -> str:
    from drivers.generators.pgenerator import discover_pgenerators

    found = discover_pgenerators(timeout_s=1.5)
    if len(found) == 1:
        log.info("found a PGenerator at %s (%s)", found[0].host, found[0].reply)
        return found[0].host
    if not found:
        raise CalibError(
            "no PGenerator answered discovery (UDP 1977) within 1.5 s: give its address "
            "with --connect HOST (PGenerator shows it on its screen)"
        )
    hosts = ", ".join(f"{f.host} ({f.reply})" for f in found)
    raise CalibError(f"several PGenerators answered: {hosts}; choose one with --connect HOST")


def _measure_settle(settings: CalibrateSettings, devices: Devices, pattern: str) -> None:
    from calib.timing.latency import LatencyError, measure_latency

    # People see this (the CLI shows INFO) when a real meter takes the time; the built-in
    # simulator measures in simulated time, instantly, so it stays quiet.
    level = logging.DEBUG if settings.meter == "sim" else logging.INFO
    log.log(level, "measuring the settle time (give --settle S to skip this)")
    try:
        result = measure_latency(
            devices.generator, devices.meter, devices.clock, bit_depth=settings.bit_depth
        )
    except LatencyError as exc:
        devices.close()
        hint = ""
        if "no change seen" in str(exc) and pattern == "resolve" and settings.bit_depth == 8:
            hint = "; some Resolve clients (dogegen) show only 10-bit patches: try --bit-depth 10"
        raise CalibError(f"{exc}{hint} (or give --settle S to skip the measurement)") from None
    except BaseException:
        devices.close()
        raise
    settings.settle_time_s = round(result.settle_time_s, 4)
    settings.reading_time_s = result.reading_time_s
    model = result.settle_model()
    settings.settle_model = model.as_dict()
    settings.measure_settle = False
    log.log(
        level,
        "settle time %.3f s for a grey step (update delay %.3f s, rise %.3f s, fall %.3f s); "
        "each wait follows the jump: delay %.3f s + τ·ln(jump / %.1f %% of the new level), "
        "τ rise %.3f s, fall %.3f s (white to black %.3f s)",
        result.settle_time_s,
        result.update_delay_s,
        result.rise_time_s,
        result.fall_time_s,
        model.update_delay_s,
        100 * model.tolerance,
        model.rise_time_constant_s,
        model.fall_time_constant_s,
        model.wait_s(result.bright_Y_cd_m2, result.bright_Y_cd_m2 / 1000.0),
    )


def _resume_state(
    settings: CalibrateSettings,
) -> tuple[PlanSpec, AdaptiveSpec | None, dict[str, MeasuredPatch]]:
    from profiles.argyll import read_ti3

    journal = read_ti3(settings.resume, allow_incomplete=True)
    keywords = journal.keywords
    if "TRISTIM_PLAN" not in keywords or "TRISTIM_SETUP" not in keywords:
        raise CalibError(
            f"{settings.resume}: not a tristim journal (no TRISTIM_PLAN/TRISTIM_SETUP keywords)"
        )
    spec = PlanSpec.from_json(keywords["TRISTIM_PLAN"])
    adaptive = None
    if "TRISTIM_ADAPTIVE" in keywords:
        from calib.adaptive import AdaptiveSpec

        adaptive = AdaptiveSpec.from_json(keywords["TRISTIM_ADAPTIVE"])
    try:
        setup = json.loads(keywords["TRISTIM_SETUP"])
    except ValueError as exc:
        raise CalibError(f"{settings.resume}: TRISTIM_SETUP is not valid JSON ({exc})") from None
    for key, value in setup.items():
        if hasattr(settings, key):
            setattr(settings, key, value)
    done: dict[str, MeasuredPatch] = {}
    for index, sample_id in enumerate(journal.sample_ids):
        reading = Reading(tuple(float(v) for v in journal.XYZ_cd_m2[index]), 0.0, 0.0, "journal")
        done[sample_id] = MeasuredPatch(index, sample_id, journal.RGB[index], reading)
    return spec, adaptive, done


def _check_journal_matches(plan: Plan, done: dict[str, MeasuredPatch], path: Path) -> None:
    ids = plan.sample_ids
    for sample_id, patch in done.items():
        if sample_id not in ids:
            raise CalibError(f"{path}: patch {sample_id} is not in the run's plan")
        expected = plan.RGB[ids.index(sample_id)]
        if not np.allclose(expected, patch.RGB, atol=1e-4):
            raise CalibError(
                f"{path}: patch {sample_id} has RGB {tuple(patch.RGB)} but the plan says "
                f"{tuple(expected)}; the journal belongs to another run"
            )


def _make_room_for_journal(path: Path, settings: CalibrateSettings) -> None:
    """Remove a finished journal at ``path``; refuse to touch an interrupted one."""
    if not path.exists():
        return
    from profiles.argyll import read_ti3
    from profiles.errors import FileFormatError

    verb = settings.command
    try:
        complete = read_ti3(path, allow_incomplete=True).complete
    except FileFormatError:
        complete = False
    if not complete:
        raise CalibError(
            f"{path} holds an interrupted run: resume it with calib {verb} --resume {path} "
            f"-o {settings.output}, or remove it (or name another with --journal)"
        )
    path.unlink()


def measure(
    settings: CalibrateSettings,
    *,
    devices: Devices | None = None,
    show_progress: bool = False,
    ask: Callable[[str], None] | None = None,
) -> Measurements:
    """Measure the whole plan, journalling each reading; resume when asked."""
    from profiles.argyll import Ti3Journal

    done: dict[str, MeasuredPatch] = {}
    adaptive = settings.adaptive_spec() if settings.adaptive else None
    if settings.resume is not None:
        spec, adaptive, done = _resume_state(settings)
    else:
        spec = settings.plan_spec()
    journal_path = journal_path_for(settings)
    plan = make_plan(spec)
    if adaptive is None:
        plan = _grown(plan, done)
        _check_journal_matches(plan, done, journal_path)
    else:
        adaptive.check()  # before anything opens or is written

    devices = devices or open_devices(settings, ask=ask)
    # After the devices open: the settle time may have been measured there.
    extra_keywords = {
        "TRISTIM_PLAN": spec.to_json(),
        "TRISTIM_SETUP": json.dumps(settings.setup(), sort_keys=True),
    }
    try:
        if settings.resume is not None:
            journal = Ti3Journal.open_existing(journal_path)
        else:
            _make_room_for_journal(journal_path, settings)
            journal = Ti3Journal.create(
                journal_path,
                instrument=devices.meter.identity,
                description="tristim measurement journal",
                extra_keywords=extra_keywords
                | ({} if adaptive is None else {"TRISTIM_ADAPTIVE": adaptive.to_json()}),
            )
    except BaseException:
        devices.close()
        raise

    def record(patch: MeasuredPatch) -> None:
        journal.append(patch.sample_id, patch.RGB, patch.reading.XYZ_cd_m2)

    if adaptive is not None:
        return _measure_adaptive(settings, devices, adaptive, spec, journal, done)

    runner = _runner_for(settings, devices, on_reading=record)
    order = None
    if runner.settle_model is not None:
        from calib.timing.order import measuring_order

        order = measuring_order(plan.RGB, plan.roles)
    for patch in done.values():
        runner.guess.note(patch.RGB, patch.reading.XYZ_cd_m2[1])
    start_s = devices.clock.monotonic()
    remaining = len(plan) - len(done)
    if settings.reading_time_s is not None and remaining:
        if runner.settle_model is None:
            waits_s = remaining * settings.settle_time_s
        else:
            left = [i for i in order if plan.sample_ids[i] not in done]
            waits_s = float(runner.settle_model.planned_waits_s(plan.RGB[left]).sum())
        log.log(
            logging.DEBUG if settings.meter == "sim" else logging.INFO,
            "measuring %d patches: about %.0f s (%.0f s of settle waits, %.2f s per mid-grey "
            "reading, longer in the dark)",
            remaining,
            waits_s + remaining * settings.reading_time_s,
            waits_s,
            settings.reading_time_s,
        )
    by_id = dict(done)
    try:
        while True:
            remaining = len(plan) - len(by_id)
            if show_progress and remaining:
                import click

                with click.progressbar(length=remaining, label="Measuring", show_eta=True) as bar:
                    measured = runner.run(
                        plan.RGB, plan.sample_ids, skip=by_id, progress=bar.update, order=order
                    )
            else:
                measured = runner.run(plan.RGB, plan.sample_ids, skip=by_id, order=order)
            by_id.update({p.sample_id: p for p in measured})
            grown = _grown(plan, by_id)
            if len(grown) == len(plan):
                break
            log.info(
                "the channels do not add (%.1f %% at white): measuring %d more patches for "
                "the LUT model (give --patches N to keep the plan as it is)",
                100 * _additivity(plan, by_id),
                len(grown) - len(plan),
            )
            plan = grown
            if order is not None:
                from calib.timing.order import measuring_order

                order = measuring_order(plan.RGB, plan.roles)
        journal.finish()
    except DriverError as exc:
        raise _stopped(exc, settings, journal_path) from exc
    finally:
        with contextlib.suppress(Exception):
            journal.close()
        devices.close()
    measuring_time_s = devices.clock.monotonic() - start_s

    XYZ = np.array([by_id[i].reading.XYZ_cd_m2 for i in plan.sample_ids])
    return Measurements(
        plan=plan,
        XYZ_cd_m2=XYZ,
        instrument=devices.meter.identity,
        journal=journal_path,
        measured=len(by_id) - len(done),
        from_journal=len(done),
        measuring_time_s=float(measuring_time_s),
    )


def _additivity(plan: Plan, by_id: dict[str, MeasuredPatch]) -> float | None:
    from calib.model.checks import additivity_error

    ids = [i for i in plan.sample_ids if i in by_id]
    if not ids:
        return None
    RGB = np.array([by_id[i].RGB for i in ids])
    XYZ = np.array([by_id[i].reading.XYZ_cd_m2 for i in ids])
    return additivity_error(RGB, XYZ)


def _grown(plan: Plan, by_id: dict[str, MeasuredPatch]) -> Plan:
    """The plan, grown for the LUT model once the readings show the channels do not add."""
    from calib.model.checks import ADDITIVITY_TOLERANCE
    from calib.patches import grow_plan_for_lut

    if not plan.spec.grow_for_lut:
        return plan
    return grow_plan_for_lut(plan, _additivity(plan, by_id), ADDITIVITY_TOLERANCE)


def _runner_for(
    settings: CalibrateSettings,
    devices: Devices,
    on_reading: Callable[[MeasuredPatch], None] | None = None,
) -> Runner:
    settle_model = None
    if settings.settle_model is not None:
        from calib.timing.settle import SettleModel

        settle_model = SettleModel.from_dict(settings.settle_model)
    return Runner(
        devices.generator,
        devices.meter,
        devices.clock,
        settle_time_s=settings.settle_time_s,
        settle_model=settle_model,
        on_reading=on_reading,
        bit_depth=settings.bit_depth,
    )


def _stopped(exc: DriverError, settings: CalibrateSettings, journal: Path) -> CalibError:
    verb = settings.command
    return CalibError(
        f"{exc}; the readings so far are in {journal}. Resume with: "
        f"calib {verb} --resume {journal} -o {settings.output}"
    )


def _measure_adaptive(
    settings: CalibrateSettings,
    devices: Devices,
    adaptive: AdaptiveSpec,
    spec: PlanSpec,
    journal,
    done: dict[str, MeasuredPatch],
) -> Measurements:
    from calib.adaptive import start_set
    from calib.adaptive_run import run_adaptive

    runner = _runner_for(settings, devices)
    if settings.reading_time_s is not None:
        per_patch_s = settings.reading_time_s + (
            settings.settle_time_s
            if runner.settle_model is None
            else float(np.median(runner.settle_model.planned_waits_s(start_set(adaptive.seed))))
        )
        first = len(start_set(adaptive.seed)) + adaptive.verification
        log.log(
            logging.DEBUG if settings.meter == "sim" else logging.INFO,
            "measuring adaptively: about %.0f s for the start set and verification (%d "
            "patches), up to about %.0f s for the budget of %d (%.2f s a patch, longer in the "
            "dark)",
            first * per_patch_s,
            first,
            (adaptive.max_patches + adaptive.verification) * per_patch_s,
            adaptive.max_patches,
            per_patch_s,
        )
    start_s = devices.clock.monotonic()
    try:
        result, recorder = run_adaptive(
            adaptive,
            runner,
            journal.append,
            done,
            model=settings.model,
            order_patches=runner.settle_model is not None,
            journal_name=str(journal.path),
        )
        journal.finish()
    except DriverError as exc:
        raise _stopped(exc, settings, journal.path) from exc
    finally:
        with contextlib.suppress(Exception):
            journal.close()
        devices.close()
    plan = Plan(spec, result.RGB, result.roles)
    return Measurements(
        plan=plan,
        XYZ_cd_m2=result.XYZ_cd_m2,
        instrument=devices.meter.identity,
        journal=journal.path,
        measured=recorder.measured,
        from_journal=recorder.from_journal,
        measuring_time_s=float(devices.clock.monotonic() - start_s),
        adaptive=result,
    )


def run_calibration(
    settings: CalibrateSettings,
    *,
    devices: Devices | None = None,
    show_progress: bool = False,
    ask: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run a whole calibration and return the report (also writes the files)."""
    from calib.gamut import gamut_report
    from calib.pipeline import fit_readings
    from profiles.argyll import write_ti3
    from profiles.icc import write_profile

    result_of = measure(settings, devices=devices, show_progress=show_progress, ask=ask)
    plan, XYZ = result_of.plan, result_of.XYZ_cd_m2
    fit_mask, verify_mask = plan.mask("fit"), plan.mask("verify")
    output = settings.output
    measurements = output.with_suffix(".ti3")
    write_ti3(
        measurements,
        plan.RGB,
        XYZ,
        sample_ids=plan.sample_ids,
        instrument=result_of.instrument,
        description="tristim calibration measurements",
    )
    result = fit_readings(
        plan.RGB[fit_mask],
        XYZ[fit_mask],
        model=settings.model,
        verify_RGB=plan.RGB[verify_mask],
        verify_XYZ_cd_m2=XYZ[verify_mask],
        seed=settings.seed,
        description=settings.description or f"tristim {{model}} ({result_of.instrument})",
        icc_version=settings.icc_version,
    )
    write_profile(result.profile, output)
    report = dict(result.report)
    report.update(
        {
            "profile": str(output),
            "measurements": str(measurements),
            "journal": str(result_of.journal),
            "meter": result_of.instrument,
            "patches": {
                "fit": int(fit_mask.sum()),
                "verify": int(verify_mask.sum()),
                "measured": result_of.measured,
                "from_journal": result_of.from_journal,
            },
            "measuring_time_s": round(result_of.measuring_time_s, 2),
            **({} if result_of.adaptive is None else {"adaptive": result_of.adaptive.summary()}),
            "gamut": gamut_report(output, references=settings.references),
        }
    )
    return report
