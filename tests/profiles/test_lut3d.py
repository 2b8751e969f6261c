"""3-D LUT files: the table, round trips per format and size, independent readers."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from profiles.errors import FileFormatError
from profiles.lut3d import (
    LUT3D,
    LUT_FORMATS,
    MAX_LUT3D_SIZE,
    LUT3DError,
    identity_table,
    read_lut3d,
    write_lut3d,
)
from profiles.lut3d.cube import format_cube, parse_cube

RNG_SEED = 20261222


def random_lut(size: int, seed: int = RNG_SEED) -> LUT3D:
    return LUT3D(np.random.default_rng(seed).random((size, size, size, 3)), title="random")


def test_identity_table_is_indexed_red_first() -> None:
    table = identity_table(5)
    assert table.shape == (5, 5, 5, 3)
    assert table[4, 0, 0].tolist() == [1.0, 0.0, 0.0]
    assert table[0, 4, 0].tolist() == [0.0, 1.0, 0.0]
    assert table[1, 2, 3].tolist() == [0.25, 0.5, 0.75]


def test_luts_compare_by_value() -> None:
    assert random_lut(3) == random_lut(3)
    assert random_lut(3) != random_lut(3, seed=2)
    assert LUT3D(identity_table(3)) != LUT3D(identity_table(3), title="other")
    assert random_lut(3) != "not a LUT"


def test_lut_is_read_only_and_validated() -> None:
    lut = random_lut(3)
    with pytest.raises(ValueError):
        lut.table[0, 0, 0, 0] = 2.0
    with pytest.raises(LUT3DError, match=r"not \(N, N, N, 3\)"):
        LUT3D(np.zeros((3, 3, 4, 3)))
    with pytest.raises(LUT3DError, match="over the maximum 129"):
        LUT3D(np.zeros((130, 130, 130, 3), dtype=np.float32))
    with pytest.raises(LUT3DError, match="under the minimum 2"):
        LUT3D(np.zeros((1, 1, 1, 3)))
    bad = identity_table(3)
    bad[1, 2, 0, 1] = np.nan
    with pytest.raises(LUT3DError, match=r"table\[1, 2, 0\] is not finite"):
        LUT3D(bad)
    with pytest.raises(LUT3DError, match="not below"):
        LUT3D(identity_table(3), domain_min=(0, 0, 1), domain_max=(1, 1, 1))
    assert issubclass(LUT3DError, FileFormatError)


@pytest.mark.parametrize("size", [17, 33, 65])
def test_cube_round_trip(tmp_path: Path, size: int) -> None:
    lut = LUT3D(
        np.random.default_rng(size).uniform(-0.1, 1.1, (size, size, size, 3)),
        title="round trip",
        domain_min=(0.0, -0.5, 0.0),
        domain_max=(1.0, 1.5, 2.0),
        comments=("made by the test", "second line"),
    )
    path = tmp_path / "x.cube"
    write_lut3d(path, lut)
    back = read_lut3d(path)
    assert back.size == size
    np.testing.assert_allclose(back.table, lut.table, rtol=0, atol=0.5e-7 + 1e-12)
    assert (back.title, back.domain_min, back.domain_max) == (
        lut.title,
        lut.domain_min,
        lut.domain_max,
    )
    assert back.comments == lut.comments


def test_cube_layout_red_fastest(tmp_path: Path) -> None:
    lut = LUT3D(identity_table(2))
    lines = format_cube(lut).splitlines()
    data = [line for line in lines if line[0].isdigit()]
    assert data[:3] == [
        "0.0000000 0.0000000 0.0000000",
        "1.0000000 0.0000000 0.0000000",
        "0.0000000 1.0000000 0.0000000",
    ]
    assert data[4] == "0.0000000 0.0000000 1.0000000"
    assert "LUT_3D_SIZE 2" in lines


def test_cube_read_by_colour_science(tmp_path: Path) -> None:
    colour = pytest.importorskip("colour")
    lut = random_lut(17)
    path = tmp_path / "r.cube"
    write_lut3d(path, lut)
    theirs = colour.io.read_LUT(str(path))
    assert isinstance(theirs, colour.LUT3D)
    assert theirs.size == 17
    np.testing.assert_allclose(theirs.table, lut.table, atol=0.5e-7 + 1e-12)
    np.testing.assert_array_equal(theirs.domain, [[0, 0, 0], [1, 1, 1]])
    assert theirs.name == "random"
    RGB = np.random.default_rng(3).random((100, 3))
    np.testing.assert_allclose(theirs.apply(RGB), lut.apply(RGB), atol=1e-6)


def test_cube_written_by_colour_science_is_read(tmp_path: Path) -> None:
    colour = pytest.importorskip("colour")
    table = np.random.default_rng(5).random((9, 9, 9, 3))
    path = tmp_path / "theirs.cube"
    colour.io.write_LUT(colour.LUT3D(table, name="theirs"), str(path))
    ours = read_lut3d(path)
    np.testing.assert_allclose(ours.table, table, atol=1e-7)
    assert ours.title == "theirs"


def test_65_write_and_read_is_quick(tmp_path: Path) -> None:
    lut = random_lut(65)
    path = tmp_path / "big.cube"
    start = time.perf_counter()
    write_lut3d(path, lut)
    read_lut3d(path)
    assert time.perf_counter() - start < 10.0


def test_registry_has_cube() -> None:
    cube = LUT_FORMATS["cube"]
    assert cube.extensions == (".cube",) and cube.bit_depths == () and cube.sizes is None
    assert MAX_LUT3D_SIZE == 129


def test_write_refuses_bits_for_cube(tmp_path: Path) -> None:
    with pytest.raises(LUT3DError, match=r"x\.cube: cube stores floats"):
        write_lut3d(tmp_path / "x.cube", random_lut(2), bits=12)
    assert not (tmp_path / "x.cube").exists()


def test_write_needs_a_known_format(tmp_path: Path) -> None:
    with pytest.raises(LUT3DError, match=r"x\.lut: no 3-D LUT format has this extension"):
        write_lut3d(tmp_path / "x.lut", random_lut(2))
    with pytest.raises(LUT3DError, match="unknown 3-D LUT format 'png'"):
        write_lut3d(tmp_path / "x.cube", random_lut(2), format="png")


# -- apply(): trilinear and tetrahedral ------------------------------------------------


@pytest.mark.parametrize("method", ["trilinear", "tetrahedral"])
def test_apply_identity_is_exact_everywhere(method: str) -> None:
    lut = LUT3D(identity_table(5))
    RGB = np.random.default_rng(1).random((7, 11, 3))
    out = lut.apply(RGB, method=method)
    assert out.shape == (7, 11, 3)
    np.testing.assert_allclose(out, RGB, atol=1e-12)


@pytest.mark.parametrize("method", ["trilinear", "tetrahedral"])
def test_apply_returns_the_table_at_grid_points(method: str) -> None:
    lut = random_lut(9)
    index = np.random.default_rng(2).integers(0, 9, (200, 3))
    out = lut.apply(index / 8.0, method=method)
    np.testing.assert_array_equal(out, lut.table[index[:, 0], index[:, 1], index[:, 2]])


def _kasson(corners: dict[str, np.ndarray], fr: float, fg: float, fb: float) -> np.ndarray:
    """The six tetrahedra written out case by case (Kasson et al. 1995, table 1)."""
    c = corners
    if fr >= fg >= fb:
        return (1 - fr) * c["000"] + (fr - fg) * c["100"] + (fg - fb) * c["110"] + fb * c["111"]
    if fr >= fb >= fg:
        return (1 - fr) * c["000"] + (fr - fb) * c["100"] + (fb - fg) * c["101"] + fg * c["111"]
    if fb >= fr >= fg:
        return (1 - fb) * c["000"] + (fb - fr) * c["001"] + (fr - fg) * c["101"] + fg * c["111"]
    if fg >= fr >= fb:
        return (1 - fg) * c["000"] + (fg - fr) * c["010"] + (fr - fb) * c["110"] + fb * c["111"]
    if fg >= fb >= fr:
        return (1 - fg) * c["000"] + (fg - fb) * c["010"] + (fb - fr) * c["011"] + fr * c["111"]
    return (1 - fb) * c["000"] + (fb - fg) * c["001"] + (fg - fr) * c["011"] + fr * c["111"]


def test_tetrahedral_matches_the_case_by_case_formula_off_grid() -> None:
    lut = random_lut(4, seed=7)
    rng = np.random.default_rng(8)
    points = rng.random((300, 3))
    out = lut.apply(points, method="tetrahedral")
    for point, value in zip(points, out):
        grid = point * 3
        low = np.minimum(np.floor(grid).astype(int), 2)
        fr, fg, fb = grid - low
        corners = {
            f"{i}{j}{k}": lut.table[low[0] + i, low[1] + j, low[2] + k]
            for i in (0, 1)
            for j in (0, 1)
            for k in (0, 1)
        }
        np.testing.assert_allclose(value, _kasson(corners, fr, fg, fb), atol=1e-12)


def test_trilinear_matches_the_product_formula_off_grid() -> None:
    lut = random_lut(2, seed=9)
    fr, fg, fb = 0.2, 0.7, 0.45
    expected = sum(
        (fr if i else 1 - fr) * (fg if j else 1 - fg) * (fb if k else 1 - fb) * lut.table[i, j, k]
        for i in (0, 1)
        for j in (0, 1)
        for k in (0, 1)
    )
    np.testing.assert_allclose(lut.apply([fr, fg, fb]), expected, atol=1e-12)


@pytest.mark.parametrize(
    ("method", "theirs"),
    [
        ("trilinear", "table_interpolation_trilinear"),
        ("tetrahedral", "table_interpolation_tetrahedral"),
    ],
)
def test_apply_agrees_with_colour_science(method: str, theirs: str) -> None:
    import colour.algebra

    lut = random_lut(17, seed=11)
    RGB = np.random.default_rng(12).random((1000, 3))
    reference = getattr(colour.algebra, theirs)(RGB, lut.table)
    np.testing.assert_allclose(lut.apply(RGB, method=method), reference, atol=1e-10)


def test_tetrahedral_and_trilinear_differ_off_grid() -> None:
    lut = random_lut(3, seed=13)
    point = [0.3, 0.8, 0.55]
    assert np.abs(lut.apply(point) - lut.apply(point, method="tetrahedral")).max() > 1e-3


def test_apply_uses_the_domain_and_clamps_outside_it() -> None:
    table = identity_table(9) ** 2
    lut = LUT3D(table, domain_min=(0.0, 0.0, -1.0), domain_max=(2.0, 2.0, 1.0))
    np.testing.assert_allclose(lut.apply([1.0, 2.0, 0.0]), [0.25, 1.0, 0.25], atol=1e-12)
    np.testing.assert_allclose(lut.apply([-5.0, 9.0, 3.0]), [0.0, 1.0, 1.0], atol=1e-12)


def test_apply_refuses_bad_input() -> None:
    lut = random_lut(2)
    with pytest.raises(LUT3DError, match="unknown interpolation 'cubic'"):
        lut.apply([0.1, 0.2, 0.3], method="cubic")  # type: ignore[arg-type]
    with pytest.raises(LUT3DError, match=r"shape \(\.\.\., 3\)"):
        lut.apply([0.1, 0.2])
    with pytest.raises(LUT3DError, match="NaN"):
        lut.apply([0.1, np.nan, 0.3])


def test_apply_is_quick_on_an_image() -> None:
    lut = random_lut(33)
    image = np.random.default_rng(4).random((512, 512, 3))
    for method in ("trilinear", "tetrahedral"):
        start = time.perf_counter()
        lut.apply(image, method=method)  # type: ignore[arg-type]
        assert time.perf_counter() - start < 10.0


@settings(max_examples=40, deadline=None)
@given(
    size=st.integers(2, 6),
    seed=st.integers(0, 2**32 - 1),
    scale=st.floats(1e-3, 1e3),
    low=st.floats(-10, 10),
)
def test_cube_round_trip_property(size: int, seed: int, scale: float, low: float) -> None:
    rng = np.random.default_rng(seed)
    high = low + scale
    lut = LUT3D(
        rng.uniform(-scale, scale, (size, size, size, 3)),
        domain_min=(low, low, low),
        domain_max=(high, high, high),
    )
    back = parse_cube(format_cube(lut).encode(), "p.cube")
    np.testing.assert_allclose(back.table, lut.table, rtol=0, atol=0.5e-7 * (1 + 1e-9))
    assert (back.domain_min, back.domain_max) == (lut.domain_min, lut.domain_max)


def test_cube_domain_read_by_colour_science(tmp_path: Path) -> None:
    import colour

    lut = LUT3D(identity_table(5), domain_min=(0.0, -0.5, 0.1), domain_max=(1.0, 1.5, 2.0))
    write_lut3d(tmp_path / "d.cube", lut)
    theirs = colour.io.read_LUT(str(tmp_path / "d.cube"))
    np.testing.assert_array_equal(theirs.domain, [[0.0, -0.5, 0.1], [1.0, 1.5, 2.0]])
    RGB = np.array([[0.5, 0.0, 1.0], [0.25, 1.5, 0.1]])
    np.testing.assert_allclose(theirs.apply(RGB), lut.apply(RGB), atol=1e-7)
