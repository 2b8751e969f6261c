"""``calib lut3d`` against ArgyllCMS ``collink`` on the same profile (Rec.709, BT.1886).

Both LUTs are applied (tetrahedral) to random Rec.709 code values and the results shown
on the profile's own forward model (the display as the profile describes it); each is
scored against the Rec.709 / BT.1886 target with the display's black, ΔE2000. The
benchmark (bench/lut3d_compare.py) does the same against the simulated display's truth.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import colour
import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast, delta_E2000
from calib.lut3d import LUT3DSpec, build_lut3d
from calib.lut3d.build import profile_boundary
from calib.lut3d.spaces import adaptation_to_PCS
from calib.lut3d.tone import DisplayTone, decode, parse_lut_tone
from calib.specs import run_specs
from calib.verification.expected import ProfileColour
from profiles.icc import read_profile
from profiles.lut3d import LUT3D, read_lut3d
from tests.helpers import require_tool

pytestmark = pytest.mark.argyll

SMALL_PLAN = {"patches": 8, "verify": 4, "grey_steps": 5, "ramp_steps": 4, "settle_time_s": 0.1}
REC709 = Path("/usr/share/color/argyll/ref/Rec709.icm")


def _collink_cube(profile: Path, folder: Path) -> Path:
    collink = require_tool("collink")
    if not REC709.exists():
        pytest.fail(f"{REC709} is missing (apt-get install argyll)")
    link = folder / "link.icm"
    run = subprocess.run(
        [collink, "-3", "c", "-I", "B", "-G", "-i", "r", "-q", "m", "-r", "33",
         str(REC709), str(profile), str(link)],
        capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=300, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    return link.with_suffix(".cube")


def _Lab(XYZ):
    return XYZ_to_Lab_fast(XYZ, np.asarray(D50_XYZ))


@pytest.mark.parametrize("preset", ["ips", "wide"])
def test_in_gamut_at_least_as_accurate_as_collink(preset, tmp_path):
    profile = tmp_path / f"{preset}.icc"
    run_calibration(run_specs(output=profile, preset=preset, model="matrix-gog", **SMALL_PLAN))
    theirs = read_lut3d(_collink_cube(profile, tmp_path))  # our reader; colour's agrees
    assert theirs.size == 33
    ours = build_lut3d(LUT3DSpec(profile, source="rec709", tone="bt1886", size=33))
    display = ProfileColour(read_profile(profile))
    V = np.random.default_rng(11).random((4000, 3))
    space = colour.RGB_COLOURSPACES["ITU-R BT.709"]
    matrix = adaptation_to_PCS(colour.xy_to_XYZ(space.whitepoint)) @ space.matrix_RGB_to_XYZ
    black = ours.summary["display_black_Y"]
    target = decode(parse_lut_tone("bt1886"), V, DisplayTone(black, None, lambda v: v)) @ matrix.T
    inside = profile_boundary(display)(target)
    scores = {}
    for name, lut in (("ours", LUT3D(ours.table)), ("collink", theirs)):
        shown = display.RGB_to_PCS(lut.apply(V, "tetrahedral"))
        scores[name] = delta_E2000(_Lab(shown), _Lab(target))
    ours_dE, their_dE = scores["ours"], scores["collink"]
    assert ours_dE[inside].mean() <= their_dE[inside].mean(), (
        ours_dE[inside].mean(),
        their_dE[inside].mean(),
    )
    assert np.percentile(ours_dE[inside], 95) <= np.percentile(their_dE[inside], 95)
    # out of gamut, never more than 3 ΔE2000 worse than collink's colour
    assert np.all(ours_dE[~inside] <= their_dE[~inside] + 3.0), (ours_dE - their_dE).max()


def test_an_icc_source_gives_what_the_named_space_gives(tmp_path):
    """ArgyllCMS's sRGB.icm as FILE.icc against ``--source srgb --tone srgb``."""
    srgb_icc = REC709.with_name("sRGB.icm")
    if not srgb_icc.exists():
        pytest.fail(f"{srgb_icc} is missing (apt-get install argyll)")
    profile = tmp_path / "ips.icc"
    run_calibration(run_specs(output=profile, preset="ips", model="matrix-gog", **SMALL_PLAN))
    from_file = build_lut3d(LUT3DSpec(profile, source=str(srgb_icc), size=17))
    named = build_lut3d(LUT3DSpec(profile, source="srgb", tone="srgb", size=17))
    assert from_file.summary["tone"] == "its own (profile)"
    # the file's curve has a zero black, ours adds the display's: compare away from black
    V = np.linspace(0.0, 1.0, 17)
    bright = np.ix_(V > 0.3, V > 0.3, V > 0.3)
    np.testing.assert_allclose(from_file.table[bright], named.table[bright], atol=5e-3)
    assert abs(from_file.out_of_gamut_share - named.out_of_gamut_share) < 0.02
