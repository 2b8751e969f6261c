"""The real specbos driver against the simulated specbos 1211 over a real pseudo-terminal."""

from __future__ import annotations

import re
import time

import pytest

from drivers.base import DriverError, InstrumentError, InstrumentTimeout
from drivers.colorimeters.errors import GarbledReply, TooBrightError, TooDarkError
from drivers.colorimeters.jeti.specbos import Specbos
from drivers.registry import open_colorimeter
from drivers.sim.pty_server import PtyServer
from drivers.sim.wire_specbos import SpecbosWire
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
XYZ = (46.676, 51.338, 38.582)
START = ["*idn?", "*para:spnum?", "*vers?"]
READ = ["*init", "*fetch:xyz"]


def test_identity_and_reading_over_a_pty() -> None:
    with PtyServer(SpecbosWire(FixedSource(XYZ, 0.4)), speed=SPEED) as server:
        with open_colorimeter("specbos", server.path, timeout_s=TIMEOUT_S) as specbos:
            assert specbos.identity == "JETI specbos 1211 S/N 62100 firmware 3.06"
            reading = specbos.measure()
        assert reading.XYZ_cd_m2 == XYZ
        # ACK to BEL as the driver saw them; wall time, so only its bounds are certain
        assert 0.0 <= reading.integration_time_s < TIMEOUT_S
        assert server.requests == START + READ
        assert open_fd_count(server.path) == 1


def test_under_and_over_exposure_from_the_simulated_light() -> None:
    source = FixedSource((1e-5, 1e-5, 1e-5))
    with PtyServer(SpecbosWire(source), speed=SPEED) as server, Specbos(server.path) as specbos:
        with pytest.raises(TooDarkError, match="underexposed"):
            specbos.measure()
        source.XYZ_cd_m2 = (2e5, 2e5, 2e5)
        with pytest.raises(TooBrightError, match="overexposed"):
            specbos.measure()
        source.XYZ_cd_m2 = XYZ
        assert specbos.measure().XYZ_cd_m2 == XYZ
        assert server.requests.count("*stat:err?") == 2


def test_against_the_simulated_display() -> None:
    from drivers.clock import SimulatedClock
    from drivers.sim import make_simulation

    display, meter, generator = make_simulation("woled", seed=7, clock=SimulatedClock())
    with PtyServer(SpecbosWire(meter), speed=100.0) as server, Specbos(server.path) as specbos:
        generator.show((0.0, 1.0, 0.0))
        display.clock.sleep(display.settle_time_s())
        reading = specbos.measure()
    truth = display.XYZ_cd_m2((0.0, 1.0, 0.0))
    assert reading.XYZ_cd_m2 == pytest.approx(tuple(truth), rel=0.02)


FAULTS = [
    ("drop", None, START + ["*init"] + READ),  # neither ACK nor BEL: sent once more
    ("drop#1x2", InstrumentTimeout, START + ["*init", "*init"]),
    ("drop@*fetch:XYZ", None, START + READ + ["*fetch:xyz"]),
    ("truncate", InstrumentTimeout, START + ["*init"]),  # ACK without BEL
    ("truncate@*fetch:XYZ", None, START + READ + ["*fetch:xyz"]),
    ("garbage", None, START + ["*init"] + READ),
    ("garbage#1x2", GarbledReply, START + ["*init", "*init"]),
    ("error", TooDarkError, START + ["*init", "*stat:err?"]),
    ("error=120", TooBrightError, START + ["*init", "*stat:err?"]),
    ("error=141", None, START + ["*init", "*stat:err?", "*conf:wran 380 780 1"] + READ),
    (
        "error=4@*fetch:XYZ",
        None,
        START + READ + ["*stat:err?", "*fetch:photometric", "*fetch:chromxy"],
    ),
    ("stall", InstrumentTimeout, START + ["*init", "*init"]),
    ("stall=0.1", None, START + READ),
    ("disconnect", PortDisconnected, START + ["*init"]),
    ("drop@*idn?", None, ["*idn?"] + START + READ),  # answered at the second baud rate
    ("drop@*idn?#1+", InstrumentTimeout, ["*idn?"] * 3),
    ("drop@*vers?", None, START + READ),  # optional
    ("garbage@any#1+", GarbledReply, ["*idn?"] * 6),
    ("disconnect@*vers?", PortDisconnected, START),
]


@pytest.mark.parametrize(("spec", "outcome", "requests"), FAULTS, ids=[f[0] for f in FAULTS])
def test_injected_fault(spec: str, outcome: type[DriverError] | None, requests: list[str]) -> None:
    source = FixedSource(XYZ, integration_time_s=0.2)
    with PtyServer(SpecbosWire(source), speed=SPEED, faults=[spec]) as server:
        path = server.path
        timeout_s = timeout_for(spec)
        start = time.monotonic()
        if outcome is None:
            with Specbos(path, timeout_s=timeout_s) as specbos:
                assert specbos.measure().XYZ_cd_m2 == pytest.approx(XYZ, rel=1e-5)
        else:
            with pytest.raises(outcome) as info, Specbos(path, timeout_s=timeout_s) as specbos:
                specbos.measure()
            message = str(info.value)
            assert message and "\n" not in message
            if not isinstance(info.value, InstrumentError):
                assert path in message
        assert time.monotonic() - start < BOUND_S
        assert server.requests == requests
        assert server.plan.applied, "the fault was never injected"
        assert open_fd_count(path) == (0 if spec.startswith("disconnect") else 1)
