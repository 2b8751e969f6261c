"""The real K-10 driver against the simulated K-10 over a real pseudo-terminal."""

from __future__ import annotations

import re
import time

import pytest

from drivers.base import DriverError, InstrumentError, InstrumentTimeout
from drivers.colorimeters.errors import GarbledReply, HardwareError, TooBrightError, TooDarkError
from drivers.colorimeters.klein.k10 import K10
from drivers.registry import open_colorimeter
from drivers.sim.pty_server import PtyServer
from drivers.sim.wire_k10 import K10Wire
from drivers.testing import FixedSource, open_fd_count
from drivers.transport import PortDisconnected

SPEED = 20.0  # N5 answers after 1/8 s / SPEED
TIMEOUT_S = 0.5


def timeout_for(spec: str) -> float:
    """Return a short timeout where the case waits for one, else a generous one."""
    kind = re.split(r"[=@#]", spec)[0]
    waits = kind in ("drop", "truncate") or spec.split("@")[0] == "stall"
    return TIMEOUT_S if waits else 4 * TIMEOUT_S


BOUND_S = 5.0  # generous: no case may take longer than this
VECTOR_XYZ = (46.676, 51.338, 38.582)


def test_identity_and_reading_over_a_pty() -> None:
    with PtyServer(K10Wire(FixedSource(VECTOR_XYZ)), speed=SPEED) as server:
        with open_colorimeter("k10", server.path, timeout_s=TIMEOUT_S) as k10:
            assert k10.identity == "Klein K-10-A S/N 10001234"
            reading = k10.measure()
        assert [round(v, 3) for v in reading.XYZ_cd_m2] == [46.676, 51.338, 38.582]
        assert server.requests == ["P0", "L0", "J8", "N5"]
        assert not server.wire.lights_on
        assert open_fd_count(server.path) == 1  # the server's own end only


def test_range_change_after_a_new_patch_is_retried() -> None:
    source = FixedSource(VECTOR_XYZ)
    with PtyServer(K10Wire(source), speed=SPEED) as server, K10(server.path) as k10:
        k10.measure()
        source.XYZ_cd_m2 = (300.0, 320.0, 350.0)  # range 3/4 -> 4: one 'v' first
        reading = k10.measure()
        assert reading.XYZ_cd_m2 == pytest.approx((300.0, 320.0, 350.0), rel=1e-4)
        assert server.requests[-3:] == ["N5", "N5", "N5"]
        assert server.wire.ranges == (4, 4, 4)


def test_low_light_averaging_over_a_pty() -> None:
    source = FixedSource((0.05, 0.06, 0.07))
    with PtyServer(K10Wire(source), speed=100.0) as server, K10(server.path) as k10:
        reading = k10.measure()
        n5 = server.requests.count("N5")
    assert n5 == 20
    assert reading.warnings == ("low light: averaged 20 readings",)
    assert reading.XYZ_cd_m2 == pytest.approx((0.05, 0.06, 0.07), rel=1e-4)


def test_against_the_simulated_display() -> None:
    from drivers.clock import SimulatedClock
    from drivers.sim import make_simulation

    display, meter, generator = make_simulation("ips", seed=3, clock=SimulatedClock())
    with PtyServer(K10Wire(meter), speed=100.0) as server, K10(server.path) as k10:
        generator.show((1.0, 1.0, 1.0))
        display.clock.sleep(display.settle_time_s())  # simulated time: the panel settles
        white = k10.measure()
        generator.show((0.5, 0.5, 0.5))
        display.clock.sleep(display.settle_time_s())
        grey = k10.measure()
    truth = display.XYZ_cd_m2((1.0, 1.0, 1.0))
    assert white.XYZ_cd_m2 == pytest.approx(tuple(truth), rel=0.02)
    assert grey.XYZ_cd_m2[1] == pytest.approx(display.XYZ_cd_m2((0.5, 0.5, 0.5))[1], rel=0.02)


# fault, expected exception (None: the driver recovers), requests the server saw
FAULTS = [
    ("drop", None, ["P0", "L0", "J8", "N5", "N5"]),  # one lost reply: sent once more
    ("drop#1x2", InstrumentTimeout, ["P0", "L0", "J8", "N5", "N5"]),
    ("drop@J8", None, ["P0", "L0", "J8", "J8", "N5"]),
    ("drop@L0", None, ["P0", "L0", "J8", "N5"]),  # its reply is optional: no resend
    ("truncate", None, ["P0", "L0", "J8", "N5", "N5"]),
    ("truncate=14", None, ["P0", "L0", "J8", "N5", "N5"]),
    ("garbage", None, ["P0", "L0", "J8", "N5", "N5"]),
    ("garbage#1x2", GarbledReply, ["P0", "L0", "J8", "N5", "N5"]),
    ("error", TooBrightError, ["P0", "L0", "J8", "N5"]),
    ("error=B", HardwareError, ["P0", "L0", "J8", "N5"]),
    ("error=u#1x2", None, ["P0", "L0", "J8", "N5", "N5", "N5"]),
    ("error=v#1+", TooBrightError, ["P0", "L0", "J8"] + ["N5"] * 5),
    ("error=u#1+", TooDarkError, ["P0", "L0", "J8"] + ["N5"] * 5),
    ("stall", InstrumentTimeout, ["P0", "L0", "J8", "N5", "N5"]),
    ("stall=0.1", None, ["P0", "L0", "J8", "N5"]),
    ("disconnect", PortDisconnected, ["P0", "L0", "J8", "N5"]),
    ("drop@P0", None, ["P0", "P0", "L0", "J8", "N5"]),
    ("drop@P0#1x2", InstrumentTimeout, ["P0", "P0"]),
    ("truncate@P0", None, ["P0", "P0", "L0", "J8", "N5"]),
    ("garbage@any#1+", GarbledReply, ["P0", "P0"]),
    ("garbage@L0", None, ["P0", "L0", "L0", "J8", "N5"]),
    ("error=X@J8", HardwareError, ["P0", "L0", "J8"]),
    ("disconnect@P0", PortDisconnected, ["P0"]),
]


@pytest.mark.parametrize(("spec", "outcome", "requests"), FAULTS, ids=[f[0] for f in FAULTS])
def test_injected_fault(spec: str, outcome: type[DriverError] | None, requests: list[str]) -> None:
    with PtyServer(K10Wire(FixedSource(VECTOR_XYZ)), speed=SPEED, faults=[spec]) as server:
        path = server.path
        timeout_s = timeout_for(spec)
        start = time.monotonic()
        if outcome is None:
            with K10(path, timeout_s=timeout_s) as k10:
                reading = k10.measure()
            assert [round(v, 3) for v in reading.XYZ_cd_m2] == [46.676, 51.338, 38.582]
        else:
            with pytest.raises(outcome) as info, K10(path, timeout_s=timeout_s) as k10:
                k10.measure()
            message = str(info.value)
            assert message and "\n" not in message
            if not isinstance(info.value, InstrumentError):
                assert path in message
        assert time.monotonic() - start < BOUND_S
        assert server.requests == requests
        assert server.plan.applied, "the fault was never injected"
        assert open_fd_count(path) == (0 if spec.startswith("disconnect") else 1)
