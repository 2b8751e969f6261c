"""Gamut mapping of a video 3-D LUT, in Oklab, keeping each colour's hue.

Colours move on lines of constant Oklab hue h toward the neutral axis (a and b scaled
together), the lightness of an outside colour first brought into the display's
black..white range:

* ``clip``: a colour the display cannot show goes to the display's gamut boundary on the
  line to the neutral axis at its own lightness, or on the line to the neutral colours
  :data:`ANCHOR_SHARES` of the way toward the display's mid grey, whichever boundary
  point is nearest to it in ΔE2000; where the display's own per-channel clip (its
  inverse's clip of linear RGB to the cube) is nearer still (in ΔE2000, and in Oklab with
  hue differences weighted by :data:`HUE_WEIGHT`), that is taken. Colours inside are
  untouched.
* ``compress``: on each line at constant lightness, the chroma C from ``knee``·Cd to the
  source's boundary Cs is compressed onto knee·Cd..Cd (Cd the display's boundary) by
  f(d) = d / (1 + (d/ℓ)^p)^(1/p) with d = C − knee·Cd (slope 1 at the knee, Cs onto
  Cd); below the knee, and wherever the display's boundary is beyond the source's,
  colours are untouched.

The boundaries are predicates on PCS XYZ (D50): exact linear-range tests for matrix/TRC
profiles and sources, a chroma-maximum table over (L, h) built from the RGB cube's
surface for LUT profiles. Oklab is computed from the PCS adapted to D65 (Bradford).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ANCHOR_SHARES",
    "COMPRESS_KNEE",
    "GAMUT_METHODS",
    "HUE_WEIGHT",
    "Inside",
    "Oklab_to_PCS",
    "PCS_to_Oklab",
    "linear_range_boundary",
    "map_gamut",
    "surface_table_boundary",
]

#: ``--gamut`` methods.
GAMUT_METHODS = ("clip", "compress")

#: Share of the display's boundary chroma below which ``compress`` leaves colours as they are.
COMPRESS_KNEE = 0.8

#: Exponent p of the compression curve (larger: closer to a clip above the knee).
_COMPRESS_POWER = 2.0

#: Bisection steps along a line (chroma found to 2^-30 of the bracket).
_BISECTION_STEPS = 30

#: Colours bisected together (their arrays stay in the processor's cache).
_CHUNK = 8192

#: A colour this close to the neutral axis (Oklab chroma) is not moved along its line.
_NEUTRAL_C = 1e-7

#: Where ``clip`` also looks, on each colour's hue: toward the neutral colours this share of
#: the way from the colour's lightness to the display's mid grey.
ANCHOR_SHARES = (0.25, 0.5, 1.0)

#: Weight of the hue difference against lightness and chroma when ``clip`` picks the nearer
#: of its two candidates (Oklab distance).
HUE_WEIGHT = 2.0

#: Linear channels this far outside their range still count as inside (s15Fixed16 noise).
_LINEAR_TOLERANCE = 1e-6

#: A predicate: which PCS XYZ colours (N, 3) lie inside a gamut.
Inside = Callable[[NDArray[np.float64]], NDArray[np.bool_]]


#: Oklab's XYZ (D65) → LMS and LMS' → Lab matrices (Ottosson 2020, as colour-science's
#: ``colour.models.oklab`` has them; tested equal).
_OKLAB_XYZ_TO_LMS = (
    (0.8189330101, 0.3618667424, -0.1288597137),
    (0.0329845436, 0.9293118715, 0.0361456387),
    (0.0482003018, 0.2643662691, 0.6338517070),
)
_OKLAB_LMS_TO_LAB = (
    (0.2104542553, 0.7936177850, -0.0040720468),
    (1.9779984951, -2.4285922050, 0.4505937099),
    (0.0259040371, 0.7827717662, -0.8086757660),
)

#: CIE D65, xy (the CIE 1931 observer's, as colour-science's ``CCS_ILLUMINANTS``).
_D65_xy = (0.3127, 0.3290)


def _matrices() -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    from calib.colorimetry import D50_XYZ
    from profiles.icc.build import matrix_adaptation_Bradford

    x, y = _D65_xy
    D65 = np.array([x / y, 1.0, (1.0 - x - y) / y])
    adapt = matrix_adaptation_Bradford(np.asarray(D50_XYZ), D65)
    to_LMS = np.asarray(np.asarray(_OKLAB_XYZ_TO_LMS) @ adapt, dtype=np.float64)
    inverse = np.asarray(np.linalg.inv(to_LMS), dtype=np.float64)
    return to_LMS, inverse, np.asarray(_OKLAB_LMS_TO_LAB, dtype=np.float64)


_PCS_TO_LMS, _LMS_TO_PCS, _LMS_TO_LAB = _matrices()
_LAB_TO_LMS = np.linalg.inv(_LMS_TO_LAB)


def PCS_to_Oklab(XYZ: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return Oklab (L 0..1 for black..white) of PCS XYZ (..., 3), D50, white Y = 1.

    >>> [round(abs(float(v)), 3) for v in PCS_to_Oklab(np.array([0.9642, 1.0, 0.8249]))]
    [1.0, 0.0, 0.0]
    """
    return np.cbrt(XYZ @ _PCS_TO_LMS.T) @ _LMS_TO_LAB.T


def Oklab_to_PCS(Lab: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return PCS XYZ (..., 3) of Oklab; the inverse of :func:`PCS_to_Oklab`."""
    return ((Lab @ _LAB_TO_LMS.T) ** 3) @ _LMS_TO_PCS.T


def linear_range_boundary(XYZ_to_linear: ArrayLike, low: ArrayLike, high: ArrayLike) -> Inside:
    """Return the predicate of a matrix gamut: linear = M·XYZ inside [low, high] per channel."""
    matrix = np.asarray(XYZ_to_linear, dtype=np.float64)
    low = np.asarray(low, dtype=np.float64) - _LINEAR_TOLERANCE
    high = np.asarray(high, dtype=np.float64) + _LINEAR_TOLERANCE

    def inside(XYZ: NDArray[np.float64]) -> NDArray[np.bool_]:
        linear = XYZ @ matrix.T
        return np.all((linear >= low) & (linear <= high), axis=-1)

    return inside


class _SurfaceTable:
    """The gamut predicate of :func:`surface_table_boundary` (Oklab chroma under a table).

    Called on PCS XYZ as any :data:`Inside`; :meth:`line` tests points along lines of
    constant hue through the neutral axis for :func:`_largest_inside`, with what stays
    the same along a line (its hue's place in the table, its chroma per unit) worked out
    once instead of at every bisection step.
    """

    def __init__(self, table: NDArray[np.float64], L_low: float, L_high: float) -> None:
        self.table = table
        self.L_low, self.L_high = L_low, L_high
        L_bins = table.shape[0]
        self.L_centres = L_low + (np.arange(L_bins) + 0.5) * (L_high - L_low) / L_bins

    def __call__(self, XYZ: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Return which PCS XYZ colours (..., 3) lie inside."""
        return self.inside_Oklab(PCS_to_Oklab(XYZ))

    def inside_Oklab(self, lab: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Return which Oklab colours (..., 3) lie inside."""
        return self._inside(
            lab[..., 0], lab[..., 1], lab[..., 2], np.hypot(lab[..., 1], lab[..., 2])
        )

    def _hue(
        self, a: NDArray[np.float64], b: NDArray[np.float64]
    ) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
        h_bins = self.table.shape[1]
        hue = np.mod(np.arctan2(b, a), 2 * np.pi) / (2 * np.pi) * h_bins
        j0 = np.floor(hue - 0.5).astype(int)
        t = hue - 0.5 - j0
        return np.mod(j0, h_bins), np.mod(j0 + 1, h_bins), t

    def _limit(
        self,
        L: NDArray[np.float64],
        j0: NDArray[np.intp],
        j1: NDArray[np.intp],
        t: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        L_bins, h_bins = self.table.shape
        rows = np.interp(L, self.L_centres, np.arange(L_bins, dtype=np.float64))
        i0 = np.clip(np.floor(rows).astype(int), 0, L_bins - 2)
        u = np.clip(rows - i0, 0.0, 1.0)
        flat = self.table.ravel()
        below, above = i0 * h_bins, (i0 + 1) * h_bins
        return (1 - u) * ((1 - t) * flat[below + j0] + t * flat[below + j1]) + u * (
            (1 - t) * flat[above + j0] + t * flat[above + j1]
        )

    def _inside(
        self,
        L: NDArray[np.float64],
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        chroma: NDArray[np.float64],
    ) -> NDArray[np.bool_]:
        limit = self._limit(L, *self._hue(a, b))
        in_L = (L >= self.L_low - 1e-9) & (L <= self.L_high + 1e-9)
        return in_L & (chroma <= limit + 1e-9)

    def line(
        self, anchor_L: NDArray[np.float64], offset: NDArray[np.float64]
    ) -> Callable[[NDArray[np.float64]], NDArray[np.bool_]]:
        """Return the test of the points anchor + s·offset (anchor neutral at ``anchor_L``)."""
        j0, j1, t = self._hue(offset[:, 1], offset[:, 2])
        C = np.hypot(offset[:, 1], offset[:, 2])
        L_offset = offset[:, 0]

        def test(s: NDArray[np.float64]) -> NDArray[np.bool_]:
            L = anchor_L + s * L_offset
            in_L = (L >= self.L_low - 1e-9) & (L <= self.L_high + 1e-9)
            return in_L & (s * C <= self._limit(L, j0, j1, t) + 1e-9)

        return test

    def largest_at_own_lightness(
        self, Lab: NDArray[np.float64], low: NDArray[np.float64], high: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Return the largest s in [low, high] with (L, s·a, s·b) inside, else ``low``.

        At a colour's own lightness the table's limit does not move with s: s is the
        limit over the chroma, exactly (what bisection finds to 2^-30).
        """
        L, C = Lab[:, 0], np.hypot(Lab[:, 1], Lab[:, 2])
        limit = self._limit(L, *self._hue(Lab[:, 1], Lab[:, 2])) + 1e-9
        in_L = (L >= self.L_low - 1e-9) & (L <= self.L_high + 1e-9)
        with np.errstate(divide="ignore"):
            s = np.where(C > 0, limit / np.where(C > 0, C, 1.0), np.inf)
        return np.where(in_L, np.clip(s, low, high), low)


def surface_table_boundary(
    RGB_to_PCS: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    points_per_edge: int = 65,
    L_bins: int = 96,
    h_bins: int = 180,
) -> Inside:
    """Return an approximate gamut predicate: Oklab chroma under the surface's maximum.

    The RGB cube's surface (``points_per_edge`` a side) is taken through ``RGB_to_PCS``;
    the most chroma found in each (L, h) bin is the boundary there, interpolated
    bilinearly (hue wraps round). Lightness outside the surface's range is outside.
    """
    from calib.gamut.mesh import cube_surface_mesh

    RGB, _ = cube_surface_mesh(points_per_edge)
    Lab = PCS_to_Oklab(RGB_to_PCS(RGB))
    L_low, L_high = float(Lab[:, 0].min()), float(Lab[:, 0].max())
    C = np.hypot(Lab[:, 1], Lab[:, 2])
    h = np.mod(np.arctan2(Lab[:, 2], Lab[:, 1]), 2 * np.pi)
    i = np.clip(((Lab[:, 0] - L_low) / (L_high - L_low) * L_bins).astype(int), 0, L_bins - 1)
    j = np.clip((h / (2 * np.pi) * h_bins).astype(int), 0, h_bins - 1)
    table = np.zeros((L_bins, h_bins))
    np.maximum.at(table, (i, j), C)
    for column in range(h_bins):  # bins no surface point fell in: interpolated along L
        filled = table[:, column] > 0
        if 0 < filled.sum() < L_bins:
            rows = np.arange(L_bins)
            table[:, column] = np.interp(rows, rows[filled], table[filled, column])
    return _SurfaceTable(table, L_low, L_high)


def _line_test(
    inside: Inside, anchor_L: NDArray[np.float64], offset: NDArray[np.float64]
) -> Callable[[NDArray[np.float64]], NDArray[np.bool_]]:
    """Return the test of the points anchor + s·offset, the anchor neutral at ``anchor_L``."""
    line = getattr(inside, "line", None)
    if line is not None:
        return cast(Callable[[NDArray[np.float64]], NDArray[np.bool_]], line(anchor_L, offset))
    anchor = np.zeros_like(offset)
    anchor[:, 0] = anchor_L

    def test(s: NDArray[np.float64]) -> NDArray[np.bool_]:
        return inside(Oklab_to_PCS(anchor + s[:, None] * offset))

    return test


def _largest_inside(
    Lab: NDArray[np.float64],
    inside: Inside,
    low: NDArray[np.float64],
    high: NDArray[np.float64],
    anchor_L: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Return, per colour, the largest s in [low, high] with its point at s inside.

    The point at s is anchor + s·(Lab − anchor), the anchor the neutral colour at
    ``anchor_L`` (by default the colour's own lightness: s scales the chroma alone).
    Bisection (the gamuts are star-shaped about the neutral axis along these lines);
    ``low`` is returned where even it is outside.
    """
    direct = getattr(inside, "largest_at_own_lightness", None)
    if anchor_L is None and direct is not None:
        return cast(NDArray[np.float64], direct(Lab, low, high))
    anchor_L = Lab[:, 0].copy() if anchor_L is None else np.asarray(anchor_L, dtype=np.float64)
    offset = Lab.copy()
    offset[:, 0] -= anchor_L
    high_inside = _line_test(inside, anchor_L, offset)(high)
    found = np.where(high_inside, high, low)
    todo = ~high_inside
    rows = np.flatnonzero(todo)
    for start in range(0, len(rows), _CHUNK):  # a chunk's arrays stay in the cache
        chunk = rows[start : start + _CHUNK]
        test = _line_test(inside, anchor_L[chunk], offset[chunk])
        below, above = low[chunk], high[chunk]
        for _ in range(_BISECTION_STEPS):
            middle = 0.5 * (below + above)
            good = test(middle)
            below = np.where(good, middle, below)
            above = np.where(good, above, middle)
        found[chunk] = below
    return found


def _compress_chroma(
    C: NDArray[np.float64], display_C: NDArray[np.float64], source_C: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Return the compressed chroma (see the module notes); C where nothing is compressed."""
    knee = COMPRESS_KNEE * display_C
    range_in = source_C - knee
    range_out = display_C - knee
    squeeze = (C > knee) & (range_in > range_out * (1 + 1e-9)) & (range_out > 0)
    p = _COMPRESS_POWER
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(squeeze, range_in / np.where(squeeze, range_out, 1.0), 2.0)
        scale = range_in / (ratio**p - 1.0) ** (1.0 / p)
        d = np.maximum(C - knee, 0.0)
        compressed = knee + d / (1.0 + (d / scale) ** p) ** (1.0 / p)
    return np.where(squeeze, np.minimum(compressed, display_C), C)


def _weighted_distance(
    Lab_1: NDArray[np.float64], Lab_2: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Oklab distance with the hue difference weighted by :data:`HUE_WEIGHT`."""
    C_1, C_2 = np.hypot(Lab_1[:, 1], Lab_1[:, 2]), np.hypot(Lab_2[:, 1], Lab_2[:, 2])
    ab2 = np.sum((Lab_1[:, 1:] - Lab_2[:, 1:]) ** 2, axis=1)
    H2 = np.maximum(ab2 - (C_1 - C_2) ** 2, 0.0)
    return np.sqrt((Lab_1[:, 0] - Lab_2[:, 0]) ** 2 + (C_1 - C_2) ** 2 + HUE_WEIGHT**2 * H2)


def _CIELAB(Lab: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the CIELAB (PCS, D50) of Oklab colours."""
    from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast

    return np.asarray(XYZ_to_Lab_fast(Oklab_to_PCS(Lab), np.asarray(D50_XYZ)), dtype=np.float64)


def _delta_E2000(Lab_1: NDArray[np.float64], CIELAB_2: NDArray[np.float64]) -> NDArray[np.float64]:
    """ΔE2000 between Oklab colours and CIELAB ones (PCS, D50; the targets, worked out once)."""
    from calib.colorimetry import delta_E2000

    return np.asarray(delta_E2000(_CIELAB(Lab_1), CIELAB_2), dtype=np.float64)


def _inside_Oklab(inside: Inside, Lab: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Return which Oklab colours ``inside`` holds (on Oklab itself where it can)."""
    direct = getattr(inside, "inside_Oklab", None)
    if direct is not None:
        return cast(NDArray[np.bool_], direct(Lab))
    return inside(Oklab_to_PCS(Lab))


def _clip(
    Lab: NDArray[np.float64],
    display_inside: Inside,
    nearest: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None,
    mid_L: float,
) -> NDArray[np.float64]:
    """Return the PCS XYZ of outside colours (Oklab, lightness clamped) clipped."""
    from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast, delta_E2000

    target = _CIELAB(Lab)
    move = np.hypot(Lab[:, 1], Lab[:, 2]) > _NEUTRAL_C
    zeros, ones = np.zeros(move.sum()), np.ones(move.sum())
    s = _largest_inside(Lab[move], display_inside, zeros, ones)
    best = Lab.copy()
    best[move, 1:] *= s[:, None]
    best_dE = _delta_E2000(best, target)
    # the same hue toward greys darker or lighter on the way to the display's mid grey:
    # lightness traded for chroma where the constant-lightness line finds little
    for share in ANCHOR_SHARES:
        anchor_L = Lab[move, 0] + share * (mid_L - Lab[move, 0])
        t = _largest_inside(Lab[move], display_inside, zeros, ones, anchor_L)
        candidate = Lab.copy()
        candidate[move] = t[:, None] * Lab[move]
        candidate[move, 0] += (1.0 - t) * anchor_L
        dE = _delta_E2000(candidate, target)
        better = (dE < best_dE) & _inside_Oklab(display_inside, candidate)
        best[better], best_dE[better] = candidate[better], dE[better]
    mapped = Oklab_to_PCS(best)
    if nearest is not None:
        candidates = nearest(Oklab_to_PCS(Lab))
        candidates_dE = delta_E2000(XYZ_to_Lab_fast(candidates, np.asarray(D50_XYZ)), target)
        nearer = (candidates_dE < best_dE) & (
            _weighted_distance(PCS_to_Oklab(candidates), Lab) < _weighted_distance(best, Lab)
        )
        mapped[nearer] = candidates[nearer]
    return mapped


def map_gamut(
    XYZ: NDArray[np.float64],
    display_inside: Inside,
    method: str,
    *,
    source_inside: Inside | None = None,
    neutral_L: tuple[float, float] = (0.0, 1.0),
    nearest: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Return PCS XYZ (N, 3) mapped into the display gamut, and which were outside it.

    ``neutral_L`` is the Oklab lightness of the display's black and white (where the
    lightness of an outside colour is clamped to); ``source_inside`` (``compress`` only)
    tests the source gamut in the same PCS; ``nearest`` (``clip`` only) gives the
    displayable colour the display's inverse clips a colour to, taken where it is nearer.
    """
    XYZ = np.asarray(XYZ, dtype=np.float64).reshape(-1, 3)
    outside = ~display_inside(XYZ)
    Lab = PCS_to_Oklab(XYZ)
    Lab[outside, 0] = np.clip(Lab[outside, 0], *neutral_L)
    mapped = XYZ.copy()  # what is not moved stays exactly as it was
    if method == "clip":
        mid_L = 0.5 * (neutral_L[0] + neutral_L[1])
        mapped[outside] = _clip(Lab[outside], display_inside, nearest, mid_L)
    elif method == "compress":
        if source_inside is None:
            raise ValueError("compress needs the source gamut")
        chroma = np.hypot(Lab[:, 1], Lab[:, 2])
        move = chroma > _NEUTRAL_C
        points = Lab[move]
        ones = np.ones(len(points))
        source_s = _largest_inside(points, source_inside, ones, 4.0 * ones)
        display_s = _largest_inside(points, display_inside, 0.0 * ones, source_s)
        C = chroma[move]
        new_C = _compress_chroma(C, display_s * C, source_s * C)
        Lab[move, 1:] *= (new_C / C)[:, None]
        changed = outside.copy()
        changed[np.flatnonzero(move)[new_C != C]] = True
        mapped[changed] = Oklab_to_PCS(Lab[changed])
    else:
        raise ValueError(f"unknown gamut method {method!r}: {', '.join(GAMUT_METHODS)}")
    return mapped, outside
