"""One switch of a latency measurement: show a patch, read back to back until stable.

:class:`SwitchSession` shows a grey level and reads the meter until the light has changed
and settled; each :class:`Transition` keeps its readings' times, the step's change time
(the update delay) and when the light was within tolerance (the settle time).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError
from drivers.base import Clock, Colorimeter, PatternGenerator

__all__ = ["MIN_STEP_FRACTION", "LatencyError", "LatencySample", "SwitchSession", "Transition"]

#: Smallest luminance difference the meter must see between the two patches, relative.
MIN_STEP_FRACTION = 0.05


class LatencyError(CalibError):
    """The latency measurement found no change, or the readings never settled."""


@dataclass(frozen=True)
class LatencySample:
    """One reading during a switch.

    Attributes
    ----------
    start_s, end_s
        Clock times at which the reading was asked for and returned, relative to the
        moment :meth:`show` returned, s.
    Y_cd_m2
        Its luminance, cd/m².
    XYZ_cd_m2
        The whole reading, cd/m² (a settled one serves as a reading of its patch).
    """

    start_s: float
    end_s: float
    Y_cd_m2: float
    XYZ_cd_m2: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Transition:
    """One switch between the dark and the bright patch.

    Attributes
    ----------
    kind
        ``"rise"`` (dark to bright) or ``"fall"``.
    from_Y_cd_m2, to_Y_cd_m2
        Stable luminance before and after, cd/m².
    update_delay_s
        Show to the light starting to change, s.
    settle_time_s
        Show to the light being within tolerance of its final level (an upper bound), s.
    samples
        The readings taken.
    level
        The grey level shown, normalised.
    stale_baseline
        Whether the light first moved the other way (an earlier patch still arriving):
        the switch's timing is then not to be trusted.
    """

    kind: str
    from_Y_cd_m2: float
    to_Y_cd_m2: float
    update_delay_s: float
    settle_time_s: float
    samples: tuple[LatencySample, ...]
    level: float = float("nan")
    stale_baseline: bool = False

    @property
    def response_time_s(self) -> float:
        """Get the time from the change starting to the light settling, s."""
        return max(self.settle_time_s - self.update_delay_s, 0.0)


class SwitchSession:
    """Show grey levels and read the meter back to back, on the injected clock."""

    def __init__(
        self,
        generator: PatternGenerator,
        meter: Colorimeter,
        clock: Clock,
        *,
        tolerance: float,
        stable_readings: int,
        max_wait_s: float,
        show_options: dict[str, object],
    ) -> None:
        self.generator = generator
        self.meter = meter
        self.clock = clock
        self.tolerance = tolerance
        self.stable_readings = stable_readings
        self.max_wait_s = max_wait_s
        self.show_options = show_options
        #: Readings taken so far.
        self.readings = 0
        self._relative_squares: list[float] = []

    def show(self, level: float) -> float:
        self.generator.show((level, level, level), **self.show_options)  # type: ignore[arg-type]
        return self.clock.monotonic()

    def read(self, origin_s: float) -> LatencySample:
        start = self.clock.monotonic()
        reading = self.meter.measure()
        self.readings += 1
        end = self.clock.monotonic()
        XYZ = tuple(float(v) for v in reading.XYZ_cd_m2)
        if len(XYZ) != 3 or not all(math.isfinite(v) for v in XYZ):
            raise LatencyError(f"the meter returned a non-finite reading {reading.XYZ_cd_m2}")
        return LatencySample(start - origin_s, end - origin_s, XYZ[1], (XYZ[0], XYZ[1], XYZ[2]))

    def settle_at(self, level: float, readings: int | None = None) -> float:
        """Show ``level``, read until ``readings`` in a row agree (``stable_readings`` by
        default); return its luminance."""
        count = self.stable_readings if readings is None else readings
        origin = self.show(level)
        values: list[float] = []
        while True:
            sample = self.read(origin)
            values.append(sample.Y_cd_m2)
            last = values[-count:]
            if len(last) == count:
                level_Y = float(np.median(last))
                # Only a starting point (the priming switches follow): lenient, with a
                # floor for the noise of dark readings.
                if max(last) - min(last) <= 3.0 * self.tolerance * max(level_Y, 1.0):
                    self.note_noise(last)
                    return level_Y
            if sample.end_s > self.max_wait_s:
                raise LatencyError(
                    f"the readings of a steady patch did not settle within {self.max_wait_s:g} s "
                    f"(last {', '.join(f'{v:.4g}' for v in last)} cd/m²): is the light steady, "
                    "the meter held still?"
                )

    def note_noise(self, readings: Sequence[float]) -> None:
        """Add readings of one level to the noise estimate.

        Second differences: white noise of σ gives them a variance of 6σ², while a slow
        drift toward the level (a display still settling) hardly adds to them.
        """
        Y = np.asarray(readings, dtype=np.float64)
        level = abs(float(np.median(Y))) if len(Y) else 0.0
        if len(Y) >= 3 and level > 0:
            second = Y[2:] - 2.0 * Y[1:-1] + Y[:-2]
            self._relative_squares.extend((second**2 / (6.0 * level**2)).tolist())

    def sigma_cd_m2(self, Y: float) -> float:
        """Return the estimated reading noise at luminance ``Y`` (proportional noise), cd/m²."""
        squares = self._relative_squares
        relative = math.sqrt(sum(squares) / len(squares)) if squares else 0.0
        return relative * abs(Y) + 1e-4

    def switch(self, kind: str, level: float, old_Y: float) -> Transition:
        """Show ``level`` and read until the change (up for a rise) is seen and stable.

        A change the other way (an earlier patch still arriving) moves the baseline; the
        timing of such a switch is not to be trusted, which is why a priming rise and fall
        come first.
        """
        origin = self.show(level)
        threshold = max(6.0 * self.sigma_cd_m2(old_Y), 0.03 * abs(old_Y), 1e-3)
        sign = 1.0 if kind == "rise" else -1.0
        samples: list[LatencySample] = []
        changed: int | None = None
        stale = False
        while True:
            sample = self.read(origin)
            samples.append(sample)
            if changed is None:
                if sign * (sample.Y_cd_m2 - old_Y) > threshold:
                    changed = len(samples) - 1
                elif sign * (old_Y - sample.Y_cd_m2) > threshold:
                    old_Y = sample.Y_cd_m2  # the baseline was stale
                    stale = True
                    threshold = max(6.0 * self.sigma_cd_m2(old_Y), 0.03 * abs(old_Y), 1e-3)
            if changed is not None:
                after = [s.Y_cd_m2 for s in samples[changed + 1 :]][-self.stable_readings :]
                if len(after) == self.stable_readings:
                    new_Y = float(np.median(after))
                    step = abs(new_Y - old_Y)
                    # Within tolerance, or within the noise of a noisy meter.
                    allowed = max(self.tolerance * step, 4.0 * self.sigma_cd_m2(new_Y))
                    if max(after) - min(after) <= allowed:
                        break
            if sample.end_s > self.max_wait_s:
                if changed is None:
                    raise LatencyError(
                        f"no change seen within {self.max_wait_s:g} s of switching the patch "
                        f"(the meter reads {sample.Y_cd_m2:.4g} cd/m² throughout): is the "
                        "meter on the screen the generator drives, and the generator showing?"
                    )
                raise LatencyError(
                    f"the readings did not settle within {self.max_wait_s:g} s of switching "
                    "the patch: is the light steady (no dimming, no auto brightness)?"
                )
        if step < MIN_STEP_FRACTION * max(abs(new_Y), abs(old_Y)):
            raise LatencyError(
                f"the dark and bright patches read alike ({old_Y:.4g} and {new_Y:.4g} cd/m²): "
                "is the meter on the screen the generator drives?"
            )
        self.note_noise(after)
        delay = _step_time(samples, old_Y, new_Y)
        transition = Transition(
            kind, float(old_Y), new_Y, delay, 0.0, tuple(samples), float(level), stale
        )
        return self.resettled(transition)

    def resettled(self, transition: Transition) -> Transition:
        """Return ``transition`` with its settle time found again on the noise known now.

        A noisy meter's noise is known only loosely from the first switch's readings; later
        switches add to the estimate, and a settle time judged on it is the better one.
        """
        old_Y, new_Y = transition.from_Y_cd_m2, transition.to_Y_cd_m2
        step = abs(new_Y - old_Y)
        tolerance = max(self.tolerance, 3.0 * self.sigma_cd_m2(new_Y) / step)
        settle = _settle_time(
            transition.samples, old_Y, new_Y, transition.update_delay_s, tolerance
        )
        return dataclasses.replace(transition, settle_time_s=settle)


def _fractions(samples: Sequence[LatencySample], old_Y: float, new_Y: float) -> NDArray:
    Y = np.array([s.Y_cd_m2 for s in samples])
    return (Y - old_Y) / (new_Y - old_Y)


def _step_time(samples: Sequence[LatencySample], old_Y: float, new_Y: float) -> float:
    """Return the change time of the step that best explains the readings' means."""
    start = np.array([s.start_s for s in samples])
    end = np.array([s.end_s for s in samples])
    measured = _fractions(samples, old_Y, new_Y)
    duration = np.maximum(end - start, 1e-9)

    def cost(change_s: float) -> float:
        model = np.clip((end - change_s) / duration, 0.0, 1.0)
        return float(np.sum((model - measured) ** 2))

    candidates = np.unique(np.concatenate([[0.0], start, end]))
    low, high = 0.0, float(end[-1])
    best = min(candidates, key=cost)
    # The cost is piecewise quadratic between reading boundaries: refine around the best.
    grid = np.linspace(max(low, best - duration.max()), min(high, best + duration.max()), 401)
    return float(max(min(grid, key=cost), 0.0))


def _settle_time(
    samples: Sequence[LatencySample],
    old_Y: float,
    new_Y: float,
    change_s: float,
    tolerance: float,
) -> float:
    """Return the end of the first reading wholly after the change that is within tolerance
    (from which on all are)."""
    residual = np.abs(1.0 - _fractions(samples, old_Y, new_Y))
    settle = samples[-1].end_s
    for index in range(len(samples) - 1, -1, -1):
        sample = samples[index]
        if sample.start_s < change_s - 1e-12 or residual[index] > tolerance:
            break
        settle = sample.end_s
    return float(max(settle, change_s))
