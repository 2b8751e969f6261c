"""The fitted ``lut`` display model: exactly the A2B0 of its ICC profile."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast, delta_E2000
from calib.errors import CalibError
from calib.model.base import PredictedWhiteBlack
from calib.model.curves import ToneCurve
from calib.model.lut.inverse import inverse_lut
from calib.model.matrix import MatrixDisplayModel
from profiles.icc.lut import LutAToB, LutBToA, PCS_encoded_to_XYZ, XYZ_to_PCS_encoded

if TYPE_CHECKING:
    from profiles.icc.profile import ICCProfile

__all__ = ["LutDisplayModel"]


@dataclass(frozen=True, eq=False)
class LutDisplayModel(PredictedWhiteBlack):
    """A fitted ``lut`` display model: exactly the A2B0 of its ICC profile.

    So its predictions come in the PCS's 16-bit steps (white/32768), black's too.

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
    def curves(self) -> tuple[ToneCurve, ...]:
        """Get the input shaper's tone curves (R, G, B), which index the CLUT."""
        return self.shaper.curves

    @property
    def fit_parameters(self) -> NDArray[np.float64] | None:
        """Get the base's fit parameters, to start another fit of this model from."""
        return self.shaper.fit_parameters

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
        return delta_E2000(
            XYZ_to_Lab_fast(PCS, D50_XYZ), XYZ_to_Lab_fast(self.PCS_XYZ(back), D50_XYZ)
        )

    def to_icc_profile(self, *, description: str, version: int = 4) -> ICCProfile:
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
