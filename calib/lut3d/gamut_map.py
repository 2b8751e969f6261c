"""Gamut mapping of a video 3-D LUT, in Oklab, keeping each colour's hue.

Colours move on lines of constant Oklab hue h toward the neutral axis (a and b scaled
together), the lightness of an outside colour first brought into the display's
black..white range:

* ``clip``: a colour the display cannot show goes to the display's gamut boundary on the
  line to the neutral axis at its own lightness, or on the line to the neutral colours
  :data:`ANCHOR_SHARES` of the way toward the display's mid grey (negative shares: as far
  away from it, within black..white, for colours too light or too dark for the display at
  their hue, such as a WOLED's saturated blue), whichever boundary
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

from calib.lut3d.oklab import Oklab_to_PCS, PCS_to_Oklab
from calib.lut3d.surface_table import surface_table_boundary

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

#: Halvings before a line's crossing is sought on one straight piece of a surface table.
_BRACKET_STEPS = 10
_REST_STEPS = _BISECTION_STEPS - _BRACKET_STEPS

#: Colours bisected together (their arrays stay in the processor's cache).
_CHUNK = 8192

#: A colour this close to the neutral axis (Oklab chroma) is not moved along its line.
_NEUTRAL_C = 1e-7

#: Where ``clip`` also looks, on each colour's hue: toward the neutral colours this share of
#: the way from the colour's lightness to the display's mid grey (negative: away from it).
ANCHOR_SHARES = (-1.0, -0.5, -0.25, 0.25, 0.5, 1.0)

#: Weight of the hue difference against lightness and chroma when ``clip`` picks the nearer
#: of its two candidates (Oklab distance).
HUE_WEIGHT = 2.0

#: Linear channels this far outside their range still count as inside (s15Fixed16 noise).
_LINEAR_TOLERANCE = 1e-6

#: A predicate: which PCS XYZ colours (N, 3) lie inside a gamut.
Inside = Callable[[NDArray[np.float64]], NDArray[np.bool_]]


def linear_range_boundary(XYZ_to_linear: ArrayLike, low: ArrayLike, high: ArrayLike) -> Inside:
    """Return the predicate of a matrix gamut: linear = M·XYZ inside [low, high] per channel."""
    matrix = np.asarray(XYZ_to_linear, dtype=np.float64)
    low = np.asarray(low, dtype=np.float64) - _LINEAR_TOLERANCE
    high = np.asarray(high, dtype=np.float64) + _LINEAR_TOLERANCE

    def inside(XYZ: NDArray[np.float64]) -> NDArray[np.bool_]:
        linear = XYZ @ matrix.T
        return np.all((linear >= low) & (linear <= high), axis=-1)

    return inside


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
        crossing = getattr(test, "crossing", None)
        if crossing is None:
            found[chunk] = _bisect(test, low[chunk], high[chunk], _BISECTION_STEPS)[0]
            continue
        # a few halvings bring the bracket onto one straight piece of the limit: there
        # the crossing is exact; elsewhere the halvings go on
        below, above = _bisect(test, low[chunk], high[chunk], _BRACKET_STEPS)
        exact, straight = crossing(below, above)
        # just inside, as far as the full bisection would stop short of the edge: a
        # point on the edge itself is inside or not by rounding
        exact = np.maximum(below, exact - (above - below) * 2.0**-_REST_STEPS)
        straight &= test(exact)
        found[chunk[straight]] = exact[straight]
        rest = chunk[~straight]
        if len(rest):
            test = _line_test(inside, anchor_L[rest], offset[rest])
            found[rest] = _bisect(test, below[~straight], above[~straight], _REST_STEPS)[0]
    return found


def _bisect(
    test: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    below: NDArray[np.float64],
    above: NDArray[np.float64],
    steps: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the bracket [below, above] halved ``steps`` times toward ``test``'s edge."""
    for _ in range(steps):
        middle = 0.5 * (below + above)
        good = test(middle)
        below = np.where(good, middle, below)
        above = np.where(good, above, middle)
    return below, above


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
    neutral_L: tuple[float, float] = (0.0, 1.0),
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
        anchor_L = np.clip(Lab[move, 0] + share * (mid_L - Lab[move, 0]), *neutral_L)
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
        mapped[outside] = _clip(Lab[outside], display_inside, nearest, mid_L, neutral_L)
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
