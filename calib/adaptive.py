"""Adaptive measurement: measure only as many patches as the display needs.

Start from a small designed set (white, black, the primaries and secondaries, a short
grey ramp, half-drive primaries and a few space-filling mixes), check early whether the
display adds its channels (white against the sum of the primaries, each secondary against
its two primaries), fit the candidate models, and add patches where they are needed until
the cross-validated error of the model ``auto`` would pick reaches the target, the patch or
time budget runs out, or more patches stop helping (the error is at the meter's noise).

New patches come from a Sobol pool over the whole cube, scored by where the candidates'
predictions disagree and by the cross-validated error of the nearest patch measured so far
(the error is local: a patch predicted badly says its neighbourhood is), and kept apart
from each other and from what is measured already.

Every reading is checked against the current fit as it arrives (:class:`ReadingCheck`): one
much farther from its prediction than the fit's own error is re-read before it is kept, and
both readings are journalled.

The algorithm only asks a ``measure(RGB, role)`` callable for readings, so the session can
journal, resume and re-read behind it, and tests can drive it with the simulator directly.
"""

from __future__ import annotations

import json
import logging
import math
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError
from calib.model import DISPLAY_MODEL_METHODS, fit_display_model
from calib.model.checks import ADDITIVITY_TOLERANCE, is_additive, worst_mixing_error
from calib.model.matrix import reference_white
from calib.verify import model_delta_E, select_model

__all__ = [
    "AdaptiveResult",
    "AdaptiveSpec",
    "AdaptiveStep",
    "ReadingCheck",
    "measure_adaptively",
    "start_set",
]

log = logging.getLogger(__name__)

#: Models that assume the channels add; the LUT is a candidate only when they do not.
MATRIX_MODELS = tuple(name for name in DISPLAY_MODEL_METHODS if name.startswith("matrix"))

#: Distinct patches the LUT model needs before it is worth a candidate's place. Its base
#: (a matrix-shaper with white sub-pixel and pairwise terms) holds from the start set:
#: on ``woled`` 22 patches give 0.60 ΔE2000 against the truth, every matrix model 6-8.
LUT_MIN_PATCHES = 20


@dataclass(frozen=True)
class AdaptiveSpec:
    """What an adaptive run aims for; stored in the journal so a run can resume.

    Attributes
    ----------
    accuracy_dE
        Target cross-validated mean ΔE2000 of the chosen model (``None``: no target, measure
        until a budget runs out or more patches stop helping).
    max_patches
        Most fitting patches to measure (the start set included).
    time_budget_s
        Most measuring time for the fitting patches, s (the verification set comes after).
    verification
        Held-out patches measured after the fit set is complete, never fitted.
    seed
        Seeds the pool and the verification set.
    growth
        Each round adds this fraction of the patches measured so far (at least ``min_batch``).
    min_batch
        Fewest patches a round adds.
    plateau
        Stop when two rounds in a row improve the best error by less than this fraction.
    targeted_fraction
        Share of each round's patches placed where the fit is least certain; the rest
        continue the space-filling sequence. None on a non-additive display: its LUT
        needs even cover (targeting there measured worse than plain Sobol, 0.79 against
        0.73 ΔE2000 on ``woled`` at 150 patches).
    """

    accuracy_dE: float | None = 0.5
    max_patches: int = 300
    time_budget_s: float | None = None
    verification: int = 16
    seed: int = 0
    growth: float = 0.3
    min_batch: int = 6
    plateau: float = 0.03
    targeted_fraction: float = 0.5

    def check(self) -> None:
        """Raise :class:`CalibError` for a target or budget the loop cannot work with."""
        if self.accuracy_dE is not None and not self.accuracy_dE > 0:
            raise CalibError(f"--accuracy must be > 0 ΔE2000, got {self.accuracy_dE}")
        first = len(start_set(self.seed))
        if self.max_patches < first:
            raise CalibError(
                f"--patches {self.max_patches} is below the {first} patches of the start set"
            )
        if self.time_budget_s is not None and not self.time_budget_s > 0:
            raise CalibError(f"--time-budget must be > 0 s, got {self.time_budget_s}")

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> AdaptiveSpec:
        try:
            return cls(**json.loads(text))
        except (TypeError, ValueError) as exc:
            raise CalibError(f"the journal's adaptive plan is not valid: {exc}") from None


def start_set(seed: int = 0, mixes: int = 8) -> NDArray[np.float64]:
    """Return the designed start set: 22 patches with the default 8 mixes.

    White, black, the three primaries and three secondaries at full drive (what the
    additivity check needs), greys at 1/4, 1/2, 3/4, each primary at half drive (the tone
    curves), and ``mixes`` scrambled-Sobol points (the interior).
    """
    from scipy.stats import qmc

    corners = [
        [1, 1, 1],
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [0, 1, 1],
        [1, 0, 1],
        [1, 1, 0],
    ]
    greys = [[v, v, v] for v in (0.25, 0.5, 0.75)]
    halves = [[0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]]
    sobol = qmc.Sobol(d=3, scramble=True, seed=20_000 + seed).random(max(mixes, 1))[:mixes]
    return np.vstack([np.array(corners + greys + halves, dtype=np.float64), sobol])


@dataclass(frozen=True)
class AdaptiveStep:
    """One round: how many patches, each candidate's cross-validated mean, the choice."""

    patches: int
    candidates: dict[str, float]
    chosen: str
    chosen_dE: float
    measuring_time_s: float


@dataclass
class AdaptiveResult:
    """The readings of an adaptive run and how it went."""

    RGB: NDArray[np.float64]
    XYZ_cd_m2: NDArray[np.float64]
    roles: tuple[str, ...]
    steps: list[AdaptiveStep]
    stopped_because: str
    additivity_error: float | None
    additive: bool
    candidates: tuple[str, ...]
    rereads: int = 0
    notes: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, object]:
        """Return a JSON-ready account of the run for the report."""
        return {
            "stopped_because": self.stopped_because,
            "additivity_error": None
            if self.additivity_error is None
            else round(self.additivity_error, 4),
            "additive": self.additive,
            "candidates": list(self.candidates),
            "rereads": self.rereads,
            "rounds": [
                {
                    "patches": s.patches,
                    "chosen": s.chosen,
                    "cv_mean_dE2000": round(s.chosen_dE, 4),
                    "candidates": {k: round(v, 4) for k, v in s.candidates.items()},
                    "measuring_time_s": round(s.measuring_time_s, 2),
                }
                for s in self.steps
            ],
        }


class ReadingCheck:
    """Flag a reading far from the current fit's prediction (a glitch, an unsettled patch).

    Far means a ΔE2000 above ``factor`` times the fit's 95th-percentile cross-validated
    error, and above ``floor_dE``: the fit's own error sets the scale, so an early, rough
    fit flags only gross errors.
    """

    def __init__(self, factor: float = 4.0, floor_dE: float = 2.0) -> None:
        self.factor = float(factor)
        self.floor_dE = float(floor_dE)
        self.model = None
        self.white_XYZ_cd_m2: NDArray[np.float64] | None = None
        self.threshold_dE = math.inf

    def update(self, model, white_XYZ_cd_m2: NDArray[np.float64], p95_dE: float) -> None:
        """Use ``model`` from now on, with its cross-validated 95th percentile."""
        self.model = model
        self.white_XYZ_cd_m2 = np.asarray(white_XYZ_cd_m2, dtype=np.float64)
        self.threshold_dE = max(self.factor * float(p95_dE), self.floor_dE)

    def delta_E(self, RGB: NDArray[np.float64], XYZ_cd_m2: NDArray[np.float64]) -> float | None:
        """Return the reading's ΔE2000 from the prediction, or ``None`` before any fit."""
        if self.model is None:
            return None
        value = model_delta_E(
            self.model,
            np.reshape(RGB, (1, 3)),
            np.reshape(XYZ_cd_m2, (1, 3)),
            self.white_XYZ_cd_m2,
        )
        return float(value[0])

    def is_suspect(self, RGB: NDArray[np.float64], XYZ_cd_m2: NDArray[np.float64]) -> bool:
        """Return whether a reading should be re-read before it is kept."""
        value = self.delta_E(RGB, XYZ_cd_m2)
        return value is not None and (not math.isfinite(value) or value > self.threshold_dE)


#: ``measure(RGB (N, 3), role)`` → XYZ (N, 3) cd/m²; the session journals behind it.
MeasureFunction = Callable[[NDArray[np.float64], str], NDArray[np.float64]]


def measure_adaptively(
    spec: AdaptiveSpec,
    measure: MeasureFunction,
    *,
    elapsed_s: Callable[[], float],
    check: ReadingCheck | None = None,
    model: str = "auto",
) -> AdaptiveResult:
    """Run the adaptive loop and return every reading with its role.

    Parameters
    ----------
    spec
        Target and budgets.
    measure
        Reads patches (shows, settles, reads, journals), in the order given.
    elapsed_s
        Measuring time so far, s (the time budget's clock).
    check
        Updated with each round's fit, so the session can re-read suspect readings.
    model
        ``auto`` chooses among the candidates each round; a model name fits only it.

    Returns
    -------
    AdaptiveResult
    """
    spec.check()
    start = start_set(spec.seed)
    RGB = start
    XYZ = np.asarray(measure(start, "fit"), dtype=np.float64)
    error = worst_mixing_error(RGB, XYZ)
    additive = is_additive(RGB, XYZ)
    if model != "auto":
        candidates: tuple[str, ...] = (model,)
    else:
        candidates = MATRIX_MODELS if additive else (*MATRIX_MODELS, "lut")
    notes = []
    if not additive:
        notes.append(
            f"channels do not add (worst {100 * error:.1f} % at white or a secondary, over "
            f"{100 * ADDITIVITY_TOLERANCE:g} %): the LUT model is a candidate and the plan "
            "grows for it"
        )
    log.info(
        "start set of %d patches: additivity error %s; candidates %s",
        len(RGB),
        "n/a" if error is None else f"{100 * error:.1f} %",
        ", ".join(candidates),
    )
    pool = _pool(spec.seed)
    used = np.zeros(len(pool), dtype=bool)
    ramps_added = False
    steps: list[AdaptiveStep] = []
    stopped = ""
    while True:
        usable = tuple(c for c in candidates if c != "lut" or len(RGB) >= LUT_MIN_PATCHES)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            choice = select_model(RGB, XYZ, candidates=usable or candidates, seed=spec.seed)
        means = {name: float(stats["mean"]) for name, stats in choice.candidates.items()}
        chosen_dE = means[choice.method]
        steps.append(AdaptiveStep(len(RGB), means, choice.method, chosen_dE, elapsed_s()))
        log.info(
            "%d patches: %s cross-validates at %.3f ΔE2000 (%s)",
            len(RGB),
            choice.method,
            chosen_dE,
            ", ".join(f"{k} {v:.3f}" for k, v in means.items()),
        )
        white = reference_white(RGB, XYZ)
        # The chosen model and the best other one: where they disagree is worth measuring.
        others = sorted((n for n in means if n != choice.method), key=means.get)[:1]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fits = {n: fit_display_model(RGB, XYZ, method=n) for n in (choice.method, *others)}
        if check is not None:
            check.update(fits[choice.method], white, float(choice.candidates[choice.method]["p95"]))
        waiting_for_lut = "lut" in candidates and "lut" not in means
        if spec.accuracy_dE is not None and chosen_dE <= spec.accuracy_dE and not waiting_for_lut:
            stopped = f"target reached: {chosen_dE:.3f} ≤ {spec.accuracy_dE:g} ΔE2000"
            break
        if _plateaued(steps, spec.plateau) and not waiting_for_lut:
            stopped = (
                f"more patches stopped helping ({chosen_dE:.3f} ΔE2000 for two rounds): "
                "the error is at the meter's noise or the model's limit"
            )
            break
        room = spec.max_patches - len(RGB)
        if room <= 0:
            stopped = f"patch budget of {spec.max_patches} reached"
            break
        growth = spec.growth if additive else 1.5 * spec.growth  # fewer LUT rounds
        batch = min(max(spec.min_batch, round(growth * len(RGB))), room)
        if waiting_for_lut:
            batch = min(max(batch, LUT_MIN_PATCHES - len(RGB)), room)
        if spec.time_budget_s is not None:
            per_patch_s = elapsed_s() / len(RGB)
            left_s = spec.time_budget_s - elapsed_s()
            affordable = int(left_s // per_patch_s) if per_patch_s > 0 else batch
            if affordable < 1:
                stopped = f"time budget of {spec.time_budget_s:g} s reached"
                break
            batch = min(batch, affordable)
        structured = np.zeros((0, 3))
        if not additive and not ramps_added:
            # The LUT sits on a matrix-shaper: its tone curves want the ramps.
            structured = _ramps_not_in(RGB)[:batch]
            ramps_added = True
        heldout = None if choice.heldout is None else choice.heldout.get(choice.method)
        indices = _choose(
            pool,
            used,
            RGB,
            fits,
            choice.method,
            heldout,
            white,
            batch - len(structured),
            spec.targeted_fraction if additive else 0.0,
        )
        new = np.vstack([structured, pool[indices]])
        if len(new) == 0:
            stopped = "the pool of candidate patches is used up"
            break
        if spec.time_budget_s is None:
            XYZ_new = np.asarray(measure(new, "fit"), dtype=np.float64)
        else:
            new, XYZ_new = _measure_within(
                new, measure, elapsed_s, spec.time_budget_s, elapsed_s() / len(RGB)
            )
        RGB = np.vstack([RGB, new])
        XYZ = np.vstack([XYZ, XYZ_new])
        if len(new) < batch:
            stopped = f"time budget of {spec.time_budget_s:g} s reached"
            break
    log.info("adaptive measurement stopped at %d patches: %s", len(RGB), stopped)
    roles = ("fit",) * len(RGB)
    if spec.verification > 0:
        from calib.patches import patch_set_verification

        verify = patch_set_verification(spec.verification, seed=spec.seed)
        XYZ_verify = np.asarray(measure(verify, "verify"), dtype=np.float64)
        RGB = np.vstack([RGB, verify])
        XYZ = np.vstack([XYZ, XYZ_verify])
        roles = roles + ("verify",) * len(verify)
    return AdaptiveResult(
        RGB=RGB,
        XYZ_cd_m2=XYZ,
        roles=roles,
        steps=steps,
        stopped_because=stopped,
        additivity_error=error,
        additive=additive,
        candidates=candidates,
        notes=notes,
    )


def _measure_within(
    RGB: NDArray[np.float64],
    measure: MeasureFunction,
    elapsed_s: Callable[[], float],
    budget_s: float,
    mean_patch_s: float,
    chunk: int = 3,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Measure ``RGB`` a few patches at a time while the next few still fit the budget.

    Readings take longer in the dark, so a round's cost is known only as it goes: each
    chunk is estimated from the slowest chunk so far (the first from the run's mean).
    """
    done_RGB, done_XYZ = [], []
    slowest_s = 0.0
    for start in range(0, len(RGB), chunk):
        part = RGB[start : start + chunk]
        guess_s = (slowest_s if done_RGB else mean_patch_s) * len(part)
        if elapsed_s() + guess_s > budget_s:
            break
        before = elapsed_s()
        done_XYZ.append(np.asarray(measure(part, "fit"), dtype=np.float64))
        done_RGB.append(part)
        slowest_s = max(slowest_s, (elapsed_s() - before) / len(part))
    if not done_RGB:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return np.vstack(done_RGB), np.vstack(done_XYZ)


def _ramps_not_in(RGB: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the fixed plan's primary ramps (6 steps) and grey ramp (9) not yet measured."""
    from calib.patches import patch_set_grey_ramp, patch_set_primary_ramps

    ramps = np.vstack([patch_set_primary_ramps(6), patch_set_grey_ramp(9)])
    known = np.all(np.abs(ramps[:, None, :] - RGB[None, :, :]) < 1e-9, axis=2).any(axis=1)
    return ramps[~known]


def _plateaued(steps: list[AdaptiveStep], fraction: float) -> bool:
    if len(steps) < 3:
        return False
    best = [min(s.candidates.values()) for s in steps[-3:]]
    return best[1] > best[0] * (1.0 - fraction) and best[2] > best[1] * (1.0 - fraction)


def _pool(seed: int, size_log2: int = 12) -> NDArray[np.float64]:
    from scipy.stats import qmc

    return qmc.Sobol(d=3, scramble=True, seed=30_000 + seed).random_base2(size_log2)


def _choose(
    pool: NDArray[np.float64],
    used: NDArray[np.bool_],
    RGB: NDArray[np.float64],
    fits: dict[str, object],
    chosen: str,
    heldout: NDArray[np.float64] | None,
    white: NDArray[np.float64],
    count: int,
    targeted_fraction: float,
) -> NDArray[np.int64]:
    """Return the pool indices of the next ``count`` patches (and mark them used).

    Most come in the pool's own (Sobol) order, which keeps the whole cube evenly covered,
    as a LUT needs; the rest, ``targeted_fraction``, go where the fit is least certain:
    where the candidates disagree and where the nearest measured patch cross-validated
    worst, kept apart from each other and from what is measured.
    """
    from scipy.spatial import cKDTree

    from calib.verify import anchor_mask

    targeted = int(round(targeted_fraction * count))
    free = np.flatnonzero(~used)
    picked = list(free[: count - targeted])
    used[picked] = True
    free = np.flatnonzero(~used)
    if targeted == 0 or len(free) == 0:
        return np.array(picked, dtype=np.int64)
    candidates = pool[free]
    known = np.vstack([RGB, pool[picked]]) if picked else RGB
    # Distances in code values, which displays encode roughly perceptually.
    gap, _ = cKDTree(known).query(candidates)
    _, nearest = cKDTree(RGB).query(candidates)
    base = fits[chosen]
    scale = float(base.white_XYZ_cd_m2[1])
    disagreement = np.zeros(len(candidates))
    for name, other in fits.items():
        if name != chosen:
            predicted = other.XYZ_cd_m2(candidates) * (scale / float(other.white_XYZ_cd_m2[1]))
            disagreement = np.maximum(
                disagreement, model_delta_E(base, candidates, predicted, white)
            )
    local = np.zeros(len(candidates))
    if heldout is not None:
        per_patch = np.zeros(len(RGB))
        per_patch[np.flatnonzero(~anchor_mask(RGB))] = heldout
        local = per_patch[nearest]
    score = disagreement + local
    spacing = 0.5 * (len(known) + targeted) ** (-1.0 / 3.0)
    chosen_here: list[int] = []
    for _ in range(min(targeted, len(candidates))):
        weight = score * np.minimum(gap / spacing, 1.0) + 1e-3 * np.minimum(gap, spacing)
        if chosen_here:
            weight[chosen_here] = -np.inf
        index = int(np.argmax(weight))
        chosen_here.append(index)
        gap = np.minimum(gap, np.linalg.norm(candidates - candidates[index], axis=1))
    extra = free[chosen_here]
    used[extra] = True
    return np.array([*picked, *extra], dtype=np.int64)
