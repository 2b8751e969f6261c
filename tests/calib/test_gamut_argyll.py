"""calib.gamut cross-checked against ArgyllCMS (``iccgamut -ir`` + ``viewgam -i``).

ArgyllCMS builds its gamut surface from sampled points, so its figures are
good to about ±0.15 percentage points; the checks allow ±0.3. A LUT profile
made by ArgyllCMS (targen -> fakeread through sRGB.icm -> colprof -ax)
exercises the mesh method.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

from calib import gamut
from calib.errors import CalibError
from tests.helpers import require_tool

pytestmark = [pytest.mark.argyll, pytest.mark.lcms]

REF = Path("/usr/share/color/argyll/ref")
TOLERANCE_ARGYLL_PP = 0.3
_INTERSECT = re.compile(
    r"'(?P<name>[^']+)' volume = (?P<volume>[\d.]+) cubic units, intersect = (?P<percent>[\d.]+)%"
)
_TOTAL = re.compile(r"Total volume of gamut is (?P<volume>[\d.]+) cubic colorspace units")


def _argyll(*args: str, cwd: Path) -> str:
    tool = require_tool(args[0])
    result = subprocess.run(
        [tool, *args[1:]],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    assert result.returncode == 0, f"{args[0]} failed: {result.stderr or result.stdout}"
    return result.stdout + result.stderr


def _iccgamut(profile: Path, directory: Path) -> tuple[Path, float]:
    """Write ``<stem>.gam`` (L*a*b* D50, relative colorimetric) and return its volume."""
    local = directory / profile.name
    if not local.exists():
        shutil.copyfile(profile, local)
    output = _argyll("iccgamut", "-v", "-w", "-ir", "-ff", "-on", "-d10", local.name, cwd=directory)
    match = _TOTAL.search(output)
    assert match, output
    return directory / f"{local.stem}.gam", float(match["volume"])


def _viewgam_coverage(reference_gam: Path, display_gam: Path) -> float:
    """The percentage of the reference gamut inside the display's, as DisplayCAL reads it."""
    output = _argyll(
        "viewgam",
        "-cw",
        "-t0",
        "-w",
        reference_gam.name,
        "-cn",
        "-t.3",
        "-s",
        display_gam.name,
        "-i",
        "intersection.wrl",
        cwd=reference_gam.parent,
    )
    for match in _INTERSECT.finditer(output):
        if match["name"] == reference_gam.name:
            return float(match["percent"])
    raise AssertionError(f"no intersect line for {reference_gam.name} in:\n{output}")


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("argyll")


@pytest.fixture(scope="module")
def reference_gams(workdir) -> dict[str, tuple[Path, float]]:
    profiles = {
        "srgb": "sRGB.icm",
        "display-p3": "DisplayP3.icm",
        "adobe-rgb": "ClayRGB1998.icm",
        "rec2020": "Rec2020.icm",
    }
    return {name: _iccgamut(REF / file, workdir) for name, file in profiles.items()}


def _check_against_argyll(profile: Path, references, workdir, reference_gams, report=None):
    report = report or gamut.gamut_report(profile, references)
    display_gam, display_volume = _iccgamut(profile, workdir)
    for row in report["references"]:
        reference_gam, reference_volume = reference_gams[row["name"]]
        coverage = _viewgam_coverage(reference_gam, display_gam)
        assert row["coverage_percent"] == pytest.approx(coverage, abs=TOLERANCE_ARGYLL_PP), row
        relative = 100.0 * display_volume / reference_volume
        assert row["relative_volume_percent"] == pytest.approx(relative, abs=TOLERANCE_ARGYLL_PP)
    return report


@pytest.mark.parametrize("profile", ["DisplayP3.icm", "Rec2020.icm", "ClayRGB1998.icm"])
def test_reference_profiles_against_srgb(profile, workdir, reference_gams):
    report = _check_against_argyll(REF / profile, ("srgb",), workdir, reference_gams)
    assert report["method"] == "matrix"


def test_srgb_against_the_wider_references(workdir, reference_gams):
    report = _check_against_argyll(
        REF / "sRGB.icm", ("display-p3", "adobe-rgb", "rec2020"), workdir, reference_gams
    )
    coverage = [row["coverage_percent"] for row in report["references"]]
    assert coverage == pytest.approx([67.554, 68.912, 44.865], abs=0.01)


def test_synthetic_matrix_profile(workdir, reference_gams):
    import colour

    from profiles.icc import ParametricCurve, build_display_profile

    white = [0.3130, 0.3290]
    colorants = colour.normalised_primary_matrix(
        np.array([[0.670, 0.320], [0.220, 0.700], [0.152, 0.058]]), np.array(white)
    )
    built = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colour.xy_to_XYZ(white),
        curves=[ParametricCurve(0, (2.2,)), ParametricCurve(0, (2.1,)), ParametricCurve(0, (2.3,))],
        luminance_cd_m2=200.0,
        description="synthetic wide",
        version=2,
    )
    path = workdir / "synthetic.icc"
    path.write_bytes(built.to_bytes())
    report = _check_against_argyll(path, ("srgb", "display-p3"), workdir, reference_gams)
    assert report["method"] == "matrix"
    assert 90.0 < report["references"][1]["coverage_percent"] < 99.9


@pytest.fixture(scope="module")
def lut_profile(workdir) -> Path:
    """An ArgyllCMS XYZ cLUT + matrix profile of an ideal sRGB display.

    A 7-level full-grid chart (343 patches), so the cube faces are measured;
    ``-ql`` keeps colprof to ~9 s (``-qm`` moves coverage and volume by < 0.1
    pp and takes ~25 s).
    """
    name = "lut"
    _argyll("targen", "-v0", "-d3", "-m7", "-f0", name, cwd=workdir)
    _argyll("fakeread", str(REF / "sRGB.icm"), name, cwd=workdir)
    _argyll("colprof", "-v0", "-ql", "-ax", "-D", "tristim test LUT", name, cwd=workdir)
    return workdir / f"{name}.icc"


def test_argyll_lut_profile_against_srgb(lut_profile, workdir, reference_gams):
    from profiles.lcms import open_profile

    with open_profile(lut_profile) as profile:
        assert profile.has_tag("A2B0") and profile.is_clut("perceptual", "input")
    report = _check_against_argyll(lut_profile, ("srgb", "display-p3"), workdir, reference_gams)
    assert report["method"] == "mesh"
    srgb = report["references"][0]
    assert srgb["coverage_percent"] == pytest.approx(100.0, abs=0.5)
    # The cLUT fitted to exact sRGB readings is itself ~0.5-0.8 % larger, in
    # the darks (ArgyllCMS measures the same), hence the wider volume bound.
    assert srgb["relative_volume_percent"] == pytest.approx(100.0, abs=1.0)
    np.testing.assert_allclose(
        list(report["primaries_xy"].values()), [[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]], atol=2e-3
    )
    with pytest.raises(CalibError, match="matrix method"):
        gamut.gamut_report(lut_profile, method="matrix")


def test_lut_mesh_converges(lut_profile):
    coarse = gamut.gamut_report(lut_profile, ("srgb",), points_per_edge=65)
    fine = gamut.gamut_report(lut_profile, ("srgb",), points_per_edge=257)
    default = gamut.gamut_report(lut_profile, ("srgb",))
    for report in (coarse, default):
        assert report["volume_cubic_lab"] == pytest.approx(fine["volume_cubic_lab"], rel=1e-4)
        assert report["references"][0]["coverage_percent"] == pytest.approx(
            fine["references"][0]["coverage_percent"], abs=0.01
        )


def test_our_lut_profile_of_a_non_additive_display(workdir, reference_gams):
    """A tristim `lut` profile (v2 mft2) of the simulated WOLED: ArgyllCMS agrees with its
    low sRGB coverage (white sub-pixel: saturated colours are dim beside white)."""
    from calib.calibrate import run_calibration
    from calib.specs import run_specs

    path = workdir / "woled.icc"
    settings = run_specs(output=path, preset="woled", icc_version=2, settle_time_s=0.3, verify=8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = run_calibration(settings).to_json()
    assert report["model"] == "lut"
    ours = gamut.gamut_report(path, ("srgb",))
    assert ours["method"] == "mesh"
    display_gam, display_volume = _iccgamut(path, workdir)
    reference_gam, reference_volume = reference_gams["srgb"]
    coverage = _viewgam_coverage(reference_gam, display_gam)
    row = ours["references"][0]
    assert row["coverage_percent"] == pytest.approx(coverage, abs=1.0)
    assert row["coverage_percent"] < 85.0
    relative = 100.0 * display_volume / reference_volume
    assert row["relative_volume_percent"] == pytest.approx(relative, abs=2.5)
