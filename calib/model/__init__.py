"""Display models: the DisplayModel contract, a lazy registry of fitting methods, one dispatcher.

Importing this package is cheap (no numpy, scipy or colour): the registry names each
fitting function as ``"module:function"`` and :func:`fit_display_model` imports it on
first use, so the CLI can build its ``--model`` choices from :data:`MODEL_CHOICES` for
free. :class:`MatrixDisplayModel` and :class:`LutDisplayModel` are imported on first
access too.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any, Protocol, cast

from calib.errors import CalibError, FitWarning
from calib.model.base import DisplayModel
from drivers.base import resolve

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from calib.model.lut import LutDisplayModel
    from calib.model.matrix import MatrixDisplayModel

__all__ = [
    "DISPLAY_MODEL_METHODS",
    "MODEL_CHOICES",
    "DisplayModel",
    "FitFunction",
    "FitWarning",
    "LutDisplayModel",
    "MatrixDisplayModel",
    "fit_display_model",
    "fit_function",
]

#: Model name (as on the command line) → ``"module:function"`` that fits it, simplest
#: first (``auto`` tries them in this order; ``lut-para``, a ``lut`` whose base has nine
#: curve parameters where the ``lut``'s shapers have 36, before the ``lut``). Each
#: function takes ``(RGB, XYZ_cd_m2, *, white_XYZ_cd_m2=None, ...)`` and returns a
#: :class:`DisplayModel`.
DISPLAY_MODEL_METHODS: dict[str, str] = {
    "matrix-gamma": "calib.model.matrix:fit_matrix_gamma",
    "matrix-gog-shared": "calib.model.matrix:fit_matrix_gog_shared",
    "matrix-para-shared": "calib.model.matrix:fit_matrix_para_shared",
    "matrix-gog": "calib.model.matrix:fit_matrix_gog",
    "matrix-para": "calib.model.matrix:fit_matrix_para",
    "matrix-shaper": "calib.model.matrix:fit_matrix_shaper",
    "lut-para": "calib.model.lut:fit_lut_para",
    "lut": "calib.model.lut:fit_lut",
}

#: The ``--model`` choices: ``auto`` (chosen by cross-validation), then every method.
MODEL_CHOICES: tuple[str, ...] = ("auto", *DISPLAY_MODEL_METHODS)

#: Where the model classes live; imported on first access (see :func:`__getattr__`).
_CLASSES = {
    "LutDisplayModel": "calib.model.lut",
    "MatrixDisplayModel": "calib.model.matrix",
}


class FitFunction(Protocol):
    """A fitting function of :data:`DISPLAY_MODEL_METHODS`."""

    def __call__(
        self, RGB: ArrayLike, XYZ_cd_m2: ArrayLike, *, white_XYZ_cd_m2: ArrayLike | None = ...
    ) -> DisplayModel: ...


def fit_function(method: str) -> FitFunction:
    """Return the fitting function of ``method`` (importing its module).

    Raises
    ------
    CalibError
        For a name not in :data:`DISPLAY_MODEL_METHODS`, listing the valid ones.
    """
    try:
        target = DISPLAY_MODEL_METHODS[method]
    except (KeyError, TypeError):
        valid = ", ".join(DISPLAY_MODEL_METHODS)
        raise CalibError(f"unknown model {method!r}: choose one of {valid}") from None
    return cast(FitFunction, resolve(target))


def fit_display_model(
    RGB: ArrayLike, XYZ_cd_m2: ArrayLike, *, method: str = "matrix-shaper", **kwargs: Any
) -> DisplayModel:
    """Fit the display model ``method`` to readings: code values RGB (N, 3) in [0, 1], XYZ cd/m².

    ``method`` is a key of :data:`DISPLAY_MODEL_METHODS`; ``kwargs`` are its options, e.g.
    ``white_XYZ_cd_m2`` (the reference white, cd/m²; the measured white by default) or
    ``initial_parameters`` (an earlier fit's ``fit_parameters`` to start from, e.g. the
    fit to every patch for a cross-validation fold). An option the method does not take
    is a TypeError.

    Raises
    ------
    CalibError
        For an unknown ``method`` (listing the valid ones) or readings the method cannot
        fit.
    """
    return fit_function(method)(RGB, XYZ_cd_m2, **kwargs)


def __getattr__(name: str) -> Any:
    """Import :class:`MatrixDisplayModel` or :class:`LutDisplayModel` on first access."""
    if name in _CLASSES:
        return getattr(importlib.import_module(_CLASSES[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
