"""Adaptive measurement: measure only as many patches as the display needs.

Start from a small designed set (white, black, the primaries and secondaries, a short
grey ramp, half-drive primaries and a few space-filling mixes), check early whether the
display adds its channels (white against the sum of the primaries, each secondary against
its two primaries), fit the candidate models, and add patches where they are needed until
the cross-validated error of the model ``auto`` would pick, less the meter's noise, reaches
the target, the patch or time budget runs out, or more patches stop helping.

The meter's noise comes from white and a grey read twice (:mod:`calib.adaptive.noise`):
the part of the held-out error that the readings' noise alone explains is taken out before
the error is compared with the target, and a target under that noise floor is reported as
unreachable after the start set instead of measured until the rounds plateau.

New patches come from :mod:`calib.adaptive.choose`. Every reading is checked against the
current fit as it arrives (:class:`calib.adaptive.check.ReadingCheck`): one much farther
from its prediction than the fit's own error is re-read before it is kept, and both
readings are journalled.

The algorithm only asks a ``measure(RGB, role)`` callable for readings, so the session can
journal, resume and re-read behind it (:mod:`calib.adaptive.recorder`), and tests can drive
it with the simulator directly.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from calib.adaptive.check import ReadingCheck
from calib.adaptive.choose import choose_patches, ramps_not_in, sobol_pool
from calib.adaptive.noise import (
    REPEATED_RGB,
    Repeatability,
    estimate_repeatability,
    model_error_dE,
    noise_floor_dE,
)
from calib.adaptive.spec import (
    AdaptiveResult,
    AdaptiveSpec,
    AdaptiveStep,
    MeasureFunction,
    start_set,
)
from calib.model import DISPLAY_MODEL_METHODS, fit_display_model
from calib.model.base import DisplayModel
from calib.model.checks import ADDITIVITY_TOLERANCE, is_additive, worst_mixing_error
from calib.model.readings import reference_white
from calib.verify import ModelChoice, anchor_mask, select_model

__all__ = ["LUT_MIN_PATCHES", "MATRIX_MODELS", "measure_adaptively", "unreachable_target"]

log = logging.getLogger(__name__)

#: Models that assume the channels add; the LUT is a candidate only when they do not.
MATRIX_MODELS = tuple(name for name in DISPLAY_MODEL_METHODS if name.startswith("matrix"))

#: Distinct patches the LUT model needs before it is worth a candidate's place. Its base
#: (a matrix-shaper with white sub-pixel and pairwise terms) holds from the start set:
#: on ``woled`` 22 patches give 0.60 ΔE2000 against the truth, every matrix model 6-8.
LUT_MIN_PATCHES = 20


@dataclass
class _Run:
    """The readings so far and what the loop has learnt."""

    spec: AdaptiveSpec
    RGB: NDArray[np.float64]
    XYZ: NDArray[np.float64]
    additive: bool
    candidates: tuple[str, ...]
    pool: NDArray[np.float64]
    used: NDArray[np.bool_]
    repeatability: Repeatability
    steps: list[AdaptiveStep] = field(default_factory=list)
    ramps_added: bool = False

    def add(self, RGB: NDArray[np.float64], XYZ: NDArray[np.float64]) -> None:
        self.RGB = np.vstack([self.RGB, RGB])
        self.XYZ = np.vstack([self.XYZ, XYZ])


@dataclass(frozen=True)
class _Round:
    """One round's choice and the fits that place the next patches."""

    choice: ModelChoice
    chosen_dE: float
    noise_dE: float
    model_dE: float
    fits: dict[str, DisplayModel]
    white: NDArray[np.float64]
    waiting_for_lut: bool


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
    run, error, notes = _start(spec, measure, model)
    while True:
        this = _fit_round(run, elapsed_s, check)
        stopped = _stop_reason(run, this)
        if stopped:
            break
        batch, stopped = _batch_size(run, this, elapsed_s)
        if stopped:
            break
        new = _next_patches(run, this, batch)
        if len(new) == 0:
            stopped = "the pool of candidate patches is used up"
            break
        if spec.time_budget_s is None:
            run.add(new, np.asarray(measure(new, "fit"), dtype=np.float64))
            continue
        new, XYZ_new = _measure_within(
            new, measure, elapsed_s, spec.time_budget_s, elapsed_s() / len(run.RGB)
        )
        run.add(new, XYZ_new)
        if len(new) < batch:
            stopped = f"time budget of {spec.time_budget_s:g} s reached"
            break
    if stopped.startswith("target unreachable"):
        log.warning("%s", stopped)
        notes.append(stopped)
    else:
        log.info("adaptive measurement stopped at %d patches: %s", len(run.RGB), stopped)
    RGB, XYZ, roles = run.RGB, run.XYZ, ("fit",) * len(run.RGB)
    if spec.verification > 0:
        from calib.patches import patch_set_verification

        verify = patch_set_verification(spec.verification, seed=spec.seed)
        XYZ_verify = np.asarray(measure(verify, "verify"), dtype=np.float64)
        RGB, XYZ = np.vstack([RGB, verify]), np.vstack([XYZ, XYZ_verify])
        roles = roles + ("verify",) * len(verify)
    return AdaptiveResult(
        RGB=RGB,
        XYZ_cd_m2=XYZ,
        roles=roles,
        steps=run.steps,
        stopped_because=stopped,
        additivity_error=error,
        additive=run.additive,
        candidates=run.candidates,
        notes=notes,
        repeatability=run.repeatability,
    )


def _start(
    spec: AdaptiveSpec, measure: MeasureFunction, model: str
) -> tuple[_Run, float | None, list[str]]:
    """Measure the start set and decide the candidates from its additivity."""
    RGB = start_set(spec.seed)
    XYZ = np.asarray(measure(RGB, "fit"), dtype=np.float64)
    repeated = REPEATED_RGB[: spec.repeats]
    XYZ_again = np.zeros((0, 3))
    if len(repeated):
        XYZ_again = np.asarray(measure(repeated, "fit"), dtype=np.float64)
    first = [int(np.flatnonzero(np.all(RGB == rgb, axis=1))[0]) for rgb in repeated]
    repeatability = estimate_repeatability(XYZ[first], XYZ_again)
    if len(repeated):
        log.info(
            "white and grey read twice: the meter repeats to %.3f %% per component",
            100 * repeatability.relative_sigma,
        )
    error = worst_mixing_error(RGB, XYZ)
    additive = is_additive(RGB, XYZ)
    if model != "auto":
        candidates: tuple[str, ...] = (model,)
    else:
        candidates = MATRIX_MODELS if additive else (*MATRIX_MODELS, "lut")
    notes = []
    if not additive:
        notes.append(
            f"channels do not add (worst {100 * (error or 0.0):.1f} % at white or a "
            f"secondary, over {100 * ADDITIVITY_TOLERANCE:g} %): the LUT model is a "
            "candidate and the plan grows for it"
        )
    log.info(
        "start set of %d patches: additivity error %s; candidates %s",
        len(RGB),
        "n/a" if error is None else f"{100 * error:.1f} %",
        ", ".join(candidates),
    )
    pool = sobol_pool(spec.seed)
    used = np.zeros(len(pool), dtype=bool)
    run = _Run(spec, RGB, XYZ, additive, candidates, pool, used, repeatability)
    run.add(repeated, XYZ_again)
    return run, error, notes


def _fit_round(run: _Run, elapsed_s: Callable[[], float], check: ReadingCheck | None) -> _Round:
    """Choose among the candidates on the readings so far and fit the two that matter."""
    usable = tuple(c for c in run.candidates if c != "lut" or len(run.RGB) >= LUT_MIN_PATCHES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        choice = select_model(
            run.RGB, run.XYZ, candidates=usable or run.candidates, seed=run.spec.seed
        )
    means = {name: float(stats["mean"]) for name, stats in choice.candidates.items()}
    chosen_dE = means[choice.method]
    white = reference_white(run.RGB, run.XYZ)
    scored = ~anchor_mask(run.RGB)
    noise_dE = noise_floor_dE(
        run.XYZ[scored], white, run.repeatability.relative_sigma, seed=run.spec.seed
    )
    model_dE = model_error_dE(chosen_dE, noise_dE)
    run.steps.append(
        AdaptiveStep(len(run.RGB), means, choice.method, chosen_dE, elapsed_s(), noise_dE, model_dE)
    )
    log.info(
        "%d patches: %s cross-validates at %.3f ΔE2000, %.3f without the meter's noise (%.3f) (%s)",
        len(run.RGB),
        choice.method,
        chosen_dE,
        model_dE,
        noise_dE,
        ", ".join(f"{k} {v:.3f}" for k, v in means.items()),
    )
    # The chosen model and the best other one: where they disagree is worth measuring.
    others = sorted((n for n in means if n != choice.method), key=means.__getitem__)[:1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fits = {n: fit_display_model(run.RGB, run.XYZ, method=n) for n in (choice.method, *others)}
    if check is not None:
        check.update(fits[choice.method], white, float(choice.candidates[choice.method]["p95"]))
    waiting_for_lut = "lut" in run.candidates and "lut" not in means
    return _Round(choice, chosen_dE, noise_dE, model_dE, fits, white, waiting_for_lut)


def _stop_reason(run: _Run, this: _Round) -> str:
    """Return why the run stops after this round's fit, or ``""`` to go on."""
    spec = run.spec
    target = spec.accuracy_dE
    if target is not None and len(run.steps) == 1 and target < this.noise_dE:
        return unreachable_target(target, this.noise_dE)
    if not this.waiting_for_lut:
        if target is not None and this.model_dE <= target:
            return (
                f"target reached: {this.model_dE:.3f} ≤ {target:g} ΔE2000 without the "
                f"meter's noise ({this.chosen_dE:.3f} cross-validated, noise "
                f"{this.noise_dE:.3f})"
            )
        if _plateaued(run.steps, spec.plateau):
            return (
                f"more patches stopped helping ({this.chosen_dE:.3f} ΔE2000 for two rounds): "
                "the error is at the meter's noise or the model's limit"
            )
    if spec.max_patches - len(run.RGB) <= 0:
        return f"patch budget of {spec.max_patches} reached"
    return ""


def unreachable_target(target_dE: float, noise_dE: float) -> str:
    """Say why a target under the meter's noise floor is not measured for."""
    return (
        f"target unreachable: --accuracy {target_dE:g} ΔE2000 is under the meter's noise "
        f"floor of {noise_dE:.3f} ΔE2000 (white and grey read twice); no more patches can "
        f"confirm it, so the run stops after the start set: give --accuracy {noise_dE:.2f} "
        "or more"
    )


def _batch_size(run: _Run, this: _Round, elapsed_s: Callable[[], float]) -> tuple[int, str]:
    """Return how many patches the next round adds, or a reason to stop (time budget)."""
    spec = run.spec
    room = spec.max_patches - len(run.RGB)
    growth = spec.growth if run.additive else 1.5 * spec.growth  # fewer LUT rounds
    batch = min(max(spec.min_batch, round(growth * len(run.RGB))), room)
    if this.waiting_for_lut:
        batch = min(max(batch, LUT_MIN_PATCHES - len(run.RGB)), room)
    if spec.time_budget_s is not None:
        per_patch_s = elapsed_s() / len(run.RGB)
        left_s = spec.time_budget_s - elapsed_s()
        affordable = int(left_s // per_patch_s) if per_patch_s > 0 else batch
        if affordable < 1:
            return 0, f"time budget of {spec.time_budget_s:g} s reached"
        batch = min(batch, affordable)
    return batch, ""


def _next_patches(run: _Run, this: _Round, batch: int) -> NDArray[np.float64]:
    """Return the next round's patches: the ramps a LUT wants first, then the pool's."""
    structured = np.zeros((0, 3))
    if not run.additive and not run.ramps_added:
        # The LUT sits on a matrix-shaper: its tone curves want the ramps.
        structured = ramps_not_in(run.RGB)[:batch]
        run.ramps_added = True
    choice = this.choice
    heldout = None if choice.heldout is None else choice.heldout.get(choice.method)
    indices = choose_patches(
        run.pool,
        run.used,
        run.RGB,
        this.fits,
        choice.method,
        heldout,
        this.white,
        batch - len(structured),
        run.spec.targeted_fraction if run.additive else 0.0,
    )
    return np.vstack([structured, run.pool[indices]])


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
    done_RGB: list[NDArray[np.float64]] = []
    done_XYZ: list[NDArray[np.float64]] = []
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


def _plateaued(steps: list[AdaptiveStep], fraction: float) -> bool:
    if len(steps) < 3:
        return False
    best = [min(s.candidates.values()) for s in steps[-3:]]
    return best[1] > best[0] * (1.0 - fraction) and best[2] > best[1] * (1.0 - fraction)
