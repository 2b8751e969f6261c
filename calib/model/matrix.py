"""Matrix display models: XYZ = M · T(RGB), fitted with perceptual weighting.

M (3×3, cd/m²) holds each channel's full-drive contribution; T applies one
tone curve per channel (see :mod:`calib.model.curves`). The black level is
``M · T(0)``, so it is represented exactly when it lies inside the cone of the
primaries. The fit minimises CIELAB differences (relative to the measured
white) with :func:`scipy.optimize.least_squares`, so the error it minimises is
perceptual rather than raw XYZ.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.colorimetry import XYZ_to_Lab_fast, XYZ_to_Lab_relative
from calib.errors import CalibError, FitWarning
from calib.model.curves import GOGCurve, PowerCurve, ShaperCurve, shaper_knots

__all__ = [
    "FitWarning",
    "INTERACTION_TERM_COUNT",
    "MatrixDisplayModel",
    "fit_interaction_shaper",
    "fit_matrix_gamma",
    "fit_matrix_gog",
    "fit_matrix_gog_shared",
    "fit_matrix_shaper",
    "interaction_terms",
    "reference_white",
]

MAX_BLACK_SHARE = 0.2


@dataclass(frozen=True)
class MatrixDisplayModel:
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
    curves: tuple
    parameter_count: int = 0
    notes: tuple[str, ...] = field(default_factory=tuple)

    def drive(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Return per-channel linear drive T(RGB), (..., 3), in [0, 1]."""
        RGB = np.asarray(RGB, dtype=float)
        return np.stack([c.evaluate(RGB[..., i]) for i, c in enumerate(self.curves)], axis=-1)

    def XYZ_cd_m2(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Predict absolute XYZ (cd/m²) for normalised RGB (..., 3) in [0, 1]."""
        return self.drive(RGB) @ self.matrix_cd_m2.T

    @property
    def white_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted white (RGB = 1), cd/m²."""
        return self.XYZ_cd_m2(np.ones(3))

    @property
    def black_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted black (RGB = 0), cd/m²."""
        return self.XYZ_cd_m2(np.zeros(3))

    def describe_curves(self) -> list[str]:
        return [c.describe() for c in self.curves]

    def to_icc_profile(self, *, description: str, version: int = 4):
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


def reference_white(RGB: NDArray[np.float64], XYZ_cd_m2: NDArray[np.float64]) -> NDArray:
    """Return the measured white: the brightest RGB = 1 reading, else the brightest reading.

    The brightest, not the mean, because ArgyllCMS normalises a measurement
    file so: with the same white, ``profcheck`` and our figures agree.
    """
    white = np.all(RGB >= 1.0 - 1e-6, axis=1)
    candidates = XYZ_cd_m2[white] if np.any(white) else XYZ_cd_m2
    return candidates[np.argmax(candidates[:, 1])]


# --- one family = how its curve parameters are laid out ---------------------


@dataclass(frozen=True)
class _Family:
    method: str
    size: int
    initial: Callable[[], NDArray[np.float64]]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    drive: Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], NDArray]
    curves: Callable[[NDArray[np.float64], NDArray[np.float64]], tuple]
    penalty: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None
    #: A penalty weighed like √N readings keeps its pull as data grows (a smoothness
    #: prior); one that is not fades as 1/√N (a prior for sparse data only).
    penalty_grows_with_data: bool = True


def _gamma_family() -> _Family:
    def drive(RGB, c, p):
        return c + (1.0 - c) * RGB ** p[0]

    def curves(c, p):
        return tuple(PowerCurve(float(p[0]), float(c[i])) for i in range(3))

    return _Family(
        "matrix-gamma", 1, lambda: np.array([2.2]), np.array([0.3]), np.array([6.0]), drive, curves
    )


#: Pull of the gain-offset-gamma gains toward 1 (no toe): worth 8 ΔE-residuals per unit of
#: gain, not growing with the data. On targen charts of 16-26 patches of ``ips`` it takes
#: the truth error of the fit from 0.27-0.45 to 0.18-0.31; from 34 patches on it changes
#: nothing measurable (``wide`` at 26: 0.21 → 0.22).
GOG_GAIN_PRIOR = 8.0


def _gog_family(*, shared: bool = False) -> _Family:
    """Per-channel (gain, gamma) pairs, or one pair for the three channels (``shared``)."""
    pairs = 1 if shared else 3

    def per_channel(p):
        return np.tile(p, 3) if shared else p

    def drive(RGB, c, p):
        q = per_channel(p)
        gain, gamma = q[0::2], q[1::2]
        return c + (1.0 - c) * np.maximum(gain * RGB + 1.0 - gain, 0.0) ** gamma

    def curves(c, p):
        q = per_channel(p)
        return tuple(GOGCurve(float(q[2 * i]), float(q[2 * i + 1]), float(c[i])) for i in range(3))

    def penalty(p):
        return GOG_GAIN_PRIOR * (p[0::2] - 1.0)

    return _Family(
        "matrix-gog-shared" if shared else "matrix-gog",
        2 * pairs,
        lambda: np.tile([1.0, 2.2], pairs),
        np.tile([0.5, 0.3], pairs),
        np.tile([2.0, 6.0], pairs),
        drive,
        curves,
        penalty,
        penalty_grows_with_data=False,
    )


def _shaper_family(knot_count: int, smoothness: float) -> _Family:
    knots = shaper_knots(knot_count)
    template = ShaperCurve(knots, tuple([2.2] * knot_count))
    K = knot_count

    def drive(RGB, c, p):
        out = np.empty_like(RGB)
        for i in range(3):
            curve = ShaperCurve(knots, tuple(p[i * K : (i + 1) * K]), 0.0)
            out[:, i] = curve._g(np.clip(RGB[:, i], 0.0, 1.0))
        return c + (1.0 - c) * out

    def curves(c, p):
        return tuple(
            ShaperCurve(knots, tuple(float(v) for v in p[i * K : (i + 1) * K]), float(c[i]))
            for i in range(3)
        )

    def penalty(p):
        slopes = p.reshape(3, K)
        return smoothness * np.diff(slopes, axis=1).ravel()

    del template
    return _Family(
        "matrix-shaper",
        3 * K,
        lambda: np.full(3 * K, 2.2),
        np.full(3 * K, 0.2),
        np.full(3 * K, 8.0),
        drive,
        curves,
        penalty,
    )


# --- the fit -----------------------------------------------------------------


def _check_inputs(RGB: ArrayLike, XYZ_cd_m2: ArrayLike) -> tuple[NDArray, NDArray]:
    RGB = np.asarray(RGB, dtype=float)
    XYZ_cd_m2 = np.asarray(XYZ_cd_m2, dtype=float)
    if RGB.ndim != 2 or RGB.shape[1] != 3 or XYZ_cd_m2.shape != RGB.shape:
        raise CalibError(
            f"readings must be (N, 3) RGB and XYZ arrays, got {RGB.shape} and {XYZ_cd_m2.shape}"
        )
    if not (np.all(np.isfinite(RGB)) and np.all(np.isfinite(XYZ_cd_m2))):
        bad = int(np.flatnonzero(~np.all(np.isfinite(np.hstack([RGB, XYZ_cd_m2])), axis=1))[0])
        raise CalibError(f"reading {bad + 1} is not a finite number (NaN or inf)")
    if len(RGB) < 4:
        raise CalibError(f"too few readings to fit a display model: {len(RGB)} (need at least 4)")
    RGB = np.clip(RGB, 0.0, 1.0)
    distinct = len(np.unique(np.round(RGB, 6), axis=0))
    if distinct < 4 or np.any(RGB.max(axis=0) <= 0.0):
        raise CalibError(
            f"the readings cover too little of the RGB cube to fit a display model "
            f"({distinct} distinct patches; every channel must be driven)"
        )
    return RGB, XYZ_cd_m2


def _initial_matrix(
    RGB: NDArray, XYZ: NDArray, drive0: NDArray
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


#: Ridge weight of the interaction coefficients (ΔE2000-like residual per unit, white Y = 1):
#: only keeps them determined where the chart cannot tell a term from the matrix.
INTERACTION_PRIOR = 1.0


def interaction_terms(drive: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the non-additive terms of linear drives (N, 3) in [0, 1]: (N, 4).

    ``min(r, g, b)``, the drive of a white sub-pixel on an RGBW panel (WOLED
    panels light W from the common part of linear R, G and B), and the three
    pairwise products ``r·g``, ``g·b``, ``b·r``: to first order, channel
    crosstalk and power limiting that depends on what else is lit. All vanish
    on black and on a single channel, so the primaries' ramps are unchanged.
    """
    return np.column_stack(
        [
            drive.min(axis=1),
            drive[:, 0] * drive[:, 1],
            drive[:, 1] * drive[:, 2],
            drive[:, 2] * drive[:, 0],
        ]
    )


INTERACTION_TERM_COUNT = 4


def _fit(
    family: _Family,
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    white_XYZ_cd_m2: ArrayLike | None,
    *,
    interactions: bool = False,
) -> tuple[MatrixDisplayModel, NDArray[np.float64]]:
    """Fit ``family``; with ``interactions`` also a 3×4 matrix on :func:`interaction_terms`.

    Returns the model and the interaction matrix (normalised XYZ, white Y = 1,
    per term; zeros without ``interactions``).
    """
    from scipy.optimize import least_squares

    RGB, XYZ = _check_inputs(RGB, XYZ_cd_m2)
    white = reference_white(RGB, XYZ) if white_XYZ_cd_m2 is None else np.asarray(white_XYZ_cd_m2)
    Y_w = float(white[1])
    if not Y_w > 0:
        raise CalibError(f"the white reading has no luminance (Y = {Y_w:g} cd/m²)")
    XYZ_n = XYZ / Y_w
    white_n = white / Y_w
    Lab_measured = XYZ_to_Lab_relative(XYZ_n, white_n)
    K = INTERACTION_TERM_COUNT if interactions else 0

    p0 = family.initial()
    M0, c0 = _initial_matrix(RGB, XYZ_n, family.drive(RGB, np.zeros(3), p0))
    x0 = np.concatenate([M0.ravel(), c0, p0, np.zeros(3 * K)])
    lower = np.concatenate(
        [np.full(9, -np.inf), np.zeros(3), family.lower, np.full(3 * K, -np.inf)]
    )
    upper = np.concatenate(
        [np.full(9, np.inf), np.full(3, MAX_BLACK_SHARE), family.upper, np.full(3 * K, np.inf)]
    )
    x0 = np.clip(x0, lower + 1e-9, upper - 1e-9)
    end = 12 + family.size

    def unpack(x):
        return x[:9].reshape(3, 3), x[9:12], x[12:end], x[end:].reshape(3, K)

    def residuals(x):
        M, c, p, N = unpack(x)
        if K:
            shape = family.drive(RGB, np.zeros(3), p)
            XYZ_model = (c + (1.0 - c) * shape) @ M.T + interaction_terms(shape) @ N.T
        else:
            XYZ_model = family.drive(RGB, c, p) @ M.T
        r = (XYZ_to_Lab_fast(XYZ_model, white_n) - Lab_measured).ravel()
        if family.penalty is not None:
            weight = np.sqrt(len(RGB)) if family.penalty_grows_with_data else 1.0
            r = np.concatenate([r, family.penalty(p) * weight])
        if K:
            r = np.concatenate([r, INTERACTION_PRIOR * x[end:]])
        return r

    if not np.all(np.isfinite(residuals(x0))):
        raise CalibError(
            f"{family.method}: the readings do not determine a display model "
            "(no usable starting point; check the white and black readings)"
        )
    try:
        result = least_squares(residuals, x0, bounds=(lower, upper), method="trf", x_scale="jac")
    except ValueError as exc:  # residuals turned non-finite on the way
        raise CalibError(f"{family.method}: the fit failed on these readings ({exc})") from None
    notes: list[str] = []
    if not result.success:
        message = f"{family.method}: the fit did not converge ({result.message})"
        warnings.warn(message, FitWarning, stacklevel=3)
        notes.append(message)
    M, c, p, N = unpack(result.x)
    if not np.all(np.isfinite(result.x)):
        raise CalibError(f"{family.method}: the fit produced non-finite parameters")
    model = MatrixDisplayModel(
        method=family.method,
        matrix_cd_m2=M * Y_w,
        curves=family.curves(c, p),
        parameter_count=12 + family.size,
        notes=tuple(notes),
    )
    return model, (N if K else np.zeros((3, INTERACTION_TERM_COUNT)))


def fit_matrix_gamma(
    RGB: ArrayLike, XYZ_cd_m2: ArrayLike, *, white_XYZ_cd_m2: ArrayLike | None = None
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
    """
    return _fit(_gamma_family(), RGB, XYZ_cd_m2, white_XYZ_cd_m2)[0]


def fit_matrix_gog(
    RGB: ArrayLike, XYZ_cd_m2: ArrayLike, *, white_XYZ_cd_m2: ArrayLike | None = None
) -> MatrixDisplayModel:
    """Fit a matrix with per-channel gain-offset-gamma curves (see :func:`fit_matrix_gamma`)."""
    return _fit(_gog_family(), RGB, XYZ_cd_m2, white_XYZ_cd_m2)[0]


def fit_matrix_gog_shared(
    RGB: ArrayLike, XYZ_cd_m2: ArrayLike, *, white_XYZ_cd_m2: ArrayLike | None = None
) -> MatrixDisplayModel:
    """Fit a matrix with one gain-offset-gamma curve shared by the three channels.

    For displays whose channels follow the same tone curve (a BT.1886 or sRGB
    target calibrated into the panel), as ArgyllCMS's ``colprof -aS`` assumes:
    two curve parameters instead of six, so small charts determine it. Each
    channel keeps its own black share. See :func:`fit_matrix_gamma`.
    """
    return _fit(_gog_family(shared=True), RGB, XYZ_cd_m2, white_XYZ_cd_m2)[0]


def fit_matrix_shaper(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    knot_count: int = 12,
    smoothness: float = 0.5,
) -> MatrixDisplayModel:
    """Fit a matrix with per-channel monotone tabulated shaper curves.

    ``smoothness`` weighs a penalty on changes of the local gamma between
    neighbouring knots, so sparse data gives a smooth curve rather than a
    wiggly one. See :func:`fit_matrix_gamma` for the other parameters.
    """
    return _fit(_shaper_family(knot_count, smoothness), RGB, XYZ_cd_m2, white_XYZ_cd_m2)[0]


def fit_interaction_shaper(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    knot_count: int = 12,
    smoothness: float = 0.5,
) -> tuple[MatrixDisplayModel, NDArray[np.float64]]:
    """Fit a matrix-shaper plus a 3×4 matrix N on :func:`interaction_terms` of the shapes.

    XYZ = M·(c + (1 − c)·s(V)) + N·φ(s(V)), with s the normalised shaper curves
    and φ the white sub-pixel and pairwise terms, fitted jointly so the curves
    are not bent to absorb what the channels do together. The ``lut`` model's
    base. Returns the matrix-shaper (M and the curves) and N (normalised XYZ,
    white Y = 1).
    """
    return _fit(
        _shaper_family(knot_count, smoothness),
        RGB,
        XYZ_cd_m2,
        white_XYZ_cd_m2,
        interactions=True,
    )
