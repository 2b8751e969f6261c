"""Accuracy: ΔE2000 of a model against readings, cross-validation, model choice.

Every figure here is computed on patches the model was not fitted to, except
:func:`fit_delta_E`, which is labelled as the self-fit error wherever shown.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_relative, delta_E2000, delta_E_statistics
from calib.errors import CalibError, FitWarning
from calib.model import DISPLAY_MODEL_METHODS, fit_display_model
from calib.model.base import DisplayModel, XYZPredictor
from calib.model.checks import is_additive, worst_mixing_error
from calib.model.matrix import remembered_fits
from calib.model.readings import reference_white
from calib.screening import (
    SCREEN_FLOOR_DE,
    SCREEN_MIN_PATCHES,
    SCREEN_STANDARD_ERRORS,
    RuledOut,
    measurably_worse,
)

if TYPE_CHECKING:
    from profiles.icc.profile import ICCProfile

__all__ = [
    "SCREEN_FLOOR_DE",
    "SCREEN_MIN_PATCHES",
    "SCREEN_STANDARD_ERRORS",
    "ModelChoice",
    "ProfileAsModel",
    "RuledOut",
    "anchor_mask",
    "cross_validate",
    "fit_delta_E",
    "model_delta_E",
    "select_model",
    "simplest_not_worse",
]

#: The one-standard-error rule of the choice: a simpler candidate is kept unless its
#: mean held-out ΔE2000 exceeds the best's by more than this many standard errors of the
#: paired per-patch difference (both scored on the same held-out patches) ...
AUTO_STANDARD_ERRORS = 1.0
#: ... and by more than this much ΔE2000, a difference nobody sees.
AUTO_FLOOR_DE = 0.01

#: With fewer patches than this to score (besides white, black and the primaries), the
#: cross-validated errors cannot rank the models: on a 16-patch targen chart of ``ips``
#: (5 scored) ``matrix-gog`` cross-validated at 1.03 against 0.91 for ``matrix-gamma``,
#: yet scored 0.27 against 0.71 on the true display. ``auto`` then decides without
#: cross-validation: the ``lut`` where white or a secondary is not the sum of its
#: primaries, otherwise ``matrix-gog``, or ``matrix-gog-shared`` where one curve fits the
#: readings about as well as three (:func:`_one_curve_is_enough`).
MIN_SCORED_PATCHES = 8


def model_delta_E(
    model: XYZPredictor, RGB: ArrayLike, XYZ_cd_m2: ArrayLike, white_XYZ_cd_m2: ArrayLike
) -> NDArray[np.float64]:
    """Return ΔE2000 between the model's predictions and readings.

    Computed as ArgyllCMS ``profcheck -k`` computes it, so the two agree:
    each side is normalised to its own white's luminance (the readings to
    ``white_XYZ_cd_m2``, the measured white; the model to its predicted white,
    as the profile's absolute colorimetric transform does), and CIELAB is
    taken with the D50 white of the ICC PCS.
    """
    white = np.asarray(white_XYZ_cd_m2, dtype=float)
    predicted = model.XYZ_cd_m2(RGB) / float(model.white_XYZ_cd_m2[1])
    measured = np.asarray(XYZ_cd_m2, dtype=float) / float(white[1])
    return delta_E2000(
        XYZ_to_Lab_relative(predicted, D50_XYZ), XYZ_to_Lab_relative(measured, D50_XYZ)
    )


def fit_delta_E(
    model: XYZPredictor,
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    white_XYZ_cd_m2: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Return the self-fit ΔE2000 on the patches the model was fitted to."""
    RGB = np.asarray(RGB, dtype=float)
    XYZ_cd_m2 = np.asarray(XYZ_cd_m2, dtype=float)
    white = reference_white(RGB, XYZ_cd_m2) if white_XYZ_cd_m2 is None else white_XYZ_cd_m2
    return model_delta_E(model, RGB, XYZ_cd_m2, white)


def anchor_mask(RGB: ArrayLike) -> NDArray[np.bool_]:
    """Return which patches are anchors (white, black, full primaries).

    Anchors are always fitted and never scored in cross-validation: every
    calibration measures them, and a model without white is not a model.
    """
    RGB = np.asarray(RGB, dtype=float)
    binary = np.all((RGB <= 1e-6) | (RGB >= 1 - 1e-6), axis=1)
    lit = np.sum(RGB >= 1 - 1e-6, axis=1)
    return binary & ((lit == 0) | (lit == 1) | (lit == 3))


def cross_validate(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    method: str,
    folds: int = 5,
    seed: int = 0,
    white_XYZ_cd_m2: ArrayLike | None = None,
    full_fit: DisplayModel | None = None,
) -> NDArray[np.float64]:
    """Return the held-out ΔE2000 of every non-anchor patch by k-fold cross-validation.

    ``white_XYZ_cd_m2`` is the reference white (the measured white by default). Each
    fold's fit starts from the parameters of ``method``'s fit to every patch
    (``full_fit``, fitted here when not given), which its optimum is close to.
    """
    return _cross_validated(
        RGB, XYZ_cd_m2, method, folds, seed, white_XYZ_cd_m2, full_fit=full_fit
    ).heldout


@dataclass(frozen=True)
class _CrossValidation:
    """One candidate's held-out ΔE2000, its fit to every patch and that fit's warnings."""

    heldout: NDArray[np.float64]
    full_fit: DisplayModel | None
    full_fit_warnings: tuple[warnings.WarningMessage, ...] = ()
    #: Why the folds stopped early (``heldout`` is NaN on the patches not held out).
    ruled_out: RuledOut | None = None


def _cross_validated(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    method: str,
    folds: int,
    seed: int,
    white_XYZ_cd_m2: ArrayLike | None,
    *,
    full_fit: DisplayModel | None = None,
    full_fit_warnings: tuple[warnings.WarningMessage, ...] = (),
    against: tuple[str, NDArray[np.float64]] | None = None,
) -> _CrossValidation:
    """Fit ``method`` to every patch (unless given), then each fold from its parameters.

    A fit to every patch that fails leaves the folds to start from the readings (and
    to fail with their own message, as they did before they were warm-started). With
    ``against`` (a candidate's name and held-out errors), the folds stop once the
    held-out errors so far are measurably worse than its on the same patches
    (:func:`_measurably_worse`): the result's ``ruled_out`` says so.
    """
    RGB = np.asarray(RGB, dtype=float)
    XYZ_cd_m2 = np.asarray(XYZ_cd_m2, dtype=float)
    white = reference_white(RGB, XYZ_cd_m2) if white_XYZ_cd_m2 is None else white_XYZ_cd_m2
    anchors = anchor_mask(RGB)
    scored = np.flatnonzero(~anchors)
    if len(scored) < folds:
        raise CalibError(
            f"too few patches for {folds}-fold cross-validation: {len(scored)} besides "
            "white, black and the primaries"
        )
    caught: tuple[warnings.WarningMessage, ...] = full_fit_warnings
    if full_fit is None:
        full_fit, caught = _full_fit(RGB, XYZ_cd_m2, method, white)
    initial = None if full_fit is None else getattr(full_fit, "fit_parameters", None)
    start = {} if initial is None else {"initial_parameters": initial}
    order = np.random.default_rng(seed).permutation(scored)
    delta_E = np.full(len(RGB), np.nan)
    compared = np.full(len(RGB), np.nan)
    if against is not None:
        compared[scored] = against[1]
    for fold in range(folds):
        if against is not None and fold > 0:  # the folds so far against the best's errors
            done = np.concatenate([order[k::folds] for k in range(fold)])
            out = measurably_worse(delta_E[done], compared[done], against[0], fold)
            if out is not None:
                return _CrossValidation(delta_E[scored], full_fit, caught, out)
        held = order[fold::folds]
        train = np.ones(len(RGB), dtype=bool)
        train[held] = False
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = fit_display_model(
                RGB[train], XYZ_cd_m2[train], method=method, white_XYZ_cd_m2=white, **start
            )
        delta_E[held] = model_delta_E(model, RGB[held], XYZ_cd_m2[held], white)
    return _CrossValidation(delta_E[scored], full_fit, caught)


def _full_fit(
    RGB: NDArray[np.float64], XYZ_cd_m2: NDArray[np.float64], method: str, white: ArrayLike
) -> tuple[DisplayModel | None, tuple[warnings.WarningMessage, ...]]:
    """Return ``method`` fitted to every patch (None if it cannot be) and its FitWarnings."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FitWarning)
        try:
            fitted = fit_display_model(RGB, XYZ_cd_m2, method=method, white_XYZ_cd_m2=white)
        except CalibError:
            fitted = None
    return fitted, tuple(caught)


def _ruled_out(
    fitted: DisplayModel,
    RGB: NDArray[np.float64],
    XYZ_cd_m2: NDArray[np.float64],
    white: ArrayLike,
    best: str,
    best_heldout: NDArray[np.float64],
) -> RuledOut | None:
    """Return why ``fitted`` is ruled out against ``best``'s held-out errors, or None.

    Its self-fit errors on the scored patches (the non-anchors, in the order of
    ``best_heldout``) against ``best``'s held-out errors, patch by patch: out when their
    mean excess is above both :data:`SCREEN_STANDARD_ERRORS` standard errors and
    :data:`SCREEN_FLOOR_DE`.
    """
    scored = ~anchor_mask(RGB)
    own = model_delta_E(fitted, RGB[scored], XYZ_cd_m2[scored], white)
    if not np.all(np.isfinite(own)):
        return None
    return measurably_worse(own, best_heldout, best, 0)


class ProfileAsModel:
    """A written matrix/TRC profile, read back, seen as a display model.

    Scoring the profile as encoded (s15Fixed16 matrix, quantised curves)
    rather than the fitted model makes our figures the ones ``profcheck``
    finds in the file: near black the encoding moves colours by ~0.01 ΔE2000.
    """

    def __init__(self, profile: ICCProfile, luminance_cd_m2: float) -> None:
        self._profile = profile
        self._scale = float(luminance_cd_m2)
        chad = profile.chad
        self._unadapt = np.eye(3) if chad is None else np.linalg.inv(chad)
        self.method = "profile"

    @classmethod
    def from_written(cls, profile: ICCProfile, luminance_cd_m2: float) -> ProfileAsModel | None:
        """Read ``profile`` back from its bytes; None unless it is matrix/TRC."""
        from profiles.icc import read_profile

        if "A2B0" in profile.tags:
            return None  # a LUT profile, told before it is written out and read back
        written = read_profile(profile.to_bytes())
        if "A2B0" in written.tags or not written.is_matrix_trc:
            return None  # a LUT profile: its model evaluates exactly what the file stores
        return cls(written, luminance_cd_m2)

    def XYZ_cd_m2(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Return the profile's absolute XYZ (..., 3), cd/m², of RGB (..., 3) in [0, 1]."""
        return self._profile.RGB_to_XYZ(RGB) @ self._unadapt.T * self._scale

    @property
    def white_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the profile's white (RGB = 1), cd/m²."""
        return self.XYZ_cd_m2(np.ones(3))


@dataclass(frozen=True)
class ModelChoice:
    """Which model was chosen and why."""

    method: str
    candidates: dict[str, dict[str, float]]
    reason: str
    #: Each candidate's held-out ΔE2000 per non-anchor patch (in patch order).
    heldout: dict[str, NDArray[np.float64]] | None = None
    #: Each candidate's fit to every patch (the folds started from it), for the caller
    #: to use rather than fit the chosen one again, and the FitWarnings that fit gave.
    fits: dict[str, DisplayModel] = field(default_factory=dict, repr=False, compare=False)
    fit_warnings: dict[str, tuple[warnings.WarningMessage, ...]] = field(
        default_factory=dict, repr=False, compare=False
    )
    #: Candidates ruled out before cross-validation (``select_model(screen=True)``); they
    #: have no entry in ``candidates`` or ``heldout``.
    ruled_out: dict[str, RuledOut] = field(default_factory=dict)


def _one_curve_is_enough(
    RGB: NDArray[np.float64],
    XYZ_cd_m2: NDArray[np.float64],
    white: ArrayLike | None,
    fits: dict[str, DisplayModel] | None = None,
) -> tuple[bool, str]:
    """Whether one shared curve fits as well as three, by BIC on the self-fit; and why.

    For charts too small to cross-validate. The self-fit RMS ΔE2000 of the shared
    curve is within a few percent of the per-channel one's where the channels share a
    curve, and 2-13 times it where they do not (targen charts of 16 and 20 patches of
    four simulated displays), so the Bayesian information criterion (the residual
    count n, the four parameters the shared curve saves) separates them. ``fits`` holds
    fits to these readings already made (by name).
    """
    n = 3 * len(RGB)
    rms = {}
    for name in ("matrix-gog-shared", "matrix-gog"):
        model = (fits or {}).get(name)
        if model is None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model = fit_display_model(RGB, XYZ_cd_m2, method=name, white_XYZ_cd_m2=white)
        errors = fit_delta_E(model, RGB, XYZ_cd_m2, white)
        rms[name] = max(float(np.sqrt(np.mean(errors**2))), 1e-9)
    gain = n * 2.0 * np.log(rms["matrix-gog-shared"] / rms["matrix-gog"])
    shared_wins = bool(gain <= 4 * np.log(n))
    why = (
        f"one shared curve fits the readings nearly as well as three (self-fit RMS "
        f"{rms['matrix-gog-shared']:.3f} against {rms['matrix-gog']:.3f} ΔE2000; BIC)"
        if shared_wins
        else f"three curves fit the readings much better than one (self-fit RMS "
        f"{rms['matrix-gog']:.3f} against {rms['matrix-gog-shared']:.3f} ΔE2000; BIC)"
    )
    return shared_wins, why


def _few_patches_choice(
    RGB: NDArray[np.float64],
    XYZ_cd_m2: NDArray[np.float64],
    names: tuple[str, ...],
    white_XYZ_cd_m2: ArrayLike | None,
    fits: dict[str, DisplayModel],
) -> tuple[str, str]:
    """Return the model ``auto`` takes without cross-validation, and why (see
    :data:`MIN_SCORED_PATCHES`)."""
    scored = int(np.sum(~anchor_mask(RGB)))
    additive = is_additive(RGB, XYZ_cd_m2)
    error = worst_mixing_error(RGB, XYZ_cd_m2)
    fallback = "matrix-gog" if additive else "lut"
    why = (
        "which holds for most displays"
        if additive or error is None
        else f"as the mixes differ from the sum of their parts by up to {100 * error:.0f} %"
    )
    if additive and {"matrix-gog", "matrix-gog-shared"} <= set(names):
        shared_wins, why = _one_curve_is_enough(RGB, XYZ_cd_m2, white_XYZ_cd_m2, fits)
        fallback = "matrix-gog-shared" if shared_wins else "matrix-gog"
    reason = (
        f"only {scored} patches to cross-validate (fewer than {MIN_SCORED_PATCHES}): "
        f"their errors cannot rank the models, so auto takes {fallback}, {why}"
    )
    return fallback, reason


def simplest_not_worse(
    heldout: dict[str, NDArray[np.float64]], *, folds: int = 5
) -> tuple[str, str]:
    """Return the simplest candidate not measurably worse than the best, and why.

    ``heldout`` maps each candidate, simplest first, to its held-out ΔE2000 on the same
    patches. A candidate is measurably worse when its per-patch excess over the best
    (lowest mean) has a mean above both :data:`AUTO_STANDARD_ERRORS` standard errors
    of that mean and :data:`AUTO_FLOOR_DE`: the one-standard-error rule on a paired
    comparison, so the margin shrinks as the chart grows and the noise falls.
    """
    means = {
        name: float(np.nanmean(errors)) if np.any(np.isfinite(errors)) else np.inf
        for name, errors in heldout.items()
    }
    best_name = min(means, key=means.__getitem__)
    best = heldout[best_name]
    for name, errors in heldout.items():
        excess = errors - best
        excess = excess[np.isfinite(excess)]
        count = len(excess)
        if count < 2 and name != best_name:
            continue  # no patches to compare on: not shown to be as good
        mean = float(excess.mean()) if count else 0.0
        se = float(excess.std(ddof=1) / np.sqrt(count)) if count > 1 else 0.0
        margin = max(AUTO_STANDARD_ERRORS * se, AUTO_FLOOR_DE)
        if name == best_name or mean <= margin:
            break
    if name == best_name:
        return name, f"lowest {folds}-fold cross-validated mean ΔE2000 ({means[name]:.3f})"
    return name, (
        f"simplest model not measurably worse than the best ({best_name}, "
        f"{means[best_name]:.3f}): {means[name]:.3f}, {mean:+.3f} ± {se:.3f} ΔE2000 per "
        f"patch on the same {count} held-out patches"
    )


def select_model(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    candidates: tuple[str, ...] | None = None,
    folds: int = 5,
    seed: int = 0,
    white_XYZ_cd_m2: ArrayLike | None = None,
    screen: bool = False,
) -> ModelChoice:
    """Cross-validate each candidate; choose the simplest one not measurably worse.

    Every candidate is scored on the same held-out patches (the same folds), simplest
    first, and :func:`simplest_not_worse` compares them patch by patch.

    With ``screen``, the most complex candidate is cross-validated first and each
    simpler one is fitted to every patch before its folds: one whose self-fit errors are
    already measurably worse than the best held-out errors so far (:func:`_ruled_out`) is
    ruled out without its folds, and one whose held-out errors on its folds so far are,
    without its other folds (``ModelChoice.ruled_out``). Not on charts with fewer than
    :data:`SCREEN_MIN_PATCHES` scored patches, where every candidate is cross-validated.
    """
    RGB = np.asarray(RGB, dtype=float)
    XYZ_cd_m2 = np.asarray(XYZ_cd_m2, dtype=float)
    names = tried = candidates or tuple(DISPLAY_MODEL_METHODS)
    stats: dict[str, dict[str, float]] = {}
    heldout: dict[str, NDArray[np.float64]] = {}
    unavailable = {}
    fits: dict[str, DisplayModel] = {}
    fit_warnings: dict[str, tuple[warnings.WarningMessage, ...]] = {}
    ruled_out: dict[str, RuledOut] = {}
    scored = int(np.sum(~anchor_mask(RGB)))
    screen = screen and scored >= max(MIN_SCORED_PATCHES, SCREEN_MIN_PATCHES)
    white = reference_white(RGB, XYZ_cd_m2) if white_XYZ_cd_m2 is None else white_XYZ_cd_m2
    with remembered_fits():  # the lut's base is matrix-shaper's fit where the channels add
        for name in reversed(names) if screen else names:
            start: dict[str, Any] = {}
            if screen and heldout:
                fitted, caught = _full_fit(RGB, XYZ_cd_m2, name, white)
                best = min(heldout, key=lambda n: float(np.nanmean(heldout[n])))
                out = (
                    None
                    if fitted is None
                    else _ruled_out(fitted, RGB, XYZ_cd_m2, white, best, heldout[best])
                )
                if out is not None:
                    ruled_out[name] = out
                    continue
                start = {"against": (best, heldout[best])}
                if fitted is not None:
                    start |= {"full_fit": fitted, "full_fit_warnings": caught}
            try:
                validated = _cross_validated(
                    RGB, XYZ_cd_m2, name, folds, seed, white_XYZ_cd_m2, **start
                )
            except CalibError as exc:  # e.g. too few patches for this model
                unavailable[name] = str(exc)
                continue
            if validated.ruled_out is not None:
                ruled_out[name] = validated.ruled_out
                continue
            heldout[name] = validated.heldout
            stats[name] = delta_E_statistics(heldout[name])
            if validated.full_fit is not None:
                fits[name] = validated.full_fit
                fit_warnings[name] = validated.full_fit_warnings
    if not stats:
        raise CalibError("no model can be fitted: " + "; ".join(unavailable.values()))
    names = tuple(n for n in names if n in stats)
    stats = {n: stats[n] for n in names}  # simplest first, however they were tried
    heldout = {n: heldout[n] for n in names}
    ruled_out = {n: ruled_out[n] for n in tried if n in ruled_out}
    if scored < MIN_SCORED_PATCHES:
        fallback, reason = _few_patches_choice(RGB, XYZ_cd_m2, names, white_XYZ_cd_m2, fits)
        if fallback in names:
            return ModelChoice(fallback, stats, reason, heldout, fits, fit_warnings)
    chosen, reason = simplest_not_worse({n: heldout[n] for n in names}, folds=folds)
    if unavailable:
        reason += "; not tried: " + "; ".join(f"{n} ({why})" for n, why in unavailable.items())
    return ModelChoice(chosen, stats, reason, heldout, fits, fit_warnings, ruled_out)
