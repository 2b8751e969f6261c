"""The A2B0 with its Jacobian (lut_forward) and the Newton inverse built on it (lut_inverse)."""

from __future__ import annotations

import numpy as np
import pytest

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast
from calib.lut3d.gamut_map import (
    Oklab_to_PCS,
    PCS_to_Oklab,
    _largest_inside,
    _line_test,
    surface_table_boundary,
)
from calib.verification.expected import ProfileColour, reference_RGB_to_PCS
from calib.verification.lut_forward import DifferencedA2B, TetrahedralA2B, forward_of
from calib.verification.lut_inverse import Lab_and_jacobian, solve
from profiles.icc.clut import CLUT
from profiles.icc.curves import TabulatedCurve
from profiles.icc.lut import PCS_XYZ_SCALE, Lut16, LutAToB, XYZ_to_PCS_encoded
from profiles.icc.profile import ICCProfile


def _lut16(flat_codes: int = 0, nodes: int = 9) -> Lut16:
    """An mft2 of sRGB with crosstalk: 256-entry power input tables, 2-entry output ones.

    ``flat_codes`` input entries at the start are 0 (a flat stretch near black).
    """
    axis = np.linspace(0.0, 1.0, nodes)
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1)
    mixed = grid + 0.05 * grid[..., [1, 2, 0]] * grid
    XYZ = reference_RGB_to_PCS("rec709", np.clip(mixed / mixed.max(), 0.0, 1.0) ** (1 / 2.4))
    entries = np.linspace(0.0, 1.0, 256) ** 1.8
    entries[:flat_codes] = 0.0
    inputs = tuple(TabulatedCurve(tuple(entries * scale)) for scale in (1.0, 0.98, 1.0))
    outputs = (TabulatedCurve((0.0, 1.0)),) * 3
    return Lut16(inputs, CLUT(XYZ_to_PCS_encoded(XYZ)), outputs)


def _random_RGB(count: int, seed: int) -> np.ndarray:
    RGB = np.random.default_rng(seed).random((count, 3))
    RGB[: count // 10] = np.round(RGB[: count // 10] * 8) / 8  # on the CLUT's nodes
    RGB[count // 10 : count // 5, 1] = RGB[count // 10 : count // 5, 0]  # on a diagonal
    RGB[-20:-10], RGB[-10:] = 0.0, 1.0
    return RGB


def test_an_mft2_without_a_matrix_is_evaluated_as_the_tag_evaluates_itself() -> None:
    a2b = _lut16()
    forward = forward_of(a2b)
    assert isinstance(forward, TetrahedralA2B)
    RGB = _random_RGB(3000, 1)
    XYZ, _ = forward(np.ascontiguousarray(RGB.T))
    np.testing.assert_allclose(XYZ.T, a2b.evaluate(RGB) * PCS_XYZ_SCALE, rtol=0, atol=1e-14)


def test_its_jacobian_is_the_derivative() -> None:
    forward = forward_of(_lut16())
    RGB = np.ascontiguousarray(np.random.default_rng(2).uniform(0.01, 0.99, (2000, 3)).T)
    XYZ, jacobian = forward(RGB)
    h = 1e-9
    for channel in range(3):
        moved = RGB.copy()
        moved[channel] += h
        column = (forward(moved)[0] - XYZ) / h
        miss = np.max(np.abs(column - jacobian[:, channel]), axis=0)
        # a step of 1e-9 crosses into the next piece for a few points only
        assert np.mean(miss < 1e-5) > 0.99
        assert np.median(miss) < 1e-6
    assert np.abs(jacobian).max() > 0.5


def test_other_tags_are_differenced_and_both_give_the_same_jacobian() -> None:
    a2b = _lut16()
    RGB = np.ascontiguousarray(np.random.default_rng(3).uniform(0.05, 0.95, (500, 3)).T)
    exact = forward_of(a2b)(RGB)[1]
    differenced = DifferencedA2B(a2b)(RGB)[1]
    # a forward difference of 1e-4 crosses a piece's edge now and then
    assert np.median(np.abs(exact - differenced)) < 1e-8
    mAB = LutAToB(b_curves=(TabulatedCurve.identity(),) * 3)
    assert isinstance(forward_of(mAB), DifferencedA2B)


def test_Lab_and_its_jacobian_are_CIE_15s() -> None:
    """With ∂XYZ/∂RGB the identity, the Jacobian is ∂Lab/∂XYZ, dark colours included."""
    XYZ = np.random.default_rng(4).uniform(0.0, 1.0, (3, 300))
    XYZ[:, :30] *= 0.005  # under CIE 15's ε: the linear part
    identity = np.repeat(np.eye(3)[:, :, None], XYZ.shape[1], axis=2)
    Lab, jacobian = Lab_and_jacobian(XYZ, identity)
    white = np.asarray(D50_XYZ)
    np.testing.assert_allclose(Lab.T, XYZ_to_Lab_fast(XYZ.T, white), atol=1e-12)
    h = 1e-8
    for k in range(3):
        shifted = XYZ.copy()
        shifted[k] += h
        column = (XYZ_to_Lab_fast(shifted.T, white) - Lab.T).T / h
        np.testing.assert_allclose(jacobian[:, k], column, rtol=1e-5, atol=1e-3)


@pytest.mark.parametrize("flat_codes", [0, 2])
def test_the_inverse_of_an_mft2_comes_back_to_a_millionth(flat_codes: int) -> None:
    profile = ICCProfile(tags={"A2B0": _lut16(flat_codes)})
    colour = ProfileColour(profile)
    RGB = np.random.default_rng(5).uniform(0.05, 0.95, (3000, 3))
    XYZ = colour.RGB_to_PCS(RGB)
    back, outside = colour.PCS_to_RGB(XYZ)
    assert not outside.any()
    white = np.asarray(D50_XYZ)
    residual = np.linalg.norm(
        XYZ_to_Lab_fast(colour.RGB_to_PCS(back), white) - XYZ_to_Lab_fast(XYZ, white), axis=1
    )
    assert residual.max() < 1e-5
    assert np.abs(back - RGB).max() < 1e-5


def test_a_channel_on_a_flat_stretch_still_moves() -> None:
    """From a start where the blue table is flat (its column zero), blue is still found."""
    forward = forward_of(_lut16(flat_codes=2))
    RGB = np.array([[0.5, 0.5, 0.3], [0.2, 0.6, 0.1]])
    XYZ = forward(np.ascontiguousarray(RGB.T))[0].T
    start = RGB.copy()
    start[:, 2] = 0.002  # inside the first 2 of 256 entries: no slope at all
    assert not np.any(forward(np.ascontiguousarray(start.T))[1][:, 2])
    found, _ = solve(forward, XYZ, start)
    np.testing.assert_allclose(found, RGB, atol=1e-5)


def test_the_surface_tables_line_test_is_its_predicate_along_the_line() -> None:
    forward = forward_of(_lut16())
    inside = surface_table_boundary(lambda RGB: forward(np.ascontiguousarray(RGB.T))[0].T)
    rng = np.random.default_rng(6)
    Lab = PCS_to_Oklab(reference_RGB_to_PCS("display-p3", rng.random((4000, 3))))
    anchor_L = rng.uniform(0.2, 0.8, len(Lab))
    offset = Lab.copy()
    offset[:, 0] -= anchor_L
    anchor = np.zeros_like(Lab)
    anchor[:, 0] = anchor_L
    line = _line_test(inside, anchor_L, offset)
    for s in (0.0, 0.3, 0.6, 0.9, 1.0):
        steps = np.full(len(Lab), s)
        expected = inside(Oklab_to_PCS(anchor + s * offset))
        assert np.mean(line(steps) == expected) > 0.999  # float noise at the edge only
    assert 0.1 < np.mean(line(np.full(len(Lab), 0.9))) < 0.99


def test_an_mft2_with_a_matrix_gives_its_values_in_pieces() -> None:
    """A B2A0-like tag (XYZ in, a matrix first): :meth:`TetrahedralA2B.evaluate` as the tag."""
    a2b = _lut16()
    matrix = np.array([[1.6, -0.4, -0.1], [-0.5, 1.4, 0.05], [0.05, -0.2, 1.1]])
    tag = Lut16(a2b.input_tables, a2b.clut, a2b.output_tables, matrix)
    pieces = TetrahedralA2B(tag)
    values = _random_RGB(2000, 7)
    np.testing.assert_allclose(
        pieces.evaluate(np.ascontiguousarray(values.T)).T, tag.evaluate(values), atol=1e-14
    )
    assert not isinstance(forward_of(tag), TetrahedralA2B)  # no Jacobian through the matrix


def test_the_surface_tables_largest_chroma_at_a_colours_lightness_is_the_bisections() -> None:
    forward = forward_of(_lut16())
    inside = surface_table_boundary(lambda RGB: forward(np.ascontiguousarray(RGB.T))[0].T)
    Lab = PCS_to_Oklab(
        reference_RGB_to_PCS("display-p3", np.random.default_rng(8).random((3000, 3)))
    )
    low, high = np.zeros(len(Lab)), np.ones(len(Lab))
    exact = _largest_inside(Lab, inside, low, high)
    bisected = _largest_inside(Lab, lambda XYZ: inside(XYZ), low, high)  # no shortcut
    assert 0.1 < np.mean(exact < 1.0) < 0.99
    np.testing.assert_allclose(exact, bisected, atol=1e-8)


def test_the_surface_tables_crossing_toward_a_grey_is_the_bisections() -> None:
    forward = forward_of(_lut16())
    inside = surface_table_boundary(lambda RGB: forward(np.ascontiguousarray(RGB.T))[0].T)
    rng = np.random.default_rng(9)
    Lab = PCS_to_Oklab(reference_RGB_to_PCS("display-p3", rng.random((3000, 3))))
    low, high = np.zeros(len(Lab)), np.ones(len(Lab))
    for share in (0.25, 1.0):
        anchor_L = Lab[:, 0] + share * (0.5 - Lab[:, 0])
        exact = _largest_inside(Lab, inside, low, high, anchor_L)
        bisected = _largest_inside(Lab, lambda XYZ: inside(XYZ), low, high, anchor_L)
        assert 0.1 < np.mean(exact < 1.0) < 0.99
        np.testing.assert_allclose(exact, bisected, atol=1e-8)
        # just inside, as the bisection's points are (on the edge, rounding decides)
        point = exact[:, None] * Lab
        point[:, 0] += (1.0 - exact) * anchor_L
        found = exact > 0
        assert np.all(inside(Oklab_to_PCS(point[found])))


def test_out_of_gamut_colours_of_an_mft2_settle_on_the_nearest_face_point() -> None:
    """Outside colours land on the cube's faces, as near (ΔE*ab) as a dense search or nearer."""
    from calib.gamut.mesh import cube_surface_mesh

    colour = ProfileColour(ICCProfile(tags={"A2B0": _lut16()}))
    white = np.asarray(D50_XYZ)
    RGB = np.random.default_rng(10).random((300, 3))
    Lab = XYZ_to_Lab_fast(colour.RGB_to_PCS(RGB), white)
    Lab[:, 1:] *= 1.6
    Lab[:, 0] = np.clip(Lab[:, 0], 20.0, 90.0)
    fy = (Lab[:, 0] + 16.0) / 116.0
    f = np.stack([fy + Lab[:, 1] / 500.0, fy, fy - Lab[:, 2] / 200.0], axis=1)
    XYZ = np.where(f > 6 / 29, f**3, 3 * (6 / 29) ** 2 * (f - 4 / 29)) * white
    found, outside = colour.PCS_to_RGB(XYZ, tries=1)
    assert outside.sum() > 150
    far = outside
    assert np.all(np.any((found[far] <= 1e-9) | (found[far] >= 1 - 1e-9), axis=1))
    target = XYZ_to_Lab_fast(XYZ[far], white)
    residual = np.linalg.norm(
        XYZ_to_Lab_fast(colour.RGB_to_PCS(found[far]), white) - target, axis=1
    )
    surface = XYZ_to_Lab_fast(colour.RGB_to_PCS(cube_surface_mesh(65)[0]), white)
    dense = np.array([np.linalg.norm(surface - t, axis=1).min() for t in target])
    assert np.all(residual <= dense + 1e-3)
    assert np.mean(residual < dense - 1e-3) > 0.5
