"""Profiles the tool writes, read back by LittleCMS and ArgyllCMS.

- LittleCMS opens every profile (v2 and v4) and its transform agrees with the
  fitted model to within 0.05 ΔE2000.
- ArgyllCMS ``iccdump -v3`` reads the v2 profile without complaint (this
  ArgyllCMS, 2.3.1, reads no v4 profile at all: see tests/profiles).
- ``profcheck -k`` against the measurements gives the error the tool reported.
- ``calib profile`` on ArgyllCMS-written .ti3 files is at least as accurate
  against the true display as ``colprof -ag`` and ``-as`` on the same files.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys

import colour
import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.colorimetry import D50_XYZ, delta_E2000
from calib.fit import fit_readings
from calib.model import DISPLAY_MODEL_METHODS
from calib.specs import run_specs
from profiles import lcms
from profiles.argyll import read_ti3
from tests.helpers import require_tool

pytestmark = [pytest.mark.argyll, pytest.mark.lcms]


def run(cmd, cwd, timeout=120):
    result = subprocess.run(
        cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL
    )
    assert result.returncode == 0, f"{cmd}: {result.stdout}\n{result.stderr}"
    return result.stdout + result.stderr


def profcheck(ti3, icc, cwd):
    output = run([require_tool("profcheck"), "-k", str(ti3), str(icc)], cwd)
    match = re.search(r"max\. = ([\d.]+), avg\. = ([\d.]+)", output)
    assert match, output
    return float(match.group(2)), float(match.group(1))


def model_PCS_Lab(model, RGB):
    """The model's prediction in the ICC PCS: relative to its white, Bradford to D50."""
    white = model.white_XYZ_cd_m2
    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], D50_XYZ, transform="Bradford"
    )
    XYZ = model.XYZ_cd_m2(RGB) / white[1]
    return colour.XYZ_to_Lab(XYZ @ cat.T, colour.XYZ_to_xy(D50_XYZ))


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """One calibration of the simulated ips display, written as v2 and v4."""
    root = tmp_path_factory.mktemp("calibrated")
    report = run_calibration(
        run_specs(output=root / "v2.icc", icc_version=2, model="matrix-shaper")
    ).to_json()
    ti3 = read_ti3(root / "v2.ti3")
    fit = fit_readings(ti3.RGB[:63], ti3.XYZ_cd_m2[:63], model="matrix-shaper")
    return root, report, ti3, fit


@pytest.mark.parametrize("version", [2, 4])
@pytest.mark.parametrize("method", [m for m in DISPLAY_MODEL_METHODS if m.startswith("matrix")])
def test_littlecms_agrees_with_the_model(calibrated, method, version):
    root, _, ti3, _ = calibrated
    result = fit_readings(ti3.RGB, ti3.XYZ_cd_m2, model=method)
    profile = result.model.to_icc_profile(description=f"{method} v{version}", version=version)
    RGB = np.vstack(
        [np.random.default_rng(4).random((400, 3)), np.linspace(0, 1, 33)[:, None] * [1, 1, 1]]
    )
    Lab_lcms = lcms.transform_RGB_to_Lab(profile.to_bytes(), RGB)
    dE = delta_E2000(Lab_lcms, model_PCS_Lab(result.model, RGB))
    assert dE.max() <= 0.05, dE.max()


def test_iccdump_reads_the_v2_profile_cleanly(calibrated):
    root, _, _, _ = calibrated
    output = run([require_tool("iccdump"), "-v3", str(root / "v2.icc")], root)
    assert not re.search(r"warning|error", output, re.IGNORECASE), output
    for tag in ("desc", "cprt", "wtpt", "chad", "rXYZ", "gXYZ", "bXYZ", "rTRC", "lumi"):
        assert f"'{tag}'" in output


def test_profcheck_gives_the_error_the_tool_reported(calibrated):
    root, report, ti3, _ = calibrated
    n_fit, n_verify = report["patches"]["fit"], report["patches"]["verify"]
    fit, held = report["fit_dE2000"], report["heldout_dE2000"]
    expected_mean = (fit["mean"] * n_fit + held["mean"] * n_verify) / (n_fit + n_verify)
    expected_max = max(fit["max"], held["max"])
    mean, maximum = profcheck(root / "v2.ti3", root / "v2.icc", root)
    assert mean == pytest.approx(expected_mean, abs=0.002)
    assert maximum == pytest.approx(expected_max, abs=0.002)


def test_calib_profile_reports_what_profcheck_finds_on_an_argyll_ti3(tmp_path):
    """An ArgyllCMS-written .ti3 (fakeread, no luminance keyword) through calib profile."""
    run([require_tool("targen"), "-v0", "-d3", "-f80", "chart"], tmp_path)
    shutil.copy("/usr/share/color/argyll/ref/sRGB.icm", tmp_path / "display.icm")
    run([require_tool("fakeread"), "-r", "0.2", "display.icm", "chart"], tmp_path)
    out = run(
        [sys.executable, "-m", "calib", "profile", "chart.ti3", "-o", "chart.icc",
         "--icc-version", "2", "--json"],
        tmp_path,
    )  # fmt: skip
    report = json.loads(out[out.index("{") :])
    mean, maximum = profcheck(tmp_path / "chart.ti3", tmp_path / "chart.icc", tmp_path)
    assert report["fit_dE2000"]["mean"] == pytest.approx(mean, abs=0.002)
    assert report["fit_dE2000"]["max"] == pytest.approx(maximum, abs=0.002)


def _truth_Lab(display, RGB):
    white = display.XYZ_cd_m2(np.ones(3))
    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], D50_XYZ, transform="Bradford"
    )
    return colour.XYZ_to_Lab((display.XYZ_cd_m2(RGB) / white[1]) @ cat.T, colour.XYZ_to_xy(D50_XYZ))


@pytest.mark.parametrize("preset", ["ips", "wide"])
def test_at_least_as_accurate_as_colprof_g_and_s(tmp_path, preset):
    """Same .ti3 (targen chart measured on a simulated display) → colprof and calib."""
    from calib.sequence import Runner
    from drivers.sim import make_simulation
    from profiles.argyll import read_ti1, write_ti3

    run([require_tool("targen"), "-v0", "-d3", "-f60", "chart"], tmp_path)
    RGB = read_ti1(tmp_path / "chart.ti1").RGB
    display, meter, generator = make_simulation(preset, seed=7)
    patches = Runner(generator, meter, display.clock).run(
        RGB, [str(i + 1) for i in range(len(RGB))]
    )
    write_ti3(tmp_path / "chart.ti3", RGB, np.array([p.reading.XYZ_cd_m2 for p in patches]))
    errors = {}
    evaluation = np.random.default_rng(11).random((600, 3))
    truth = _truth_Lab(display, evaluation)
    for kind in ("g", "s"):
        shutil.copy(tmp_path / "chart.ti3", tmp_path / f"a{kind}.ti3")
        run([require_tool("colprof"), "-qm", f"-a{kind}", f"a{kind}"], tmp_path, timeout=300)
        Lab = lcms.transform_RGB_to_Lab((tmp_path / f"a{kind}.icc").read_bytes(), evaluation)
        errors[kind] = delta_E2000(Lab, truth).mean()
    run(
        [sys.executable, "-m", "calib", "profile", "chart.ti3", "-o", "ours.icc", "--json"],
        tmp_path,
    )
    ours = delta_E2000(
        lcms.transform_RGB_to_Lab((tmp_path / "ours.icc").read_bytes(), evaluation), truth
    )
    assert ours.mean() <= min(errors.values()) * 1.02, (ours.mean(), errors)
