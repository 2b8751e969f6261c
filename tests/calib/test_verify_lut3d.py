"""``calib verify --lut3d``: patches through a 3-D LUT, in software or the simulator's LUT box."""

from __future__ import annotations

import json
from pathlib import Path

import colour
import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.colorimetry import D50_XYZ, delta_E2000
from calib.devices import Devices
from calib.lut3d import LUT3DSpec, build_lut3d
from calib.specs import DeviceSpec, run_specs
from calib.verification.charts import load_chart
from calib.verification.figures import PCS_to_Lab, measured_to_PCS
from calib.verification.lut3d import LUT3D_WHITES, LUT3DVerify, _mapping, lut3d_expected
from calib.verification.run import VerifySpec, verify_profile
from drivers.sim import make_simulation
from profiles.argyll import read_ti3
from profiles.icc import read_profile
from profiles.lut3d import LUT3D, read_lut3d, write_lut3d
from tests.helpers import run_calib_in_process

SMALL_PLAN = {"patches": 8, "verify": 4, "grey_steps": 5, "ramp_steps": 4, "settle_time_s": 0.1}
NOISE_FREE = {"noise_fraction": 0.0, "noise_floor_cd_m2": 0.0}
LINK_BITS = 16  # the simulator's generator takes 16-bit code values


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A matrix profile of the simulated IPS display and its rec709 LUT (17³), made once."""
    folder = tmp_path_factory.mktemp("verify_lut3d")
    profile = folder / "ips.icc"
    run_calibration(run_specs(output=profile, preset="ips", model="matrix-gog", **SMALL_PLAN))
    cube = folder / "rec709.cube"
    write_lut3d(cube, LUT3D(build_lut3d(LUT3DSpec(profile, size=17)).table))
    return profile, cube


def truth_Lab(XYZ_cd_m2: np.ndarray, white_XYZ_cd_m2: np.ndarray) -> np.ndarray:
    return PCS_to_Lab(measured_to_PCS(XYZ_cd_m2, white_XYZ_cd_m2))


def software_truth(cube: Path, RGB: np.ndarray, bit_depth: int = 8) -> np.ndarray:
    """The noise-free XYZ of code values shown through the LUT in software, by colour-science."""
    display, _, _ = make_simulation("ips")
    table = colour.io.read_LUT(str(cube))  # an independent reader and interpolator
    top = 2**bit_depth - 1
    nominal = np.round(np.clip(RGB, 0, 1) * top) / top
    looked_up = table.apply(nominal, interpolator=colour.algebra.table_interpolation_tetrahedral)
    sent = np.round(np.clip(looked_up, 0, 1) * (2**LINK_BITS - 1)) / (2**LINK_BITS - 1)
    return display.XYZ_cd_m2(sent)


def test_the_expected_colours_are_bt1886_rec709_on_the_display_black(made):
    profile, _ = made
    chart = load_chart("extended")
    mapping = _mapping(LUT3DVerify(Path("x.cube")), profile)
    expected = lut3d_expected(mapping, chart.RGB)
    # independently: colour-science's BT.1886 with the profile's black, BT.709 primaries,
    # Bradford D65 → D50 (the relative intent's native white)
    black_Y = float(read_profile(profile).RGB_to_XYZ(np.zeros(3))[1])
    linear = colour.models.eotf_BT1886(chart.RGB, L_B=black_Y, L_W=1.0)
    space = colour.RGB_COLOURSPACES["ITU-R BT.709"]
    XYZ = linear @ np.asarray(space.matrix_RGB_to_XYZ).T
    PCS = colour.chromatic_adaptation(
        XYZ, colour.xy_to_XYZ(space.whitepoint), D50_XYZ, method="Von Kries", transform="Bradford"
    )
    dE = delta_E2000(PCS_to_Lab(PCS), PCS_to_Lab(expected.expected_XYZ))
    assert np.max(dE) < 0.02, np.max(dE)
    assert np.array_equal(expected.RGB_sent, chart.RGB)
    by_name = dict(zip(chart.patch_names, expected.out_of_gamut, strict=True))
    assert not by_name["grey 50 %"] and 0 < sum(by_name.values()) < len(chart) // 2


@pytest.mark.parametrize("where", ["software", "display"])
def test_a_noise_free_meter_reports_the_truth(made, tmp_path, where):
    profile, cube = made
    display, meter, generator = make_simulation("ips", colorimeter_kwargs=NOISE_FREE)
    devices = Devices(generator, meter, display.clock)
    spec = VerifySpec(profile, output=tmp_path / "v.ti3", lut3d=LUT3DVerify(cube, where=where))
    report = verify_profile(spec, DeviceSpec(preset="ips", settle_time_s=1.0), devices=devices)
    chart = load_chart("extended")
    if where == "software":
        truth = software_truth(cube, chart.RGB)
        white = software_truth(cube, np.ones((1, 3)))[0]
    else:  # the display's truth through its own LUT box (unloaded after the run)
        assert display.lut_box.lut is None
        display.load_lut3d(read_lut3d(cube))
        truth, white = display.XYZ_cd_m2(chart.RGB), display.XYZ_cd_m2(np.ones(3))
    measured = np.array([row.measured_XYZ_cd_m2 for row in report.patches])
    np.testing.assert_allclose(measured, truth, rtol=2e-3, atol=2e-3)
    expected_Lab = np.array([row.expected_Lab for row in report.patches])
    true_mean = float(delta_E2000(expected_Lab, truth_Lab(truth, white)).mean())
    assert report.figures.delta_E["2000"]["mean"] == pytest.approx(true_mean, abs=0.02)
    assert 0.1 < true_mean < 2.0  # the LUT is good, not perfect (gamut, a 17³ grid)
    assert report.against == "rec709 through the 3-D LUT"
    assert any(where_word in " ".join(report.notes) for where_word in ("software", "LUT box"))
    assert len(read_ti3(spec.journal_path).RGB) == len(chart) + LUT3D_WHITES  # white references


def test_both_paths_give_the_same_readings_within_quantisation(made, tmp_path):
    profile, cube = made
    readings = []
    for where in ("software", "display"):
        display, meter, generator = make_simulation(
            "ips", bit_depth=10, colorimeter_kwargs=NOISE_FREE
        )
        spec = VerifySpec(
            profile,
            chart="random:40",
            output=tmp_path / f"{where}.ti3",
            lut3d=LUT3DVerify(cube, where=where),
        )
        report = verify_profile(
            spec,
            DeviceSpec(preset="ips", settle_time_s=1.0, bit_depth=10),
            devices=Devices(generator, meter, display.clock),
        )
        readings.append(np.array([row.measured_XYZ_cd_m2 for row in report.patches]))
    # the box rounds to 12 bits, then nothing; software to 16 bits, then the 10-bit panel
    np.testing.assert_allclose(readings[0], readings[1], rtol=6e-3, atol=0.02)
    assert np.max(np.abs(readings[0] - readings[1])) > 0  # two paths, not one


def test_the_cli_with_noise_reports_within_a_third_of_the_truth(made, tmp_path):
    profile, cube = made
    html = tmp_path / "r.html"
    result = run_calib_in_process(
        "verify", str(profile), "--lut3d", str(cube), "--source", "rec709", "--settle", "1",
        "--html", str(html), "-o", str(tmp_path / "n.ti3"), "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    chart = load_chart("extended")
    truth = software_truth(cube, chart.RGB)
    white = software_truth(cube, np.ones((1, 3)))[0]
    expected_Lab = np.array([row["expected_Lab"] for row in report["patches"]])
    true_mean = float(delta_E2000(expected_Lab, truth_Lab(truth, white)).mean())
    reported = report["figures"]["delta_E"]["2000"]["mean"]
    assert abs(reported - true_mean) <= true_mean / 3, (reported, true_mean)
    assert report["against"] == "rec709 through the 3-D LUT"
    flagged = [row["name"] for row in report["patches"] if row["out_of_gamut"]]
    assert flagged and report["figures"]["out_of_gamut"] == len(flagged)
    page = html.read_text()
    assert "3-D LUT" in page and str(cube) in page and "BT.1886" in page
    assert "<script src" not in page and "<link" not in page  # self-contained


def _bad_cube(folder: Path) -> Path:
    path = folder / "bad.cube"
    path.write_text("LUT_3D_SIZE 2\n0 0 0\n1 0 0\nnot numbers here\n")
    return path


def _shaper_cube(folder: Path) -> Path:
    path = folder / "shaper.cube"
    lines = ["LUT_3D_SIZE 2", "DOMAIN_MIN 0 0 0", "DOMAIN_MAX 4 4 4"]
    lines += [f"{b} {g} {r}" for r in (0, 1) for g in (0, 1) for b in (0, 1)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_bad_input_gets_one_line_errors(made, tmp_path):
    profile, cube = made
    p, c = str(profile), str(cube)
    cases = [
        ([p, "--lut3d", str(_bad_cube(tmp_path))], "bad.cube:4"),
        ([p, "--lut3d", str(_shaper_cube(tmp_path))], "is not 0..1"),
        ([p, "--lut3d", str(tmp_path / "none.cube")], "none.cube: no such file"),
        ([p, "--lut3d", c, "--against", "srgb"], "--against and --lut3d"),
        ([p, "--source", "srgb"], "--source is for --lut3d"),
        ([p, "--lut3d", c, "--lut3d-in", "display", "--meter", "k10", "--port", "/dev/null"],
         "only the built-in simulated display"),
        ([p, "--lut3d", c, "--tone", "hlg"], "--tone hlg: not a tone curve"),
    ]  # fmt: skip
    for args, message in cases:
        result = run_calib_in_process("verify", *args, "-o", str(tmp_path / "e.ti3"))
        assert result.returncode != 0, args
        assert message in result.stderr, (args, result.stderr)
        assert "Traceback" not in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr


@pytest.mark.parametrize(
    ("built", "told", "distinct"),
    [
        # the IPS white is near D65: its source white is about its native one
        ({"white": "source"}, {"white": "source"}, False),
        ({"tone": "gamma:2.2"}, {"tone": "gamma:2.2"}, True),
        ({"input_range": "video", "output_range": "full"}, {"input_range": "video"}, True),
    ],
)
def test_what_the_lut_was_built_for_is_what_is_expected(made, tmp_path, built, told, distinct):
    profile, _ = made
    cube = tmp_path / "t.cube"
    write_lut3d(cube, LUT3D(build_lut3d(LUT3DSpec(profile, size=33, **built)).table))
    display, meter, generator = make_simulation("ips", colorimeter_kwargs=NOISE_FREE)
    spec = VerifySpec(profile, output=tmp_path / "t.ti3", lut3d=LUT3DVerify(cube, **told))
    report = verify_profile(
        spec,
        DeviceSpec(preset="ips", settle_time_s=1.0),
        devices=Devices(generator, meter, display.clock),
    )
    chart = load_chart("extended")
    sent = np.array([row.RGB_sent for row in report.patches])
    if told.get("input_range") == "video":  # the chart's levels as 16..235
        np.testing.assert_allclose(sent, (16 + 219 * chart.RGB) / 255)
    truth = software_truth(cube, sent)
    white = software_truth(cube, np.ones((1, 3)))[0]
    expected_Lab = np.array([row.expected_Lab for row in report.patches])
    dE = delta_E2000(expected_Lab, truth_Lab(truth, white))
    assert report.figures.delta_E["2000"]["mean"] == pytest.approx(float(dE.mean()), abs=0.02)
    inside = ~np.array([row.out_of_gamut for row in report.patches])
    assert float(dE[inside].mean()) < 0.6  # the LUT does what it was built for
    if not distinct:
        return
    # told something else, the same LUT misses
    wrong = VerifySpec(profile, output=tmp_path / "w.ti3", lut3d=LUT3DVerify(cube))
    display, meter, generator = make_simulation("ips", colorimeter_kwargs=NOISE_FREE)
    missed = verify_profile(
        wrong,
        DeviceSpec(preset="ips", settle_time_s=1.0),
        devices=Devices(generator, meter, display.clock),
    )
    assert missed.figures.delta_E["2000"]["mean"] > report.figures.delta_E["2000"]["mean"] + 0.3
