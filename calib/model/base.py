"""The contract every fitted display model meets: :class:`DisplayModel`.

The rest of :mod:`calib` (the fit, the report, the verification, the adaptive run and the
trade-off) uses a model only through these members, so a new model family needs only to
meet them and be named in :data:`calib.model.DISPLAY_MODEL_METHODS`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import ArrayLike, NDArray

    from profiles.icc.profile import ICCProfile

__all__ = ["DisplayModel", "PredictedWhiteBlack", "XYZPredictor"]


@runtime_checkable
class XYZPredictor(Protocol):
    """What scoring a model against readings needs: its predictions and its white.

    Met by every :class:`DisplayModel` and by a written profile read back
    (:class:`calib.verify.ProfileAsModel`).
    """

    @property
    def white_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted white (RGB = 1), (3,) cd/m²."""
        ...

    def XYZ_cd_m2(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Predict absolute XYZ (..., 3), cd/m², for normalised RGB (..., 3) in [0, 1]."""
        ...


@runtime_checkable
class DisplayModel(XYZPredictor, Protocol):
    """A fitted display model: normalised RGB to absolute XYZ, and its ICC profile.

    Met by :class:`~calib.model.matrix.MatrixDisplayModel` and
    :class:`~calib.model.lut.LutDisplayModel`. Arrays are ``(..., 3)``; RGB is normalised
    code values in [0, 1], XYZ is absolute, cd/m². Besides the members below, the
    :class:`XYZPredictor` ones: ``white_XYZ_cd_m2`` and ``XYZ_cd_m2(RGB)``.
    """

    @property
    def method(self) -> str:
        """Get the registry name of the model's family (``matrix-gog``, ``lut`` …)."""
        ...

    @property
    def parameter_count(self) -> int:
        """Get the number of fitted parameters (effective ones for a smoothed table)."""
        ...

    @property
    def notes(self) -> tuple[str, ...]:
        """Get what the fit warned about, one message each (the report lists them)."""
        ...

    @property
    def black_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted black (RGB = 0), (3,) cd/m²."""
        ...

    @property
    def matrix_cd_m2(self) -> NDArray[np.float64]:
        """Get the 3×3 whose column i is the XYZ (cd/m²) channel i adds at full drive."""
        ...

    def describe_curves(self) -> list[str]:
        """Return one line per channel (R, G, B) describing its tone curve."""
        ...

    def to_icc_profile(self, *, description: str, version: int = 4) -> ICCProfile:
        """Return the ICC display profile (``version`` 4 or 2) that evaluates this model."""
        ...


class PredictedWhiteBlack:
    """Give a model ``white_XYZ_cd_m2`` and ``black_XYZ_cd_m2`` from its ``XYZ_cd_m2`` (a mixin)."""

    def XYZ_cd_m2(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Predict absolute XYZ (..., 3), cd/m², for normalised RGB (..., 3) in [0, 1]."""
        raise NotImplementedError

    @property
    def white_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted white (RGB = 1), (3,) cd/m²."""
        return self.XYZ_cd_m2((1.0, 1.0, 1.0))

    @property
    def black_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the predicted black (RGB = 0), (3,) cd/m²."""
        return self.XYZ_cd_m2((0.0, 0.0, 0.0))
