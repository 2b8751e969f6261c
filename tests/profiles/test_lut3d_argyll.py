"""3-D LUTs from ArgyllCMS's collink, read by us and checked against xicclu on the link.

collink writes a device link and, with ``-3``, the same link sampled as a ``.cube`` or an
eeColor table; xicclu evaluates the link itself, so it tells where each grid point's
value belongs (it catches a wrong axis order or a wrong scale).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from profiles.lut3d import identity_table, read_lut3d, write_lut3d
from tests.helpers import require_tool

REFERENCE = Path("/usr/share/color/argyll/ref")
SRGB = REFERENCE / "sRGB.icm"
REC2020 = REFERENCE / "Rec2020.icm"


def _run(arguments: list[str], stdin: str | None = None) -> str:
    result = subprocess.run(
        arguments,
        input=stdin,
        stdin=None if stdin is not None else subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


@pytest.fixture(scope="module")
def links(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    collink = require_tool("collink")
    for profile in (SRGB, REC2020):
        if not profile.exists():
            pytest.fail(f"{profile} is missing (it comes with the argyll package)")
    folder = tmp_path_factory.mktemp("collink")
    made = {}
    for name, flags, source, destination in (
        ("identity", ["-3", "c", "-r", "17"], SRGB, SRGB),
        ("wide", ["-3", "c", "-r", "65"], SRGB, REC2020),
        ("wide_ee", ["-3", "e"], SRGB, REC2020),
    ):
        link = folder / f"{name}.icc"
        _run([collink, "-qm", "-ir", *flags, str(source), str(destination), str(link)])
        made[name] = link
    return made


@pytest.mark.argyll
def test_collink_cube_of_an_identity_link_is_the_identity(links: dict[str, Path]) -> None:
    lut = read_lut3d(links["identity"].with_suffix(".cube"))
    assert lut.size == 17
    assert lut.comments == ("Created by ArgyllCMS",)
    np.testing.assert_allclose(lut.table, identity_table(17), atol=1e-3)


def _xicclu(link: Path, RGB: np.ndarray) -> np.ndarray:
    xicclu = require_tool("xicclu")
    stdin = "".join(f"{r:.6f} {g:.6f} {b:.6f}\n" for r, g, b in RGB)
    out = _run([xicclu, "-ff", str(link)], stdin=stdin)
    rows = [line.split("->")[-1].split("[")[0].split() for line in out.splitlines() if "->" in line]
    return np.array(rows, dtype=np.float64)


@pytest.mark.argyll
def test_collink_cube_holds_the_link_at_each_grid_point(links: dict[str, Path]) -> None:
    lut = read_lut3d(links["wide"].with_suffix(".cube"))
    assert lut.size == 65
    index = np.random.default_rng(1).integers(0, 65, (60, 3))
    index[:3] = [[64, 0, 0], [0, 64, 0], [0, 0, 64]]
    link = _xicclu(links["wide"], index / 64.0)
    np.testing.assert_allclose(lut.table[index[:, 0], index[:, 1], index[:, 2]], link, atol=1e-4)
    # Plausible for sRGB into the wider Rec.2020: the primaries move inwards.
    red = lut.table[64, 0, 0]
    assert 0.6 < red[0] < 0.95 and red[1] > 0.05 and red[2] > 0.01


@pytest.mark.argyll
def test_collink_eecolor_holds_the_link_at_each_grid_point(links: dict[str, Path]) -> None:
    path = links["wide_ee"].with_suffix(".txt")
    lut = read_lut3d(path)
    assert (lut.size, lut.domain_max) == (64, (63 / 64,) * 3)
    index = np.random.default_rng(2).integers(0, 64, (60, 3))
    index[:3] = [[63, 0, 0], [0, 63, 0], [0, 0, 63]]
    link = _xicclu(links["wide_ee"], index / 64.0)
    # collink samples the eeColor table with the link's per-channel curves disabled (it
    # says so), so it is 5e-4 off the link, not 1e-5 as the .cube is; an axis order
    # mistaken would be 0.1 or more off.
    np.testing.assert_allclose(lut.table[index[:, 0], index[:, 1], index[:, 2]], link, atol=1e-3)
    swapped = lut.table[index[:, 1], index[:, 0], index[:, 2]]
    assert np.abs(swapped - link).max() > 0.1
    # The 65-point .cube of the same link agrees where both have points.
    cube = read_lut3d(links["wide"].with_suffix(".cube"))
    np.testing.assert_allclose(lut.table, cube.table[:64, :64, :64], atol=2e-3)


@pytest.mark.argyll
def test_collink_eecolor_file_is_written_back_byte_for_byte(
    links: dict[str, Path], tmp_path: Path
) -> None:
    path = links["wide_ee"].with_suffix(".txt")
    write_lut3d(tmp_path / "again.txt", read_lut3d(path))
    assert (tmp_path / "again.txt").read_bytes() == path.read_bytes()
