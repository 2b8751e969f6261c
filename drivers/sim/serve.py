"""Serve a simulated instrument on a pseudo-terminal until interrupted (``calib sim serve``).

The simulated display (:func:`drivers.sim.make_simulation`) shows a fixed patch set at the
start; tests that run the server in-process change it through
:attr:`ServedSimulation.generator`. The meter reads the display in the wire protocol of
the chosen instrument (:data:`WIRES`).

With a network pattern generator (``generator="resolve"``: a simulated Resolve client that
connects to the calibration software; ``generator="pgenerator"``: a simulated PGenerator
that it connects to) another process sets the display's patch, so the display's clock is a
:class:`ScaledClock`: wall time times ``speed``. The meter's replies come ``speed`` times
sooner too, so settle and latency measured through the generator and the meter mean
simulated seconds divided by ``speed``.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TextIO

from drivers.base import Clock
from drivers.clock import SimulatedClock
from drivers.sim.faults import Fault
from drivers.sim.pty_server import PtyServer
from drivers.sim.wire_base import ReadingSource, WireProtocol
from drivers.sim.wire_cr import CRWire
from drivers.sim.wire_k10 import K10Wire
from drivers.sim.wire_specbos import SpecbosWire

if TYPE_CHECKING:
    from drivers.sim.colorimeter import SimulatedColorimeter
    from drivers.sim.display import SimulatedDisplay
    from drivers.sim.generator import SimulatedPatternGenerator
    from drivers.sim.presets import DisplayPreset

__all__ = [
    "GENERATOR_ENDPOINTS",
    "WIRES",
    "ScaledClock",
    "ServedSimulation",
    "make_wire",
    "serve",
    "served_display",
    "shared_display",
    "start_simulation",
]

#: Network generators the served simulation can act as (``--generator``).
GENERATOR_ENDPOINTS = ("resolve", "pgenerator")

#: Meter name -> wire protocol class (names as in :data:`drivers.registry.COLORIMETERS`).
WIRES: dict[str, Callable[..., WireProtocol]] = {
    "k10": K10Wire,
    "cr": CRWire,
    "specbos": SpecbosWire,
}


def make_wire(meter: str, source: ReadingSource, **options: Any) -> WireProtocol:
    """Return the wire protocol of ``meter`` reading from ``source``.

    Raises
    ------
    ValueError
        For an unknown meter, listing the valid ones.
    """
    try:
        factory = WIRES[meter]
    except KeyError:
        raise ValueError(f"unknown meter {meter!r}: choose one of {', '.join(WIRES)}") from None
    return factory(source, **options)


class ScaledClock:
    """Wall-clock time scaled by ``speed``: simulated seconds pass ``speed`` times faster.

    Parameters
    ----------
    speed
        Simulated seconds per wall-clock second (> 0).
    start_s
        Reading at construction, simulated s.

    Examples
    --------
    >>> clock = ScaledClock(1000.0, start_s=5.0)
    >>> 5.0 <= clock.monotonic() < 5.0 + 1000.0 * 60  # a simulated minute takes 60 ms
    True
    """

    def __init__(self, speed: float = 1.0, *, start_s: float = 0.0) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed!r}")
        self.speed = float(speed)
        self._origin_s = time.monotonic()
        self._start_s = float(start_s)

    def __repr__(self) -> str:
        return f"ScaledClock(speed={self.speed:g})"

    def monotonic(self) -> float:
        return self._start_s + (time.monotonic() - self._origin_s) * self.speed

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds / self.speed)


def shared_display(preset: str | DisplayPreset = "ips", **options: Any) -> Any:
    """Return a :class:`drivers.sim.SimulatedDisplay` that several threads may use at once.

    A generator thread shows patches while the meter thread reads; a lock keeps the
    display's history consistent. ``options`` are those of ``SimulatedDisplay``.
    """
    from drivers.sim.display import SimulatedDisplay

    class SharedDisplay(SimulatedDisplay):
        """A :class:`SimulatedDisplay` whose changes and reads hold one lock."""

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            self._lock = threading.RLock()
            super().__init__(*args, **kwargs)

        def show_patch(self, shown: Any) -> None:
            with self._lock:
                super().show_patch(shown)

        def emitted_XYZ_cd_m2(self, time_s: float | None = None) -> Any:
            with self._lock:
                return super().emitted_XYZ_cd_m2(time_s)

        def mean_emitted_XYZ_cd_m2(self, start_s: float, end_s: float) -> Any:
            with self._lock:
                return super().mean_emitted_XYZ_cd_m2(start_s, end_s)

    return SharedDisplay(preset, **options)


@dataclass
class ServedSimulation:
    """A running simulated instrument: the pty server and the simulation behind it.

    ``endpoint`` is the simulated network generator (a
    :class:`drivers.sim.resolve_client.SimulatedResolveClient` or
    :class:`drivers.sim.pgenerator_server.SimulatedPGenerator`), or ``None``.
    """

    server: PtyServer
    display: Any
    colorimeter: Any
    generator: Any
    endpoint: Any = None

    @property
    def path(self) -> str:
        """Get the device path of the pty."""
        return self.server.path

    @property
    def endpoint_address(self) -> str | None:
        """Get ``HOST:PORT`` the generator listens on (pgenerator) or connects to (resolve)."""
        if self.endpoint is None:
            return None
        return str(getattr(self.endpoint, "where", None) or self.endpoint.address)

    def close(self) -> None:
        """Stop the generator endpoint and the server, and close the pty."""
        if self.endpoint is not None:
            self.endpoint.close()
        self.server.close()

    def __enter__(self) -> ServedSimulation:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


def start_simulation(
    meter: str,
    *,
    display: str = "ips",
    seed: int = 0,
    speed: float = 1.0,
    faults: Iterable[Fault | str] = (),
    patch: Sequence[float] = (1.0, 1.0, 1.0),
    window_percent: float = 100.0,
    generator: str | None = None,
    connect: str | tuple[str, int] | None = None,
    listen: str | tuple[str, int] | None = None,
    pipeline_delay_s: float = 0.0,
    response_time_s: float | None = None,
    drop_after: int | None = None,
    resolution: tuple[int, int] = (1920, 1080),
    discovery: str | tuple[str, int] | None = None,
    clock: Clock | None = None,
    noise: str = "default",
    white_cd_m2: float | None = None,
    bit_depth: int = 8,
) -> ServedSimulation:
    """Build a simulated display and meter and serve the meter on a new pty.

    Parameters
    ----------
    meter
        ``"k10"``, ``"cr"`` or ``"specbos"``.
    display
        A key of :data:`drivers.sim.DISPLAY_PRESETS`.
    seed, noise
        Seed and model of the meter's noise (:func:`drivers.sim.presets.parse_meter_noise`).
    speed
        Replies come ``speed`` times sooner than the real instrument's (and with a network
        generator, the display's clock runs ``speed`` times faster than the wall clock).
    faults
        Faults to inject (:mod:`drivers.sim.faults`).
    patch
        Normalised RGB code values shown at the start.
    window_percent
        Patch area, percent of the screen.
    generator
        ``None`` (patches set in-process through :attr:`ServedSimulation.generator`),
        ``"resolve"`` (a Resolve client connecting to ``connect``) or ``"pgenerator"`` (a
        PGenerator listening on ``listen``), see :data:`GENERATOR_ENDPOINTS`.
    connect
        ``HOST:PORT`` of the calibration software, for ``generator="resolve"``
        (default 127.0.0.1:20002).
    listen
        ``HOST:PORT`` to listen on, for ``generator="pgenerator"`` (default 127.0.0.1:85;
        port 0 picks a free one).
    pipeline_delay_s, response_time_s, white_cd_m2, bit_depth
        The display's timing, white and panel depth (:func:`served_display`).
    drop_after
        The generator drops its connection after this many patches (then comes back).
    resolution, discovery
        The simulated PGenerator's screen (pixels), and the ``HOST:PORT`` on which it
        answers UDP discovery.
    clock
        The display's clock; default a :class:`SimulatedClock` without a network
        generator, a :class:`ScaledClock` of ``speed`` with one.

    Raises
    ------
    ValueError
        For an unknown meter, display preset or generator, a bad fault, address, noise or
        luminance.
    """
    _check_options(display, generator, connect, listen)
    if clock is None:
        clock = SimulatedClock() if generator is None else ScaledClock(speed)
    sim_display = served_display(
        display, clock, pipeline_delay_s, response_time_s, white_cd_m2, bit_depth
    )
    colorimeter, in_process = _meter_and_generator(sim_display, seed, patch, window_percent, noise)
    endpoint = _start_endpoint(
        generator, sim_display, connect, listen, drop_after, resolution, discovery
    )
    server = _pty_server(meter, colorimeter, speed, faults, endpoint)
    return ServedSimulation(server.start(), sim_display, colorimeter, in_process, endpoint)


def served_display(
    display: str,
    clock: Clock,
    pipeline_delay_s: float = 0.0,
    response_time_s: float | None = None,
    white_cd_m2: float | None = None,
    bit_depth: int = 8,
) -> Any:
    """Return the :func:`shared_display` of preset ``display`` that a simulation serves.

    Parameters
    ----------
    display
        A key of :data:`drivers.sim.DISPLAY_PRESETS`.
    clock
        The display's clock.
    pipeline_delay_s
        Delay from a patch change to the panel starting to change, simulated s.
    response_time_s
        Panel response time constant, simulated s (``None``: the preset's).
    white_cd_m2
        The display's full-field white, cd/m² (:func:`drivers.sim.presets.with_white_luminance`;
        ``None``: the preset's).
    bit_depth
        The panel's bit depth: code values are quantised to it (a 10-bit link's patches
        reach an 8-bit panel rounded to 8 bits).
    """
    from drivers.sim.presets import with_white_luminance

    preset = display if white_cd_m2 is None else with_white_luminance(display, white_cd_m2)
    return shared_display(
        preset,
        bit_depth=bit_depth,
        clock=clock,
        pipeline_delay_s=pipeline_delay_s,
        response_time_s=response_time_s,
    )


def _check_options(
    display: str,
    generator: str | None,
    connect: str | tuple[str, int] | None,
    listen: str | tuple[str, int] | None,
) -> None:
    from drivers.sim import DISPLAY_PRESETS

    if display not in DISPLAY_PRESETS:
        raise ValueError(
            f"unknown display preset {display!r}: choose one of {', '.join(DISPLAY_PRESETS)}"
        )
    if generator is not None and generator not in GENERATOR_ENDPOINTS:
        raise ValueError(
            f"unknown generator {generator!r}: choose one of {', '.join(GENERATOR_ENDPOINTS)}"
        )
    if connect is not None and generator != "resolve":
        raise ValueError("--connect is for --generator resolve (the simulator is the client)")
    if listen is not None and generator != "pgenerator":
        raise ValueError("--listen is for --generator pgenerator (the simulator is the server)")


def _meter_and_generator(
    display: SimulatedDisplay,
    seed: int,
    patch: Sequence[float],
    window_percent: float,
    noise: str,
) -> tuple[SimulatedColorimeter, SimulatedPatternGenerator]:
    """Return the meter reading ``display`` and the in-process generator, ``patch`` settled."""
    from drivers.sim.colorimeter import SimulatedColorimeter
    from drivers.sim.generator import SimulatedPatternGenerator
    from drivers.sim.presets import parse_meter_noise

    white_Y_cd_m2 = float(display.XYZ_cd_m2((1.0, 1.0, 1.0), through_video_lut=False)[1])
    colorimeter = SimulatedColorimeter(
        display,
        seed=seed,
        clock=display.clock,
        **parse_meter_noise(noise).colorimeter_kwargs(white_Y_cd_m2),
    )
    in_process = SimulatedPatternGenerator(display)
    in_process.show(tuple(float(v) for v in patch), window_percent=window_percent)
    display.clock.sleep(display.settle_time_s())  # the panel settles
    return colorimeter, in_process


def _pty_server(
    meter: str,
    colorimeter: SimulatedColorimeter,
    speed: float,
    faults: Iterable[Fault | str],
    endpoint: Any,
) -> PtyServer:
    """Return the pty server of ``meter``; a failure closes the generator endpoint."""
    try:
        return PtyServer(make_wire(meter, colorimeter), speed=speed, faults=faults)
    except BaseException:
        if endpoint is not None:
            endpoint.close()
        raise


def _start_endpoint(
    generator: str | None,
    display: Any,
    connect: str | tuple[str, int] | None,
    listen: str | tuple[str, int] | None,
    drop_after: int | None,
    resolution: tuple[int, int],
    discovery: str | tuple[str, int] | None,
) -> Any:
    from drivers.base import DriverError

    try:
        if generator == "resolve":
            from drivers.sim.resolve_client import SimulatedResolveClient

            return SimulatedResolveClient(
                display, connect or "127.0.0.1:20002", drop_after=drop_after
            ).start()
        if generator == "pgenerator":
            from drivers.sim.pgenerator_server import SimulatedPGenerator

            return SimulatedPGenerator(
                display,
                listen or "127.0.0.1:85",
                resolution=resolution,
                discovery=discovery,
                drop_after=drop_after,
            ).start()
    except DriverError as exc:  # a bad address
        raise ValueError(str(exc)) from None
    return None


def serve(
    meter: str,
    *,
    out: TextIO | None = None,
    err: TextIO | None = None,
    **options: Any,
) -> int:
    """Serve until SIGINT/SIGTERM (or a ``disconnect`` fault); return the exit status.

    The first line written to ``out`` is the device path. ``options`` are those of
    :func:`start_simulation`.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    stop = threading.Event()
    previous: dict[int, Any] = {}

    def on_signal(signum: int, frame: object) -> None:
        stop.set()

    in_main = threading.current_thread() is threading.main_thread()
    with start_simulation(meter, **options) as served:
        if in_main:
            for signum in (signal.SIGINT, signal.SIGTERM):
                previous[signum] = signal.signal(signum, on_signal)
        try:
            print(served.path, file=out, flush=True)
            if served.endpoint is not None:
                print(served.endpoint_address, file=out, flush=True)
            print(
                f"serving a simulated {meter} ({options.get('display', 'ips')} display) on "
                f"{served.path}{_endpoint_text(options.get('generator'), served)}; Ctrl-C stops",
                file=err,
                flush=True,
            )
            while not stop.is_set() and not served.server.disconnected.is_set():
                stop.wait(0.2)
        finally:
            for number, handler in previous.items():
                signal.signal(number, handler)
        if served.server.error is not None:
            print(f"calib sim serve: server failed: {served.server.error}", file=err, flush=True)
            return 1
        endpoint_error = getattr(served.endpoint, "error", None)
        if endpoint_error is not None:
            print(f"calib sim serve: generator failed: {endpoint_error}", file=err, flush=True)
            return 1
        if not stop.is_set():
            print("calib sim serve: disconnected (fault injected)", file=err, flush=True)
    return 0


def _endpoint_text(generator: str | None, served: ServedSimulation) -> str:
    if generator == "resolve":
        return f", showing what a Resolve server at {served.endpoint_address} sends"
    if generator == "pgenerator":
        return f", showing what a host sends to the PGenerator on {served.endpoint_address}"
    return ""
