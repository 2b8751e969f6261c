"""``calib load`` and ``calib install`` under Xvfb, read back through the X server.

The ramps are read back with RandR (:mod:`drivers.screen.randr`), the ``_ICC_PROFILE``
property with ``xprop`` (one subprocess per command) and with Xlib. Bad input ends in one
``calib: error:`` line and exit status 1.
"""

from __future__ import annotations

import datetime as dt
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from calib.cli import main
from drivers.curves import curves_to_ramp, identity_curves
from drivers.screen.icc import get_icc_profile
from drivers.screen.randr import read_ramps
from profiles.argyll import write_cal
from profiles.icc.build import build_display_profile
from profiles.icc.curves import ParametricCurve
from profiles.icc.profile import write_profile
from tests.drivers import test_window
from tests.drivers.test_window import Xvfb
from tests.helpers import require_tool, run_calib

#: The patch window tests' Xvfb (a fixture of this module too).
xvfb = test_window.xvfb

VCGT = 0.02 + 0.96 * np.linspace(0, 1, 1024)[:, None] ** np.array([1.0, 0.9, 1.1])
CAL = np.linspace(0, 1, 256)[:, None] ** np.array([1.2, 1.0, 0.8])


def display_profile(path: Path, vcgt: np.ndarray | None) -> Path:
    colorants = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    )
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colorants.sum(axis=1),
        curves=[ParametricCurve(0, (2.2,))] * 3,
        luminance_cd_m2=120.0,
        description="Load test display",
        created=dt.datetime(2024, 1, 2, tzinfo=dt.UTC),
        version=2,
        vcgt=vcgt,
    )
    return write_profile(profile, path)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("load")
    falling = folder / "falling.cal"
    write_cal(falling, np.linspace(0, 1, 4)[:, None] * [1.0, 1.0, 1.0])
    text = falling.read_text().replace(
        "0.66666667 0.66666667 0.66666667", "0.66666667 0.66666667 0.20000000"
    )
    falling.write_text(text)
    return {
        "icc": display_profile(folder / "display.icc", VCGT),
        "plain": display_profile(folder / "plain.icc", None),
        "cal": write_cal(folder / "display.cal", CAL),
        "falling": falling,
        "truncated": folder / "truncated.icc",
    }


@pytest.fixture(scope="module", autouse=True)
def _truncated(files: dict[str, Path]) -> None:
    files["truncated"].write_bytes(files["icc"].read_bytes()[:300])


def calib(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """Run ``calib ARGS`` in this process; return (exit status, stdout, stderr)."""
    try:
        main(list(args))
        status = 0
    except SystemExit as exc:
        status = int(exc.code or 0)
    out, err = capsys.readouterr()
    return status, out, err


def test_load_sets_the_vcgt_and_show_says_it_matches(
    xvfb: Xvfb, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    screen = xvfb.screen(0)
    status, out, err = calib(capsys, "load", str(files["icc"]), "--screen", screen)
    assert (status, err) == (0, "")
    assert f"into output screen on {screen} (256 entries)" in out
    ramp = read_ramps(display_name=screen)["screen"]
    # The 1024-entry vcgt resampled to Xvfb's 256 entries, green's read back as computed.
    green = np.interp(np.linspace(0, 1, 256), np.linspace(0, 1, 1024), VCGT[:, 1])
    assert np.abs(ramp[:, 1].astype(int) - np.rint(green * 65535)).max() <= 1
    assert ramp[0].tolist() == [round(0.02 * 65535)] * 3
    status, out, _ = calib(capsys, "load", "--show", str(files["icc"]), "--screen", screen)
    assert status == 0
    assert "output screen: 256 entries, R 0.0200..0.9800" in out
    assert "not linear (calibrated)" in out and f"  matches {files['icc']}" in out
    status, out, _ = calib(capsys, "load", "--show", str(files["cal"]), "--screen", screen)
    assert "does NOT match" in out


def test_load_a_cal_then_reset_to_linear(
    xvfb: Xvfb, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    screen = xvfb.screen(1)
    status, _, err = calib(
        capsys, "load", str(files["cal"]), "--screen", screen, "--output", "screen"
    )
    assert status == 0, err
    assert np.array_equal(read_ramps(display_name=screen)["screen"], curves_to_ramp(CAL, 256))
    status, out, _ = calib(capsys, "load", "--reset", "--screen", screen)
    assert status == 0 and "loaded linear ramps into output screen" in out
    linear = curves_to_ramp(identity_curves(2), 256)
    assert np.array_equal(read_ramps(display_name=screen)["screen"], linear)
    status, out, _ = calib(capsys, "load", "--show", "--json", "--screen", screen)
    assert status == 0 and '"identity": true' in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["nowhere.icc"], r"nowhere\.icc: no such file"),
        (["{plain}"], r"plain\.icc: the profile has no calibration curves \(no vcgt tag\)"),
        (["{falling}"], r"falling\.cal.*RGB_G falls from 0\.333333 to 0\.2"),
        (["{truncated}"], r"truncated\.icc"),
        (["{icc}", "--output", "HDMI-9"], r"no output 'HDMI-9': it has screen"),
        (["{icc}", "--reset"], r"--reset loads linear ramps: give no file with it"),
        ([], r"give PROFILE\.icc or FILE\.cal, --reset or --show"),
    ],
)
def test_bad_input_to_load_is_one_line(
    xvfb: Xvfb,
    files: dict[str, Path],
    capsys: pytest.CaptureFixture[str],
    args: list[str],
    message: str,
) -> None:
    named = [a.format(**{k: str(v) for k, v in files.items()}) for a in args]
    before = read_ramps(display_name=xvfb.screen(0))["screen"]
    status, out, err = calib(capsys, "load", *named, "--screen", xvfb.screen(0))
    assert status in (1, 2) and out == ""
    assert err.count("\n") == 1 and err.startswith("calib: error: "), err
    assert re.search(message, err), err
    assert np.array_equal(read_ramps(display_name=xvfb.screen(0))["screen"], before)


def test_load_under_wayland_is_not_supported_here(
    files: dict[str, Path], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setenv("WAYLAND_DISPLAY", "wayland-0")
    status, _, err = calib(capsys, "load", str(files["icc"]))
    assert status == 1
    assert err.startswith("calib: error: loading calibration curves is not supported under")


def test_calib_load_as_a_command(xvfb: Xvfb, files: dict[str, Path]) -> None:
    screen = xvfb.screen(2)
    result = run_calib("load", str(files["cal"]), "--screen", screen)
    assert result.returncode == 0, result.stderr
    assert np.array_equal(read_ramps(display_name=screen)["screen"], curves_to_ramp(CAL, 256))


def test_install_copies_sets_the_property_and_notes_colord(
    xvfb: Xvfb,
    files: dict[str, Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    monkeypatch.setenv("PATH", str(tmp_path))  # no colormgr here
    status, out, err = calib(capsys, "install", str(files["icc"]), "--screen", xvfb.screen(1))
    assert status == 0, err
    installed = tmp_path / "data" / "icc" / "display.icc"
    assert installed.read_bytes() == files["icc"].read_bytes()
    assert f"set _ICC_PROFILE_1 on the root window of {xvfb.screen(1)}" in out
    assert "notice: colormgr is not installed" in out
    assert f"calib load {files['icc']}" in out
    assert get_icc_profile(display_name=xvfb.screen(1)) == files["icc"].read_bytes()
    # A colormgr that is there is run on the installed copy.
    log = tmp_path / "colormgr.log"
    fake = tmp_path / "colormgr"
    fake.write_text(f'#!/bin/sh\necho "$@" > {log}\n')
    fake.chmod(0o755)
    status, out, err = calib(capsys, "install", str(files["plain"]), "--screen", xvfb.screen(1))
    assert status == 0, err
    assert "registered with colord" in out
    assert log.read_text() == f"import-profile {tmp_path / 'data' / 'icc' / 'plain.icc'}\n"


def test_install_bad_input_is_one_line(
    files: dict[str, Path], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    for path, message in ((tmp_path / "none.icc", "no such file"), (files["cal"], "")):
        status, _, err = calib(capsys, "install", str(path))
        assert status == 1 and err.count("\n") == 1 and err.startswith("calib: error: ")
        assert message in err and str(path) in err


def test_calib_install_as_a_command_read_back_with_xprop(
    xvfb: Xvfb, files: dict[str, Path], tmp_path: Path
) -> None:
    xprop = require_tool("xprop")
    result = run_calib(
        "install",
        str(files["icc"]),
        "--screen",
        xvfb.screen(0),
        "--no-colord",
        env={**os.environ, "XDG_DATA_HOME": str(tmp_path)},
    )
    assert result.returncode == 0, result.stderr
    shown = subprocess.run(
        [xprop, "-display", xvfb.screen(0), "-root", "_ICC_PROFILE"],
        capture_output=True,
        text=True,
        check=True,
        timeout=10,
    ).stdout
    assert shown.startswith("_ICC_PROFILE(CARDINAL) = ")
    values = [int(v) for v in shown.split("=", 1)[1].split(",")]
    assert bytes(values) == files["icc"].read_bytes()
