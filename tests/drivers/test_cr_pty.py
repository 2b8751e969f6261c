"""The real CR driver against the simulated CR meter over a real pseudo-terminal."""

from __future__ import annotations

import re
import time

import pytest

from drivers.base import DriverError, InstrumentError, InstrumentTimeout
from drivers.colorimeters.cr.cr import CR
from drivers.colorimeters.errors import (
    GarbledReply,
    HardwareError,
    TooBrightError,
    TooDarkError,
    UnstableLightError,
)
from drivers.registry import open_colorimeter
from drivers.sim.pty_server import PtyServer
from drivers.sim.wire_cr import CRWire
from drivers.testing import FixedSource, open_fd_count
from drivers.transport import PortDisconnected

SPEED = 20.0
TIMEOUT_S = 0.5


def timeout_for(spec: str) -> float:
    """Return a short timeout where the case waits for one, else a generous one."""
    kind = re.split(r"[=@#]", spec)[0]
    waits = kind in ("drop", "truncate") or spec.split("@")[0] == "stall"
    return TIMEOUT_S if waits else 4 * TIMEOUT_S


BOUND_S = 5.0
XYZ = (1.737, 1.685, 1.830)
START = ["RC ID", "RC Model", "RC Firmware"]
READ = ["M", "RM XYZ", "RM Exposure"]


def test_identity_and_reading_over_a_pty() -> None:
    source = FixedSource(XYZ, integration_time_s=0.111622)
    with PtyServer(CRWire(source), speed=SPEED) as server:
        with open_colorimeter("cr", server.path, timeout_s=TIMEOUT_S) as cr:
            assert cr.identity == "Colorimetry Research CR-100 S/N A00102 firmware 1.04"
            reading = cr.measure()
        assert reading.XYZ_cd_m2 == XYZ  # %.3e on the wire: exact for these values
        assert reading.integration_time_s == pytest.approx(0.111622)
        assert server.requests == START + READ
        assert open_fd_count(server.path) == 1


def test_fixed_range_too_bright_and_auto_again() -> None:
    source = FixedSource((152.0, 160.0, 177.0))
    with (
        PtyServer(CRWire(source), speed=SPEED) as server,
        CR(server.path, range_id="D", timeout_s=TIMEOUT_S) as cr,
    ):
        with pytest.raises(TooBrightError, match="too bright for range"):
            cr.measure()
        cr.set("SM RangeMode 0")
        assert cr.measure().XYZ_cd_m2 == (152.0, 160.0, 177.0)


def test_fixed_exposure_sets_the_reported_exposure() -> None:
    with PtyServer(CRWire(FixedSource(XYZ)), speed=SPEED) as server:
        with CR(server.path, exposure_ms=40.0, timeout_s=TIMEOUT_S) as cr:
            assert cr.measure().integration_time_s == pytest.approx(0.040)
        assert server.wire.exposure_mode == 1


def test_against_the_simulated_display() -> None:
    from drivers.clock import SimulatedClock
    from drivers.sim import make_simulation

    display, meter, generator = make_simulation("wide", seed=5, clock=SimulatedClock())
    with PtyServer(CRWire(meter, model="CR-250"), speed=100.0) as server, CR(server.path) as cr:
        for RGB in ((1.0, 0.0, 0.0), (0.2, 0.2, 0.2)):
            generator.show(RGB)
            display.clock.sleep(display.settle_time_s())
            reading = cr.measure()
            truth = display.XYZ_cd_m2(RGB)
            assert reading.XYZ_cd_m2 == pytest.approx(tuple(truth), rel=0.02, abs=0.01)
        assert cr.model == "CR-250"


FAULTS = [
    ("drop", None, START + ["M"] + READ),  # one lost reply: sent once more
    ("drop#1x2", InstrumentTimeout, START + ["M", "M"]),
    ("drop@RM XYZ", None, START + ["M", "RM XYZ", "RM XYZ", "RM Exposure"]),
    ("truncate", None, START + ["M"] + READ),
    ("garbage", None, START + ["M"] + READ),
    ("garbage#1x2", GarbledReply, START + ["M", "M"]),
    ("error", TooDarkError, START + ["M"]),
    ("error=-304", TooDarkError, START + ["M"]),
    ("error=-306", TooBrightError, START + ["M"]),
    ("error=-303", UnstableLightError, START + ["M"]),
    ("error=-331", HardwareError, START + ["M"]),
    ("stall", InstrumentTimeout, START + ["M", "M"]),
    ("stall=0.1", None, START + READ),
    ("disconnect", PortDisconnected, START + ["M"]),
    ("drop@RC ID", None, ["RC ID", *START, *READ]),
    ("drop@RC ID#1x2", InstrumentTimeout, ["RC ID", "RC ID"]),
    ("truncate@RC Model", None, ["RC ID", "RC Model", *START[1:], *READ]),
    ("garbage@RM XYZ", None, START + ["M", "RM XYZ", "RM XYZ", "RM Exposure"]),
    ("error=-500@RM Exposure", None, START + READ),
    ("garbage@any#1+", GarbledReply, ["RC ID", "RC ID"]),
    ("disconnect@RC Firmware", PortDisconnected, START),
]


@pytest.mark.parametrize(("spec", "outcome", "requests"), FAULTS, ids=[f[0] for f in FAULTS])
def test_injected_fault(spec: str, outcome: type[DriverError] | None, requests: list[str]) -> None:
    source = FixedSource(XYZ, integration_time_s=0.1)
    with PtyServer(CRWire(source), speed=SPEED, faults=[spec]) as server:
        path = server.path
        timeout_s = timeout_for(spec)
        start = time.monotonic()
        if outcome is None:
            with CR(path, timeout_s=timeout_s) as cr:
                assert cr.measure().XYZ_cd_m2 == XYZ
        else:
            with pytest.raises(outcome) as info, CR(path, timeout_s=timeout_s) as cr:
                cr.measure()
            message = str(info.value)
            assert message and "\n" not in message
            if not isinstance(info.value, InstrumentError):
                assert path in message
        assert time.monotonic() - start < BOUND_S
        assert server.requests == requests
        assert server.plan.applied, "the fault was never injected"
        assert open_fd_count(path) == (0 if spec.startswith("disconnect") else 1)
