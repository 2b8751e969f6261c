"""The numerical inverse of a LUT profile: in gamut exact, out of gamut on the cube's faces."""

from __future__ import annotations

import numpy as np

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast
from calib.gamut.mesh import cube_surface_mesh
from calib.verification.expected import ProfileColour
from tests.calib.test_verification_figures import _lut_profile


def _Lab(XYZ: np.ndarray) -> np.ndarray:
    return np.asarray(XYZ_to_Lab_fast(XYZ, np.asarray(D50_XYZ)))


def _XYZ(Lab: np.ndarray) -> np.ndarray:
    """CIE 15's CIELAB inverse, white D50 (the PCS)."""
    fy = (Lab[:, 0] + 16.0) / 116.0
    f = np.stack([fy + Lab[:, 1] / 500.0, fy, fy - Lab[:, 2] / 200.0], axis=1)
    linear = np.where(f > 6 / 29, f**3, 3 * (6 / 29) ** 2 * (f - 4 / 29))
    return linear * np.asarray(D50_XYZ)


def test_out_of_gamut_colours_settle_on_the_nearest_face_point() -> None:
    """Each colour outside lands on the cube's surface, as near (ΔE*ab) as a dense search."""
    colour = ProfileColour(_lut_profile())
    rng = np.random.default_rng(11)
    RGB = rng.random((400, 3))
    Lab = _Lab(colour.RGB_to_PCS(RGB))
    Lab[:, 1:] *= 1.6  # more chroma than the display has, at the same lightness and hue
    Lab[:, 0] = np.clip(Lab[:, 0], 20.0, 90.0)
    XYZ = _XYZ(Lab)
    found, outside = colour.PCS_to_RGB(XYZ, tries=1)
    far = outside
    assert far.sum() > 200
    on_face = np.any((found[far] <= 1e-9) | (found[far] >= 1 - 1e-9), axis=1)
    assert on_face.all()
    residual = np.linalg.norm(_Lab(colour.RGB_to_PCS(found[far])) - _Lab(XYZ[far]), axis=1)
    surface, _ = cube_surface_mesh(65)
    surface_Lab = _Lab(colour.RGB_to_PCS(surface))
    dense = np.array(
        [np.linalg.norm(surface_Lab - target, axis=1).min() for target in _Lab(XYZ[far])]
    )
    # the dense search's points are 1/64 apart: the solver finds its minimum or better
    assert np.all(residual <= dense + 1e-3)
    assert np.mean(residual < dense - 1e-3) > 0.5


def test_in_gamut_colours_come_back_to_a_millionth() -> None:
    colour = ProfileColour(_lut_profile())
    RGB = np.random.default_rng(12).random((2000, 3)) * 0.9 + 0.05
    XYZ = colour.RGB_to_PCS(RGB)
    found, outside = colour.PCS_to_RGB(XYZ)
    assert not outside.any()
    assert np.linalg.norm(_Lab(colour.RGB_to_PCS(found)) - _Lab(XYZ), axis=1).max() < 1e-5
    assert np.abs(found - RGB).max() < 1e-5
