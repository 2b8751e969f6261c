"""``calib lookup``: forward and inverse through a display profile, checked by referees.

ArgyllCMS ``xicclu`` (forward ``-ff``, inverse of the forward ``-fif``, relative ``-ir``
and absolute ``-ia``) and LittleCMS read the same profiles we write: a matrix/TRC profile
of the simulated wide-gamut display and an RGB → XYZ LUT profile of the WOLED one (v2 for
ArgyllCMS, which does not read our v4 LUT profiles, v4 for LittleCMS).
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_relative, delta_E2000
from tests.helpers import (
    ROOT,
    require_tool,
    run_calib_in_process,
    simulated_round_trip_readings,
)

#: One 16-bit code on [0, 1].
CODE_16 = 1.0 / 65535


def _matrix_profile(root: Path) -> Path:
    from calib.calibrate import run_calibration
    from calib.specs import run_specs

    plan = {"patches": 8, "verify": 4, "grey_steps": 5, "ramp_steps": 4, "settle_time_s": 0.1}
    output = root / "wide.icc"
    run_calibration(run_specs(output=output, preset="wide", model="matrix-gog", **plan))
    return output


def _lut_profiles(root: Path) -> dict[int, Path]:
    from calib.model.lut import fit_lut
    from profiles.icc import write_profile

    RGB, XYZ = simulated_round_trip_readings("woled")
    model = fit_lut(RGB, XYZ)
    return {
        version: write_profile(
            model.to_icc_profile(description=f"lut woled v{version}", version=version),
            root / f"woled-v{version}.icc",
        )
        for version in (2, 4)
    }


@pytest.fixture(scope="module")
def profiles(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("lookup")
    lut = _lut_profiles(root)
    return {"matrix": _matrix_profile(root), "lut-v2": lut[2], "lut-v4": lut[4]}


def _lookup_json(*args: str) -> dict:
    result = run_calib_in_process("lookup", *args, "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def _rows(profile: Path, option: str, values: np.ndarray, *extra: str) -> list[dict]:
    args = [a for row in values for a in (option, ",".join(repr(float(v)) for v in row))]
    return _lookup_json(str(profile), *args, *extra)["results"]


def _xicclu(profile: Path, values: np.ndarray, *flags: str) -> tuple[np.ndarray, np.ndarray]:
    """Return xicclu's answers (N, 3) and which it marks ``(clip)``."""
    text = "\n".join(" ".join(f"{v:.10f}" for v in row) for row in values) + "\n"
    result = subprocess.run(
        [require_tool("xicclu"), *flags, str(profile)],
        input=text,
        capture_output=True,
        text=True,
        timeout=20,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stdout.splitlines() if "->" in line]
    answers = np.array([[float(v) for v in line.split("->")[-1].split()[:3]] for line in lines])
    return answers, np.array(["(clip)" in line for line in lines])


def _grid_RGB(low: float = 0.0) -> np.ndarray:
    rng = np.random.default_rng(7)
    corners = np.array(list(np.ndindex(2, 2, 2)), dtype=float)
    return low + (1 - low) * np.vstack([corners, rng.random((200, 3))])


@pytest.mark.argyll
@pytest.mark.parametrize("kind", ["matrix", "lut-v2"])
def test_forward_agrees_with_xicclu_relative_and_absolute(profiles, kind):
    RGB = _grid_RGB()
    rows = _rows(profiles[kind], "--rgb", RGB, "--scale", "1")
    ours = np.array([r["relative"]["XYZ"] for r in rows])
    theirs, _ = _xicclu(profiles[kind], RGB, "-ff", "-ir", "-pX")
    assert np.abs(ours - theirs).max() < 3e-6  # xicclu prints 6 decimals
    lumi = _lookup_json(str(profiles[kind]), "--rgb", "0,0,0")["luminance_cd_m2"]
    assert 150 < lumi < 250
    ours_absolute = np.array([r["absolute"]["XYZ_cd_m2"] for r in rows]) / lumi * 100
    theirs_absolute, _ = _xicclu(profiles[kind], RGB, "-ff", "-ia", "-pX")
    assert np.abs(ours_absolute - theirs_absolute).max() < 3e-6
    # absolute is not relative: the wide display's white is D65-ish, not D50
    assert np.abs(ours_absolute - ours).max() > 1.0


@pytest.mark.argyll
@pytest.mark.parametrize("kind", ["matrix", "lut-v2"])
def test_inverse_agrees_with_xicclu_and_flags_what_it_clips(profiles, kind):
    import colour

    rng = np.random.default_rng(11)
    Lab = np.column_stack(
        [rng.uniform(5, 95, 150), rng.uniform(-120, 120, 150), rng.uniform(-120, 120, 150)]
    )
    XYZ = 100 * np.asarray(colour.Lab_to_XYZ(Lab, colour.XYZ_to_xy(np.asarray(D50_XYZ))))
    rows = _rows(profiles[kind], "--lab", Lab, "--scale", "1")
    ours = np.array([r["RGB"] for r in rows])
    outside = np.array([not r["in_gamut"] for r in rows])
    theirs, clipped = _xicclu(profiles[kind], XYZ, "-fif", "-ir", "-pX")
    assert 20 < outside.sum() < 140  # both kinds of answer are tried
    disagree = outside != clipped
    # ArgyllCMS clips at its own tolerance: a colour within a hair of the surface may go
    # either way, and ours is within 0.5 ΔE*ab of it then
    for row in np.array(rows)[disagree]:
        assert row["delta_E2000"] < 0.5
    assert disagree.sum() <= 3
    inside = ~outside & ~clipped
    assert np.abs(ours[inside] - theirs[inside]).max() < CODE_16
    # out of gamut: the colour shown is the clipped RGB's, its ΔE2000 from the request
    shown = np.array([r["shown"]["relative"]["Lab"] for r in rows])
    assert np.allclose(delta_E2000(Lab, shown), [r["delta_E2000"] for r in rows], atol=1e-6)
    assert min(r["delta_E2000"] for r in np.array(rows)[outside]) > 0.0
    forward = _rows(profiles[kind], "--rgb", ours[outside], "--scale", "1")
    assert np.allclose([r["relative"]["Lab"] for r in forward], shown[outside], atol=1e-6)
    # the nearest colour shown is no farther than ArgyllCMS's own gamut mapping finds
    theirs_shown = _rows(profiles[kind], "--rgb", np.clip(theirs[outside], 0, 1), "--scale", "1")
    theirs_dE = delta_E2000(Lab[outside], [r["relative"]["Lab"] for r in theirs_shown])
    assert np.median(delta_E2000(Lab[outside], shown[outside])) <= np.median(theirs_dE) + 0.01


@pytest.mark.lcms
@pytest.mark.parametrize("kind", ["matrix", "lut-v4"])
def test_forward_agrees_with_littlecms(profiles, kind):
    from profiles.lcms import transform_RGB_to_XYZ

    RGB = _grid_RGB()
    rows = _rows(profiles[kind], "--rgb", RGB, "--scale", "1")
    ours = np.array([r["relative"]["XYZ"] for r in rows]) / 100
    theirs = transform_RGB_to_XYZ(profiles[kind], RGB)
    dE = delta_E2000(XYZ_to_Lab_relative(ours, D50_XYZ), XYZ_to_Lab_relative(theirs, D50_XYZ))
    # LittleCMS evaluates these tags at 16-bit precision (tests/calib/test_lut_model.py)
    assert dE.mean() < 0.01 and dE.max() < 0.1


@pytest.mark.parametrize("kind", ["matrix", "lut-v2", "lut-v4"])
def test_rgb_to_xyz_to_rgb_within_one_16_bit_code(profiles, kind):
    """Through the command's JSON, both ways, over the whole cube."""
    RGB = _grid_RGB()
    forward = _rows(profiles[kind], "--rgb", RGB, "--scale", "1")
    XYZ = np.array([r["relative"]["XYZ"] for r in forward])
    back = _rows(profiles[kind], "--xyz", XYZ, "--scale", "1")
    assert all(r["in_gamut"] and r["same_colour_codes"] is None for r in back)
    assert np.abs(np.array([r["RGB"] for r in back]) - RGB).max() <= CODE_16


def _near_black_grid() -> np.ndarray:
    """Every combination of 0, near-0 and higher 16-bit codes on the three channels."""
    codes = np.array([0, 1, 2, 3, 5, 10, 17, 30, 64, 100, 300, 1000, 3277, 30000, 65535])
    return codes[np.array(list(np.ndindex(len(codes), len(codes), len(codes))))] / 65535.0


@pytest.mark.parametrize("kind", ["matrix", "lut-v2", "lut-v4"])
def test_round_trips_within_one_code_down_to_black(profiles, kind):
    """The tables rise wherever the curves do: every code near black comes back.

    (Rounded entry by entry, a 4096-entry table of the GOG curve held one colour for up
    to 48 codes near black, and the matrix profile's round trip came back up to 36 codes
    off; the LUT profile's A curves held one colour for the first 300-1000 codes, and its
    round trip came back up to 492 codes off on this grid.)
    """
    RGB = _near_black_grid()
    forward = _rows(profiles[kind], "--rgb", RGB, "--scale", "1")
    back = _rows(profiles[kind], "--xyz", [r["relative"]["XYZ"] for r in forward], "--scale", "1")
    assert all(r["in_gamut"] and r["same_colour_codes"] is None for r in back)
    assert np.abs(np.array([r["RGB"] for r in back]) - RGB).max() <= CODE_16


@pytest.mark.parametrize(("kind", "channel"), [("lut-v2", 1), ("lut-v4", 0)])
def test_lut_profile_round_trips_every_code_of_a_channel_and_near_black(profiles, kind, channel):
    """Through the Python API: all 65536 codes of one channel (the others 0), and codes
    0 to 64 on every channel at once; each comes back within one code, the only RGB
    (to a code) that shows its colour. (Before the A curves rose a code an entry: up to
    956 codes off on the green ramp, 64 on the codes 0 to 64, where all showed black.)
    """
    from calib.lookup import read_lookup

    lookup = read_lookup(str(profiles[kind]))
    a2b = lookup.colour.profile.tags["A2B0"]
    for curve in a2b.input_tables if kind == "lut-v2" else a2b.a_curves:
        assert np.diff(curve.codes.astype(int)).min() >= 1  # the woled's curves rise
    ramp = np.zeros((65536, 3))
    ramp[:, channel] = np.arange(65536) / 65535.0
    low = np.random.default_rng(11).integers(0, 65, (500, 3)) / 65535.0
    greys = np.repeat(np.arange(65)[:, None], 3, axis=1) / 65535.0
    RGB = np.vstack([ramp, low, greys])
    back, outside = lookup.colour.PCS_to_RGB(lookup.colour.RGB_to_PCS(RGB))
    assert not np.any(outside)
    assert np.abs(np.clip(back, 0.0, 1.0) - RGB).max() <= CODE_16
    assert all(same is None for same in lookup.same_colour_codes(np.clip(back, 0.0, 1.0)))


def test_a_flat_table_is_flagged_with_the_codes_that_show_the_colour(tmp_path):
    """A pure 2.2 power rounded into a 4096-entry table is 0 for the first 305 codes
    (ArgyllCMS and older profiles hold such tables): no inverse can tell those codes
    apart, and the lookup says which show the colour instead of pretending."""
    from profiles.icc import write_profile
    from profiles.icc.build import build_display_profile
    from profiles.icc.curves import ParametricCurve, TabulatedCurve

    colorants = np.array([[0.41, 0.36, 0.18], [0.21, 0.72, 0.07], [0.02, 0.12, 0.95]])
    curves = [TabulatedCurve.from_curve(ParametricCurve(0, (2.2,)), 4096)] * 3
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colorants.sum(axis=1),
        curves=curves,
        luminance_cd_m2=100.0,
        description="flat near black",
        version=2,
    )
    path = write_profile(profile, tmp_path / "flat.icc")
    first = int(np.argmax(curves[0].codes > 0))  # the first entry above 0
    run_end = int(np.floor((first - 1) * 65535 / 4095))  # the last code showing black
    RGB = np.array([[10, 0, 0], [300, 300, 300], [30000, 20, 65535], [5000, 5000, 5000]])
    forward = _rows(path, "--rgb", RGB / 65535.0, "--scale", "1")
    back = _rows(path, "--xyz", [r["relative"]["XYZ"] for r in forward], "--scale", "1")
    same = [r["same_colour_codes"] for r in back]
    assert same[0] == {name: [0, run_end] for name in "RGB"}
    assert same[1] == same[0]
    assert same[2] == {"G": [0, run_end]}  # red and blue tell their codes apart
    assert same[3] is None
    got = np.array([r["RGB"] for r in back]) * 65535.0
    for row, expected, runs in zip(got, RGB, same, strict=True):
        for c, name in enumerate("RGB"):
            low, high = (runs or {}).get(name, (expected[c], expected[c]))
            assert low - 1 <= row[c] <= high + 1 and low <= expected[c] <= high
    # every code of a channel up to 2000: back within one code, or in the run flagged
    # (a value just above a flat run used to come back inside it: code 497 as 484.96)
    from calib.lookup import read_lookup

    lookup = read_lookup(str(path))
    ramp = np.zeros((2001, 3))
    ramp[:, 0] = np.arange(2001) / 65535.0
    back, _ = lookup.colour.PCS_to_RGB(lookup.colour.RGB_to_PCS(ramp))
    same = lookup.same_colour_codes(back)
    for code, found, runs in zip(range(2001), back[:, 0] * 65535.0, same, strict=True):
        low, high = (runs or {}).get("R", (code, code))
        assert low - 1 <= found <= high + 1 and low <= code <= high
    text = run_calib_in_process("lookup", str(path), "--xyz", "0,0,0")
    assert text.returncode == 0, text.stderr
    assert f"NOT UNIQUE: 16-bit codes R 0–{run_end}, G 0–{run_end}, B 0–{run_end}" in text.stdout


def test_a_curve_black_up_to_a_threshold_round_trips_just_above_it(tmp_path):
    """A v4 GOG ``para`` with an input offset is black up to X = −b/a and rises from there
    as a power: the codes just above come back within one code (interpolating the
    inverse's samples instead of bisecting the curve brought them back up to 1.3 codes
    off), and those below are flagged as one colour."""
    from profiles.icc import write_profile
    from profiles.icc.build import build_display_profile
    from profiles.icc.curves import ParametricCurve

    gain, gamma, black = 1.0155, 1.9, 0.0012
    scale = (1.0 - black) ** (1.0 / gamma)
    threshold = (gain - 1.0) / gain  # -b/a
    curve = ParametricCurve(
        4, (gamma, gain * scale, (1 - gain) * scale, 0.0, threshold, black, black)
    )
    colorants = np.array([[0.41, 0.36, 0.18], [0.21, 0.72, 0.07], [0.02, 0.12, 0.95]])
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colorants.sum(axis=1),
        curves=[curve] * 3,
        luminance_cd_m2=100.0,
        description="gog",
        version=4,
    )
    from calib.lookup import read_lookup

    lookup = read_lookup(str(write_profile(profile, tmp_path / "gog.icc")))
    threshold = lookup.colour.profile.curves[1].params[4] * 65535  # as stored
    codes = np.arange(int(threshold) - 20, int(threshold) + 200)
    RGB = np.full((len(codes), 3), 0.5)  # red and blue off their black runs
    RGB[:, 1] = codes / 65535.0
    back, _ = lookup.colour.PCS_to_RGB(lookup.colour.RGB_to_PCS(RGB))
    same = lookup.same_colour_codes(back)
    for code, found, runs in zip(codes, back[:, 1] * 65535, same, strict=True):
        if code < threshold:
            assert runs is not None and runs["G"][0] == 0 and code <= runs["G"][1]
        elif runs is None:
            assert abs(found - code) <= 1.0
        else:  # a code a hair above the threshold shows black to 1e-12
            assert runs["G"][0] <= code <= runs["G"][1]


@pytest.mark.parametrize("kind", ["matrix", "lut-v2"])
def test_near_black_the_colour_comes_back(profiles, kind):
    rng = np.random.default_rng(3)
    RGB = rng.random((100, 3)) * np.array([0.05, 1.0, 1.0])  # red below 5 %
    RGB = np.vstack([RGB, np.eye(3), np.zeros((1, 3))])
    forward = _rows(profiles[kind], "--rgb", RGB, "--scale", "1")
    back = _rows(profiles[kind], "--xyz", [r["relative"]["XYZ"] for r in forward], "--scale", "1")
    assert all(r["in_gamut"] for r in back)
    assert max(r["delta_E2000"] for r in back) < 0.02
    shown = np.array([r["shown"]["relative"]["Lab"] for r in back])
    assert delta_E2000(shown, [r["relative"]["Lab"] for r in forward]).max() < 0.02


def test_text_output_inverts_to_within_one_code(profiles):
    """The printed digits are enough: the text of a forward lookup, looked up back."""
    RGB = _grid_RGB(low=0.05)[:40]
    args = [a for row in RGB for a in ("--rgb", ",".join(f"{v:.9f}" for v in row))]
    forward = run_calib_in_process("lookup", str(profiles["matrix"]), *args, "--scale", "1")
    assert forward.returncode == 0, forward.stderr
    XYZ = [line.split("XYZ ")[1].split(" |")[0] for line in forward.stdout.splitlines()]
    assert len(XYZ) == len(RGB)
    back_args = [a for text in XYZ for a in ("--xyz", text.replace(" ", ","))]
    back = run_calib_in_process("lookup", str(profiles["matrix"]), *back_args, "--scale", "1")
    assert back.returncode == 0, back.stderr
    lines = back.stdout.splitlines()
    assert all(line.endswith("(in gamut)") for line in lines)
    got = np.array([[float(v) for v in line.split("RGB ")[1].split()[:3]] for line in lines])
    assert np.abs(got - RGB).max() <= CODE_16


def test_absolute_inputs_are_the_displays_own_colour_in_cd_m2(profiles):
    path = str(profiles["matrix"])
    white = _lookup_json(path, "--rgb", "255,255,255")["results"][0]
    absolute = white["absolute"]["XYZ_cd_m2"]
    assert white["relative"]["XYZ"] == pytest.approx([96.42, 100.0, 82.49], abs=0.01)
    x, y, _ = white["absolute"]["xyY_cd_m2"]
    assert (x, y) == pytest.approx((0.3127, 0.329), abs=0.01)  # the display's D65-ish white
    back = _lookup_json(path, "--absolute", "--xyz", ",".join(map(str, absolute)))["results"][0]
    assert back["RGB_scaled"] == pytest.approx([255, 255, 255], abs=255 * CODE_16)
    assert back["in_gamut"]
    # the same numbers read as relative are a bluish colour, not the white
    relative = _lookup_json(path, "--xyz", ",".join(map(str, absolute)))["results"][0]
    assert relative["requested"]["Lab"][2] < -10
    xyY = _lookup_json(path, "--absolute", "--xyY", f"{x},{y},{absolute[1] / 2}")["results"][0]
    assert xyY["shown"]["absolute"]["xyY_cd_m2"][2] == pytest.approx(absolute[1] / 2, rel=1e-6)


def test_values_from_stdin_one_a_line(profiles):
    text = "# R G B\n255 128 0\n\n0,0,255  # blue\n"
    result = subprocess.run(
        [sys.executable, "-m", "calib", "lookup", str(profiles["matrix"]), "--json"],
        input=text,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)["results"]
    assert [r["input"]["values"] for r in rows] == [[255, 128, 0], [0, 0, 255]]
    assert [r["input"]["where"] for r in rows] == ["stdin line 2", "stdin line 4"]
    direct = _lookup_json(str(profiles["matrix"]), "--rgb", "255,128,0")["results"][0]
    assert rows[0]["relative"] == direct["relative"]
    bad = subprocess.run(
        [sys.executable, "-m", "calib", "lookup", str(profiles["matrix"]), "--lab", "-"],
        input="50 0 0\n50 0\n",
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        check=False,
    )
    assert bad.returncode == 1
    assert bad.stderr.startswith("calib: error: stdin line 2:") and bad.stderr.count("\n") == 1


def _edited(source: Path, target: Path, **changes: object) -> Path:
    from profiles.icc import read_profile, write_profile

    return write_profile(dataclasses.replace(read_profile(source), **changes), target)


def test_bad_input_is_one_line_and_a_non_zero_exit(profiles, tmp_path):
    path = str(profiles["matrix"])
    scanner = _edited(profiles["matrix"], tmp_path / "scanner.icc", device_class="scnr")
    cases = {
        ("--rgb", "1,2"): "not three numbers",
        ("--rgb", "256,0,0"): "outside 0 to 255",
        ("--rgb", "2,0,0", "--scale", "1"): "outside 0 to 1",
        ("--rgb", "nan,0,0"): "not finite",
        ("--rgb", "red,0,0"): "not three numbers",
        ("--xyz", "1,inf,2"): "not finite",
        ("--xyY", "0.3,0,20"): "x and y must lie in (0, 1)",
        ("--lab", "-5,0,0"): "L* below 0",
        ("--absolute", "--lab", "50,0,0"): "not with --absolute",
        ("--to", "HSV", "--rgb", "1,1,1"): "HSV",
    }
    for args, words in cases.items():
        result = run_calib_in_process("lookup", path, *args)
        assert result.returncode != 0, args
        assert words in result.stderr and result.stderr.count("\n") == 1, (args, result.stderr)
        assert "Traceback" not in result.stderr
    for profile, words in (
        (str(scanner), "not a display profile"),
        (str(tmp_path / "missing.icc"), "cannot read"),
    ):
        result = run_calib_in_process("lookup", profile, "--rgb", "1,1,1")
        assert result.returncode == 1 and words in result.stderr, result.stderr
        assert result.stderr.count("\n") == 1


def test_a_profile_that_is_not_rgb_is_refused(profiles, tmp_path):
    from profiles.icc import read_profile, write_profile
    from profiles.icc.curves import TabulatedCurve
    from profiles.icc.profile import ICCProfile

    grey = ICCProfile(
        colour_space="GRAY",
        tags={"wtpt": np.asarray(D50_XYZ), "kTRC": TabulatedCurve(gamma=2.2)},
    )
    path = write_profile(grey, tmp_path / "grey.icc")
    assert read_profile(path).colour_space == "GRAY"
    result = run_calib_in_process("lookup", str(path), "--rgb", "1,1,1")
    assert result.returncode == 1
    assert "not an RGB profile" in result.stderr and result.stderr.count("\n") == 1


@pytest.mark.parametrize("space", ["XYZ", "xyY", "Lab", "LCh"])
def test_to_prints_the_space_asked_for(profiles, space):
    path = str(profiles["lut-v2"])
    text = run_calib_in_process("lookup", path, "--rgb", "255,128,0", "--to", space)
    assert text.returncode == 0, text.stderr
    row = _lookup_json(path, "--rgb", "255,128,0")["results"][0]
    printed = text.stdout.split(f"-> {space} ")[1].split(" |")[0].split()
    assert [float(v) for v in printed] == pytest.approx(row["relative"][space], abs=1e-5)
    L, C, h = row["relative"]["LCh"]
    _, a, b = row["relative"]["Lab"]
    assert (C, h) == pytest.approx((np.hypot(a, b), np.degrees(np.arctan2(b, a)) % 360))
    assert 30 < h < 90  # orange


def test_a_lut_profile_with_no_flat_table_round_trips_everywhere(tmp_path):
    """A 17³ A2B0 with identity curves (not additive): codes near black come back too."""
    from profiles.icc import write_profile
    from tests.calib.test_verification_figures import _lut_profile

    path = write_profile(_lut_profile(), tmp_path / "lut17.icc")
    rng = np.random.default_rng(5)
    RGB = np.vstack([_grid_RGB(), rng.random((100, 3)) * 0.02])
    forward = _rows(path, "--rgb", RGB, "--scale", "1")
    back = _rows(path, "--xyz", [r["relative"]["XYZ"] for r in forward], "--scale", "1")
    assert all(r["in_gamut"] for r in back)
    assert np.abs(np.array([r["RGB"] for r in back]) - RGB).max() <= CODE_16
