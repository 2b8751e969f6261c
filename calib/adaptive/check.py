"""Re-read a reading far from the current fit before it is kept (a glitch, an unsettled patch)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from calib.model.base import DisplayModel
from calib.verify import model_delta_E

__all__ = ["ReadingCheck"]


class ReadingCheck:
    """Flag a reading far from the current fit's prediction (a glitch, an unsettled patch).

    Far means a ΔE2000 above ``factor`` times the fit's 95th-percentile cross-validated
    error, and above ``floor_dE``: the fit's own error sets the scale, so an early, rough
    fit flags only gross errors.
    """

    def __init__(self, factor: float = 4.0, floor_dE: float = 2.0) -> None:
        self.factor = float(factor)
        self.floor_dE = float(floor_dE)
        self.model: DisplayModel | None = None
        self.white_XYZ_cd_m2: NDArray[np.float64] | None = None
        self.threshold_dE = math.inf

    def update(
        self, model: DisplayModel, white_XYZ_cd_m2: NDArray[np.float64], p95_dE: float
    ) -> None:
        """Use ``model`` from now on, with its cross-validated 95th percentile."""
        self.model = model
        self.white_XYZ_cd_m2 = np.asarray(white_XYZ_cd_m2, dtype=np.float64)
        self.threshold_dE = max(self.factor * float(p95_dE), self.floor_dE)

    def delta_E(self, RGB: NDArray[np.float64], XYZ_cd_m2: NDArray[np.float64]) -> float | None:
        """Return the reading's ΔE2000 from the prediction, or ``None`` before any fit."""
        if self.model is None or self.white_XYZ_cd_m2 is None:
            return None
        value = model_delta_E(
            self.model,
            np.reshape(RGB, (1, 3)),
            np.reshape(XYZ_cd_m2, (1, 3)),
            self.white_XYZ_cd_m2,
        )
        return float(value[0])

    def is_suspect(self, RGB: NDArray[np.float64], XYZ_cd_m2: NDArray[np.float64]) -> bool:
        """Return whether a reading should be re-read before it is kept."""
        value = self.delta_E(RGB, XYZ_cd_m2)
        return value is not None and (not math.isfinite(value) or value > self.threshold_dE)
