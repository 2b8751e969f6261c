"""The ``lut`` display model: a matrix-shaper with interaction terms plus a smooth CLUT correction.

For displays whose channels do not add (a white sub-pixel, ABL, crosstalk):

1. :func:`~calib.model.matrix.fit_interaction_shaper` gives per-channel
   curves T, a matrix M and a 3×4 matrix N on the non-additive terms φ(a)
   (a white sub-pixel's min(a), and the pairwise products a_i·a_j), fitted
   jointly; where white and the secondaries are the sums of their primaries
   (within 3 %), :func:`~calib.model.matrix.fit_matrix_shaper` alone (N = 0).
   The curves, normalised to [0, 1], become the profile's A curves
   (4096-entry tables), so the CLUT is indexed by each channel's linear
   drive a.
2. The CLUT holds XYZ at the nodes of a g³ grid in a (g = 9 by default):
   this base, M·T + N·φ (the min term is reproduced exactly by tetrahedral
   interpolation, the products to within h²/4 of their coefficient), plus a
   correction fitted to the readings. The base does most of the work on
   sparse charts: on ``woled`` a 16-patch ``targen`` chart (10 colours)
   scores 0.66 ΔE2000 against the truth, where every matrix model is at 6-7.
3. The correction is regularised least squares: the error is weighted
   toward CIELAB (a perceptual weight per patch in an opponent space, see
   Notes), the penalty is the squared second differences of the correction
   along each grid axis, plus a small ridge that pulls it toward zero (that
   is, toward the base) where no patch says otherwise. The penalty
   weight is chosen per opponent component by exact leave-one-out
   cross-validation over a grid of 37 values, so a display the base
   describes gets the base back.
4. The model *is* the profile's ``A2B0``: node values quantised to 16 bits
   in the PCS (D50, white Y = 1, Bradford ``chad``) and evaluated with the
   same tables and the same interpolation.
5. ``B2A0`` (:func:`inverse_lut`) inverts it numerically on a 33³ grid laid
   along the display's own gamut: a matrix from PCS XYZ to the model's
   primaries, the inverse A curves, then a CLUT that is close to the
   identity for an additive display. Out of gamut it clips to the nearest
   colour shown, lightness first.

Notes
-----
Opponent space: o = (116 Y, 500 (X − Y), 200 (Y − Z)) on XYZ relative to the
white, so that for a neutral colour a CIELAB difference is f′(Y)·Δo with f
the CIELAB function. Each patch is weighted by f′(Y) of its reading; the
prior scale of the correction at a node is 1/f′(Y) of the base
there. This keeps the three components independent, and the whole fit is a
ridge regression solved once by an eigendecomposition, so every penalty
weight and its leave-one-out error come at no extra cost (well under a
second for 500 patches).

References
----------
ICC.1:2010 10.12, 10.13 (lutAToBType, lutBToAType); Wahba, *Spline Models
for Observational Data* (1990), ch. 4 (leave-one-out for linear smoothers).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.colorimetry import XYZ_to_Lab_fast, delta_E2000
from calib.errors import CalibError
from calib.model.checks import ADDITIVITY_TOLERANCE, mixing_errors
from calib.model.matrix import (
    INTERACTION_TERM_COUNT,
    FitWarning,
    MatrixDisplayModel,
    fit_interaction_shaper,
    fit_matrix_shaper,
    interaction_terms,
    reference_white,
)
from profiles.icc.curves import TabulatedCurve
from profiles.icc.lut import (
    CLUT,
    PCS_XYZ_SCALE,
    LutAToB,
    LutBToA,
    PCS_encoded_to_XYZ,
    XYZ_to_PCS_encoded,
    tetrahedral_weights,
)

__all__ = [
    "B2A_GRID_POINTS",
    "DEFAULT_GRID_POINTS",
    "LUT_FEW_PATCHES",
    "LUT_MIN_PATCHES",
    "LutDisplayModel",
    "fit_lut",
    "inverse_lut",
]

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
#: Nodes per axis of the B2A CLUT.
B2A_GRID_POINTS = 33

#: Weight of ΔL* against Δa*, Δb* when a B2A node is out of gamut: colours
#: darker than black go to black, brighter than white to white, and others
#: keep their lightness before their chroma.
_CLIP_LIGHTNESS_WEIGHT = 2.0
#: Node coordinates this far below zero (quantisation) do not widen the B2A basis.
_ENCLOSING_TOLERANCE = 2e-4
#: Candidate penalty weights, 10^-9 … 10^3 in thirds of a decade.
_SMOOTHING_WEIGHTS = np.logspace(-9.0, 3.0, 37)
#: Ridge weight relative to the curvature penalty (prior pull toward M·T).
_RIDGE = 1e-2
#: A fitted luminance may fall by at most this share of white from one node to
#: the next along an axis before the smoothing of the Y component is raised (a
#: display's ABL can lower it by about 2 %: the simulated WOLED does).
_MONOTONE_TOLERANCE = 0.05
#: Node values this far outside the PCS range (share of white) are clipped silently.
_CLIP_TOLERANCE = 1e-3
_A_CURVE_ENTRIES = 4096

#: PCS illuminant D50 (ICC.1:2010 7.2.16), white Y = 1.
_D50 = np.array([0.9642, 1.0, 0.8249])
#: CIELAB from XYZ relative to the white: rows L (less 16), a, b.
_OPPONENT = np.array([[0.0, 116.0, 0.0], [500.0, -500.0, 0.0], [0.0, 200.0, -200.0]])
_LAB_EPSILON = (6.0 / 29.0) ** 3


# -- small numerics -----------------------------------------------------------------


def _Lab_slope(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return f′(t) of the CIELAB function f, t = X/X_n (≥ 0)."""
    t = np.maximum(t, 0.0)
    return np.where(
        t > _LAB_EPSILON,
        np.cbrt(np.maximum(t, _LAB_EPSILON)) ** -2 / 3.0,
        1.0 / (3.0 * (6.0 / 29.0) ** 2),
    )


@functools.lru_cache(maxsize=4)
def _prior_root(grid_points: int) -> NDArray[np.float64]:
    """Return K with K·Kᵀ = R⁻¹, R the correction's penalty (per component).

    R = PᵀP / rows(P) + ridge · I, P the second differences along each axis of
    the g³ grid divided by the squared node spacing (second derivatives).
    """
    g = grid_points
    n = g**3
    index = np.arange(n).reshape(g, g, g)
    spacing = 1.0 / (g - 1)
    blocks = []
    for axis in range(3):
        moved = np.moveaxis(index, axis, 0)
        low, mid, high = moved[:-2].ravel(), moved[1:-1].ravel(), moved[2:].ravel()
        rows = np.arange(mid.size)
        block = np.zeros((mid.size, n))
        block[rows, low] += 1.0
        block[rows, mid] -= 2.0
        block[rows, high] += 1.0
        blocks.append(block / spacing**2)
    P = np.vstack(blocks)
    R = P.T @ P / len(P) + _RIDGE * np.eye(n)
    L = np.linalg.cholesky(R)
    root = np.linalg.solve(L.T, np.eye(n))  # L⁻ᵀ: R⁻¹ = L⁻ᵀ L⁻¹
    root.setflags(write=False)
    return root


def _grid_nodes(grid_points: int) -> NDArray[np.float64]:
    axis = np.linspace(0.0, 1.0, grid_points)
    return np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)


# -- the model ------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LutDisplayModel:
    """A fitted ``lut`` display model: exactly the A2B0 of its ICC profile.

    Attributes
    ----------
    method
        ``"lut"``.
    a2b
        Device RGB [0, 1] → PCS XYZ (normalised, D50, relative to the
        model's white), as written to the profile.
    chad
        3×3 Bradford matrix from the model's white (relative) to D50.
    white_luminance_cd_m2
        Luminance of the model's white (RGB = 1), cd/m².
    shaper
        The matrix-shaper part of the base (its interaction terms are in the
        table only); also the profile's matrix/TRC fallback.
    smoothing
        Penalty weights chosen for the opponent components (L, a, b).
    parameter_count
        The base's parameters (the shaper's and 12 interaction coefficients)
        plus the correction's effective degrees of
        freedom (trace of the smoother), rounded.
    notes
        What the fit warned about.
    interaction
        The base's 3×4 matrix on :func:`~calib.model.matrix.interaction_terms`
        (normalised XYZ, white Y = 1); ``None`` where the channels add and the
        base is the matrix-shaper alone.
    """

    a2b: LutAToB
    chad: NDArray[np.float64]
    white_luminance_cd_m2: float
    shaper: MatrixDisplayModel
    smoothing: tuple[float, float, float]
    parameter_count: int = 0
    notes: tuple[str, ...] = field(default_factory=tuple)
    interaction: NDArray[np.float64] | None = None
    method: str = "lut"

    @property
    def curves(self) -> tuple:
        """Get the input shaper's tone curves (R, G, B), which index the CLUT."""
        return self.shaper.curves

    @property
    def grid_points(self) -> int:
        """Get the number of CLUT nodes per axis."""
        assert self.a2b.clut is not None
        return self.a2b.clut.grid_points[0]

    def PCS_XYZ(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Return PCS XYZ (D50-adapted, model white Y = 1) of RGB (..., 3) in [0, 1]."""
        return PCS_encoded_to_XYZ(self.a2b.evaluate(np.asarray(RGB, dtype=float)))

    def XYZ_cd_m2(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Predict absolute XYZ (cd/m²) for normalised RGB (..., 3) in [0, 1]."""
        relative = self.PCS_XYZ(RGB) @ np.linalg.inv(self.chad).T
        return relative * self.white_luminance_cd_m2

    @property
    def white_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted white (RGB = 1), cd/m²."""
        return self.XYZ_cd_m2(np.ones(3))

    @property
    def black_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted black (RGB = 0), cd/m² (16-bit PCS: steps of white/32768)."""
        return self.XYZ_cd_m2(np.zeros(3))

    @property
    def matrix_cd_m2(self) -> NDArray[np.float64]:
        """Get the 3×3 whose column i is primary i's predicted XYZ minus black, cd/m²."""
        return (self.XYZ_cd_m2(np.eye(3)) - self.black_XYZ_cd_m2).T

    def describe_curves(self) -> list[str]:
        """Return one line per channel: its input shaper, then the CLUT."""
        g = self.grid_points
        terms = "" if self.interaction is None else "white sub-pixel and pairwise terms and "
        return [f"{text}; then {terms}a {g}³ CLUT" for text in self.shaper.describe_curves()]

    @functools.cached_property
    def b2a(self) -> LutBToA:
        """Get the inverse table (PCS → device), computed on first use (about a second)."""
        return inverse_lut(self)

    def round_trip_delta_E(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Return the inverse table's error on colours the display shows.

        Parameters
        ----------
        RGB
            Device values (N, 3) in [0, 1]; their colours are in gamut by
            construction.

        Returns
        -------
        ndarray
            (N,) ΔE2000 in PCS CIELAB (D50) of RGB → A2B → B2A → A2B against
            RGB → A2B.
        """
        PCS = self.PCS_XYZ(RGB)
        back = self.b2a.evaluate(XYZ_to_PCS_encoded(PCS))
        return delta_E2000(XYZ_to_Lab_fast(PCS, _D50), XYZ_to_Lab_fast(self.PCS_XYZ(back), _D50))

    def to_icc_profile(self, *, description: str, version: int = 4):
        """Return the ICC LUT profile of this model.

        Parameters
        ----------
        description
            Profile description (``desc``).
        version
            4 (``mAB``/``mBA``, written as 4.3) or 2 (``mft2``, written as 2.4).

        Returns
        -------
        profiles.icc.profile.ICCProfile
            ``A2B0``/``A2B1``: this model; ``B2A0``/``B2A1``: :attr:`b2a`; and
            the shaper's matrix/TRC tags, the colorants scaled to add up to
            this model's white, so colour managers without LUT support still
            work; ``wtpt``, ``chad``, ``lumi``, ``desc``, ``cprt``.
        """
        from profiles.icc.build import build_lut_display_profile

        white = self.white_XYZ_cd_m2
        Y_w = float(white[1])
        if not np.isfinite(Y_w) or Y_w <= 0:
            raise CalibError(f"the fitted white has no luminance ({Y_w:g} cd/m²)")
        M = self.shaper.matrix_cd_m2
        try:
            scale = np.linalg.solve(M, white)
        except np.linalg.LinAlgError:
            raise CalibError("the shaper's matrix is singular; no matrix/TRC fallback") from None
        colorants = M * np.where(scale > 0, scale, 1.0)
        return build_lut_display_profile(
            a2b=self.a2b,
            b2a=self.b2a,
            colorants_XYZ=colorants / Y_w,
            white_XYZ=white / Y_w,
            curves=[curve.to_icc() for curve in self.shaper.curves],
            luminance_cd_m2=Y_w,
            description=description,
            copyright="No copyright. Created with tristim.",
            version=version,
        )


# -- the fit --------------------------------------------------------------------------


def _check_readings(RGB: ArrayLike, XYZ_cd_m2: ArrayLike) -> tuple[NDArray, NDArray, int]:
    RGB = np.asarray(RGB, dtype=float)
    XYZ = np.asarray(XYZ_cd_m2, dtype=float)
    if RGB.ndim != 2 or RGB.shape[1] != 3 or XYZ.shape != RGB.shape:
        raise CalibError(
            f"readings must be (N, 3) RGB and XYZ arrays, got {RGB.shape} and {XYZ.shape}"
        )
    finite = np.all(np.isfinite(RGB), axis=1) & np.all(np.isfinite(XYZ), axis=1)
    if not np.all(finite):
        bad = int(np.flatnonzero(~finite)[0])
        raise CalibError(f"reading {bad + 1} is not a finite number (NaN or inf)")
    RGB = np.clip(RGB, 0.0, 1.0)
    distinct = len(np.unique(np.round(RGB * 65535.0), axis=0))
    if distinct < LUT_MIN_PATCHES:
        raise CalibError(
            f"too few patches for the lut model: {distinct} distinct patches, it needs at "
            f"least {LUT_MIN_PATCHES} (and {LUT_FEW_PATCHES} or more to be reliable); "
            "use a matrix model or measure more patches"
        )
    return RGB, XYZ, distinct


def _channels_add(RGB: NDArray[np.float64], XYZ: NDArray[np.float64]) -> bool:
    """Whether white and the secondaries measured are the sums of their primaries.

    Only then does the base leave out its interaction terms: on an additive display they
    would follow the noise of the few white readings (on ``ips`` they took a 159-patch
    plan from 0.147 to 0.184 ΔE2000 against the truth). Without the patches to tell, the
    terms stay in.
    """
    errors = mixing_errors(RGB, XYZ)
    return bool(errors) and max(errors.values()) <= ADDITIVITY_TOLERANCE


def _a_curves(shaper: MatrixDisplayModel) -> tuple[TabulatedCurve, ...]:
    """The shaper's curves normalised to run from 0 to 1: the profile's A curves."""
    x = np.linspace(0.0, 1.0, _A_CURVE_ENTRIES)
    curves = []
    for curve in shaper.curves:
        black = float(getattr(curve, "black_share", 0.0))
        shape = (curve.evaluate(x) - black) / (1.0 - black)
        curves.append(TabulatedCurve(np.clip(shape, 0.0, 1.0)))
    return tuple(curves)


@dataclass(frozen=True)
class _Correction:
    values: NDArray[np.float64]  # (n, 3) opponent-space correction at the nodes
    smoothing: tuple[float, float, float]
    degrees_of_freedom: float
    raised_for_monotony: bool


def _spectrum(
    design: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], Callable[[NDArray], NDArray]]:
    """Return U, s² and β(c) of the ridge regression on ``design`` (N × n).

    U (N × r) has orthonormal columns spanning the fits, s² the squared
    singular values; the ridge solution for penalty weight μ is
    ``β((Uᵀy) / (s² + μ))``. Computed from the eigenvectors of the smaller Gram
    matrix, which is much cheaper than an SVD for these shapes.
    """
    count, size = design.shape
    if count <= size:
        s2, U = np.linalg.eigh(design @ design.T)
        s2 = np.maximum(s2, 0.0)
        return U, s2, lambda c: design.T @ (U @ c)
    s2, V = np.linalg.eigh(design.T @ design)
    keep = s2 > 1e-12 * max(float(s2.max()), 1e-300)
    s2, V = s2[keep], V[:, keep]
    s = np.sqrt(s2)
    U = (design @ V) / s
    return U, s2, lambda c: V @ (s * c)


def _fit_correction(
    a: NDArray[np.float64],
    residual: NDArray[np.float64],
    weight: NDArray[np.float64],
    node_scale: NDArray[np.float64],
    base_Y: NDArray[np.float64],
    grid_points: int,
) -> _Correction:
    """Ridge-regress the opponent residuals on the grid; pick each weight by leave-one-out.

    ``a`` (N, 3) CLUT inputs of the patches; ``residual`` (N, 3) reading minus
    base in opponent units; ``weight`` (N,) the perceptual weight
    f′(Y); ``node_scale`` (n,) the prior scale of the correction per node;
    ``base_Y`` (n,) the base luminance at the nodes (white = 1).
    """
    count = len(a)
    indices, weights = tetrahedral_weights(a, grid_points)
    root = _prior_root(grid_points)
    design_weights = weights * node_scale[indices] * weight[:, None]
    design = np.zeros((count, root.shape[1]))
    for k in range(indices.shape[1]):
        design += design_weights[:, k, None] * root[indices[:, k]]
    target = weight[:, None] * residual
    U, s2, beta_of = _spectrum(design)
    projected = U.T @ target
    U2 = U**2

    def shrink(smoothing: float) -> NDArray[np.float64]:
        return s2 / (s2 + count * smoothing)

    chosen = []
    for component in range(3):
        scores = []
        for smoothing in _SMOOTHING_WEIGHTS:
            f = shrink(smoothing)
            fitted = U @ (f * projected[:, component])
            leverage = np.minimum(U2 @ f, 1.0 - 1e-9)
            held_out = (target[:, component] - fitted) / (1.0 - leverage)
            scores.append(float(np.mean(held_out**2)))
        chosen.append(int(np.argmin(scores)))

    def solve(component: int, choice: int) -> NDArray[np.float64]:
        coefficients = projected[:, component] / (s2 + count * _SMOOTHING_WEIGHTS[choice])
        return node_scale * (root @ beta_of(coefficients))

    values = np.column_stack([solve(k, chosen[k]) for k in range(3)])
    raised = False
    g = grid_points
    while True:
        Y = (base_Y + values[:, 0] / 116.0).reshape(g, g, g)
        drop = min(float(np.diff(Y, axis=axis).min()) for axis in range(3))
        if drop >= -_MONOTONE_TOLERANCE or chosen[0] == len(_SMOOTHING_WEIGHTS) - 1:
            break
        chosen[0] += 1
        raised = True
        values[:, 0] = solve(0, chosen[0])
    dof = float(sum(np.sum(shrink(_SMOOTHING_WEIGHTS[c])) for c in chosen))
    smoothing = tuple(float(_SMOOTHING_WEIGHTS[c]) for c in chosen)
    return _Correction(values, smoothing, dof, raised)  # type: ignore[arg-type]


def fit_lut(
    RGB: ArrayLike,
    XYZ_cd_m2: ArrayLike,
    *,
    white_XYZ_cd_m2: ArrayLike | None = None,
    grid_points: int = DEFAULT_GRID_POINTS,
) -> LutDisplayModel:
    """Fit the non-additive ``lut`` model: a base with interaction terms plus a CLUT correction.

    Parameters
    ----------
    RGB
        Normalised code values (N, 3) in [0, 1].
    XYZ_cd_m2
        Readings (N, 3), cd/m².
    white_XYZ_cd_m2
        Reference white for the normalisation and the CIELAB weighting, cd/m²;
        the measured white (:func:`~calib.model.matrix.reference_white`) by
        default.
    grid_points
        CLUT nodes per axis, 5 to 13 (the fit's unknowns are 3·g³).

    Returns
    -------
    LutDisplayModel
        The model, evaluated exactly as its profile's A2B0.

    Raises
    ------
    CalibError
        On malformed readings, fewer than :data:`LUT_MIN_PATCHES` distinct
        patches (the message starts "too few patches for the lut model"), a
        white without luminance, or a bad ``grid_points``.

    Warns
    -----
    FitWarning
        With fewer than :data:`LUT_FEW_PATCHES` distinct patches, when the
        matrix-shaper fit did not converge, when node values had to be
        clipped to what the PCS encodes, or when the luminance smoothing had
        to be raised to keep the model monotone.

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
    if not isinstance(grid_points, int | np.integer) or not 5 <= grid_points <= 13:
        raise CalibError(f"grid_points must be an integer from 5 to 13, got {grid_points!r}")
    RGB, XYZ, distinct = _check_readings(RGB, XYZ_cd_m2)
    white = reference_white(RGB, XYZ) if white_XYZ_cd_m2 is None else np.asarray(white_XYZ_cd_m2)
    white = np.asarray(white, dtype=float)
    Y_w = float(white[1])
    if white.shape != (3,) or not np.all(np.isfinite(white)) or np.any(white <= 0):
        raise CalibError(f"the white reading must have positive X, Y and Z, got {white.tolist()}")
    notes: list[str] = []
    if distinct < LUT_FEW_PATCHES:
        notes.append(
            f"lut: fitted to only {distinct} distinct patches, so its CLUT correction is "
            f"loosely determined ({LUT_FEW_PATCHES} or more recommended)"
        )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FitWarning)
        additive = _channels_add(RGB, XYZ)
        if additive:
            shaper = fit_matrix_shaper(RGB, XYZ, white_XYZ_cd_m2=white)
            interaction = np.zeros((3, INTERACTION_TERM_COUNT))
        else:
            shaper, interaction = fit_interaction_shaper(RGB, XYZ, white_XYZ_cd_m2=white)
    notes.extend(f"lut base: {w.message}" for w in caught if issubclass(w.category, FitWarning))

    white_n = white / Y_w
    readings = XYZ / Y_w
    a_curves = _a_curves(shaper)
    a = np.stack([curve.evaluate(RGB[:, i]) for i, curve in enumerate(a_curves)], axis=-1)
    M = shaper.matrix_cd_m2 / Y_w
    black_share = np.array([float(getattr(c, "black_share", 0.0)) for c in shaper.curves])
    nodes = _grid_nodes(grid_points)
    base_nodes = (black_share + (1.0 - black_share) * nodes) @ M.T
    base_nodes += interaction_terms(nodes) @ interaction.T
    # The base as the table holds it: tetrahedral interpolation between the nodes.
    indices, node_weights = tetrahedral_weights(a, grid_points)
    base_readings = np.einsum("nk,nkc->nc", node_weights, base_nodes[indices])
    to_opponent = _OPPONENT / white_n[None, :]
    residual = (readings - base_readings) @ to_opponent.T
    weight = _Lab_slope(readings[:, 1])
    node_scale = 1.0 / _Lab_slope(base_nodes[:, 1])
    node_scale /= node_scale.mean()
    correction = _fit_correction(a, residual, weight, node_scale, base_nodes[:, 1], grid_points)
    if correction.raised_for_monotony:
        notes.append("lut: luminance smoothing raised to keep the model monotone")
    values = base_nodes + correction.values @ np.linalg.inv(to_opponent).T

    model_white = values[-1]
    if not model_white[1] > 0:
        raise CalibError(f"lut: the fitted white has no luminance (Y = {model_white[1]:g})")
    from profiles.icc.build import matrix_chad_Bradford

    chad = matrix_chad_Bradford(model_white / model_white[1])
    PCS = values @ chad.T / model_white[1]
    beyond = np.maximum(-PCS, PCS - PCS_XYZ_SCALE).max(axis=1)
    clipped = int(np.sum(beyond > _CLIP_TOLERANCE))
    if clipped:
        notes.append(
            f"lut: {clipped} CLUT nodes clipped to the PCS XYZ range [0, 2), by up to "
            f"{beyond.max():.2g} of white"
        )
    table = XYZ_to_PCS_encoded(PCS).reshape(grid_points, grid_points, grid_points, 3)
    identity = (TabulatedCurve.identity(),) * 3
    a2b = LutAToB(identity, None, None, CLUT(table, precision=2), a_curves)
    for note in notes:
        warnings.warn(note, FitWarning, stacklevel=2)
    return LutDisplayModel(
        a2b=a2b,
        chad=chad,
        white_luminance_cd_m2=float(model_white[1] * Y_w),
        shaper=shaper,
        smoothing=correction.smoothing,
        parameter_count=int(
            shaper.parameter_count
            + (0 if additive else interaction.size)
            + round(correction.degrees_of_freedom)
        ),
        notes=tuple(notes),
        interaction=None if additive else interaction,
    )


# -- the inverse ----------------------------------------------------------------------


def _enclosing_mix(coordinates: NDArray[np.float64], tolerance: float) -> float:
    """Return δ ≤ 0.5 so that (1 − δ)·b + δ·Σb ≥ −tolerance for every row b."""
    total = coordinates.sum(axis=1, keepdims=True)
    negative = coordinates < -tolerance
    if not np.any(negative):
        return 0.0
    room = np.broadcast_to(total, coordinates.shape) - coordinates
    if np.any(negative & (room <= 0)):
        return 0.5
    with np.errstate(divide="ignore", invalid="ignore"):
        needed = np.where(negative, (-coordinates - tolerance) / room, 0.0)
    return float(min(0.5, 1.05 * needed.max()))


def _Lab_and_slope(
    table: NDArray[np.float64], grid_points: int, drive: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return PCS CIELAB of CLUT inputs (N, 3) and its Jacobian (N, 3, 3) in the inputs.

    L* is multiplied by :data:`_CLIP_LIGHTNESS_WEIGHT` (the inversion's metric).

    The CLUT is linear on each tetrahedron, and each edge of the path from its
    first vertex steps along one axis, so the slope along that axis is the
    difference of the two vertices over the node spacing.
    """
    indices, weights = tetrahedral_weights(drive, grid_points)
    vertices = table[indices] * PCS_XYZ_SCALE  # (N, 4, 3) PCS XYZ
    XYZ = np.einsum("nk,nkc->nc", weights, vertices)
    slope_XYZ = np.zeros((len(drive), 3, 3))
    axis_of_stride = {grid_points * grid_points: 0, grid_points: 1, 1: 2}
    for k in range(3):
        stride = indices[:, k + 1] - indices[:, k]
        edge = (vertices[:, k + 1] - vertices[:, k]) * (grid_points - 1)
        for value, axis in axis_of_stride.items():
            chosen = stride == value
            slope_XYZ[chosen, :, axis] = edge[chosen]
    f_slope = _Lab_slope(XYZ / _D50) / _D50  # d f(X/Xn) / dX
    weights_Lab = np.array([_CLIP_LIGHTNESS_WEIGHT, 1.0, 1.0])
    d_Lab_d_XYZ = (weights_Lab[:, None] * _OPPONENT)[None, :, :] * f_slope[:, None, :]
    return XYZ_to_Lab_fast(XYZ, _D50) * weights_Lab, d_Lab_d_XYZ @ slope_XYZ


def _invert(
    model: LutDisplayModel, Lab_target: NDArray[np.float64], guess_RGB: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Device RGB in [0, 1]³ whose PCS CIELAB is nearest each target, (N, 3).

    Nearest in ΔE76 with L* weighted by :data:`_CLIP_LIGHTNESS_WEIGHT`: exact in
    gamut; out of gamut it keeps lightness first.

    Solved by damped Gauss-Newton for the CLUT input (each channel's linear
    drive, where the model is piecewise linear and its slope never vanishes),
    from the better of ``guess_RGB`` and the nearest of 17³ device samples;
    then mapped back through the inverse A curves.
    """
    from scipy.spatial import cKDTree

    clut = model.a2b.clut
    a_curves = model.a2b.a_curves
    assert clut is not None and a_curves is not None
    g = clut.grid_points[0]
    table = clut.table.reshape(-1, 3)

    def to_drive(RGB: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.stack([c.evaluate(RGB[:, i]) for i, c in enumerate(a_curves)], axis=-1)

    Lab_target = Lab_target * np.array([_CLIP_LIGHTNESS_WEIGHT, 1.0, 1.0])
    seeds = to_drive(_grid_nodes(17))
    seeds_Lab, _ = _Lab_and_slope(table, g, seeds)
    distance, nearest = cKDTree(seeds_Lab).query(Lab_target)
    drive = to_drive(guess_RGB)
    Lab, jacobian = _Lab_and_slope(table, g, drive)
    use_seed = distance < np.linalg.norm(Lab - Lab_target, axis=1)
    drive[use_seed] = seeds[nearest[use_seed]]
    Lab[use_seed], jacobian[use_seed] = _Lab_and_slope(table, g, drive[use_seed])
    error = Lab - Lab_target
    cost = np.sum(error**2, axis=1)
    damping = np.full(len(drive), 1e-4)
    active = np.ones(len(drive), dtype=bool)
    for _ in range(25):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        J, r = jacobian[idx], error[idx]
        JtJ = np.einsum("nij,nik->njk", J, J)
        gradient = np.einsum("nij,ni->nj", J, r)
        diagonal = np.einsum("nii->ni", JtJ)
        system = JtJ + (damping[idx, None] * diagonal + 1e-12)[:, :, None] * np.eye(3)
        delta = -np.linalg.solve(system, gradient[:, :, None])[:, :, 0]
        candidate = np.clip(drive[idx] + delta, 0.0, 1.0)
        new_Lab, new_jacobian = _Lab_and_slope(table, g, candidate)
        new_error = new_Lab - Lab_target[idx]
        new_cost = np.sum(new_error**2, axis=1)
        better = new_cost < cost[idx]
        gain = cost[idx] - new_cost
        moved = np.max(np.abs(candidate - drive[idx]), axis=1)
        accepted = idx[better]
        drive[accepted] = candidate[better]
        error[accepted] = new_error[better]
        jacobian[accepted] = new_jacobian[better]
        cost[accepted] = new_cost[better]
        damping[idx] = np.where(better, damping[idx] / 4.0, damping[idx] * 4.0)
        stalled = better & ((gain <= 1e-9 * (1.0 + cost[idx])) | (moved < 1e-9))
        done = (cost[idx] < 1e-10) | stalled | (damping[idx] > 1e6)
        active[idx[done]] = False
    return np.stack([c.evaluate_inverse(drive[:, i]) for i, c in enumerate(a_curves)], axis=-1)


def inverse_lut(model: LutDisplayModel, grid_points: int = B2A_GRID_POINTS) -> LutBToA:
    """Return the B2A table of a ``lut`` model: PCS XYZ → device RGB.

    Parameters
    ----------
    model
        The fitted model.
    grid_points
        Nodes per axis of the inverse CLUT.

    Returns
    -------
    LutBToA
        Identity B curves; a matrix (no offset) from PCS XYZ to the shaper's
        linear RGB, its primaries widened just enough that every A2B node
        has non-negative coordinates and scaled so they end at 1; M curves,
        the inverse A curves, so the CLUT input is close to the device RGB;
        the CLUT, holding at each node the device RGB whose colour is nearest
        in CIELAB (ΔE76 with ΔL* counted twice): the exact inverse in gamut,
        out of gamut the closest colour the display shows, lightness first
        (below black: black; above white: white); identity A curves.

    Notes
    -----
    The grid is aligned with the display's gamut, so nearly every node is
    in gamut and, for an additive display, the CLUT is nearly the identity.
    Each node is inverted by damped Gauss-Newton, started from the node itself
    or the nearest of 17³ device samples, within [0, 1]³. Matrix output outside [0, 1] is clipped,
    a per-channel clip in linear RGB, before the CLUT's own.
    """
    assert model.a2b.clut is not None and model.a2b.a_curves is not None
    g = model.grid_points
    nodes_PCS = PCS_encoded_to_XYZ(model.a2b.clut.table.reshape(-1, 3))
    black = nodes_PCS[0]
    corners = nodes_PCS[[(g - 1) * g * g, (g - 1) * g, g - 1]]
    primaries = (corners - black).T
    if not np.isfinite(np.linalg.cond(primaries)) or np.linalg.cond(primaries) > 1e8:
        raise CalibError("lut: the model's primaries are not independent; no inverse table")
    to_basis = np.linalg.inv(primaries)
    relative = (nodes_PCS - black) @ to_basis.T
    black_coordinates = black @ to_basis.T
    mix = max(
        _enclosing_mix(relative, _ENCLOSING_TOLERANCE),
        _enclosing_mix(black_coordinates[None, :], 0.0),
    )
    widen = (1.0 - mix) * np.eye(3) + mix * np.ones((3, 3))
    top = np.max(nodes_PCS @ to_basis.T @ widen.T, axis=0)
    top = np.where(top > 1e-6, top, 1.0)
    matrix = np.diag(1.0 / top) @ widen @ to_basis * PCS_XYZ_SCALE
    identity = (TabulatedCurve.identity(),) * 3
    stages = LutBToA(identity, np.column_stack([matrix, np.zeros(3)]), identity, None, None)
    assert stages.matrix is not None
    black_level = np.clip(XYZ_to_PCS_encoded(black) @ stages.matrix[:, :3].T, 0.0, 0.999)
    ramp = np.linspace(0.0, 1.0, _A_CURVE_ENTRIES)
    m_curves = tuple(
        TabulatedCurve(curve.evaluate_inverse(np.clip((ramp - k) / (1.0 - k), 0.0, 1.0)))
        for curve, k in zip(model.a2b.a_curves, black_level, strict=True)
    )
    u = _grid_nodes(grid_points)
    linear = np.stack([c.evaluate_inverse(u[:, i]) for i, c in enumerate(m_curves)], axis=-1)
    encoded = linear @ np.linalg.inv(stages.matrix[:, :3]).T
    RGB = _invert(model, XYZ_to_Lab_fast(PCS_encoded_to_XYZ(encoded), _D50), u)
    table = RGB.reshape(grid_points, grid_points, grid_points, 3)
    return LutBToA(identity, stages.matrix, m_curves, CLUT(table, precision=2), identity)
