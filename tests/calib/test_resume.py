"""A resumed run is the run that began: its options come back from the journal.

The runs that stop (interrupted, unplugged, killed, failing to write) are children; the
runs that follow a hint run in this process (tests.helpers.run_calib_in_process), except
the second run on a journal in use, which must be another process.
"""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from profiles.icc import read_profile
from tests.helpers import run_calib, run_calib_in_process

FAST = ("--patches", "8", "--verify", "4", "--settle", "0.1", "--no-calibration")


def interrupted_run(tmp_path: Path, *options: str, kind: str = "interrupt") -> list[str]:
    """Start a run that stops after 12 readings; return the resume command it prints."""
    result = run_calib(
        "calibrate", "-o", "h.icc", *FAST, *options,
        "--sim-stop-after", "12", "--sim-stop-kind", kind, cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode in (1, 130), result.stderr
    hint = re.search(r"Resume with: calib (.*)$", result.stderr.strip())
    assert hint, result.stderr
    return shlex.split(hint.group(1))


@pytest.mark.parametrize("kind", ["interrupt", "unplug"])
def test_the_resume_hint_resumes_into_exactly_the_run_that_began(tmp_path: Path, kind) -> None:
    hint = interrupted_run(
        tmp_path, "--icc-version", "4", "--model", "matrix-gamma", "--vs", "srgb,rec2020",
        "--description", "bench left", kind=kind,
    )  # fmt: skip
    result = run_calib_in_process(*hint, "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["model_requested"] == report["model"] == "matrix-gamma"
    assert report["patches"]["from_journal"] == 12
    assert [row["name"] for row in report["gamut"]["references"]] == ["srgb", "rec2020"]
    profile = read_profile(tmp_path / "h.icc")
    assert profile.version[0] == 4 and profile.description == "bench left"


def test_an_option_that_conflicts_with_the_journal_names_both_values(tmp_path: Path) -> None:
    hint = interrupted_run(tmp_path, "--model", "matrix-gamma", "--display", "wide")
    for extra, message in [
        (("--model", "lut"), "--model matrix-gamma, but the command line says --model lut"),
        (("--display", "ips"), "--display wide, but the command line says --display ips"),
    ]:
        result = run_calib_in_process(*hint, *extra, cwd=tmp_path)
        assert result.returncode == 1
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0] and "h.journal.ti3" in lines[0]
    # The same value again is no conflict.
    result = run_calib_in_process(*hint, "--model", "matrix-gamma", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["model"] == "matrix-gamma"


@pytest.mark.parametrize("adaptive", [False, True])
def test_a_failure_after_the_measurement_says_how_to_finish_and_the_hint_does(
    tmp_path: Path, adaptive: bool
) -> None:
    """The outputs cannot be written (here a folder where the .ti3 goes; a full disk or a
    read-only folder fail the same way): the journal holds every reading by then, and
    ``--resume`` of it fits and writes without opening a device or measuring again."""
    (tmp_path / "h.ti3").mkdir()
    plan = ("--accuracy", "0.5", "--verify", "4", "--no-calibration") if adaptive else FAST
    result = run_calib("calibrate", "-o", "h.icc", "--settle", "0.1", *plan, cwd=tmp_path)
    assert result.returncode == 1
    errors = [line for line in result.stderr.splitlines() if line.startswith("calib: error:")]
    assert len(errors) == 1 and "h.ti3" in errors[0], result.stderr
    assert "Traceback" not in result.stderr
    hint = re.search(r"Finish with: calib (.*)$", errors[0])
    assert hint and "every reading is in h.journal.ti3" in errors[0]
    assert not (tmp_path / "h.icc").exists()
    (tmp_path / "h.ti3").rmdir()
    finish = shlex.split(hint.group(1))
    finished = run_calib_in_process(*finish, "--json", "--meter", "k10", cwd=tmp_path)
    assert finished.returncode == 1 and "--meter sim, but the command line says --meter k10" in (
        finished.stderr
    )  # the journal's devices are kept, and nothing is opened: no port is asked for
    finished = run_calib_in_process(*finish, "--json", cwd=tmp_path)
    assert finished.returncode == 0, finished.stderr
    report = json.loads(finished.stdout)
    assert report["patches"]["measured"] == 0 and report["patches"]["from_journal"] > 0
    assert read_profile(tmp_path / "h.icc").description.startswith("tristim")
    assert [p.name for p in tmp_path.iterdir() if p.suffix == ".tmp"] == []


@pytest.mark.parametrize("killed_after", [1, 90])
def test_a_run_killed_at_any_reading_resumes_with_no_reading_lost_or_doubled(
    tmp_path: Path, killed_after: int
) -> None:
    """SIGKILL (nothing cleaned up: no finish, no lock released) after a reading, then the
    printed resume command: every patch of the plan is read exactly once, and the readings
    taken before the kill are kept as they were."""
    from profiles.argyll import read_ti3

    base = ("calibrate", "-o", "k.icc", "--settle", "0.1", "--seed", "5", "--no-calibration")
    killed = run_calib(
        *base, "--sim-stop-after", str(killed_after), "--sim-stop-kind", "kill", cwd=tmp_path
    )
    assert killed.returncode == -9
    before = read_ti3(tmp_path / "k.journal.ti3", allow_incomplete=True)
    assert len(before.sample_ids) == killed_after
    resumed = run_calib_in_process(
        "calibrate", "--resume", "k.journal.ti3", "-o", "k.icc", "--json", cwd=tmp_path
    )
    assert resumed.returncode == 0, resumed.stderr
    report = json.loads(resumed.stdout)
    assert report["patches"]["from_journal"] == killed_after
    after = read_ti3(tmp_path / "k.journal.ti3")
    assert after.complete
    assert len(after.sample_ids) == len(set(after.sample_ids)) == 95  # the ips plan, once each
    assert after.sample_ids[:killed_after] == before.sample_ids
    assert (after.XYZ_cd_m2[:killed_after] == before.XYZ_cd_m2).all()
    assert read_profile(tmp_path / "k.icc").is_matrix_trc


def test_a_second_run_on_a_journal_in_use_stops_at_once_naming_the_pid(tmp_path: Path) -> None:
    """Two ``--resume`` of one journal: the second gets one line and touches nothing."""
    import os

    from profiles.argyll import Ti3Journal

    interrupted_run(tmp_path)
    journal = tmp_path / "h.journal.ti3"
    before = journal.read_bytes()
    with Ti3Journal.open_existing(journal):  # the first run, still measuring
        second = run_calib("calibrate", "--resume", "h.journal.ti3", "-o", "h.icc", cwd=tmp_path)
    assert second.returncode == 1
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and f"in use by PID {os.getpid()}" in lines[0], second.stderr
    assert journal.read_bytes() == before


@pytest.mark.parametrize("stopped_after", [50])
def test_a_resumed_run_builds_the_same_profile_as_an_uninterrupted_one(
    tmp_path: Path, stopped_after: int
) -> None:
    """With a noise-free meter (the only difference between two runs of one seed is then
    where the readings came from), stop-and-resume and one go give the same profile."""
    from calib.calibrate import run_calibration
    from calib.devices import Devices
    from calib.errors import CalibError
    from calib.specs import run_specs
    from drivers.sim import make_simulation
    from drivers.sim.unplug import StopAfter

    def devices(stop: int | None = None) -> Devices:
        exact = {"noise_fraction": 0.0, "noise_floor_cd_m2": 0.0}
        display, meter, generator = make_simulation("ips", seed=3, colorimeter_kwargs=exact)
        return Devices(generator, meter if stop is None else StopAfter(meter, stop), display.clock)

    whole = run_calibration(
        run_specs(output=tmp_path / "a.icc", settle_time_s=0.3), devices=devices()
    )
    with pytest.raises(CalibError, match="Resume with"):
        run_calibration(
            run_specs(output=tmp_path / "b.icc", settle_time_s=0.3), devices=devices(stopped_after)
        )
    resumed = run_calibration(
        run_specs(output=tmp_path / "b.icc", resume=tmp_path / "b.journal.ti3"), devices=devices()
    )
    assert resumed.patches.from_journal == stopped_after
    assert resumed.fit.to_json() == whole.fit.to_json()
    # Byte for byte after the header (which holds the creation time).
    a, b = (tmp_path / "a.icc").read_bytes(), (tmp_path / "b.icc").read_bytes()
    assert a[128:] == b[128:]
