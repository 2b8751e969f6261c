"""How long a run should take to measure: one estimate, for the log lines and ``--dry-run``.

A patch costs its settle wait plus a reading. With a measured settle model the waits are
the planned ones, jump by jump, in measuring order
(:meth:`calib.timing.settle.SettleModel.planned_waits_s`); with a fixed ``--settle`` every
patch waits that long. The reading time is the one measured at the start, or for a meter
not opened yet (``--dry-run``) a nominal one per meter, stated as an assumption.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib.records import Timing

__all__ = [
    "NOMINAL_READING_TIME_S",
    "NOMINAL_SETTLE_S",
    "MeasuringEstimate",
    "adaptive_estimate",
    "nominal_estimate_line",
    "plan_estimate",
]

#: Rough time of one reading of a mid-grey patch, s, for a real meter's estimate (longer in
#: the dark). K-10: averages several 1/8 s readings; CR: ~1 s auto exposure; specbos: ~1 s
#: integration plus transfer.
NOMINAL_READING_TIME_S = {"k10": 0.5, "cr": 1.0, "specbos": 1.5}

#: Settle wait assumed for a real meter when --settle is not given (it is measured then).
NOMINAL_SETTLE_S = 0.3


@dataclass(frozen=True)
class MeasuringEstimate:
    """Patches to measure and the time they should take, s."""

    patches: int
    waits_s: float
    reading_time_s: float

    @property
    def total_s(self) -> float:
        return self.waits_s + self.patches * self.reading_time_s

    def line(self) -> str:
        """Return the log line that announces a fixed plan's measurement."""
        return (
            f"measuring {self.patches} patches: about {self.total_s:.0f} s ({self.waits_s:.0f} s "
            f"of settle waits, {self.reading_time_s:.2f} s per mid-grey reading, longer in the "
            "dark)"
        )


def plan_estimate(RGB_in_order: NDArray[np.float64], timing: Timing) -> MeasuringEstimate | None:
    """Return the estimate for measuring these patches in this order (None: no reading time)."""
    if timing.reading_time_s is None or not len(RGB_in_order):
        return None
    if timing.settle_model is None:
        waits_s = len(RGB_in_order) * timing.settle_time_s
    else:
        waits_s = float(timing.settle_model.planned_waits_s(RGB_in_order).sum())
    return MeasuringEstimate(len(RGB_in_order), waits_s, timing.reading_time_s)


def adaptive_estimate(
    start_RGB: NDArray[np.float64],
    verification: int,
    max_patches: int,
    timing: Timing,
    settled: Sequence[tuple[float, float, float]] = (),
) -> str | None:
    """Return the log line that announces an adaptive run (None: no reading time).

    ``settled`` are the RGB of the latency measurement's settled readings that the run
    takes for start-set patches of the same RGB (one each), so those are not counted.
    """
    if timing.reading_time_s is None:
        return None
    start_RGB = _without_settled(start_RGB, settled)
    per_patch_s = timing.reading_time_s + (
        timing.settle_time_s
        if timing.settle_model is None
        else float(np.median(timing.settle_model.planned_waits_s(start_RGB)))
    )
    first = len(start_RGB) + verification
    return (
        f"measuring adaptively: about {first * per_patch_s:.0f} s for the start set and "
        f"verification ({first} patches), up to about "
        f"{(max_patches + verification) * per_patch_s:.0f} s for the budget of {max_patches} "
        f"({per_patch_s:.2f} s a patch, longer in the dark)"
    )


def _without_settled(
    start_RGB: NDArray[np.float64], settled: Sequence[tuple[float, float, float]]
) -> NDArray[np.float64]:
    """Return ``start_RGB`` less one row for each settled reading of exactly its RGB."""
    keep = np.ones(len(start_RGB), dtype=bool)
    for RGB in settled:
        match = np.flatnonzero(keep & np.all(start_RGB == np.asarray(RGB), axis=1))
        if len(match):
            keep[match[0]] = False
    return start_RGB[keep]


def nominal_estimate_line(meter: str, settle_time_s: float | None, low: int, high: int) -> str:
    """Return ``--dry-run``'s estimate for a real meter that is not opened.

    ``settle_time_s`` is ``--settle`` (``None``: it would be measured; assumed
    :data:`NOMINAL_SETTLE_S`); ``low``/``high`` are the fewest and most patches the plan
    may measure.
    """
    reading_s = NOMINAL_READING_TIME_S.get(meter, 1.0)
    settle_s = NOMINAL_SETTLE_S if settle_time_s is None else settle_time_s
    per_patch_s = reading_s + settle_s
    if low == high:
        span, count = f"{low * per_patch_s:.0f} s", f"{low}"
    else:
        span, count = f"{low * per_patch_s:.0f}–{high * per_patch_s:.0f} s", f"{low}–{high}"
    return (
        f"Estimate       {span} for {count} patches, assuming {settle_s:g} s settle and "
        f"{reading_s:g} s per reading for {meter} (more in the dark; the settle time is "
        "measured at the start unless --settle is given)"
    )
