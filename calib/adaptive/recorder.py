"""An adaptive run on real devices: journal, resume and re-read behind the algorithm.

Sample ids are given in the order the algorithm asks for patches (1, 2, …), so a resumed
run replays the algorithm against the journal: a patch the journal holds is taken from it,
the rest are measured, and the choices come out the same because they depend only on the
readings. A reading far from the current fit is journalled as ``<id>-suspect`` when it
arrives, then the patch is read again after the longest settle wait, and the re-read is
kept under ``<id>``.

The latency measurement at the start of a run reads white and the ½ grey, the start set's
first patches and its repeats, after the settle wait the runner would wait for them
(:meth:`calib.timing.latency.LatencyResult.settled_readings`): a fitting patch of that RGB
takes one of them instead of a new reading, journalled under its sample id like any other,
so a resumed run finds it there.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from calib.adaptive.algorithm import measure_adaptively
from calib.adaptive.check import ReadingCheck
from calib.adaptive.spec import AdaptiveResult, AdaptiveSpec
from calib.errors import CalibError
from calib.sequence import MeasuredPatch, Runner

if TYPE_CHECKING:
    from calib.timing.latency import SettledReading

__all__ = ["SUSPECT_SUFFIX", "AdaptiveRecorder", "replay_adaptive", "run_adaptive"]

log = logging.getLogger(__name__)

#: Sample id suffix of a reading that was re-read (kept in the journal, not fitted).
SUSPECT_SUFFIX = "-suspect"


@dataclass
class AdaptiveRecorder:
    """Measure what the algorithm asks for: from the journal when it holds it, else live."""

    runner: Runner
    record: Callable[[str, NDArray[np.float64], tuple[float, float, float]], None]
    done: dict[str, MeasuredPatch]
    check: ReadingCheck
    order_patches: bool
    journal_name: str
    count: int = 0
    measured: int = 0
    from_journal: int = 0
    rereads: int = 0
    #: Settled readings of the latency measurement not used yet, in the order to use them.
    reusable: list[SettledReading] = field(default_factory=list)
    #: Fitting patches that took a reading of the latency measurement.
    reused: int = 0

    def __call__(self, RGB: NDArray[np.float64], role: str) -> NDArray[np.float64]:
        from calib.timing.order import order_for_settling

        RGB = np.asarray(RGB, dtype=np.float64)
        ids = [str(self.count + i + 1) for i in range(len(RGB))]
        self.count += len(RGB)
        XYZ = np.empty((len(RGB), 3))
        if self.order_patches and len(RGB):
            order = order_for_settling(RGB, after=self.runner.last_RGB)
        else:
            order = np.arange(len(RGB))
        for i in order:
            XYZ[i] = self._one(ids[i], RGB[i], reuse=role == "fit")
        return XYZ

    def _one(
        self, sample_id: str, RGB: NDArray[np.float64], *, reuse: bool = False
    ) -> NDArray[np.float64]:
        if sample_id in self.done:
            kept = self.done[sample_id]
            if not np.allclose(kept.RGB, RGB, atol=1e-4):
                raise CalibError(
                    f"{self.journal_name}: patch {sample_id} has RGB {tuple(kept.RGB)} but the "
                    f"adaptive run asks for {tuple(RGB)}; the journal belongs to another run"
                )
            self.from_journal += 1
            self.runner.guess.note(RGB, kept.reading.XYZ_cd_m2[1])
            return np.asarray(kept.reading.XYZ_cd_m2, dtype=np.float64)
        taken = self._reusable(RGB) if reuse else None
        if taken is not None:
            self.record(sample_id, RGB, taken.XYZ_cd_m2)
            self.runner.guess.note(RGB, taken.XYZ_cd_m2[1])
            self.reused += 1
            return np.asarray(taken.XYZ_cd_m2, dtype=np.float64)
        patch = self.runner.measure_one(self.count, sample_id, RGB)
        XYZ = np.asarray(patch.reading.XYZ_cd_m2, dtype=np.float64)
        if self.check.is_suspect(RGB, XYZ):
            first = self.check.delta_E(RGB, XYZ)
            self.record(sample_id + SUSPECT_SUFFIX, RGB, patch.reading.XYZ_cd_m2)
            self.runner.clock.sleep(self.runner.worst_wait_s)
            patch = self.runner.measure_one(self.count, sample_id, RGB)
            XYZ = np.asarray(patch.reading.XYZ_cd_m2, dtype=np.float64)
            self.rereads += 1
            log.info(
                "patch %s read %.2f ΔE2000 from the fit (over %.2f): read again, %.2f",
                sample_id,
                first,
                self.check.threshold_dE,
                self.check.delta_E(RGB, XYZ),
            )
        self.record(sample_id, RGB, patch.reading.XYZ_cd_m2)
        self.measured += 1
        return XYZ

    def _reusable(self, RGB: NDArray[np.float64]) -> SettledReading | None:
        """Take the next unused settled reading of exactly this patch, if there is one."""
        for index, candidate in enumerate(self.reusable):
            if np.array_equal(np.asarray(candidate.RGB, dtype=np.float64), RGB):
                return self.reusable.pop(index)
        return None


def reuse_order(readings: Sequence[SettledReading]) -> list[SettledReading]:
    """Return the settled readings in the order to use them: of each patch the latest (the
    most settled) first, then the earliest (the farthest in time from it, so that a patch
    read twice is read on two switches where there were two), then the rest."""
    by_patch: dict[tuple[float, float, float], list[SettledReading]] = {}
    for reading in readings:
        by_patch.setdefault(reading.RGB, []).append(reading)
    out = []
    for group in by_patch.values():
        out.extend([group[-1], *group[:-1]])
    return out


def run_adaptive(
    spec: AdaptiveSpec,
    runner: Runner,
    record: Callable[[str, NDArray[np.float64], tuple[float, float, float]], None],
    done: dict[str, MeasuredPatch],
    *,
    model: str,
    order_patches: bool,
    journal_name: str,
    settled: Sequence[SettledReading] = (),
) -> tuple[AdaptiveResult, AdaptiveRecorder]:
    """Run :func:`calib.adaptive.measure_adaptively` on the runner's devices.

    ``settled`` are the latency measurement's settled readings, taken for fitting patches
    of the same RGB (see the module notes); give none when the plan is measured through
    a calibration they were not.
    """
    check = ReadingCheck()
    recorder = AdaptiveRecorder(
        runner=runner,
        record=record,
        done={k: v for k, v in done.items() if not k.endswith(SUSPECT_SUFFIX)},
        check=check,
        order_patches=order_patches,
        journal_name=journal_name,
        reusable=reuse_order(settled),
    )
    start_s = runner.clock.monotonic()
    result = measure_adaptively(
        spec,
        recorder,
        elapsed_s=lambda: runner.clock.monotonic() - start_s,
        check=check,
        model=model,
    )
    result.rereads = recorder.rereads
    result.reused_from_latency = recorder.reused
    return result, recorder


def replay_adaptive(
    spec: AdaptiveSpec, done: dict[str, MeasuredPatch], *, model: str, journal_name: str
) -> AdaptiveResult:
    """Run the adaptive algorithm against a finished journal alone (nothing is measured).

    The choices depend only on the readings, so the replay asks for the patches the run
    measured, in the same order. A patch the journal does not hold (a time-budget run,
    whose replay cannot know the time each reading took) is an error naming it.
    """
    kept = {k: v for k, v in done.items() if not k.endswith(SUSPECT_SUFFIX)}
    count = 0

    def lookup(RGB: NDArray[np.float64], role: str) -> NDArray[np.float64]:
        nonlocal count
        XYZ = np.empty((len(RGB), 3))
        for i, rgb in enumerate(np.asarray(RGB, dtype=np.float64)):
            count += 1
            patch = kept.get(str(count))
            if patch is None or not np.allclose(patch.RGB, rgb, atol=1e-4):
                raise CalibError(
                    f"{journal_name}: the finished journal does not hold patch {count} "
                    f"(RGB {tuple(round(float(v), 4) for v in rgb)}) as the adaptive run asks "
                    "for it; start a new run"
                )
            XYZ[i] = patch.reading.XYZ_cd_m2
        return XYZ

    result = measure_adaptively(
        spec, lookup, elapsed_s=lambda: 0.0, check=ReadingCheck(), model=model
    )
    result.rereads = sum(1 for k in done if k.endswith(SUSPECT_SUFFIX))
    return result
