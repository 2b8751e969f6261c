"""The Resolve server against the simulated Resolve client, in process and as ``calib sim serve``.

The served simulation's display runs on a :class:`ScaledClock` (wall time × speed), so a
patch sent over TCP and a reading taken through the real K-10 driver on the pty meet on
one time line.
"""

from __future__ import annotations

import contextlib
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from drivers.generators.resolve import ResolvePatternGenerator, encode_message
from drivers.registry import open_colorimeter
from drivers.sim import SimulatedColorimeter
from drivers.sim.resolve_client import SimulatedResolveClient
from drivers.sim.serve import GENERATOR_ENDPOINTS, ScaledClock, shared_display, start_simulation

ROOT = Path(__file__).resolve().parents[2]
DEADLINE_S = 5.0
LOOPBACK = "127.0.0.1"


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind((LOOPBACK, 0))
        return sock.getsockname()[1]


def test_readings_through_the_k10_driver_follow_the_patches_sent() -> None:
    port = free_port()
    with start_simulation(
        "k10", generator="resolve", connect=f"{LOOPBACK}:{port}", speed=100.0, seed=2
    ) as served:
        assert isinstance(served.display.clock, ScaledClock)
        assert served.endpoint_address == f"{LOOPBACK}:{port}"
        with (
            ResolvePatternGenerator(f"{LOOPBACK}:{port}", wait_timeout_s=DEADLINE_S) as generator,
            open_colorimeter("k10", served.path) as meter,
        ):
            for RGB in [(1.0, 1.0, 1.0), (0.6, 0.2, 0.9), (0.0, 0.5, 0.0)]:
                generator.show(RGB)
                served.display.clock.sleep(served.display.settle_time_s())
                truth = served.display.XYZ_cd_m2(RGB)
                reading = np.array(meter.measure().XYZ_cd_m2)
                assert reading == pytest.approx(truth, rel=0.02, abs=0.05)
        assert served.endpoint.wait_until(lambda: served.endpoint.sessions_ended == 1, DEADLINE_S)


def test_closing_the_server_restores_the_display_and_the_client_comes_back() -> None:
    port = free_port()
    display = shared_display("ips", clock=ScaledClock(50.0), initial_RGB=(0.3, 0.3, 0.3))
    before = display.current_patch
    with SimulatedResolveClient(display, f"{LOOPBACK}:{port}") as client:
        for run in (1, 2):
            with ResolvePatternGenerator(f"{LOOPBACK}:{port}", wait_timeout_s=DEADLINE_S) as g:
                g.show((1.0, 0.0, 0.0), window_percent=10.0, background=(0.5, 0.5, 0.5))
                assert client.wait_for_patches(run, DEADLINE_S)
                shown = display.current_patch
                assert shown.RGB == (1.0, 0.0, 0.0)
                assert shown.window_percent == pytest.approx(10.0, abs=0.01)
                assert shown.background == pytest.approx((128 / 255,) * 3)
            assert client.wait_until(lambda r=run: client.sessions_ended == r, DEADLINE_S)
            assert display.current_patch == before
        assert client.connections == 2


def test_a_client_that_drops_keeps_its_patch_and_gets_the_next_one() -> None:
    port = free_port()
    clock = ScaledClock(50.0)
    display = shared_display("ips", clock=clock)
    meter = SimulatedColorimeter(display, clock=clock, seed=1)
    with (
        SimulatedResolveClient(display, f"{LOOPBACK}:{port}", drop_after=2, drop_for_s=0.1),
        ResolvePatternGenerator(f"{LOOPBACK}:{port}", wait_timeout_s=DEADLINE_S) as generator,
    ):
        for level in (0.2, 0.4, 0.6, 0.8, 1.0):
            generator.show((level, level, level))
            clock.sleep(display.settle_time_s())
            truth = display.XYZ_cd_m2((level,) * 3)[1]
            assert meter.measure().XYZ_cd_m2[1] == pytest.approx(truth, rel=0.02)
        assert generator.connections >= 3


def test_garbage_from_the_server_drops_the_connection_not_the_client() -> None:
    with socket.create_server((LOOPBACK, 0)) as listener:
        listener.settimeout(DEADLINE_S)
        display = shared_display("ips", clock=ScaledClock(50.0))
        with SimulatedResolveClient(display, listener.getsockname()[:2]) as client:
            bad, _ = listener.accept()
            bad.sendall(struct.pack(">I", 0) + b"junk")  # a zero length: the stream is lost
            with bad:
                bad.settimeout(DEADLINE_S)
                # the client hung up: a FIN, or a RST when "junk" was still unread
                with contextlib.suppress(ConnectionResetError):
                    assert bad.recv(16) == b""
            good, _ = listener.accept()  # and connected again
            with good:
                good.sendall(encode_message((0, 255, 0)))
                assert client.wait_for_patches(1, DEADLINE_S)
                # inside: closing ends the session, and the client restores the display
                assert display.current_patch.RGB == (0.0, 1.0, 0.0)
            assert client.error is None


def test_start_simulation_checks_its_generator_options() -> None:
    assert GENERATOR_ENDPOINTS == ("resolve", "pgenerator")
    with pytest.raises(ValueError, match="unknown generator 'madvr'"):
        start_simulation("k10", generator="madvr")
    with pytest.raises(ValueError, match="--connect is for --generator resolve"):
        start_simulation("k10", generator="pgenerator", connect="127.0.0.1:1")
    with pytest.raises(ValueError, match="--listen is for --generator pgenerator"):
        start_simulation("k10", generator="resolve", listen="127.0.0.1:1")


def run_serve(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "calib", "sim", "serve", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_serve_prints_the_pty_then_the_generator_address_and_stops() -> None:
    process = run_serve(
        "--meter", "cr", "--generator", "pgenerator", "--listen", "127.0.0.1:0", "--speed", "50"
    )
    watchdog = threading.Timer(30.0, process.kill)  # no hang if it never prints
    watchdog.start()
    try:
        assert process.stdout is not None
        path = process.stdout.readline().strip()
        address = process.stdout.readline().strip()
        assert path.startswith("/dev/pts/")
        host, port = address.rsplit(":", 1)
        assert host == LOOPBACK and int(port) > 0
        from drivers.generators.pgenerator import PGeneratorPatternGenerator

        with (
            PGeneratorPatternGenerator(address) as generator,
            open_colorimeter("cr", path, timeout_s=DEADLINE_S) as meter,
        ):
            generator.show((0.5, 0.5, 0.5))
            start = time.monotonic()
            Y = meter.measure().XYZ_cd_m2[1]
            assert 20.0 < Y < 60.0 and time.monotonic() - start < DEADLINE_S
    finally:
        watchdog.cancel()
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=10)
    assert process.returncode == 0
    assert "host 127.0.0.1" in err and "connected" in err


def test_serve_rejects_a_listen_address_for_resolve() -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "calib",
            "sim",
            "serve",
            "--meter",
            "k10",
            "--generator",
            "resolve",
            "--listen",
            "127.0.0.1:0",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
        stdin=subprocess.DEVNULL,
    )
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        "calib: error: --listen is for --generator pgenerator (the simulator is the server)"
    ]
