"""The CIELAB function ``f``, its derivative and its inverse (CIE 15:2018 8.2.1).

The volume integrals need ``f`` piece by piece (cube root above ε, the linear
toe below) and its derivative, which :mod:`calib.colorimetry` does not give;
the break point, the toe's slope and the PCS white come from there.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import _EPSILON, _KAPPA_SLOPE

__all__ = ["EPSILON", "LAB_JACOBIAN", "f", "f_inverse", "f_prime"]

#: ``(6/29)³``: ``f`` is the cube root above, the linear toe below.
EPSILON = _EPSILON
#: ``|det ∂(L, a, b)/∂(fx, fy, fz)|``.
LAB_JACOBIAN = 116.0 * 500.0 * 200.0

_DELTA = 6.0 / 29.0


def f(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return CIELAB ``f(t)``: cube root above ε, the linear toe below."""
    return np.where(t > _EPSILON, np.cbrt(np.maximum(t, _EPSILON)), t * _KAPPA_SLOPE + 4.0 / 29.0)


def f_prime(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return ``df/dt``."""
    cube_root = np.cbrt(np.maximum(t, _EPSILON))
    return np.where(t > _EPSILON, 1.0 / (3.0 * cube_root * cube_root), _KAPPA_SLOPE)


def f_inverse(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return ``t`` with ``f(t) = s``."""
    return np.where(s > _DELTA, s**3, (s - 4.0 / 29.0) / _KAPPA_SLOPE)
