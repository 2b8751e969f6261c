"""``calib gamut`` on hostile profiles (issue 12 items 6-8): one line, bounded time and memory.

Each profile is built here (profiles.icc build and write, then a byte-level mutation
where the builder refuses the value) and run through ``calib gamut`` in a child process
under an address-space limit and a timeout per case (all cases in one child, as
:func:`tests.helpers.run_calib_cases` runs them): the run must end in exactly one
``calib: error:`` line naming the file and the fault.
"""

from __future__ import annotations

import re
import struct
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import colour
import numpy as np
import pytest

from calib.errors import CalibError
from calib.gamut.limits import GamutLimitError, check_report_sense
from calib.gamut.mesh import cube_surface_mesh, volume_Lab_mesh_in_polytope
from calib.gamut.references import reference_gamut_XYZ
from calib.gamut.report import gamut_report
from calib.gamut.volume import volume_Lab_polytope
from profiles.icc import (
    ICCProfile,
    ParametricCurve,
    TabulatedCurve,
    build_display_profile,
    build_lut_display_profile,
    read_profile,
    write_profile,
)
from profiles.icc.clut import CLUT
from profiles.icc.lut import LutAToB, LutBToA, XYZ_to_PCS_encoded
from tests.helpers import run_calib_cases

pytestmark = pytest.mark.lcms

#: The bounds the issue sets for every reproducer: 2 GB of address space, 60 s.
ADDRESS_SPACE_BYTES = 2 * 1024**3
TIMEOUT_S = 60

SRGB_XY = np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]])
D65_XY = np.array([0.3127, 0.3290])
D50 = np.array([0.9642, 1.0, 0.8249])
GAMMA_22 = ParametricCurve(0, (2.2,))
IDENTITY = (TabulatedCurve.identity(),) * 3
REF = Path("/usr/share/color/argyll/ref")


# --------------------------------------------------------------------------- builders


def _colorants() -> np.ndarray:
    return np.asarray(colour.normalised_primary_matrix(SRGB_XY, D65_XY))


def _matrix_profile(curves=(GAMMA_22,) * 3, version: int = 4) -> ICCProfile:
    return build_display_profile(
        colorants_XYZ=_colorants(),
        white_XYZ=colour.xy_to_XYZ(D65_XY),
        curves=list(curves),
        luminance_cd_m2=120.0,
        description="hostile",
        version=version,
    )


def _lut_profile(table: np.ndarray, matrix: np.ndarray | None = None) -> ICCProfile:
    """A v4 LUT profile: A2B0 through a 5³ CLUT (and a matrix, if given) to PCS XYZ."""
    if matrix is None:
        a2b = LutAToB(IDENTITY, None, None, CLUT(table), IDENTITY)
    else:
        a2b = LutAToB(IDENTITY, matrix, IDENTITY, CLUT(table), IDENTITY)
    axis = np.linspace(0.0, 1.0, 5)
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1)
    return build_lut_display_profile(
        a2b=a2b,
        b2a=LutBToA(IDENTITY, None, None, CLUT(grid), IDENTITY),
        colorants_XYZ=_colorants(),
        white_XYZ=colour.xy_to_XYZ(D65_XY),
        curves=[GAMMA_22] * 3,
        luminance_cd_m2=120.0,
        description="hostile LUT",
    )


def _srgb_like_clut() -> np.ndarray:
    axis = np.linspace(0.0, 1.0, 5)
    drive = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1)
    adapted = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        colour.xy_to_XYZ(D65_XY), D50, transform="Bradford"
    )
    return XYZ_to_PCS_encoded(drive**2.2 @ (adapted @ _colorants()).T)


def _entry_index(data: bytes, signature: str) -> int:
    return [entry.signature for entry in read_profile(data).tag_table].index(signature)


def _mutated(path: Path, mutate: Callable[[bytearray], None]) -> Path:
    data = bytearray(path.read_bytes())
    mutate(data)
    data[84:100] = bytes(16)  # no v4 profile ID to disagree with
    path.write_bytes(bytes(data))
    return path


def _with_XYZ(signature: str, XYZ: Callable[[dict[str, Any]], Any]):
    """Overwrite one XYZ tag (s15Fixed16, packed by struct) with a function of the tags."""

    def mutate(data: bytearray) -> None:
        profile = read_profile(bytes(data))
        entry = profile.tag_table[_entry_index(bytes(data), signature)]
        new = [round(float(value) * 65536) for value in np.ravel(XYZ(profile.tags))]
        data[entry.offset + 8 : entry.offset + 20] = struct.pack(">3i", *new)

    return mutate


def _with_tag_size(signature: str, size: int):
    def mutate(data: bytearray) -> None:
        struct.pack_into(">I", data, 128 + 4 + 12 * _entry_index(bytes(data), signature) + 8, size)

    return mutate


def _with_curv_count(signature: str, count: int):
    def mutate(data: bytearray) -> None:
        entry = read_profile(bytes(data)).tag_table[_entry_index(bytes(data), signature)]
        struct.pack_into(">I", data, entry.offset + 8, count)

    return mutate


def _written(tmp_path: Path, profile: ICCProfile, mutate=None) -> Path:
    path = write_profile(profile, tmp_path / "hostile.icc")
    return _mutated(path, mutate) if mutate is not None else path


SRGB_PARA = ParametricCurve(3, (2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045))

#: id -> (build the profile in tmp_path, what the error line says).
HOSTILE: dict[str, tuple[Callable[[Path], Path], str]] = {
    # item 6: degenerate but well-formed
    "zero colorant": (
        lambda tmp: _written(tmp, _matrix_profile(), _with_XYZ("rXYZ", lambda tags: [0, 0, 0])),
        r"colorants from the colorant tags span no gamut: they are zero, equal or in one plane",
    ),
    "equal colorants": (
        lambda tmp: _written(tmp, _matrix_profile(), _with_XYZ("gXYZ", lambda tags: tags["rXYZ"])),
        r"span no gamut.*condition number",
    ),
    "collinear colorants": (
        lambda tmp: _written(
            tmp,
            _matrix_profile(),
            _with_XYZ("bXYZ", lambda tags: (tags["rXYZ"] + tags["gXYZ"]) / 2),
        ),
        r"span no gamut.*condition number [\d.e+]+, at most 1000",
    ),
    "zero TRC": (
        lambda tmp: _written(tmp, _matrix_profile([TabulatedCurve([0.0, 0.0])] * 3, version=2)),
        r"rTRC is constant \(0 at every input\): a display's tone curve rises",
    ),
    "constant TRC": (
        lambda tmp: _written(
            tmp,
            _matrix_profile([GAMMA_22, TabulatedCurve([0.5, 0.5]), GAMMA_22], version=2),
        ),
        r"gTRC is constant \(0\.5 at every input\)",
    ),
    "falling TRC": (
        lambda tmp: _written(
            tmp, _matrix_profile([GAMMA_22, GAMMA_22, TabulatedCurve([1.0, 0.0])], version=2)
        ),
        r"bTRC does not rise \(1 at 0, 0 at 1\)",
    ),
    "gamma 0": (
        lambda tmp: _written(tmp, _matrix_profile([TabulatedCurve.from_gamma(0.0)] * 3, 2)),
        r"rTRC is flat over 100\.0 % of its input \(at most 90 %\): a step",
    ),
    "gamma 255 (curv)": (
        lambda tmp: _written(tmp, _matrix_profile([TabulatedCurve.from_gamma(255.0)] * 3, 2)),
        r"rTRC is flat over 94\.7 % of its input",
    ),
    "gamma 32767 (para)": (
        lambda tmp: _written(tmp, _matrix_profile([ParametricCurve(0, (32767.0,))] * 3)),
        r"rTRC is flat over 100\.0 % of its input",
    ),
    # item 7: absurd colorants and LUTs, which took gigabytes
    "colorant X at -32768": (
        lambda tmp: _written(
            tmp, _matrix_profile(), _with_XYZ("rXYZ", lambda tags: [-32768, *tags["rXYZ"][1:]])
        ),
        r"the red colorant XYZ \(-32768, [\d.]+, [\d.]+\) from the colorant tags has X "
        r"beyond 3 times the white's",
    ),
    "colorant Y at -32768": (
        lambda tmp: _written(
            tmp,
            _matrix_profile(),
            _with_XYZ("gXYZ", lambda tags: [tags["gXYZ"][0], -32768, tags["gXYZ"][2]]),
        ),
        r"the green colorant XYZ .* has a negative luminance Y",
    ),
    "colorant at 32767": (
        lambda tmp: _written(
            tmp, _matrix_profile(), _with_XYZ("bXYZ", lambda tags: [32767, 32767, 32767])
        ),
        r"the blue colorant XYZ \(32767, 32767, 32767\) .* has X, Y, Z beyond 3 times",
    ),
    "LUT matrix at -30000": (
        lambda tmp: _written(
            tmp,
            _lut_profile(
                _srgb_like_clut(), np.column_stack([np.diag([-30000.0, 1.0, 1.0]), np.zeros(3)])
            ),
        ),
        r"the device cube reaches a\* -1\.\d+e\+08 to .*, outside any display's -600 to 600",
    ),
    "LUT of black": (
        lambda tmp: _written(tmp, _lut_profile(np.zeros((5, 5, 5, 3)))),
        r"the gamut has no volume \(0 cubic L\*a\*b\* units, under 0\.001 × sRGB\)",
    ),
    # item 8: what our reader rejects, LittleCMS reads
    "para parameters past the tag": (
        lambda tmp: _written(tmp, _matrix_profile([SRGB_PARA] * 3), _with_tag_size("rTRC", 20)),
        r"tag 'rTRC' \('para'\): truncated para type 3 parameters",
    ),
    "curv entries past the tag": (
        lambda tmp: _written(
            tmp,
            _matrix_profile(
                [GAMMA_22, TabulatedCurve(np.linspace(0, 1, 16) ** 2.2), GAMMA_22], version=2
            ),
            _with_curv_count("gTRC", 4096),
        ),
        r"tag 'gTRC' \('curv'\): curv declares 4096 entries but the element holds 16",
    ),
}


def _assert_one_line_error(result: subprocess.CompletedProcess[str], path: Path, expected: str):
    assert result.returncode == 1, (result.returncode, result.stdout, result.stderr)
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    (line,) = lines
    assert line.startswith(f"calib: error: {path}: "), line
    assert re.search(expected, line), line
    assert result.stdout == ""


#: The cases whose profile ``calib info`` refuses as ``calib gamut`` does.
INFO_REFUSES = ["para parameters past the tag", "curv entries past the tag"]


@pytest.fixture(scope="module")
def refusals(
    tmp_path_factory: pytest.TempPathFactory,
) -> dict[tuple[str, str], tuple[Path, subprocess.CompletedProcess[str]]]:
    """(case, run) -> (profile, result) of every hostile profile's ``calib`` runs.

    Runs: ``gamut --vs srgb,rec2020 --json`` for each case; ``info`` and plain ``gamut``
    for the INFO_REFUSES cases. Each profile is written in a folder of its own.
    """
    folder = tmp_path_factory.mktemp("hostile")
    runs: list[tuple[str, str, Path, list[str]]] = []
    for index, (case, (build, _expected)) in enumerate(HOSTILE.items()):
        (folder / str(index)).mkdir()
        path = build(folder / str(index))
        runs.append(
            (case, "gamut json", path, ["gamut", str(path), "--vs", "srgb,rec2020", "--json"])
        )
        if case in INFO_REFUSES:
            runs.append((case, "info", path, ["info", str(path)]))
            runs.append((case, "gamut", path, ["gamut", str(path)]))
    results = run_calib_cases(
        folder,
        [argv for *_, argv in runs],
        case_timeout_s=TIMEOUT_S,
        address_space_bytes=ADDRESS_SPACE_BYTES,
    )
    return {(case, run): (path, result) for (case, run, path, _), result in zip(runs, results)}


@pytest.mark.parametrize("case", list(HOSTILE), ids=list(HOSTILE))
def test_hostile_profile_is_one_line_error(refusals, case):
    path, result = refusals[case, "gamut json"]
    _assert_one_line_error(result, path, HOSTILE[case][1])


@pytest.mark.parametrize("case", INFO_REFUSES)
def test_gamut_refuses_what_info_refuses(refusals, case):
    path, info = refusals[case, "info"]
    _, gamut = refusals[case, "gamut"]
    _assert_one_line_error(info, path, HOSTILE[case][1])
    assert gamut.stderr == info.stderr


# --------------------------------------------------------------------------- in process


def _report(version: int = 4) -> dict:
    return gamut_report(_matrix_profile(version=version).to_bytes(), ("srgb", "rec2020"))


def _volumes() -> tuple[float, float]:
    return volume_Lab_polytope(reference_gamut_XYZ("srgb")), volume_Lab_polytope(
        reference_gamut_XYZ("rec2020")
    )


def test_sense_check_refuses_coverage_beyond_100():
    report = _report()
    check_report_sense(report, "good.icc", *_volumes())
    report["references"][0]["coverage_percent"] = 5_910_188_282.0
    with pytest.raises(CalibError, match=r"^good\.icc: coverage of sRGB is 5\.91e\+09 %"):
        check_report_sense(report, "good.icc", *_volumes())


def test_sense_check_refuses_a_volume_of_many_bt2020():
    srgb, bt2020 = _volumes()
    report = _report()
    report["volume_cubic_lab"] = 595_321_255.0 * srgb
    with pytest.raises(CalibError, match=r"^x\.icc: the gamut's volume is 2\.\d+e\+08 × BT\.2020"):
        check_report_sense(report, "x.icc", srgb, bt2020)
    report["volume_cubic_lab"] = float("nan")
    with pytest.raises(CalibError, match="non-finite"):
        check_report_sense(report, "x.icc", srgb, bt2020)


def test_volume_integral_has_a_work_budget():
    colorants = np.array([[0.4, 0.2, 0.02], [0.36, 0.7, 0.1], [32767.0, 32767.0, 32767.0]]).T
    corners = np.array([colorants @ np.array(c) for c in np.ndindex(2, 2, 2)])
    with pytest.raises(GamutLimitError, match="does not converge within its budget"):
        volume_Lab_polytope(corners)


def test_mesh_coverage_has_a_work_budget():
    RGB, triangles = cube_surface_mesh(33)
    Lab = (RGB - 0.5) * 1e5
    with pytest.raises(GamutLimitError, match=r"span \d+ \(L\*, a\*\) columns"):
        volume_Lab_mesh_in_polytope(Lab, triangles, reference_gamut_XYZ("srgb"))


@pytest.mark.parametrize("name", ["ProPhoto.icm", "Rec2020.icm", "sRGB.icm"])
def test_wide_reference_profiles_pass_the_checks(name):
    path = REF / name
    if not path.exists():
        pytest.fail(f"{path} is missing (apt-get install argyll)")
    report = gamut_report(path, ("srgb", "rec2020"))
    assert report["method"] == "matrix"
    assert report["references"][1]["coverage_percent"] <= 100.0


def test_a_non_monotone_curve_still_measures_by_the_mesh():
    bump = TabulatedCurve([0.0, 0.5, 0.3, 1.0])
    report = gamut_report(_matrix_profile([bump] * 3, version=2).to_bytes(), ("srgb",))
    assert report["method"] == "mesh"
    assert 0.0 < report["references"][0]["coverage_percent"] <= 100.0
