"""``calib sim serve`` as a real subprocess: path first, protocol, faults, clean exit."""

from __future__ import annotations

import os
import selectors
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from drivers.colorimeters.jeti.specbos import Specbos
from drivers.registry import open_colorimeter
from drivers.transport import PortDisconnected
from tests.helpers import run_calib

ROOT = Path(__file__).resolve().parents[2]
START_S = 30.0  # generous: the simulation imports colour
EXIT_S = 10.0


def first_line(process: subprocess.Popen[str], timeout_s: float = START_S) -> str:
    """Return the first stdout line, failing (not hanging) if it does not come."""
    assert process.stdout is not None
    with selectors.DefaultSelector() as selector:
        selector.register(process.stdout, selectors.EVENT_READ)
        if not selector.select(timeout_s):
            process.kill()
            pytest.fail(f"no output within {timeout_s} s: {process.stderr.read()}")  # type: ignore[union-attr]
    return process.stdout.readline().strip()


@contextmanager
def served(*args: str) -> Iterator[tuple[subprocess.Popen[str], str]]:
    process = subprocess.Popen(
        [sys.executable, "-m", "calib", "sim", "serve", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        yield process, first_line(process)
    finally:
        if process.poll() is None:
            process.kill()
        process.wait(EXIT_S)
        for stream in (process.stdout, process.stderr):
            if stream is not None:
                stream.close()


def _held_open_by_another_process(path: str) -> bool:
    """Whether a process other than this one has ``path`` open (a file of /proc/PID/fd)."""
    for fd_dir in Path("/proc").glob("[0-9]*/fd"):
        if fd_dir.parent.name == str(os.getpid()):
            continue
        try:
            if any(os.readlink(fd) == path for fd in fd_dir.iterdir()):
                return True
        except OSError:  # gone meanwhile, or not ours to read
            continue
    return False


@pytest.mark.parametrize(("meter", "stop"), [("k10", signal.SIGINT), ("cr", signal.SIGTERM)])
def test_serve_prints_the_path_answers_and_stops_cleanly(meter: str, stop: signal.Signals) -> None:
    with served("--meter", meter, "--speed", "50", "--seed", "1") as (process, path):
        assert path.startswith("/dev/pts/") and os.path.exists(path)
        with open_colorimeter(meter, path, timeout_s=2.0) as colorimeter:
            reading = colorimeter.measure()
        assert reading.XYZ_cd_m2[1] == pytest.approx(160.0, rel=0.02)  # ips white
        process.send_signal(stop)
        assert process.wait(EXIT_S) == 0
        # the pty is gone, unless the kernel already gave its number to another test's new
        # pty (two workers): then another process holds it open
        assert not os.path.exists(path) or _held_open_by_another_process(path)


def test_serve_with_a_patch_and_a_fault() -> None:
    with served(
        "--meter", "specbos", "--speed", "50", "--patch", "0.5,0.5,0.5", "--fault", "disconnect#2"
    ) as (process, path):
        with Specbos(path, timeout_s=2.0) as specbos:
            grey = specbos.measure()
            assert 20.0 < grey.XYZ_cd_m2[1] < 60.0
            start = time.monotonic()
            with pytest.raises(PortDisconnected):
                specbos.measure()
            assert time.monotonic() - start < EXIT_S
        assert process.wait(EXIT_S) == 0
        assert "disconnected" in process.stderr.read()  # type: ignore[union-attr]


def test_bad_fault_spec_is_a_usage_error() -> None:
    result = run_calib("sim", "serve", "--meter", "k10", "--fault", "explode")
    assert result.returncode == 2
    assert "unknown fault 'explode'" in result.stderr


def test_unknown_display_is_a_one_line_error() -> None:
    result = run_calib("sim", "serve", "--meter", "cr", "--display", "crt")
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        "calib: error: unknown display preset 'crt': choose one of "
        + ", ".join(__import__("drivers.sim", fromlist=["DISPLAY_PRESETS"]).DISPLAY_PRESETS)
    ]
    assert result.stdout == ""


def test_help_lists_the_fault_options() -> None:
    result = run_calib("sim", "serve", "--help")
    assert result.returncode == 0
    for word in ("--meter", "--display", "--seed", "--speed", "--fault", "disconnect"):
        assert word in result.stdout


def test_serve_with_a_luminance_and_no_noise_reads_that_white() -> None:
    given = ("--meter", "cr", "--speed", "50", "--luminance", "100", "--noise", "none")
    with served(*given) as (process, path):
        with open_colorimeter("cr", path, timeout_s=2.0) as colorimeter:
            readings = [colorimeter.measure().XYZ_cd_m2[1] for _ in range(2)]
        process.send_signal(signal.SIGINT)
        assert process.wait(EXIT_S) == 0
    # ips at 100 cd/m² instead of 160, and without noise the two readings agree
    assert readings[0] == pytest.approx(100.0, rel=2e-3) and readings[0] == readings[1]


def test_a_bad_noise_is_a_one_line_error() -> None:
    result = run_calib("sim", "serve", "--meter", "cr", "--noise", "loud")
    assert result.returncode == 1
    (line,) = result.stderr.strip().splitlines()
    assert "meter noise 'loud'" in line


def test_the_served_panel_rounds_a_10_bit_patch_to_its_own_depth() -> None:
    from drivers.sim.serve import start_simulation

    codes = [(512 / 1023,) * 3, (513 / 1023,) * 3]
    Y = {}
    for bits in (8, 10):
        with start_simulation("k10", bit_depth=bits, speed=500.0) as served:
            assert served.display.bit_depth == bits
            Y[bits] = [served.display.XYZ_cd_m2(RGB)[1] for RGB in codes]
    assert Y[8][0] == Y[8][1]  # one 8-bit code
    assert Y[10][1] > Y[10][0] * 1.002  # two 10-bit codes


def test_help_says_the_panel_is_10_bit_behind_a_generator() -> None:
    result = run_calib("sim", "serve", "--help")
    assert "--bit-depth" in result.stdout and "10 with --generator" in result.stdout
