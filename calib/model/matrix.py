"""Matrix display models: XYZ = M · T(RGB), fitted with perceptual weighting.

M (3×3, cd/m²) holds each channel's full-drive contribution; T applies one
tone curve per channel (see :mod:`calib.model.curves`, laid out for the fit by
:mod:`calib.model.matrix_families`). The black level is ``M · T(0)``, so it is
represented exactly when it lies inside the cone of the primaries. The fit
minimises CIELAB differences (relative to the measured white) with
:func:`calib.model.solve.least_squares` (scipy's trust-region reflective method in
numpy, so that a matrix profile does not import scipy.optimize), so the error it
minimises is perceptual rather than raw XYZ.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import CalibError, FitWarning
from calib.model.base import PredictedWhiteBlack
from calib.model.curves import ToneCurve
from calib.model.matrix_families import (
    Family,
    gamma_family,
    gog_family,
    para_family,
    shaper_family,
)
from calib.model.matrix_objective import (
    INTERACTION_TERM_COUNT,
    fit_objective,
    interaction_terms,
)
from calib.model.readings import reference_white
from calib.model.remembered import remembered, remembered_fits
from calib.model.solve import least_squares

if TYPE_CHECKING:
    from profiles.icc.profile import ICCProfile

__all__ = [
    "INTERACTION_TERM_COUNT",
    "MatrixDisplayModel",
    "fit_interaction_para",
    "fit_interaction_shaper",
    "fit_matrix_gamma",
    "fit_matrix_gog",
    "fit_matrix_gog_shared",
    "fit_matrix_para",
    "fit_matrix_para_shared",
    "fit_matrix_shaper",
    "interaction_terms",
    "reference_white",
    "remembered_fits",
]

MAX_BLACK_SHARE = 0.2

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class MatrixDisplayModel(PredictedWhiteBlack):
    """A fitted matrix/TRC display model.

    Attributes
    ----------
    method
        Registry name of the model family (``matrix-gamma`` …).
    matrix_cd_m2
        3×3, column i = XYZ (cd/m²) that channel i adds at full drive.
    curves
        Tone curves for R, G, B.
    """

    method: str
    matrix_cd_m2: NDArray[np.float64]
    curves: tuple[ToneCurve, ...]
    parameter_count: int = 0
    notes: tuple[str, ...] = field(default_factory=tuple)
    #: The fit's parameter vector (M and the interaction coefficients relative to the
    #: white's luminance), to start another fit of the same model from (a
    #: cross-validation fold from the fit to every patch); None when not fitted.
    fit_parameters: NDArray[np.float64] | None = field(default=None, repr=False, compare=False)

    def drive(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Return per-channel linear drive T(RGB), (..., 3), in [0, 1]."""
        RGB = np.asarray(RGB, dtype=float)
        return np.stack([c.evaluate(RGB[..., i]) for i, c in enumerate(self.curves)], axis=-1)

    def XYZ_cd_m2(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Predict absolute XYZ (cd/m²) for normalised RGB (..., 3) in [0, 1]."""
        return self.drive(RGB) @ self.matrix_cd_m2.T

    def describe_curves(self) -> list[str]:
        """Return one line per channel (R, G, B) describing its tone curve."""
        return [c.describe() for c in self.curves]

    def to_icc_profile(self, *, description: str, version: int = 4) -> ICCProfile:
        """Return the matrix/TRC ICC profile that evaluates exactly this model."""
        from profiles.icc.build import build_display_profile

        white = self.white_XYZ_cd_m2
        Y_w = float(white[1])
        if not np.isfinite(Y_w) or Y_w <= 0:
            raise CalibError(f"the fitted white has no luminance ({Y_w:g} cd/m²)")
        return build_display_profile(
            colorants_XYZ=self.matrix_cd_m2 / Y_w,
            white_XYZ=white / Y_w,
            curves=[curve.to_icc() for curve in self.curves],
            luminance_cd_m2=Y_w,
            description=description,
            copyright="No copyright. Created with tristim.",
            version=version,
        )


# --- the fit -----------------------------------------------------------------


def _initial_matrix(
    RGB: NDArray[np.float64], XYZ: NDArray[np.float64], drive0: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Linear least squares for M with the initial curves; then black shares."""
    weights = 1.0 / np.sqrt(np.maximum(XYZ[:, 1], 1e-3 * XYZ[:, 1].max()))
    M_T, *_ = np.linalg.lstsq(drive0 * weights[:, None], XYZ * weights[:, None], rcond=None)
    M = M_T.T
    black = RGB.sum(axis=1) <= 1e-6
    c = np.zeros(3)
    if np.any(black) and np.linalg.cond(M) < 1e8:
        c = np.linalg.solve(M, XYZ[black].mean(axis=0))
    return M, np.clip(c, 0.0, MAX_BLACK_SHARE * 0.5)


def _start(family: Family, RGB: Vector, XYZ_n: Vector, K: int) -> tuple[Vector, Vector, Vector]:
    """Return the starting point and the bounds of the fit's parameters.

    Laid out as M (9), the black shares (3), the curve parameters, then with ``K``
    interaction terms their 3·K coefficients.
    """
    p0 = family.initial()
    M0, c0 = _initial_matrix(RGB, XYZ_n, family.drive(RGB, np.zeros(3), p0))
    x0 = np.concatenate([M0.ravel(), c0, p0, np.zeros(3 * K)])
    lower = np.concatenate(
        [np.full(9, -np.inf), np.zeros(3), family.lower, np.full(3 * K, -np.inf)]
    )
    upper = np.concatenate(
        [np.full(9, np.inf), np.full(3, MAX_BLACK_SHARE), family.upper, np.full(3 * K, np.inf)]
    )
    return np.clip(x0, lower + 1e-9, upper - 1e-9), lower, upper


#: Function evaluations (Jacobians aside) after which a fit stops and says it did not
#: converge. Good fits take 5-33 on the simulator's presets (``calib calibrate`` and
#: ``calib profile`` on ips, woled, crosstalk, every model and fold) and at most 116 on
#: the model tests' hardest synthetic charts; scipy's default for ``trf`` is 100 per
#: parameter (1,300-6,000 here), which lets a hopeless fit run for minutes.
MAX_FIT_EVALUATIONS = 300
#: Wall-clock seconds after which a fit is abandoned (CalibError); good fits take well
#: under 2 s, and the evaluation bound normally stops a bad one long before.
MAX_FIT_SECONDS = 60.0


class _OutOfTime(Exception):
    """Raised from inside the residuals when a fit has run past its deadline."""


def _solve(
    method: str,
    residuals: Callable[[Vector], Vector],
    x0: Vector,
    lower: Vector,
    upper: Vector,
    jacobian: Callable[[Vector], Vector] | None = None,
) -> tuple[Vector, list[str]]:
    """Minimise ``residuals`` within the bounds; return the parameters and the fit's notes.

    ``jacobian`` is the residuals' derivative (rows, parameters); None: finite
    differences. Bounded by :data:`MAX_FIT_EVALUATIONS` (a FitWarning and a note when
    it is reached) and :data:`MAX_FIT_SECONDS` (a CalibError).
    """
    deadline = time.monotonic() + MAX_FIT_SECONDS

    def timed(x: Vector) -> Vector:
        if time.monotonic() > deadline:
            raise _OutOfTime
        return residuals(x)

    def timed_jacobian(x: Vector) -> Vector:
        if time.monotonic() > deadline:
            raise _OutOfTime
        assert jacobian is not None
        return jacobian(x)

    try:
        result = least_squares(
            timed,
            x0,
            lower,
            upper,
            None if jacobian is None else timed_jacobian,
            max_nfev=MAX_FIT_EVALUATIONS,
        )
    except ValueError as exc:  # residuals turned non-finite on the way
        raise CalibError(f"{method}: the fit failed on these readings ({exc})") from None
    except _OutOfTime:
        raise CalibError(
            f"{method}: the fit ran for over {MAX_FIT_SECONDS:g} s and was stopped "
            "(the readings do not determine a display model)"
        ) from None
    notes: list[str] = []
    if result.status == 0:
        message = (
            f"{method}: the fit did not converge within {MAX_FIT_EVALUATIONS} evaluations; "
            "its parameters are the last reached"
        )
    else:
        message = f"{method}: the fit did not converge ({result.message})"
    if not result.success:
        warnings.warn(message, FitWarning, stacklevel=7)
        notes.append(message)
    if not np.all(np.isfinite(result.x)):
        raise CalibError(f"{method}: the fit produced non-finite parameters")
    return result.x, notes


_FitResult = tuple[MatrixDisplayModel, NDArray[np.float64]]


def _fit(
    family: Family,
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    white_XYZ_cd_m2: ArrayLike | None,
    *,
    interactions: bool = False,
    initial_parameters: ArrayLike | None = None,
) -> _FitResult:
    """Fit ``family`` (:func:`_fit_once`); within :func:`remembered_fits` once per inputs."""
    K = INTERACTION_TERM_COUNT if interactions else 0
    return remembered(
        (family.method, family.size, family.settings, K),
        (RGB, XYZ_cd_m2, white_XYZ_cd_m2, initial_parameters),
        lambda: _fit_once(
            family,
            RGB,
            XYZ_cd_m2,
            white_XYZ_cd_m2,
            interactions=interactions,
            initial_parameters=initial_parameters,
        ),
    )


def _fit_once(
    family: Family,
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    white_XYZ_cd_m2: ArrayLike | None,
    *,
    interactions: bool = False,
    initial_parameters: ArrayLike | None = None,
) -> _FitResult:
    """Fit ``family``; with ``interactions`` also a 3×4 matrix on :func:`interaction_terms`.

    ``initial_parameters`` (an earlier fit's :attr:`MatrixDisplayModel.fit_parameters`,
    e.g. to every patch when this is a cross-validation fold) start the fit where they
    fit the layout and give finite residuals; otherwise it starts from the readings.
    Returns the model and the interaction matrix (normalised XYZ, white Y = 1,
    per term; zeros without ``interactions``).
    """
    K = INTERACTION_TERM_COUNT if interactions else 0
    objective, XYZ_n, Y_w = fit_objective(family, RGB, XYZ_cd_m2, white_XYZ_cd_m2, K)
    x0, lower, upper = _start(family, objective.RGB, XYZ_n, K)
    if not np.all(np.isfinite(objective.residuals(x0))):
        raise CalibError(
            f"{family.method}: the readings do not determine a display model "
            "(no usable starting point; check the white and black readings)"
        )
    if initial_parameters is not None:
        given = np.asarray(initial_parameters, dtype=float)
        if given.shape == x0.shape and np.all(np.isfinite(given)):
            given = np.clip(given, lower + 1e-9, upper - 1e-9)
            if np.all(np.isfinite(objective.residuals(given))):
                x0 = given
    jacobian = objective.jacobian if objective.has_jacobian else None
    x, notes = _solve(family.method, objective.residuals, x0, lower, upper, jacobian)
    M, c, p, N = objective.unpack(x)
    model = MatrixDisplayModel(
        method=family.method,
        matrix_cd_m2=M * Y_w,
        curves=family.curves(c, p),
        parameter_count=12 + family.size,
        notes=tuple(notes),
        fit_parameters=x,
    )
    return model, (N if K else np.zeros((3, INTERACTION_TERM_COUNT)))


def fit_matrix_gamma(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    initial_parameters: ArrayLike | None = None,
) -> MatrixDisplayModel:
    """Fit a matrix with one power-law tone curve shared by all channels.

    Parameters
    ----------
    RGB
        Normalised code values (N, 3) in [0, 1].
    XYZ_cd_m2
        Readings (N, 3), cd/m².
    white_XYZ_cd_m2
        Reference white for the CIELAB weighting; the measured white by default.
    initial_parameters
        Where to start: the :attr:`~MatrixDisplayModel.fit_parameters` of an earlier
        fit of the same model with the same white (for a cross-validation fold, the
        fit to every patch); from the readings by default.
    """
    return _fit(
        gamma_family(), RGB, XYZ_cd_m2, white_XYZ_cd_m2, initial_parameters=initial_parameters
    )[0]


def fit_matrix_gog(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    initial_parameters: ArrayLike | None = None,
) -> MatrixDisplayModel:
    """Fit a matrix with per-channel gain-offset-gamma curves (see :func:`fit_matrix_gamma`)."""
    return _fit(
        gog_family(), RGB, XYZ_cd_m2, white_XYZ_cd_m2, initial_parameters=initial_parameters
    )[0]


def fit_matrix_gog_shared(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    initial_parameters: ArrayLike | None = None,
) -> MatrixDisplayModel:
    """Fit a matrix with one gain-offset-gamma curve shared by the three channels.

    For displays whose channels follow the same tone curve (a BT.1886 or sRGB
    target calibrated into the panel), as ArgyllCMS's ``colprof -aS`` assumes:
    two curve parameters instead of six, so small charts determine it. Each
    channel keeps its own black share. See :func:`fit_matrix_gamma`.
    """
    return _fit(
        gog_family(shared=True),
        RGB,
        XYZ_cd_m2,
        white_XYZ_cd_m2,
        initial_parameters=initial_parameters,
    )[0]


def fit_matrix_para(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    initial_parameters: ArrayLike | None = None,
) -> MatrixDisplayModel:
    """Fit a matrix with per-channel power curves with a linear toe (ICC ``para``).

    The IEC 61966-2-1 (sRGB) shape: (a·x + 1 − a)^γ above a toe d, a straight line
    from black below it (see :func:`fit_matrix_gamma`).
    """
    return _fit(
        para_family(), RGB, XYZ_cd_m2, white_XYZ_cd_m2, initial_parameters=initial_parameters
    )[0]


def fit_matrix_para_shared(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    initial_parameters: ArrayLike | None = None,
) -> MatrixDisplayModel:
    """Fit a matrix with one power curve with a linear toe shared by the three channels.

    Three curve parameters (gain, gamma, toe) for panels calibrated to sRGB; each channel
    keeps its own black share. See :func:`fit_matrix_para`.
    """
    return _fit(
        para_family(shared=True),
        RGB,
        XYZ_cd_m2,
        white_XYZ_cd_m2,
        initial_parameters=initial_parameters,
    )[0]


def fit_matrix_shaper(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    knot_count: int = 12,
    smoothness: float = 0.5,
    initial_parameters: ArrayLike | None = None,
) -> MatrixDisplayModel:
    """Fit a matrix with per-channel monotone tabulated shaper curves.

    ``smoothness`` weighs a penalty on changes of the local gamma between
    neighbouring knots, so sparse data gives a smooth curve rather than a
    wiggly one. See :func:`fit_matrix_gamma` for the other parameters.
    """
    return _fit(
        shaper_family(knot_count, smoothness),
        RGB,
        XYZ_cd_m2,
        white_XYZ_cd_m2,
        initial_parameters=initial_parameters,
    )[0]


def fit_interaction_shaper(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    knot_count: int = 12,
    smoothness: float = 0.5,
    initial_parameters: ArrayLike | None = None,
) -> tuple[MatrixDisplayModel, NDArray[np.float64]]:
    """Fit a matrix-shaper plus a 3×4 matrix N on :func:`interaction_terms` of the shapes.

    XYZ = M·(c + (1 − c)·s(V)) + N·φ(s(V)), with s the normalised shaper curves
    and φ the white sub-pixel and pairwise terms, fitted jointly so the curves
    are not bent to absorb what the channels do together. The ``lut`` model's
    base. Returns the matrix-shaper (M and the curves) and N (normalised XYZ,
    white Y = 1).
    """
    return _fit(
        shaper_family(knot_count, smoothness),
        RGB,
        XYZ_cd_m2,
        white_XYZ_cd_m2,
        interactions=True,
        initial_parameters=initial_parameters,
    )


def fit_interaction_para(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    initial_parameters: ArrayLike | None = None,
) -> tuple[MatrixDisplayModel, NDArray[np.float64]]:
    """Fit per-channel linear-toe curves plus the interaction terms (see
    :func:`fit_interaction_shaper`): the ``lut-para`` model's base, nine curve parameters
    where the shaper has 36."""
    return _fit(
        para_family(),
        RGB,
        XYZ_cd_m2,
        white_XYZ_cd_m2,
        interactions=True,
        initial_parameters=initial_parameters,
    )
