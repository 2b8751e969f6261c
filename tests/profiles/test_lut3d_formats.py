"""The .3dl and eeColor formats, the registry's refusals, and OpenColorIO as a referee."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from profiles.lut3d import (
    LUT3D,
    LUT_FORMATS,
    LUT3DError,
    format_for,
    identity_table,
    read_lut3d,
    write_lut3d,
)
from profiles.lut3d.eecolor import format_eecolor
from profiles.lut3d.threedl import format_3dl


def random_lut(size: int, seed: int = 1) -> LUT3D:
    return LUT3D(np.random.default_rng(seed).random((size, size, size, 3)), title="random")


# -- .3dl -------------------------------------------------------------------------------


@pytest.mark.parametrize("size", [17, 33, 65])
@pytest.mark.parametrize("bits", [10, 12, 16])
def test_3dl_round_trip(tmp_path: Path, size: int, bits: int) -> None:
    lut = LUT3D(
        np.random.default_rng(size + bits).random((size, size, size, 3)),
        title="three dl",
        comments=("second",),
    )
    path = tmp_path / "x.3dl"
    write_lut3d(path, lut, bits=bits)
    back = read_lut3d(path)
    full = 2**bits - 1
    assert back.size == size
    assert np.abs(back.table - lut.table).max() <= 0.5 / full + 1e-12
    # The codes read back are the codes written: the table is exactly code / full.
    np.testing.assert_array_equal(back.table * full, np.round(lut.table * full))
    assert (back.title, back.comments) == ("three dl", ("second",))


def test_3dl_title_and_comments_come_back_apart(tmp_path: Path) -> None:
    for title, comments in (("", ("only a comment",)), ("a title", ()), ("t", ("c1", "c2"))):
        write_lut3d(tmp_path / "c.3dl", LUT3D(identity_table(3), title=title, comments=comments))
        back = read_lut3d(tmp_path / "c.3dl")
        assert (back.title, back.comments) == (title, comments)


def test_3dl_layout_blue_fastest_12_bit_by_default() -> None:
    text = format_3dl(LUT3D(identity_table(3)))
    lines = text.splitlines()
    assert lines[:3] == ["3DMESH", "Mesh 1 12", "0 512 1023"]
    assert lines[3:7] == ["0 0 0", "0 0 2048", "0 0 4095", "0 2048 0"]
    assert lines[3 + 9] == "2048 0 0"
    assert lines[3 + 26] == "4095 4095 4095"
    assert lines[-2:] == ["LUT8", "gamma 1.0"]
    assert LUT_FORMATS["3dl"].default_bits == 12


def test_3dl_without_lustre_header_takes_the_depth_from_the_values(tmp_path: Path) -> None:
    mesh = "0 512 1023\n"
    for top, full in ((1000, 1023), (4000, 4095), (60000, 65535)):
        rows = [
            f"{top * r // 2} {top * g // 2} {top * b // 2}"
            for r in range(3)
            for g in range(3)
            for b in range(3)
        ]
        path = tmp_path / f"flame{top}.3dl"
        path.write_text(mesh + "\n".join(rows) + "\n")
        lut = read_lut3d(path)
        assert lut.table[2, 0, 1].tolist() == pytest.approx([top / full, 0.0, top / 2 / full])


def test_3dl_refuses_what_it_cannot_hold(tmp_path: Path) -> None:
    with pytest.raises(
        LUT3DError, match=r"x\.3dl: 3dl holds grid sizes 3, 5, 9, 17, 33, 65, 129 only, not 20"
    ):
        write_lut3d(tmp_path / "x.3dl", random_lut(20))
    with pytest.raises(LUT3DError, match=r"x\.3dl: 3dl is written at 12, 10, 16 bits, not 14"):
        write_lut3d(tmp_path / "x.3dl", random_lut(17), bits=14)
    over = LUT3D(identity_table(3) * 1.5)
    with pytest.raises(
        LUT3DError, match=r"x\.3dl: table\[0, 0, 2\] holds 1\.5, outside the 0\.\.1"
    ):
        write_lut3d(tmp_path / "x.3dl", over)
    shifted = LUT3D(identity_table(3), domain_max=(2.0, 2.0, 2.0))
    with pytest.raises(LUT3DError, match="domain 0..1 only"):
        write_lut3d(tmp_path / "x.3dl", shifted)
    assert not (tmp_path / "x.3dl").exists()


def test_integer_formats_clip_rounding_noise(tmp_path: Path) -> None:
    table = identity_table(3)
    table[2, 2, 2] = [1 + 1e-9, 1.0, -1e-9]
    write_lut3d(tmp_path / "n.3dl", LUT3D(table), bits=10)
    assert read_lut3d(tmp_path / "n.3dl").table[2, 2, 2].tolist() == [1.0, 1.0, 0.0]


# -- eeColor ----------------------------------------------------------------------------


def test_eecolor_round_trip_keeps_the_64_points_in_the_file(tmp_path: Path) -> None:
    lut = random_lut(65, seed=3)
    path = tmp_path / "box.txt"
    write_lut3d(path, lut)
    back = read_lut3d(path)
    assert back.size == 64
    assert back.domain_max == (63 / 64,) * 3
    np.testing.assert_allclose(back.table, lut.table[:64, :64, :64], atol=0.5e-6 + 1e-12)
    # Both tables are the same function where both are defined.
    RGB = np.random.default_rng(4).random((500, 3)) * 63 / 64
    np.testing.assert_allclose(back.apply(RGB), lut.apply(RGB), atol=1e-6)
    # What was read is written back unchanged.
    write_lut3d(tmp_path / "again.txt", back)
    assert (tmp_path / "again.txt").read_bytes() == path.read_bytes()


def test_eecolor_layout_green_fastest_then_red_then_blue() -> None:
    table = identity_table(65) ** 2
    lines = format_eecolor(LUT3D(table)).splitlines()
    assert len(lines) == 64**3
    assert lines[0] == " 0.000000 0.000000 0.000000 0.000000 0.000000 0.000000"
    assert lines[1] == " 0.000000 0.015625 0.000000 0.000000 0.000244 0.000000"
    assert lines[64].startswith(" 0.015625 0.000000 0.000000 ")
    assert lines[64**2].startswith(" 0.000000 0.000000 0.015625 ")
    assert lines[-1] == " 0.984375 0.984375 0.984375 0.968994 0.968994 0.968994"


def test_eecolor_reads_lines_in_any_order(tmp_path: Path) -> None:
    lut = random_lut(65, seed=5)
    lines = format_eecolor(lut).splitlines(keepends=True)
    order = np.random.default_rng(6).permutation(len(lines))
    path = tmp_path / "shuffled.txt"
    path.write_text("".join(lines[i] for i in order))
    np.testing.assert_allclose(read_lut3d(path).table, lut.table[:64, :64, :64], atol=1e-6)


def test_eecolor_refuses_other_sizes_and_bits(tmp_path: Path) -> None:
    with pytest.raises(LUT3DError, match=r"x\.txt: eecolor holds grid sizes 65, 64 only, not 33"):
        write_lut3d(tmp_path / "x.txt", random_lut(33))
    with pytest.raises(LUT3DError, match="eecolor stores floats"):
        write_lut3d(tmp_path / "x.txt", random_lut(65), bits=16)
    with pytest.raises(LUT3DError, match="65-point table on 0..1"):
        write_lut3d(tmp_path / "x.txt", LUT3D(identity_table(64)))


# -- the registry ------------------------------------------------------------------------


def test_format_from_the_extension_or_the_name(tmp_path: Path) -> None:
    assert format_for("a/b.CUBE").name == "cube"
    assert format_for("b.3dl").name == "3dl"
    assert format_for("b.txt").name == "eecolor"
    assert format_for("b.anything", "3DL").name == "3dl"
    lut = random_lut(17)
    write_lut3d(tmp_path / "cube_named.lut", lut, format="cube")
    assert read_lut3d(tmp_path / "cube_named.lut", format="cube").size == 17
    with pytest.raises(LUT3DError, match=r"\.lut: no 3-D LUT format has this extension"):
        read_lut3d(tmp_path / "cube_named.lut")


def test_every_format_round_trips_through_the_dispatcher(tmp_path: Path) -> None:
    for name, entry in LUT_FORMATS.items():
        size = 65 if entry.sizes is None or 65 in entry.sizes else entry.sizes[-1]
        lut = random_lut(size, seed=len(name))
        path = tmp_path / f"all{entry.extensions[0]}"
        write_lut3d(path, lut)
        back = read_lut3d(path)
        n = back.size
        tolerance = 0.5 / (2 ** (entry.default_bits or 16) - 1)
        assert np.abs(back.table - lut.table[:n, :n, :n]).max() <= tolerance, name


def test_write_is_atomic_and_keeps_the_old_file_on_refusal(tmp_path: Path) -> None:
    path = tmp_path / "keep.3dl"
    write_lut3d(path, random_lut(17))
    before = path.read_bytes()
    with pytest.raises(LUT3DError):
        write_lut3d(path, LUT3D(identity_table(17) * 2))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.3dl"]


# -- OpenColorIO, an independent reader and writer of .cube and .3dl ---------------------


def _ocio():
    return pytest.importorskip("PyOpenColorIO", reason="OpenColorIO (pip install opencolorio)")


def _ocio_apply(path: Path, RGB: np.ndarray) -> np.ndarray:
    OCIO = _ocio()
    config = OCIO.Config.CreateRaw()
    transform = OCIO.FileTransform(src=str(path), interpolation=OCIO.INTERP_TETRAHEDRAL)
    processor = config.getProcessor(transform).getDefaultCPUProcessor()
    return np.array([processor.applyRGB([float(v) for v in point]) for point in RGB])


@pytest.mark.parametrize(
    ("suffix", "bits", "tolerance"),
    [(".cube", None, 1e-6), (".3dl", 10, 2e-6), (".3dl", 12, 2e-6), (".3dl", 16, 2e-6)],
)
def test_opencolorio_reads_what_we_write(
    tmp_path: Path, suffix: str, bits: int | None, tolerance: float
) -> None:
    _ocio()
    lut = random_lut(17, seed=21)
    path = tmp_path / f"ours{suffix}"
    write_lut3d(path, lut, bits=bits)
    ours = read_lut3d(path)
    RGB = np.random.default_rng(22).random((200, 3))
    RGB[:27] = identity_table(3).reshape(-1, 3)
    # OpenColorIO computes in float32.
    np.testing.assert_allclose(
        _ocio_apply(path, RGB), ours.apply(RGB, method="tetrahedral"), atol=tolerance
    )


@pytest.mark.parametrize("baker", ["lustre", "flame", "resolve_cube", "iridas_cube"])
def test_we_read_what_opencolorio_bakes(tmp_path: Path, baker: str) -> None:
    OCIO = _ocio()
    source = random_lut(17, seed=31)
    write_lut3d(tmp_path / "source.cube", source)
    config = OCIO.Config.CreateRaw()
    space = OCIO.ColorSpace(name="graded")
    space.setTransform(
        OCIO.FileTransform(
            src=str(tmp_path / "source.cube"), interpolation=OCIO.INTERP_TETRAHEDRAL
        ),
        OCIO.COLORSPACE_DIR_FROM_REFERENCE,
    )
    config.addColorSpace(space)
    config.addColorSpace(OCIO.ColorSpace(name="linear"))  # "raw" is data: never converted
    bake = OCIO.Baker()
    bake.setConfig(config)
    bake.setFormat(baker)
    bake.setInputSpace("linear")
    bake.setTargetSpace("graded")
    bake.setCubeSize(17)
    extension = dict(OCIO.Baker.getFormats())[baker]
    path = tmp_path / f"baked.{extension}"
    path.write_text(bake.bake())
    theirs = read_lut3d(path)
    assert theirs.size == 17
    tolerance = 0.5 / 4095 + 1e-6 if extension == "3dl" else 1e-6
    np.testing.assert_allclose(theirs.table, source.table, atol=tolerance)
