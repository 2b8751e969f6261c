"""From readings to a fitted model, its report and its ICC profile.

Shared by ``calib profile`` (a measurement file) and ``calib calibrate``
(readings just taken). Held-out accuracy comes from patches the shipped model
never saw: a separate verification set when there is one, else k-fold
cross-validation.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import delta_E_statistics
from calib.errors import CalibError
from calib.model import MODEL_CHOICES, DisplayModel, FitWarning, fit_display_model
from calib.model.checks import check_readings
from calib.model.readings import reference_white, validate_readings
from calib.records import FitResult
from calib.report import display_report
from calib.verify import (
    ModelChoice,
    ProfileAsModel,
    cross_validate,
    fit_delta_E,
    model_delta_E,
    select_model,
)

if TYPE_CHECKING:
    from profiles.icc.vcgt import VideoCardGamma

__all__ = ["CV_FOLDS", "calibration_vcgt", "file_scale_readings", "fit_readings"]

CV_FOLDS = 5


def fit_readings(
    RGB: NDArray[np.float64],
    XYZ_cd_m2: NDArray[np.float64],
    *,
    model: str = "auto",
    verify_RGB: NDArray[np.float64] | None = None,
    verify_XYZ_cd_m2: NDArray[np.float64] | None = None,
    seed: int = 0,
    white_XYZ_cd_m2: NDArray[np.float64] | None = None,
    description: str | None = None,
    icc_version: int = 2,
    vcgt: VideoCardGamma | None = None,
    screen: bool = False,
) -> FitResult:
    """Fit ``model`` (or choose one with ``auto``) and measure its held-out error.

    With a verification set, the model is fitted to ``RGB``/``XYZ_cd_m2`` only
    and scored on the verification patches. Without one, the held-out error is
    the k-fold cross-validation error of the same method and the model is
    fitted to all readings. ``white_XYZ_cd_m2`` is the white the readings are
    relative to (the brightest white patch by default). With ``description``
    the ICC profile is built too, and the self-fit and verification figures
    are those of the profile as encoded; ``vcgt`` (a
    :class:`~profiles.icc.vcgt.VideoCardGamma`, e.g. from :func:`calibration_vcgt`)
    is the calibration the readings were taken through, embedded as its ``vcgt`` tag.
    With ``screen``, ``auto`` screens its candidates (:func:`~calib.verify.select_model`).

    Raises
    ------
    CalibError
        For an unknown ``model``, readings refused before any fit
        (:func:`~calib.model.readings.validate_readings`: no white patch, a white
        without luminance, darker than black or outside the spectral locus, a
        primary likewise, NaN or inf), or a fit that fails.
    """
    if model not in MODEL_CHOICES:
        raise CalibError(f"unknown model {model!r}: choose one of {', '.join(MODEL_CHOICES)}")
    RGB = np.asarray(RGB, dtype=float)
    XYZ_cd_m2 = np.asarray(XYZ_cd_m2, dtype=float)
    validate_readings(RGB, XYZ_cd_m2, white_XYZ_cd_m2=white_XYZ_cd_m2)
    with warnings.catch_warnings(record=True) as checked:
        warnings.simplefilter("always", FitWarning)
        check_readings(RGB, XYZ_cd_m2)
    choice, fitted, caught = _fit_every_patch(RGB, XYZ_cd_m2, model, seed, white_XYZ_cd_m2, screen)
    method = model if choice is None else choice.method
    white = reference_white(RGB, XYZ_cd_m2) if white_XYZ_cd_m2 is None else white_XYZ_cd_m2
    profile = None
    scored: Any = fitted
    if description is not None:
        text = description.replace("{model}", fitted.method)
        profile = fitted.to_icc_profile(description=text, version=icc_version)
        if vcgt is not None:
            profile.tags["vcgt"] = vcgt
        scored = ProfileAsModel.from_written(profile, fitted.white_XYZ_cd_m2[1]) or fitted
    fit_stats = delta_E_statistics(fit_delta_E(scored, RGB, XYZ_cd_m2, white))
    if verify_RGB is not None and verify_XYZ_cd_m2 is not None and len(verify_RGB):
        held = model_delta_E(scored, verify_RGB, verify_XYZ_cd_m2, white)
        heldout = delta_E_statistics(held) | {"method": "verification patches, not fitted"}
    elif choice is not None:
        heldout = dict(choice.candidates[method]) | {"method": f"{CV_FOLDS}-fold cross-validation"}
    else:
        folds = cross_validate(
            RGB,
            XYZ_cd_m2,
            method=method,
            folds=CV_FOLDS,
            seed=seed,
            white_XYZ_cd_m2=white,
            full_fit=fitted,
        )
        heldout = delta_E_statistics(folds) | {"method": f"{CV_FOLDS}-fold cross-validation"}
    report = display_report(
        fitted,
        requested_model=model,
        heldout=heldout,
        fit=fit_stats,
        choice=choice,
        warnings=_passed_on([*checked, *caught], set(fitted.notes)),
    )
    return FitResult(fitted, report, profile)


def _fit_every_patch(
    RGB: NDArray[np.float64],
    XYZ_cd_m2: NDArray[np.float64],
    model: str,
    seed: int,
    white_XYZ_cd_m2: NDArray[np.float64] | None,
    screen: bool = False,
) -> tuple[ModelChoice | None, DisplayModel, list[warnings.WarningMessage]]:
    """Choose the model (``auto``) and fit it to every patch; return the choice, the model
    and the FitWarnings of its fit (``auto``'s own fit of it, its warnings given again)."""
    choice = None
    method = model
    if model == "auto":
        choice = select_model(
            RGB,
            XYZ_cd_m2,
            folds=CV_FOLDS,
            seed=seed,
            white_XYZ_cd_m2=white_XYZ_cd_m2,
            screen=screen,
        )
        method = choice.method
    white = reference_white(RGB, XYZ_cd_m2) if white_XYZ_cd_m2 is None else white_XYZ_cd_m2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FitWarning)
        if choice is not None and method in choice.fits:  # fitted to every patch already
            fitted = choice.fits[method]
            for record in choice.fit_warnings.get(method, ()):
                warnings.warn(record.message, record.category, stacklevel=2)
        else:
            fitted = fit_display_model(RGB, XYZ_cd_m2, method=method, white_XYZ_cd_m2=white)
    return choice, fitted, caught


def _passed_on(records: list[warnings.WarningMessage], noted: set[str]) -> tuple[str, ...]:
    """Warn again (once each) of the fit warnings caught; return those the report adds.

    The model's own notes are in the report already, so they are not added twice.
    """
    seen: set[str] = set()
    added: list[str] = []
    for record in records:
        message = str(record.message)
        if issubclass(record.category, FitWarning) and message not in seen:
            seen.add(message)
            if message not in noted:
                added.append(f"{record.category.__name__}: {message}")
            warnings.warn(record.message, record.category, stacklevel=3)
    return tuple(added)


def calibration_vcgt(calibration: NDArray[np.float64] | None) -> VideoCardGamma | None:
    """Return a measurement file's ``CAL`` table as the ``vcgt`` of its profile, or None.

    ``calibration`` is :attr:`profiles.argyll.Ti3.calibration` (columns ``RGB_I, R, G,
    B``, as ``dispread -k`` writes the video LUT in effect); the table keeps its own
    entry count, resampled onto evenly spaced inputs if its ``RGB_I`` are not.

    Raises
    ------
    CalibError
        If the curves cannot be a ``vcgt``: falling somewhere (a video card would show
        a falling ramp), or more than 65535 entries.
    """
    from profiles.argyll.cal import Cal
    from profiles.errors import FileFormatError
    from profiles.icc.vcgt import VideoCardGamma, check_monotone

    if calibration is None:
        return None
    cal = Cal(calibration[:, 0], calibration[:, 1:])
    try:
        curves = cal.resampled()
        check_monotone(curves, "its CAL table")
        return VideoCardGamma(curves)
    except FileFormatError as exc:
        raise CalibError(f"{exc}; it cannot be embedded as the profile's vcgt") from None


def file_scale_readings(ti3: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return a measurement file's readings and the white they are relative to.

    The white is the brightest white patch, as ArgyllCMS normalises, so that ``profcheck``
    and our figures agree. ``ti3`` is a :class:`profiles.argyll.Ti3`.
    """
    return ti3.XYZ_cd_m2, reference_white(ti3.RGB, ti3.XYZ_cd_m2)
