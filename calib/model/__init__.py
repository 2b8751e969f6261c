"""Display models: a registry of fitting methods and one dispatcher."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from calib.errors import CalibError
from calib.model.lut import LutDisplayModel, fit_lut
from calib.model.matrix import (
    FitWarning,
    MatrixDisplayModel,
    fit_matrix_gamma,
    fit_matrix_gog,
    fit_matrix_gog_shared,
    fit_matrix_shaper,
)

__all__ = [
    "DISPLAY_MODEL_METHODS",
    "FitWarning",
    "LutDisplayModel",
    "MatrixDisplayModel",
    "fit_display_model",
]

#: name → fitting function, simplest first. The CLI's --model choices come from here.
DISPLAY_MODEL_METHODS: dict[str, Callable[..., Any]] = {
    "matrix-gamma": fit_matrix_gamma,
    "matrix-gog-shared": fit_matrix_gog_shared,
    "matrix-gog": fit_matrix_gog,
    "matrix-shaper": fit_matrix_shaper,
    "lut": fit_lut,
}


def fit_display_model(RGB, XYZ_cd_m2, *, method: str = "matrix-shaper", **kwargs):
    """Fit the display model ``method`` to readings (RGB in [0, 1], XYZ in cd/m²)."""
    if method not in DISPLAY_MODEL_METHODS:
        valid = ", ".join(DISPLAY_MODEL_METHODS)
        raise CalibError(f"unknown model {method!r}: choose one of {valid}")
    return DISPLAY_MODEL_METHODS[method](RGB, XYZ_cd_m2, **kwargs)
