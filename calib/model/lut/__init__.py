"""The ``lut`` display model: a matrix-shaper with interaction terms plus a smooth CLUT correction.

For displays whose channels do not add (a white sub-pixel, ABL, crosstalk):

1. :func:`~calib.model.matrix.fit_interaction_shaper` gives per-channel
   curves T, a matrix M and a 3×4 matrix N on the non-additive terms φ(a)
   (a white sub-pixel's min(a), and the pairwise products a_i·a_j), fitted
   jointly; where white and the secondaries are the sums of their primaries
   (within 3 %), :func:`~calib.model.matrix.fit_matrix_shaper` alone (N = 0).
   The curves, normalised to [0, 1], become the profile's A curves
   (tables that rise wherever the curves do, a 16-bit code an entry at
   least), so the CLUT is indexed by each channel's linear drive a.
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

One module per step: :mod:`~calib.model.lut.fit` (the readings, the base, the
whole fit), :mod:`~calib.model.lut.correction` (3),
:mod:`~calib.model.lut.encoding` (the A curves and 4),
:mod:`~calib.model.lut.inverse` (5), :mod:`~calib.model.lut.model` (the
fitted model and its profile), :mod:`~calib.model.lut.grid` (what they share).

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

from calib.model.lut.fit import (
    DEFAULT_GRID_POINTS,
    LUT_FEW_PATCHES,
    LUT_MIN_PATCHES,
    fit_lut,
    fit_lut_para,
)
from calib.model.lut.inverse import B2A_GRID_POINTS, inverse_lut
from calib.model.lut.model import LutDisplayModel

__all__ = [
    "B2A_GRID_POINTS",
    "DEFAULT_GRID_POINTS",
    "LUT_FEW_PATCHES",
    "LUT_MIN_PATCHES",
    "LutDisplayModel",
    "fit_lut",
    "fit_lut_para",
    "inverse_lut",
]
