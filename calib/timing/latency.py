"""Settle time, measured: the pipeline's update delay and the display's response.

:func:`measure_latency` switches the generator between a dark and a bright patch and reads
the meter back to back until the readings are stable, as ArgyllCMS measures the update
delay of a display at the start of a calibration [anchors.md A7]. From the readings'
times it finds, for each switch,

* the **update delay**: from :meth:`show` returning to the light starting to change, the
  change time of the step that best explains the readings (each reading is the mean over
  its own time span, so a reading straddling the change reads part old, part new);
* the **settle time**: until the light is within ``tolerance`` of the step from its final
  level, taken as the end of the first reading that lies wholly after the change and reads
  within tolerance. The light decays monotonically, so where a whole reading's mean is
  within tolerance, the light is at its end: this is an upper bound, at most one reading
  long, and the runner then waits that long after each patch.

It starts at dark, then rises, falls, … until ``cycles`` rises and falls can be trusted:
the first rise only when the start read the level the first fall ends at (so no earlier
patch was still in the pipeline during it) and it settled promptly (a noisy meter's noise
is known loosely that early), no switch whose light first moved the other way. On a
display that settles within a reading that is 11-12 readings (20 before, with a priming
rise and fall of which nothing was used); each reading keeps its XYZ, and the settled
readings of the two patches serve the adaptive plan as readings of them
(:meth:`LatencyResult.settled_readings`).

The result's :attr:`LatencyResult.settle_time_s` is the longest settle time of all
switches, with a margin added (10 % and one 50 Hz frame). The meter's own timing
(integration, averaging at low light) is part of what is measured, as it is of every
reading the runner takes.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from calib.timing.settle import SettleModel, StepReadings, fit_response
from calib.timing.switching import LatencyError, LatencySample, SwitchSession, Transition
from drivers.base import Clock, Colorimeter, PatternGenerator

__all__ = [
    "LatencyError",
    "LatencyResult",
    "LatencySample",
    "SettledReading",
    "Transition",
    "format_latency",
    "measure_latency",
]

log = logging.getLogger(__name__)

#: Cycles measured beyond ``cycles`` at most, in place of ones an earlier patch disturbed.
_EXTRA_CYCLES = 2


@dataclass(frozen=True)
class SettledReading:
    """A reading of the latency measurement taken once its patch had settled.

    Attributes
    ----------
    RGB
        The grey patch shown, normalised.
    XYZ_cd_m2
        The reading, cd/m².
    """

    RGB: tuple[float, float, float]
    XYZ_cd_m2: tuple[float, float, float]


@dataclass(frozen=True)
class LatencyResult:
    """What :func:`measure_latency` found.

    Attributes
    ----------
    update_delay_s
        Longest update delay of all switches, s.
    rise_time_s, fall_time_s
        Longest response time (change start to settled) getting brighter / darker, s.
    settle_time_s
        The wait after each patch change: the longest settle time, plus the margins, s.
    reading_time_s
        Median time one reading took, s.
    dark_Y_cd_m2, bright_Y_cd_m2
        Luminance of the two patches, cd/m².
    tolerance
        Settled means within this fraction of the step from the final level.
    transitions
        The switches measured and trusted, rises and falls in turn.
    readings
        Readings the measurement took, those of the switches set aside included.
    set_aside
        Switches not trusted: the first rise when the start did not read the dark level
        (an earlier patch may have arrived during it), any whose light first moved the
        other way.
    """

    update_delay_s: float
    rise_time_s: float
    fall_time_s: float
    settle_time_s: float
    reading_time_s: float
    dark_Y_cd_m2: float
    bright_Y_cd_m2: float
    tolerance: float
    transitions: tuple[Transition, ...]
    response_delay_s: float = 0.0
    rise_time_constant_s: float = 0.0
    fall_time_constant_s: float = 0.0
    margin_s: float = 0.02
    readings: int = 0
    set_aside: tuple[Transition, ...] = ()

    def as_dict(self) -> dict[str, object]:
        """Return a JSON-ready dict (the samples included)."""
        return asdict(self)

    def settled_readings(self, model: SettleModel | None = None) -> tuple[SettledReading, ...]:
        """Return the readings of the trusted switches that began after the wait ``model``
        (:meth:`settle_model` by default) gives for the switch's jump, in the order taken.

        The runner reads a patch after that same wait, so each is as good a reading of its
        grey as the plan would take. Switches set aside are left out.
        """
        model = self.settle_model() if model is None else model
        out = []
        for transition in self.transitions:
            wait_s = model.wait_s(transition.from_Y_cd_m2, transition.to_Y_cd_m2)
            level = float(transition.level)
            for sample in transition.samples:
                if sample.XYZ_cd_m2 is not None and sample.start_s >= wait_s:
                    out.append(SettledReading((level, level, level), sample.XYZ_cd_m2))
        return tuple(out)

    def settle_model(self, tolerance: float = 0.002) -> SettleModel:
        """Return the per-jump settle model (:mod:`calib.timing.settle`) fitted to the switches.

        Parameters
        ----------
        tolerance
            Settled means within this fraction of the new level.
        """
        # The fitted constants are upper bounds of the readings' resolution; on the
        # simulator they still fall up to a fifth short of the truth now and then
        # (a meter's reading is not exactly the mean over its span), hence 25 % more.
        return SettleModel(
            update_delay_s=self.response_delay_s,
            rise_time_constant_s=1.25 * self.rise_time_constant_s,
            fall_time_constant_s=1.25 * self.fall_time_constant_s,
            tolerance=tolerance,
            margin_s=self.margin_s,
        )


def _check_arguments(
    dark: float, bright: float, cycles: int, stable_readings: int, tolerance: float
) -> None:
    """Refuse the arguments :func:`measure_latency` cannot measure with."""
    if not (0.0 <= dark < bright <= 1.0):
        raise LatencyError(f"need 0 <= dark < bright <= 1, got dark {dark}, bright {bright}")
    if cycles < 1 or stable_readings < 2:
        raise LatencyError("need cycles >= 1 and stable_readings >= 2")
    if not 0.0 < tolerance < 0.5:
        raise LatencyError(f"tolerance must be in (0, 0.5), got {tolerance}")


def measure_latency(
    generator: PatternGenerator,
    meter: Colorimeter,
    clock: Clock,
    *,
    dark: float = 0.5,
    bright: float = 1.0,
    cycles: int = 1,
    tolerance: float = 0.01,
    stable_readings: int = 3,
    max_wait_s: float = 30.0,
    margin: float = 0.1,
    margin_s: float = 0.02,
    bit_depth: int = 8,
    window_percent: float = 100.0,
    background: Sequence[float] = (0.0, 0.0, 0.0),
    progress: Callable[[str], None] | None = None,
) -> LatencyResult:
    """Measure the update delay and response of the display chain, and the settle time.

    Parameters
    ----------
    generator, meter
        Meet :class:`drivers.base.PatternGenerator` and :class:`drivers.base.Colorimeter`;
        the meter must see the patches the generator shows.
    clock
        The clock the runner waits on (its ``monotonic`` times the readings).
    dark, bright
        Normalised grey levels of the two patches (dark is not black: a meter averages
        longer at low light, which blurs the timing).
    cycles
        How many rise + fall pairs to measure.
    tolerance
        Settled means within this fraction of the step from the final level.
    stable_readings
        Readings in a row that must agree (within ``tolerance`` of the step) to call the
        light stable.
    max_wait_s
        Longest wait for one switch to become stable, clock s.
    margin, margin_s
        Fraction, and time in s, added to the longest settle time found (the time: one
        50 Hz frame, as a display's delay may vary by a frame from patch to patch).
    bit_depth, window_percent, background
        Passed to the generator with each patch.
    progress
        Called with a line of text after each switch.

    Returns
    -------
    LatencyResult

    Raises
    ------
    LatencyError
        If the meter sees no difference between the patches, no change after a switch, or
        readings that do not settle within ``max_wait_s``.
    drivers.base.DriverError
        From the generator or the meter.
    """
    _check_arguments(dark, bright, cycles, stable_readings, tolerance)
    session = SwitchSession(
        generator,
        meter,
        clock,
        tolerance=tolerance,
        stable_readings=stable_readings,
        max_wait_s=max_wait_s,
        show_options={
            "bit_depth": bit_depth,
            "window_percent": window_percent,
            "background": tuple(float(v) for v in background),
        },
    )
    transitions, aside = _switches(session, dark, bright, cycles, progress)
    transitions = [session.resettled(t) for t in transitions]
    return _result(transitions, aside, session, tolerance, margin, margin_s)


def _switches(
    session: SwitchSession,
    dark: float,
    bright: float,
    cycles: int,
    progress: Callable[[str], None] | None,
) -> tuple[list[Transition], list[Transition]]:
    """Switch dark → bright → dark … until ``cycles`` rises and falls can be trusted; return
    those and the switches set aside."""
    # What the display showed before is unknown, and a change still in the pipeline (the
    # start's dark patch, late) may arrive during the first rise and pass for its change.
    # Changes arrive in order, so the first rise is trusted only when the start read the
    # level the first fall ends at: the dark had arrived before the rise was shown. Else it
    # is set aside, as is any switch whose light first moved the other way (an earlier
    # patch arriving), and the next of its kind is measured.
    start_Y = session.settle_at(dark)
    levels = {"rise": bright, "fall": dark}
    kept: list[Transition] = []
    aside: list[Transition] = []
    old_Y = start_Y
    kind = "rise"
    for count in range(2 * (cycles + _EXTRA_CYCLES)):
        transition = session.switch(kind, levels[kind], old_Y)
        _tell(transition, progress)
        old_Y = transition.to_Y_cd_m2
        (aside if transition.stale_baseline else kept).append(transition)
        first_rise = kept[0] if count == 1 and kept and kept[0].kind == "rise" else None
        if first_rise and not _first_rise_holds(first_rise, start_Y, transition, session):
            aside.insert(0, kept.pop(0))
        if all(sum(t.kind == k for t in kept) >= cycles for k in levels):
            return kept, aside
        kind = "fall" if kind == "rise" else "rise"
    raise LatencyError(
        f"the light moved the wrong way after a patch change in {len(aside)} of "
        f"{len(aside) + len(kept)} switches: is the light steady (no dimming, no auto "
        "brightness)?"
    )


def _first_rise_holds(
    rise: Transition, start_Y: float, fall: Transition, session: SwitchSession
) -> bool:
    """Whether the first rise can be trusted, now that the fall after it is measured.

    The start must have read the level the fall settled at (as closely as it settled), so
    the dark had arrived before the rise was shown; and the rise must have settled
    promptly (from its change on, at most twice ``stable_readings`` readings): its
    stability was judged on the noise of the start's few readings alone, and a long wait
    for it (a noisy meter) gives a settle time set by a late outlier.
    """
    if fall.stale_baseline:
        return False
    step = abs(fall.from_Y_cd_m2 - fall.to_Y_cd_m2)
    allowed = max(session.tolerance * step, 4.0 * session.sigma_cd_m2(fall.to_Y_cd_m2))
    from_change = sum(sample.end_s > rise.update_delay_s for sample in rise.samples)
    prompt = from_change <= 2 * session.stable_readings  # 4 when it settles in a reading
    return prompt and abs(start_Y - fall.to_Y_cd_m2) <= allowed


def _tell(transition: Transition, progress: Callable[[str], None] | None) -> None:
    text = (
        f"{transition.kind}: {transition.from_Y_cd_m2:.4g} → {transition.to_Y_cd_m2:.4g} "
        f"cd/m², delay {transition.update_delay_s:.3f} s, settled by "
        f"{transition.settle_time_s:.3f} s"
        + (" (set aside: the light first moved the other way)" if transition.stale_baseline else "")
    )
    log.debug("latency %s", text)
    if progress is not None:
        progress(text)


def _result(
    transitions: list[Transition],
    aside: list[Transition],
    session: SwitchSession,
    tolerance: float,
    margin: float,
    margin_s: float,
) -> LatencyResult:
    dark_Y = next(t.to_Y_cd_m2 for t in transitions if t.kind == "fall")
    bright_Y = max(t.to_Y_cd_m2 for t in transitions if t.kind == "rise")
    rise_s = max(t.response_time_s for t in transitions if t.kind == "rise")
    fall_s = max(t.response_time_s for t in transitions if t.kind == "fall")
    durations = [s.end_s - s.start_s for t in transitions for s in t.samples]
    settle = max(t.settle_time_s for t in transitions) * (1.0 + margin) + margin_s
    delay_s, rise_tau_s, fall_tau_s = _fit_time_constants(transitions, session.sigma_cd_m2)
    return LatencyResult(
        update_delay_s=max(t.update_delay_s for t in transitions),
        rise_time_s=rise_s,
        fall_time_s=fall_s,
        settle_time_s=float(settle),
        reading_time_s=float(np.median(durations)),
        dark_Y_cd_m2=float(dark_Y),
        bright_Y_cd_m2=float(bright_Y),
        tolerance=tolerance,
        transitions=tuple(transitions),
        response_delay_s=delay_s,
        rise_time_constant_s=rise_tau_s,
        fall_time_constant_s=fall_tau_s,
        margin_s=margin_s,
        readings=session.readings,
        set_aside=tuple(aside),
    )


def _fit_time_constants(
    transitions: Sequence[Transition], sigma_cd_m2: Callable[[float], float]
) -> tuple[float, float, float]:
    """Return the update delay and the rise and fall time constants the readings allow, s."""
    delays, taus = [], {}
    for kind in ("rise", "fall"):
        chosen = [t for t in transitions if t.kind == kind]
        steps = [
            StepReadings(
                start_s=np.array([s.start_s for s in t.samples]),
                end_s=np.array([s.end_s for s in t.samples]),
                Y_cd_m2=np.array([s.Y_cd_m2 for s in t.samples]),
                from_Y_cd_m2=t.from_Y_cd_m2,
                to_Y_cd_m2=t.to_Y_cd_m2,
            )
            for t in chosen
        ]
        bound_s = max(t.settle_time_s for t in chosen)
        delay_s, tau_s = fit_response(
            steps,
            np.vectorize(sigma_cd_m2, otypes=[np.float64]),
            max_tau_s=bound_s,
            max_delay_s=bound_s,
        )
        delays.append(delay_s)
        taus[kind] = tau_s
    return max(delays), taus["rise"], taus["fall"]


def format_latency(result: LatencyResult) -> str:
    """Return the result as a few lines of text for people."""
    percent = f"{100 * result.tolerance:g} %"
    model = result.settle_model()
    bright = result.bright_Y_cd_m2
    small = model.wait_s(0.95 * bright, bright)
    step = model.wait_s(result.dark_Y_cd_m2, bright)
    worst = model.wait_s(bright, bright / 1000.0)
    return "\n".join(
        [
            f"Update delay   {result.update_delay_s:.3f} s   (patch shown → the light changes)",
            f"Rise           {result.rise_time_s:.3f} s   (to within {percent}, "
            f"{result.dark_Y_cd_m2:.4g} → {result.bright_Y_cd_m2:.4g} cd/m²)",
            f"Fall           {result.fall_time_s:.3f} s   (to within {percent})",
            f"Readings       {result.reading_time_s:.3f} s each",
            f"Settle time    {result.settle_time_s:.3f} s   (this grey step, margin included)",
            f"Time constants rise {model.rise_time_constant_s:.4f} s, fall "
            f"{model.fall_time_constant_s:.4f} s, delay {model.update_delay_s:.3f} s "
            "(upper bounds)",
            f"Waits          {small:.3f} s for a 5 % step, {step:.3f} s for this step, "
            f"{worst:.3f} s from white to black",
            "               (calibrate sizes each wait by its jump; --settle S waits S "
            "after every patch instead)",
        ]
    )
