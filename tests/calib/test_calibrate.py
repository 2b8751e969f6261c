"""`calib calibrate` end to end on the simulated display, with journal and resume.

The JSON report, the progress bar on a terminal and the interrupted runs run the command
as a child process; the other runs test its behaviour in this process (run_calib_in_process).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.specs import run_specs
from drivers.sim import SimulatedDisplay, make_simulation
from profiles.argyll import read_ti3
from tests.helpers import run_calib, run_calib_in_process


def test_calibrate_json_writes_profile_measurements_and_report(tmp_path):
    result = run_calib("calibrate", "-o", "out.icc", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["model"] in ("matrix-gamma", "matrix-gog", "matrix-shaper")
    held = report["heldout_dE2000"]
    assert set(held) >= {"mean", "p95", "max"}
    assert 0 < held["mean"] < 1.0
    assert held["count"] == report["patches"]["verify"] > 0
    assert (tmp_path / "out.icc").stat().st_size > 300
    ti3 = read_ti3(tmp_path / "out.ti3")
    assert len(ti3.RGB) == report["patches"]["fit"] + report["patches"]["verify"]
    srgb = report["gamut"]["references"][0]
    assert srgb["name"] == "srgb" and 80 < srgb["coverage_percent"] <= 100
    assert report["measuring_time_s"] > 10  # simulated instrument time, not wall time


def test_calibrate_text_report(tmp_path):
    result = run_calib_in_process("calibrate", "-o", "d.icc", "--display", "wide", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for text in ("Model", "White", "Black", "held out", "sRGB", "d.icc"):
        assert text in result.stdout


def test_profile_matches_simulated_truth(tmp_path):
    settings = run_specs(output=tmp_path / "p.icc", preset="ips", seed=3)
    report = run_calibration(settings).to_json()
    from profiles import lcms

    display = SimulatedDisplay("ips")
    RGB = np.random.default_rng(9).random((300, 3))
    Lab_profile = lcms.transform_RGB_to_Lab((tmp_path / "p.icc").read_bytes(), RGB)
    # truth through the same PCS: relative to the display white, Bradford to D50
    import colour

    from calib.colorimetry import D50_XYZ, delta_E2000

    white = display.XYZ_cd_m2(np.ones(3))
    XYZ = display.XYZ_cd_m2(RGB) / white[1]
    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], D50_XYZ, transform="Bradford"
    )
    Lab_truth = colour.XYZ_to_Lab(XYZ @ cat.T, colour.XYZ_to_xy(D50_XYZ))
    dE = delta_E2000(Lab_profile, Lab_truth)
    assert dE.mean() < 0.3
    assert report["heldout_dE2000"]["mean"] < 0.4


@pytest.mark.parametrize("preset", ["ips", "crosstalk"])
def test_heldout_error_predicts_fresh_readings_of_new_patches(tmp_path, preset):
    """The held-out mean ΔE2000 is within a third of the error on fresh readings."""
    from calib.colorimetry import D50_XYZ, XYZ_to_Lab_relative, delta_E2000
    from calib.devices import Devices
    from calib.sequence import Runner
    from drivers.sim import SimulatedColorimeter, SimulatedPatternGenerator, make_simulation
    from profiles.icc import read_profile

    display, meter, generator = make_simulation(preset, seed=21)
    settings = run_specs(output=tmp_path / "h.icc", preset=preset, seed=21)
    report = run_calibration(settings, devices=Devices(generator, meter, display.clock)).to_json()
    profile = read_profile(tmp_path / "h.icc")

    fresh_meter = SimulatedColorimeter(display, seed=777)
    runner = Runner(SimulatedPatternGenerator(display), fresh_meter, display.clock)
    new_RGB = np.random.default_rng(5).random((150, 3))
    patches = runner.run(np.vstack([np.ones((1, 3)), new_RGB]), [str(i) for i in range(151)])
    readings = np.array([p.reading.XYZ_cd_m2 for p in patches])

    # the shipped profile (LittleCMS), un-adapted from the PCS as profcheck does
    from profiles import lcms

    PCS = lcms.transform_RGB_to_XYZ((tmp_path / "h.icc").read_bytes(), new_RGB)
    predicted = PCS @ np.linalg.inv(profile.chad).T
    measured = readings[1:] / readings[0, 1]
    fresh = delta_E2000(
        XYZ_to_Lab_relative(predicted, D50_XYZ), XYZ_to_Lab_relative(measured, D50_XYZ)
    ).mean()
    held = report["heldout_dE2000"]["mean"]
    assert abs(held - fresh) <= fresh / 3, (held, fresh)


@pytest.mark.parametrize("kind", ["unplug", "interrupt"])
def test_interrupted_run_resumes_without_remeasuring(tmp_path, kind):
    result = run_calib(
        "calibrate", "-o", "r.icc", "--no-calibration", "--sim-stop-after", "20",
        "--sim-stop-kind", kind, cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    journal = tmp_path / "r.journal.ti3"
    partial = read_ti3(journal, allow_incomplete=True)
    assert len(partial.RGB) == 20
    if kind == "interrupt":
        assert "--resume" in result.stderr and str(journal.name) in result.stderr

    resumed = run_calib_in_process(
        "calibrate", "--resume", str(journal), "-o", "r.icc", "--json", cwd=tmp_path
    )
    assert resumed.returncode == 0, resumed.stderr
    report = json.loads(resumed.stdout)
    assert report["patches"]["from_journal"] == 20
    total = report["patches"]["fit"] + report["patches"]["verify"]
    assert report["patches"]["measured"] == total - 20
    final = read_ti3(journal, allow_incomplete=True)
    assert len(final.RGB) == total
    # the first 20 readings are the journal's, untouched
    np.testing.assert_allclose(final.XYZ_cd_m2[:20], partial.XYZ_cd_m2, rtol=1e-9)


def test_resume_from_a_file_that_is_not_a_journal(tmp_path):
    bogus = tmp_path / "bogus.ti3"
    bogus.write_text("this is not CGATS\n")
    result = run_calib_in_process("calibrate", "--resume", str(bogus), "-o", "x.icc", cwd=tmp_path)
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    assert "bogus.ti3" in result.stderr


def test_progress_bar_on_a_terminal_and_quiet_otherwise(tmp_path):
    import os
    import pty

    main_fd, child_fd = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "calib", "calibrate", "-o", "t.icc", "--patches", "8"],
        stdin=child_fd,
        stdout=child_fd,
        stderr=child_fd,
        cwd=tmp_path,
    )
    os.close(child_fd)
    chunks = []
    while True:
        try:
            data = os.read(main_fd, 65536)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(main_fd)
    assert process.wait(timeout=120) == 0
    assert b"Measuring" in b"".join(chunks)

    quiet = run_calib_in_process("calibrate", "-o", "q.icc", "--patches", "8", cwd=tmp_path)
    assert quiet.returncode == 0
    assert "Measuring" not in quiet.stdout + quiet.stderr
    assert quiet.stderr == ""


def test_a_second_run_replaces_a_finished_journal_but_not_an_interrupted_one(tmp_path):
    first = run_calib_in_process("calibrate", "-o", "a.icc", "--patches", "8", cwd=tmp_path)
    assert first.returncode == 0
    again = run_calib_in_process("calibrate", "-o", "a.icc", "--patches", "8", cwd=tmp_path)
    assert again.returncode == 0, again.stderr

    stopped = run_calib_in_process(
        "calibrate", "-o", "b.icc", "--sim-stop-after", "5", cwd=tmp_path
    )
    assert stopped.returncode != 0
    fresh = run_calib_in_process("calibrate", "-o", "b.icc", cwd=tmp_path)
    assert fresh.returncode != 0
    assert "Traceback" not in fresh.stderr
    assert "interrupted run" in fresh.stderr and "--resume" in fresh.stderr
    assert len(read_ti3(tmp_path / "b.journal.ti3", allow_incomplete=True).RGB) == 5


class ShowsNothing:
    """A generator that accepts every patch and shows none of them (the display stays put)."""

    def __init__(self, generator, after: int = 0) -> None:
        self.generator, self.after, self.shown = generator, after, 0

    def show(self, RGB, **options) -> None:
        self.shown += 1
        if self.shown <= self.after:
            self.generator.show(RGB, **options)

    def close(self) -> None:
        self.generator.close()


@pytest.mark.parametrize("after", [0, 30])
def test_a_run_whose_readings_stop_changing_stops_with_a_clear_error(tmp_path, after) -> None:
    """A generator that shows nothing (from the start, or from patch 31 on) stops the run
    instead of building a profile of readings nobody showed."""
    from calib.devices import Devices
    from calib.errors import CalibError

    display, meter, generator = make_simulation("ips", seed=4)
    devices = Devices(ShowsNothing(generator, after=after), meter, display.clock)
    specs = run_specs(output=tmp_path / "n.icc", settle_time_s=0.1)
    with pytest.raises(CalibError, match="the readings stopped changing while the patches"):
        run_calibration(specs, devices=devices)
    assert not (tmp_path / "n.icc").exists()
    kept = read_ti3(tmp_path / "n.journal.ti3", allow_incomplete=True)
    assert len(kept.sample_ids) <= after + 12  # stopped within one window of the freeze
