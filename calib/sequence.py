"""Measurement sequencing: show a patch, wait the settle time, read, record.

The runner talks only to the contracts in :mod:`drivers.base`; the clock is
injected, so with a simulated clock nothing sleeps but the clock still tells
how long a real instrument would have taken.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError
from calib.timing.settle import LUMA_WEIGHTS, LuminanceGuess, SettleModel, linearised
from drivers.base import Clock, Colorimeter, PatternGenerator, Reading
from drivers.colorimeters.errors import TooDarkError

__all__ = [
    "BELOW_RANGE_MAX_LEVEL",
    "BELOW_RANGE_WARNING",
    "MeasuredPatch",
    "Runner",
    "UnchangingReadings",
]

logger = logging.getLogger(__name__)

#: A patch the meter says is too dark to read is taken as 0 cd/m² when its Rec. 709 luma
#: (of the linearised code values) is at most this share of white: an OLED's black, or a
#: near-black grey, under the meter's floor. A brighter patch that the meter cannot read
#: stops the run (the meter is not on the screen, or the patch is too small).
BELOW_RANGE_MAX_LEVEL = 0.01
#: The warning a reading taken as 0 cd/m² carries (:attr:`drivers.base.Reading.warnings`).
BELOW_RANGE_WARNING = "below the meter's range: taken as 0 cd/m²"


def _luma(RGB: NDArray[np.float64]) -> float:
    """Rec. 709 luma of a patch's linearised code values, a share of white."""
    return float(linearised(np.reshape(RGB, (1, 3)))[0] @ LUMA_WEIGHTS)


@dataclass(frozen=True)
class MeasuredPatch:
    """One patch of the plan with its reading."""

    index: int
    sample_id: str
    RGB: NDArray[np.float64]
    reading: Reading


class UnchangingReadings:
    """Stop a run whose readings do not change while its patches do.

    A generator that shows nothing (or stopped showing, or shows to another screen) leaves
    the meter reading the same light whatever the patch. Each reading is compared with the
    patches read so far: once patches a luminance guess puts far apart (the Rec. 709 luma
    of the linearised code values differs by ``min_luma_range`` or more; white and black
    come first in every plan) have read within ``max_relative_range`` of each other, the
    run stops before the reading is kept. The same holds over any ``window`` patches in a
    row, so a generator that freezes later is caught too.
    """

    def __init__(
        self, window: int = 12, min_luma_range: float = 0.3, max_relative_range: float = 0.02
    ) -> None:
        self.window = window
        self.min_luma_range = min_luma_range
        self.max_relative_range = max_relative_range
        self._luma: list[float] = []
        self._Y: list[float] = []
        self._ids: list[str] = []

    def check(self, sample_id: str, RGB: NDArray[np.float64], Y_cd_m2: float) -> None:
        """Raise :class:`CalibError` if this reading shows that the light stopped changing."""
        self._luma.append(_luma(RGB))
        self._Y.append(float(Y_cd_m2))
        self._ids.append(sample_id)
        if len(self._Y) <= self.window:
            self._raise_if_flat(0)
        else:
            self._raise_if_flat(len(self._Y) - self.window)

    def _raise_if_flat(self, start: int) -> None:
        luma, Y = self._luma[start:], self._Y[start:]
        if len(Y) < 2 or max(luma) - min(luma) < self.min_luma_range:
            return
        if max(Y) - min(Y) > self.max_relative_range * max(abs(max(Y)), 1e-6):
            return
        first, last = self._ids[start], self._ids[-1]
        raise CalibError(
            f"the readings stopped changing while the patches changed (patches {first} to "
            f"{last} all read {np.median(Y):.4g} cd/m², though they run from dark to bright): "
            "is the generator showing the patches on the screen the meter reads? The journal "
            "holds these suspect readings: remove it and start again"
        )


class Runner:
    """Show each patch, settle, read, and hand every reading to ``on_reading`` at once.

    Parameters
    ----------
    generator, meter
        Meet :class:`drivers.base.PatternGenerator` and :class:`drivers.base.Colorimeter`.
    clock
        Time source; the settle wait uses ``clock.sleep``.
    settle_time_s
        Wait after each patch change before reading, s (when there is no ``settle_model``).
    settle_model
        Size each wait from the jump instead: from the patch last read to the next, as
        :class:`calib.timing.settle.LuminanceGuess` guesses it from the white and black read so
        far (the worst jump until both are read).
    on_reading
        Called with each :class:`MeasuredPatch` as it arrives (the journal).
    bit_depth, window_percent
        Passed to the generator with every patch.
    """

    def __init__(
        self,
        generator: PatternGenerator,
        meter: Colorimeter,
        clock: Clock,
        *,
        settle_time_s: float = 0.2,
        settle_model: SettleModel | None = None,
        on_reading: Callable[[MeasuredPatch], None] | None = None,
        bit_depth: int = 8,
        window_percent: float = 100.0,
    ) -> None:
        self.generator = generator
        self.meter = meter
        self.clock = clock
        self.settle_time_s = float(settle_time_s)
        self.settle_model = settle_model
        self.guess = LuminanceGuess()
        self.last_RGB: NDArray[np.float64] | None = None
        self.settle_total_s = 0.0
        self.on_reading = on_reading
        self.bit_depth = bit_depth
        self.window_percent = window_percent
        self.unchanging = UnchangingReadings()
        #: Sample ids of the patches read as 0 cd/m² (too dark for the meter).
        self.below_range: list[str] = []

    def measure_one(self, index: int, sample_id: str, RGB: NDArray[np.float64]) -> MeasuredPatch:
        self.generator.show(
            tuple(float(v) for v in RGB),
            bit_depth=self.bit_depth,
            window_percent=self.window_percent,
        )
        wait_s = self.wait_before_s(RGB)
        self.settle_total_s += wait_s
        self.clock.sleep(wait_s)
        try:
            reading = self.meter.measure()
        except TooDarkError as error:
            reading = self._below_range(sample_id, RGB, error)
        if not all(math.isfinite(v) for v in reading.XYZ_cd_m2):
            raise CalibError(
                f"the meter returned a non-finite reading {reading.XYZ_cd_m2} for patch "
                f"{sample_id} (RGB {tuple(round(float(v), 4) for v in RGB)})"
            )
        patch = MeasuredPatch(index, sample_id, np.asarray(RGB, dtype=float), reading)
        self.unchanging.check(sample_id, patch.RGB, reading.XYZ_cd_m2[1])
        self.note(patch.RGB, reading.XYZ_cd_m2[1])
        if self.on_reading is not None:
            self.on_reading(patch)
        return patch

    def _below_range(
        self, sample_id: str, RGB: NDArray[np.float64], error: TooDarkError
    ) -> Reading:
        """Return a 0 cd/m² reading for a dark patch the meter cannot read, or re-raise."""
        level = _luma(RGB)
        if level > BELOW_RANGE_MAX_LEVEL:
            raise error
        self.below_range.append(sample_id)
        if len(self.below_range) == 1:
            logger.info(
                "patch %s (RGB %s) is under the meter's range (%s): taken as 0 cd/m², as are "
                "any darker patches it cannot read",
                sample_id,
                ",".join(f"{float(v):.4g}" for v in RGB),
                str(error).rsplit(" (", 1)[-1].rstrip(")"),
            )
        return Reading(
            (0.0, 0.0, 0.0),
            self.clock.monotonic(),
            0.0,
            self.meter.identity,
            (BELOW_RANGE_WARNING,),
        )

    def wait_before_s(self, RGB: NDArray[np.float64]) -> float:
        """Return the settle wait before reading a patch about to be shown, s."""
        if self.settle_model is None:
            return self.settle_time_s
        return self.settle_model.wait_for_step_s(self.guess.step(self.last_RGB, RGB))

    @property
    def worst_wait_s(self) -> float:
        """Get the longest settle wait the runner may use, s."""
        if self.settle_model is None:
            return self.settle_time_s
        return self.settle_model.worst_wait_s

    def note(self, RGB: NDArray[np.float64], Y_cd_m2: float) -> None:
        """Remember a reading: the next jump starts from it (and white, black teach the guess)."""
        self.last_RGB = np.asarray(RGB, dtype=np.float64)
        self.guess.note(RGB, float(Y_cd_m2))

    def run(
        self,
        RGB: NDArray[np.float64],
        sample_ids: list[str],
        *,
        skip: Iterable[str] = (),
        progress: Callable[[int], None] | None = None,
        order: Iterable[int] | None = None,
    ) -> list[MeasuredPatch]:
        """Measure every patch whose sample id is not in ``skip``, in plan order or ``order``.

        Returns the patches in the order measured; each keeps its plan index.
        """
        skip = set(skip)
        measured = []
        for index in range(len(RGB)) if order is None else order:
            sample_id, rgb = sample_ids[index], RGB[index]
            if sample_id in skip:
                continue
            measured.append(self.measure_one(int(index), sample_id, rgb))
            if progress is not None:
                progress(1)
        return measured
