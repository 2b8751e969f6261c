"""Fitting the ``lut`` model: the base (a matrix-shaper with interaction terms), then the CLUT."""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import CalibError, FitWarning
from calib.model.checks import is_additive
from calib.model.lut.correction import Correction, fit_correction
from calib.model.lut.encoding import a_curves, encode_a2b
from calib.model.lut.grid import OPPONENT, Lab_slope, grid_nodes
from calib.model.lut.model import LutDisplayModel
from calib.model.matrix import (
    INTERACTION_TERM_COUNT,
    MatrixDisplayModel,
    fit_interaction_para,
    fit_interaction_shaper,
    fit_matrix_para,
    fit_matrix_shaper,
    interaction_terms,
)
from calib.model.readings import finite_readings, reference_white
from profiles.icc.clut import tetrahedral_weights
from profiles.icc.curves import TabulatedCurve

__all__ = ["DEFAULT_GRID_POINTS", "LUT_FEW_PATCHES", "LUT_MIN_PATCHES", "fit_lut", "fit_lut_para"]

#: The base's curve family → (its additive fit, its fit with the interaction terms).
_BASES = {
    "shaper": (fit_matrix_shaper, fit_interaction_shaper),
    "para": (fit_matrix_para, fit_interaction_para),
}

#: Below this many distinct patches :func:`fit_lut` refuses (CalibError). The base carries
#: the non-additive terms and the correction is regularised toward zero, so a few patches
#: are worth fitting where the channels do not add: on ``woled`` targen charts of 16-45
#: patches (10-39 colours) the LUT scores 0.93-0.29 ΔE2000 against the truth where every
#: matrix model stays at 6.5-8.5.
LUT_MIN_PATCHES = 8
#: Below this many distinct patches :func:`fit_lut` warns (FitWarning).
LUT_FEW_PATCHES = 100
#: Nodes per axis of the A2B CLUT (the fit grid).
DEFAULT_GRID_POINTS = 9


def _check_inputs(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    white_XYZ_cd_m2: ArrayLike | None,
    grid_points: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], list[str]]:
    """Return the readings (RGB clipped to [0, 1]), the white and the notes they call for."""
    if not isinstance(grid_points, int | np.integer) or not 5 <= grid_points <= 13:
        raise CalibError(f"grid_points must be an integer from 5 to 13, got {grid_points!r}")
    RGB, XYZ = finite_readings(RGB, XYZ_cd_m2)
    RGB = np.clip(RGB, 0.0, 1.0)
    distinct = len(np.unique(np.round(RGB * 65535.0), axis=0))
    if distinct < LUT_MIN_PATCHES:
        raise CalibError(
            f"too few patches for the lut model: {distinct} distinct patches, it needs at "
            f"least {LUT_MIN_PATCHES} (and {LUT_FEW_PATCHES} or more to be reliable); "
            "use a matrix model or measure more patches"
        )
    white = reference_white(RGB, XYZ) if white_XYZ_cd_m2 is None else np.asarray(white_XYZ_cd_m2)
    white = np.asarray(white, dtype=float)
    if white.shape != (3,) or not np.all(np.isfinite(white)) or np.any(white <= 0):
        raise CalibError(f"the white reading must have positive X, Y and Z, got {white.tolist()}")
    notes = []
    if distinct < LUT_FEW_PATCHES:
        notes.append(
            f"lut: fitted to only {distinct} distinct patches, so its CLUT correction is "
            f"loosely determined ({LUT_FEW_PATCHES} or more recommended)"
        )
    return RGB, XYZ, white, notes


def _fit_base(
    RGB: NDArray[np.float64],
    XYZ: NDArray[np.float64],
    white: NDArray[np.float64],
    base: str = "shaper",
    initial_parameters: ArrayLike | None = None,
) -> tuple[MatrixDisplayModel, NDArray[np.float64] | None, list[str]]:
    """Return the base's matrix-shaper, its interaction matrix (None: none), and its notes.

    The interaction terms are left out only where white and the secondaries measured are
    the sums of their primaries: on an additive display they would follow the noise of
    the few white readings (on ``ips`` they took a 159-patch plan from 0.147 to 0.184
    ΔE2000 against the truth). Without the patches to tell, the terms stay in. ``base``
    names the curves' family (a key of :data:`_BASES`); ``initial_parameters`` start
    the base's fit (see :func:`~calib.model.matrix.fit_matrix_gamma`).
    """
    if base not in _BASES:
        raise CalibError(f"unknown lut base {base!r}: choose one of {', '.join(_BASES)}")
    additive_fit, interaction_fit = _BASES[base]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FitWarning)
        if is_additive(RGB, XYZ, unknown=False):
            shaper = additive_fit(
                RGB, XYZ, white_XYZ_cd_m2=white, initial_parameters=initial_parameters
            )
            interaction = None
        else:
            shaper, interaction = interaction_fit(
                RGB, XYZ, white_XYZ_cd_m2=white, initial_parameters=initial_parameters
            )
    notes = [f"lut base: {w.message}" for w in caught if issubclass(w.category, FitWarning)]
    return shaper, interaction, notes


def _base_nodes(
    shaper: MatrixDisplayModel,
    interaction: NDArray[np.float64],
    grid_points: int,
    Y_w: float,
) -> NDArray[np.float64]:
    """Return the base, M·T + N·φ, at the CLUT's nodes (g³, 3), white Y = 1."""
    M = shaper.matrix_cd_m2 / Y_w
    black_share = np.array([float(getattr(c, "black_share", 0.0)) for c in shaper.curves])
    nodes = grid_nodes(grid_points)
    base_nodes = (black_share + (1.0 - black_share) * nodes) @ M.T
    base_nodes += interaction_terms(nodes) @ interaction.T
    return base_nodes


def _corrected(
    RGB: NDArray[np.float64],
    readings: NDArray[np.float64],
    white_n: NDArray[np.float64],
    curves: tuple[TabulatedCurve, ...],
    base_nodes: NDArray[np.float64],
    grid_points: int,
) -> tuple[Correction, NDArray[np.float64]]:
    """Return the CLUT correction fitted to the readings, and the corrected node values.

    ``readings`` and ``white_n`` are relative (white Y = 1), as are ``base_nodes`` and
    the node values returned (g³, 3).
    """
    a = np.stack([curve.evaluate(RGB[:, i]) for i, curve in enumerate(curves)], axis=-1)
    # The base as the table holds it: tetrahedral interpolation between the nodes.
    indices, node_weights = tetrahedral_weights(a, grid_points)
    base_readings = np.einsum("nk,nkc->nc", node_weights, base_nodes[indices])
    to_opponent = OPPONENT / white_n[None, :]
    residual = (readings - base_readings) @ to_opponent.T
    weight = Lab_slope(readings[:, 1])
    node_scale = 1.0 / Lab_slope(base_nodes[:, 1])
    node_scale /= node_scale.mean()
    correction = fit_correction(a, residual, weight, node_scale, base_nodes[:, 1], grid_points)
    return correction, base_nodes + correction.values @ np.linalg.inv(to_opponent).T


def fit_lut(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    grid_points: int = DEFAULT_GRID_POINTS,
    base: str = "shaper",
    initial_parameters: ArrayLike | None = None,
) -> LutDisplayModel:
    """Fit the non-additive ``lut`` model: a base with interaction terms plus a CLUT correction.

    Parameters
    ----------
    RGB, XYZ_cd_m2
        The readings: normalised code values (N, 3) in [0, 1] and XYZ (N, 3), cd/m².
    white_XYZ_cd_m2
        Reference white for the normalisation and the CIELAB weighting, cd/m²; the
        measured white (:func:`~calib.model.readings.reference_white`) by default.
    grid_points
        CLUT nodes per axis, 5 to 13 (the fit's unknowns are 3·g³).
    base, initial_parameters
        The base's curves, ``"shaper"`` or ``"para"`` (:func:`fit_lut_para`), and where
        its fit starts (an earlier fit's ``fit_parameters``; the readings by default).

    Returns
    -------
    LutDisplayModel
        The model, evaluated exactly as its profile's A2B0.

    Raises
    ------
    CalibError
        On malformed readings, fewer than :data:`LUT_MIN_PATCHES` distinct patches (the
        message starts "too few patches for the lut model"), a white without luminance,
        or a bad ``grid_points``.

    Warns
    -----
    FitWarning
        With fewer than :data:`LUT_FEW_PATCHES` distinct patches, when the matrix-shaper
        fit did not converge, when node values had to be clipped to what the PCS encodes,
        or when the luminance smoothing had to be raised to keep the model monotone.

    Examples
    --------
    >>> from drivers.sim import SimulatedDisplay
    >>> from calib.patches import make_patch_set
    >>> display = SimulatedDisplay("crosstalk")
    >>> RGB = np.vstack([np.eye(3), np.ones((1, 3)), np.zeros((1, 3)),
    ...                  make_patch_set("space-filling", 128)])
    >>> model = fit_lut(RGB, display.XYZ_cd_m2(RGB))
    >>> model.method, model.grid_points, round(float(model.white_XYZ_cd_m2[1]), 1)
    ('lut', 9, 114.1)
    """
    RGB, XYZ, white, notes = _check_inputs(RGB, XYZ_cd_m2, white_XYZ_cd_m2, grid_points)
    Y_w = float(white[1])
    shaper, interaction, base_notes = _fit_base(RGB, XYZ, white, base, initial_parameters)
    notes.extend(base_notes)
    terms = np.zeros((3, INTERACTION_TERM_COUNT)) if interaction is None else interaction
    curves = a_curves(shaper)
    base_nodes = _base_nodes(shaper, terms, grid_points, Y_w)
    correction, values = _corrected(RGB, XYZ / Y_w, white / Y_w, curves, base_nodes, grid_points)
    if correction.raised_for_monotony:
        notes.append("lut: luminance smoothing raised to keep the model monotone")
    encoded = encode_a2b(values, curves, grid_points)
    notes.extend([] if encoded.note is None else [encoded.note])
    for note in notes:
        warnings.warn(note, FitWarning, stacklevel=2)
    count = shaper.parameter_count + terms.size * (interaction is not None)
    return LutDisplayModel(
        a2b=encoded.a2b,
        chad=encoded.chad,
        white_luminance_cd_m2=float(encoded.white_Y * Y_w),
        shaper=shaper,
        smoothing=correction.smoothing,
        parameter_count=int(count) + round(correction.degrees_of_freedom),
        notes=tuple(notes),
        interaction=interaction,
        method="lut" if base == "shaper" else f"lut-{base}",
    )


def fit_lut_para(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    grid_points: int = DEFAULT_GRID_POINTS,
    initial_parameters: ArrayLike | None = None,
) -> LutDisplayModel:
    """Fit the ``lut-para`` model: :func:`fit_lut` on a base of linear-toe curves.

    Nine curve parameters instead of the shaper's 36, so a small chart of a panel whose
    channels follow the IEC 61966-2-1 shape determines the base; the CLUT correction
    takes up what the curves miss.
    """
    return fit_lut(
        RGB,
        XYZ_cd_m2,
        white_XYZ_cd_m2=white_XYZ_cd_m2,
        grid_points=grid_points,
        base="para",
        initial_parameters=initial_parameters,
    )
