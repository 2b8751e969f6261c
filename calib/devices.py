"""Open the meter and the pattern generator a :class:`~calib.specs.DeviceSpec` names.

``--meter sim`` reads the built-in simulated display, shown by ``--pattern sim``. A real
meter reads what ``resolve``, ``pgenerator``, ``window`` or ``manual`` shows (``auto``:
resolve with ``--listen``, pgenerator with ``--connect``, else manual). Tests pass their
own :class:`Devices` instead (a real driver against a served simulator).

:func:`measure_timing` measures the display's response once the devices are open and
returns it (:class:`calib.records.Timing`); nothing is written back into the spec.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType

from calib.errors import CalibError
from calib.records import Timing
from calib.specs import DEFAULT_SETTLE_S, DeviceSpec
from drivers.base import Clock, Colorimeter, PatternGenerator

__all__ = ["PATTERN_NAMES", "Devices", "measure_timing", "open_devices", "resolved_pattern"]

log = logging.getLogger(__name__)


def _generator_names() -> tuple[str, ...]:
    from drivers.generators.registry import GENERATORS

    return tuple(sorted(GENERATORS))


#: ``auto`` plus the pattern generators of :data:`drivers.generators.registry.GENERATORS`.
PATTERN_NAMES = ("auto", *_generator_names())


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

    def __enter__(self) -> Devices:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def open_devices(
    spec: DeviceSpec,
    *,
    ask: Callable[[str], None] | None = None,
    timing: Timing | None = None,
) -> tuple[Devices, Timing]:
    """Open the meter and pattern generator ``spec`` names, and time the display.

    The timing is ``timing`` when given (a resumed run keeps its journal's), else
    :func:`measure_timing`'s. Everything opened is closed again on failure.
    """
    devices = _open(spec, ask)
    if timing is None:
        timing = measure_timing(spec, devices)
    if spec.stop_after is not None:
        from drivers.sim.unplug import StopAfter

        devices.meter = StopAfter(devices.meter, spec.stop_after, spec.stop_kind)
    return devices, timing


def _open(spec: DeviceSpec, ask: Callable[[str], None] | None) -> Devices:
    pattern = resolved_pattern(spec)
    if spec.meter == "sim":
        devices = _open_simulation(spec, pattern)
    else:
        devices = _open_real(spec, pattern, ask)
    if spec.window_percent != 100.0 or spec.background != 0.0:
        from drivers.generators.registry import PatchLayout

        try:
            devices.generator = PatchLayout(
                devices.generator,
                window_percent=spec.window_percent,
                background=(spec.background,) * 3,
            )
        except BaseException:
            devices.close()
            raise
    return devices


def _open_simulation(spec: DeviceSpec, pattern: str) -> Devices:
    if pattern != "sim":
        raise CalibError(
            "the simulated meter reads only the simulated display: use --pattern sim, or "
            "serve a simulated meter that a network generator drives (calib sim serve "
            "--meter k10 --generator resolve --connect HOST:PORT) and calibrate with "
            "--meter k10 --port <its pty>"
        )
    from drivers.sim import make_simulation

    try:
        display, meter, generator = make_simulation(
            spec.preset,
            seed=spec.seed,
            bit_depth=spec.bit_depth,
            meter_noise=spec.sim_noise,
            white_cd_m2=spec.sim_luminance_cd_m2,
        )
    except ValueError as exc:  # a journal's setup that no command line could give
        raise CalibError(f"the simulated display: {exc}") from None
    return Devices(generator, meter, display.clock)


def _open_real(spec: DeviceSpec, pattern: str, ask: Callable[[str], None] | None) -> Devices:
    if spec.port is None:
        raise CalibError(f"--meter {spec.meter} needs --port (see: calib devices)")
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

    meter = open_colorimeter(spec.meter, spec.port)
    try:
        generator = _open_generator(spec, pattern, ask)
    except BaseException:
        with contextlib.suppress(Exception):
            meter.close()
        raise
    return Devices(generator, meter, SystemClock())


def resolved_pattern(spec: DeviceSpec) -> str:
    """Return the pattern generator the run uses (``auto`` resolved), or raise."""
    pattern = spec.pattern
    if pattern == "auto":
        if spec.meter == "sim":
            pattern = "sim"
        elif spec.listen is not None:
            pattern = "resolve"
        elif spec.connect is not None:
            pattern = "pgenerator"
        else:
            pattern = "manual"
    if pattern not in PATTERN_NAMES:
        raise CalibError(
            f"unknown pattern generator {pattern!r}: choose one of {', '.join(PATTERN_NAMES)}"
        )
    if spec.listen is not None and pattern != "resolve":
        raise CalibError("--listen is for --pattern resolve (the generator connects to us)")
    if spec.connect is not None and pattern != "pgenerator":
        raise CalibError("--connect is for --pattern pgenerator (we connect to the PGenerator)")
    return pattern


def _open_generator(
    spec: DeviceSpec, pattern: str, ask: Callable[[str], None] | None
) -> PatternGenerator:
    from drivers.generators.registry import open_generator

    if pattern == "manual":
        return open_generator("manual", ask=ask)
    if pattern == "resolve":
        return open_generator(
            "resolve",
            listen=spec.listen or "127.0.0.1:20002",
            wait_timeout_s=spec.generator_timeout_s,
        )
    if pattern == "pgenerator":
        host = spec.connect or _discover_pgenerator()
        return open_generator("pgenerator", host=host, timeout_s=spec.generator_timeout_s)
    return open_generator(
        "window",
        fullscreen=not spec.windowed,
        screen=spec.window_screen,
        geometry=spec.window_geometry,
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


def measure_timing(spec: DeviceSpec, devices: Devices) -> Timing:
    """Return the settle timing of the run: ``--settle``, or measured now.

    The display's response is measured (:func:`calib.timing.latency.measure_latency`) when
    no ``--settle`` was given and the generator is automatic; with ``--pattern manual`` the
    wait is :data:`calib.specs.DEFAULT_SETTLE_S`. The devices are closed if it fails.
    """
    if spec.settle_time_s is not None:
        return Timing(settle_time_s=spec.settle_time_s)
    pattern = resolved_pattern(spec)
    if pattern == "manual":
        return Timing(settle_time_s=DEFAULT_SETTLE_S)
    from calib.timing.latency import LatencyError, measure_latency
    from calib.timing.settle import SettleModel

    # People see this (the CLI shows INFO) when a real meter takes the time; the built-in
    # simulator measures in simulated time, instantly, so it stays quiet.
    level = logging.DEBUG if spec.meter == "sim" else logging.INFO
    log.log(level, "measuring the settle time (give --settle S to skip this)")
    try:
        result = measure_latency(
            devices.generator, devices.meter, devices.clock, bit_depth=spec.bit_depth
        )
    except LatencyError as exc:
        devices.close()
        hint = ""
        if "no change seen" in str(exc) and pattern == "resolve" and spec.bit_depth == 8:
            hint = "; some Resolve clients (dogegen) show only 10-bit patches: try --bit-depth 10"
        raise CalibError(f"{exc}{hint} (or give --settle S to skip the measurement)") from None
    except BaseException:
        devices.close()
        raise
    model = result.settle_model()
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
    # The model as the journal keeps it (rounded), so a resumed run waits exactly as this one.
    return Timing(
        settle_time_s=round(result.settle_time_s, 4),
        settle_model=SettleModel.from_dict(model.as_dict()),
        reading_time_s=result.reading_time_s,
        latency_readings=result.readings,
        settled_readings=result.settled_readings(model),
    )
