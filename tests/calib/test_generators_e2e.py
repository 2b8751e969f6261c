"""Whole calibrations through the real protocols, across processes.

One ``calib sim serve`` process holds the simulated display: it serves a simulated K-10 on
a pty and acts as the network pattern generator (a Resolve client, or a PGenerator) that
sets the display's patch. ``calib calibrate --meter k10 --port <pty> --pattern ...`` runs
in another process. The display's clock runs ``SPEED`` times faster than the wall clock,
with a pipeline delay, so the settle time the calibration measures has something to find.
The profile is checked against the simulated display's noise-free truth.
"""

from __future__ import annotations

import json
import queue
import signal
import socket
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from profiles import lcms
from profiles.argyll import read_ti3
from tests.helpers import run_calib, run_calib_in_process

ROOT = Path(__file__).resolve().parents[2]
START_S = 30.0  # generous: the simulation imports colour
RUN_S = 240.0
SPEED = 200.0
PIPELINE_DELAY_S = 4.0  # simulated: 20 ms of wall time
SMALL_PLAN = ("--patches", "16", "--verify", "12", "--ramp-steps", "5", "--grey-steps", "7")


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def line_reader(process: subprocess.Popen[str]) -> Callable[[], str]:
    """Return a function giving the next stdout line, failing (not hanging) after START_S."""
    lines: queue.Queue[str] = queue.Queue()
    assert process.stdout is not None
    stream = process.stdout
    threading.Thread(target=lambda: [lines.put(line) for line in stream], daemon=True).start()

    def next_line() -> str:
        try:
            return lines.get(timeout=START_S).strip()
        except queue.Empty:
            process.kill()
            pytest.fail(f"no output from calib sim serve within {START_S} s")

    return next_line


@contextmanager
def served(*args: str) -> Iterator[tuple[subprocess.Popen[str], str, str]]:
    """Run ``calib sim serve --meter k10 ARGS``; yield it, its pty and its generator address."""
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "calib",
            "sim",
            "serve",
            "--meter",
            "k10",
            "--speed",
            str(SPEED),
            "--pipeline-delay",
            str(PIPELINE_DELAY_S),
            "--seed",
            "7",
            *args,
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        next_line = line_reader(process)
        path = next_line()
        address = next_line()
        yield process, path, address
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(10)
        if process.stderr is not None:
            process.stderr.close()


def profile_error_against_truth(profile: Path) -> float:
    """Mean ΔE2000 of the profile against the simulated ips display, 300 random colours."""
    import colour

    from calib.colorimetry import D50_XYZ, delta_E2000
    from drivers.sim import SimulatedDisplay

    display = SimulatedDisplay("ips")
    RGB = np.random.default_rng(11).random((300, 3))
    Lab = lcms.transform_RGB_to_Lab(profile.read_bytes(), RGB, intent="absolute")
    white = display.XYZ_cd_m2(np.ones(3))
    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], D50_XYZ, transform="Bradford"
    )
    truth = colour.XYZ_to_Lab(
        (display.XYZ_cd_m2(RGB) / white[1]) @ cat.T, colour.XYZ_to_xy(D50_XYZ)
    )
    return float(delta_E2000(Lab, truth).mean())


def measured_settle_s(journal: Path) -> float:
    return float(json.loads(read_ti3(journal).keywords["TRISTIM_SETUP"])["settle_time_s"])


def check_calibration(result: subprocess.CompletedProcess[str], tmp_path: Path) -> dict:
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["meter"].startswith("Klein K-10")
    assert report["heldout_dE2000"]["mean"] < 1.0
    assert profile_error_against_truth(tmp_path / "p.icc") < 1.0
    settle = measured_settle_s(tmp_path / "p.journal.ti3")
    # measured, not guessed: at least the pipeline delay (wall time), and not absurdly more
    assert PIPELINE_DELAY_S / SPEED <= settle < 0.5, settle
    assert "settle time" in result.stderr
    return report


def test_calibrate_through_a_resolve_client(tmp_path: Path) -> None:
    port = free_port()
    with served("--generator", "resolve", "--connect", f"127.0.0.1:{port}") as (_, pty, address):
        assert address == f"127.0.0.1:{port}"
        result = run_calib(
            "calibrate",
            "--meter",
            "k10",
            "--port",
            pty,
            "--pattern",
            "resolve",
            "--listen",
            f"127.0.0.1:{port}",
            "-o",
            "p.icc",
            "--json",
            *SMALL_PLAN,
            cwd=tmp_path,
        )
    check_calibration(result, tmp_path)
    assert f"waiting up to 30 s for a Resolve client on 127.0.0.1:{port}" in result.stderr


def test_latency_then_calibrate_through_a_pgenerator(tmp_path: Path) -> None:
    with served("--generator", "pgenerator", "--listen", "127.0.0.1:0") as (_, pty, address):
        latency = run_calib(
            "latency",
            "--meter",
            "k10",
            "--port",
            pty,
            "--connect",  # --pattern auto with --connect is pgenerator
            address,
            "--json",
            cwd=tmp_path,
        )
        assert latency.returncode == 0, latency.stderr
        found = json.loads(latency.stdout)
        wall_delay_s = PIPELINE_DELAY_S / SPEED
        # from show() returning, which for PGenerator is after its OK: a little under
        assert 0.5 * wall_delay_s <= found["update_delay_s"] < wall_delay_s + 0.03
        assert found["settle_time_s"] >= found["update_delay_s"]
        # the same simulator serves the next run
        result = run_calib(
            "calibrate",
            "--meter",
            "k10",
            "--port",
            pty,
            "--pattern",
            "pgenerator",
            "--connect",
            address,
            "-o",
            "p.icc",
            "--json",
            "--patch-size",
            "50",
            "--background",
            "0.1",
            *SMALL_PLAN,
            cwd=tmp_path,
        )
    check_calibration(result, tmp_path)
    setup = json.loads(read_ti3(tmp_path / "p.journal.ti3").keywords["TRISTIM_SETUP"])
    assert setup["pattern"] == "pgenerator" and setup["window_percent"] == 50.0


def test_a_resolve_client_that_drops_mid_run_is_awaited(tmp_path: Path) -> None:
    port = free_port()
    with served(
        "--generator", "resolve", "--connect", f"127.0.0.1:{port}", "--drop-after", "15"
    ) as (process, pty, _):
        result = run_calib(
            "calibrate",
            "--meter",
            "k10",
            "--port",
            pty,
            "--listen",
            f"127.0.0.1:{port}",
            "-o",
            "p.icc",
            "--json",
            "--settle",
            "0.08",
            *SMALL_PLAN,
            cwd=tmp_path,
        )
        assert result.returncode == 0, result.stderr
        process.send_signal(signal.SIGINT)
        assert process.wait(10) == 0
        assert process.stderr is not None
        assert "dropping the connection after 15 patches" in process.stderr.read()
    report = json.loads(result.stdout)
    assert report["heldout_dE2000"]["mean"] < 1.0
    assert profile_error_against_truth(tmp_path / "p.icc") < 1.0
    assert result.stderr.count("waiting up to 30 s for the Resolve client to return") >= 3
    assert measured_settle_s(tmp_path / "p.journal.ti3") == 0.08  # given, so not measured


def test_no_resolve_client_is_a_one_line_error(tmp_path: Path) -> None:
    port = free_port()
    # a meter to open first (its simulator's own generator is not the one awaited)
    with served("--generator", "pgenerator", "--listen", "127.0.0.1:0") as (_, pty, _address):
        result = run_calib(
            "calibrate",
            "--meter",
            "k10",
            "--port",
            pty,
            "--pattern",
            "resolve",
            "--listen",
            f"127.0.0.1:{port}",
            "--generator-timeout",
            "0.5",
            cwd=tmp_path,
            timeout_s=60,
        )
    assert result.returncode == 1
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith(
        f"calib: error: no Resolve client connected to 127.0.0.1:{port} within 0.5 s: "
        "start PGenerator's Resolve mode"
    ), result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ("--pattern", "resolve"),
            "calib: error: the simulated meter reads only the simulated display: use --pattern sim",
        ),
        (
            ("--meter", "k10", "--port", "/dev/null", "--pattern", "pgenerator", "--listen", ":1"),
            "calib: error: --listen is for --pattern resolve",
        ),
        (
            ("--meter", "k10", "--port", "/dev/null", "--pattern", "window", "--connect", "x"),
            "calib: error: --connect is for --pattern pgenerator",
        ),
    ],
)
def test_generator_choices_that_cannot_work_are_one_line_errors(
    tmp_path: Path, args: tuple[str, ...], message: str
) -> None:
    result = run_calib_in_process("calibrate", *args, cwd=tmp_path)
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(message), result.stderr
