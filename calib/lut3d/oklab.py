"""Oklab of the PCS: XYZ (D50, white Y = 1) adapted to D65 (Bradford), then Ottosson's Oklab."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["Oklab_to_PCS", "PCS_to_Oklab"]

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
