"""The calibration phase of ``calibrate``: characterise, compute curves, refine, load them.

1. Characterise: 16 patches without curves (white, black, each primary at 1, 1/2, 1/4,
   greys at 10 %, 1/4, 1/2, 3/4, 90 %): enough for a per-channel matrix model of the grey
   axis, and the "before" figures.
2. Curves from the model (:mod:`calib.calibration.curves`) toward the target.
3. Refinement passes through the curves (:mod:`calib.calibration.refine`).
4. The final curves stay loaded in the generator: the profile is measured through them.

Every reading goes to the run's journal under a ``cal-`` sample id as it arrives; a
resumed run replays the phase from those readings (the curves come out the same, as every
step is deterministic) and measures only what the journal lacks.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from calib.calibration.corrected import grey_corrected
from calib.calibration.curves import CURVE_ENTRIES, ResolvedTarget, levels_kept, resolve_target
from calib.calibration.figures import grey_figures
from calib.calibration.refine import Refinement, refine
from calib.errors import CalibError

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from calib.calibration.targets import Target
    from calib.sequence import MeasuredPatch, Runner
    from drivers.base import PatternGenerator

__all__ = [
    "CHARACTERISATION_RGB",
    "CalibrationResult",
    "is_calibration_id",
    "run_calibration_phase",
]

log = logging.getLogger(__name__)

_LEVEL = [round(v * 255) / 255 for v in (0.1, 0.25, 0.5, 0.75, 0.9)]

#: The characterisation patches, measured without curves.
CHARACTERISATION_RGB = np.array(
    [[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]
    + [
        [s if c == i else 0.0 for c in range(3)]
        for s in (1.0, _LEVEL[2], _LEVEL[1])
        for i in range(3)
    ]
    + [[v, v, v] for v in _LEVEL],
    dtype=np.float64,
)

#: The model the curves are computed from.
CURVE_MODEL = "matrix-gog"

_PREFIX = "cal-"


def is_calibration_id(sample_id: str) -> bool:
    """Whether a journal's sample id is a calibration reading (not a profile patch)."""
    return sample_id.startswith(_PREFIX)


@dataclass(frozen=True)
class CalibrationResult:
    """What the calibration phase did and measured."""

    resolved: ResolvedTarget
    curves: NDArray[np.float64]
    refinement: Refinement
    before: dict[str, Any]
    after: dict[str, Any]
    readings: dict[str, int]
    levels_kept: tuple[int, int, int]
    applied: str
    patches: dict[str, MeasuredPatch] = field(default_factory=dict, repr=False)

    def with_latency(self, readings: int) -> CalibrationResult:
        """Return the result with the run's latency measurement counted in ``readings``."""
        return dataclasses.replace(self, readings={"latency": readings, **self.readings})

    def to_json(self) -> dict[str, Any]:
        """Return the ``"calibration"`` object of ``calibrate --json``."""
        resolved = self.resolved
        return {
            "target": resolved.target.describe(),
            "white_xy": [round(c, 5) for c in resolved.white_xy],
            "white_cd_m2": round(resolved.white_cd_m2, 3),
            "notes": list(resolved.notes),
            "before": self.before,
            "after": self.after,
            "readings": dict(self.readings),
            "passes": [
                {
                    "pass": p.index,
                    "greys": len(p.v),
                    "delta_E2000_mean": round(float(p.delta_E.mean()), 3),
                    "delta_E2000_max": round(float(p.delta_E.max()), 3),
                }
                for p in self.refinement.passes
            ],
            "accuracy_delta_E2000": self.refinement.accuracy_dE,
            "met": self.refinement.met,
            "curve_entries": len(self.curves),
            "levels_kept_8bit": list(self.levels_kept),
            "applied": self.applied,
        }


def _read(
    runner: Runner,
    RGB: NDArray[np.float64],
    ids: list[str],
    done: dict[str, MeasuredPatch],
    kept: dict[str, MeasuredPatch],
) -> NDArray[np.float64]:
    """Readings of ``RGB`` under ``ids``: the journal's where it has them, else measured
    (each one's patch also kept in ``kept``)."""
    for sample_id, rgb in zip(ids, RGB, strict=True):
        if sample_id in done and not np.allclose(done[sample_id].RGB, rgb, atol=1e-5):
            raise CalibError(
                f"the journal's calibration patch {sample_id} was RGB "
                f"{tuple(np.round(done[sample_id].RGB, 4))}, the run now asks for "
                f"{tuple(np.round(rgb, 4))}: it cannot be resumed"
            )
    measured = {p.sample_id: p for p in runner.run(RGB, ids, skip=done)}
    kept.update({i: done.get(i) or measured[i] for i in ids})
    return np.array([kept[i].reading.XYZ_cd_m2 for i in ids], dtype=np.float64)


def run_calibration_phase(
    target: Target,
    runner: Runner,
    done: dict[str, MeasuredPatch],
    *,
    accuracy_dE: float,
    budget: int,
    link_bits: int,
) -> tuple[CalibrationResult, PatternGenerator]:
    """Calibrate: return the result and the generator that shows through the final curves.

    ``runner`` measures (its ``on_reading`` journals each reading); ``done`` holds the
    journal's calibration readings of a resumed run. ``budget`` is the readings the
    refinement passes may take.
    """
    from calib.model import fit_display_model
    from calib.video_lut import describe, load_curves

    ids = [f"{_PREFIX}c{i + 1:02d}" for i in range(len(CHARACTERISATION_RGB))]
    runner.generator = load_curves(runner.generator, None, link_bits=link_bits)
    kept: dict[str, MeasuredPatch] = {}
    XYZ = _read(runner, CHARACTERISATION_RGB, ids, done, kept)
    model = fit_display_model(CHARACTERISATION_RGB, XYZ, method=CURVE_MODEL)
    grey = np.ptp(CHARACTERISATION_RGB, axis=1) == 0.0
    start_greys = (CHARACTERISATION_RGB[grey], XYZ[grey])
    resolved = resolve_target(grey_corrected(model, *start_greys), target, black_XYZ_cd_m2=XYZ[1])
    for note in resolved.notes:
        log.warning("%s", note)
    black = XYZ[1]

    def measure(
        v: NDArray[np.float64], curves: NDArray[np.float64], index: int
    ) -> NDArray[np.float64]:
        runner.generator = load_curves(runner.generator, curves, link_bits=link_bits)
        codes = [round(float(level) * 255) for level in v]
        pass_ids = [
            f"{_PREFIX}p{index}-{c:03d}{'abcdefgh'[codes[:k].count(c)]}"
            for k, c in enumerate(codes)
        ]
        return _read(runner, np.repeat(v[:, None], 3, axis=1), pass_ids, done, kept)

    refinement = refine(
        model,
        resolved,
        measure=measure,
        accuracy_dE=accuracy_dE,
        budget=budget,
        start_greys=start_greys,
        entries=CURVE_ENTRIES,
    )
    runner.generator = load_curves(runner.generator, refinement.curves, link_bits=link_bits)
    resolved = refinement.resolved
    before_v = np.append(CHARACTERISATION_RGB[-5:, 0], 1.0)
    before_XYZ = np.vstack([XYZ[-5:], XYZ[0]])
    after_v, after_XYZ = refinement.final_greys()
    # a black moved off the display's own was read through the curves: that is the black now
    after_black = after_XYZ[after_v == 0.0][-1] if np.any(after_v == 0.0) else black
    result = CalibrationResult(
        resolved=resolved,
        curves=refinement.curves,
        refinement=refinement,
        before=grey_figures(before_v, before_XYZ, black, resolved, refinement.target_at(before_v)),
        after=grey_figures(
            after_v, after_XYZ, after_black, resolved, refinement.target_at(after_v)
        ),
        readings={"characterisation": len(ids), "refinement": refinement.readings},
        levels_kept=levels_kept(refinement.curves),
        applied=describe(runner.generator),
        patches=kept,
    )
    return result, runner.generator
