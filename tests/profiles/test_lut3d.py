"""3-D LUT files: the table, round trips per format and size, independent readers."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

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
from profiles.lut3d.cube import format_cube

RNG_SEED = 20261222


def random_lut(size: int, seed: int = RNG_SEED) -> LUT3D:
    return LUT3D(np.random.default_rng(seed).random((size, size, size, 3)), title="random")


def test_identity_table_is_indexed_red_first() -> None:
    table = identity_table(5)
    assert table.shape == (5, 5, 5, 3)
    assert table[4, 0, 0].tolist() == [1.0, 0.0, 0.0]
    assert table[0, 4, 0].tolist() == [0.0, 1.0, 0.0]
    assert table[1, 2, 3].tolist() == [0.25, 0.5, 0.75]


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
