"""Every driver on a real instrument: `pytest --port PORT --meter k10|cr|specbos`.

Skipped without ``--port``. Point the meter at a steady, lit patch (a white
screen) before running.
"""

from __future__ import annotations

import math
import os

import pytest

from drivers.registry import COLORIMETERS, colorimeter_class, open_colorimeter
from drivers.testing import open_fd_count

pytestmark = pytest.mark.hardware

IDENTITY_PREFIX = {"k10": "Klein", "cr": "Colorimetry Research", "specbos": "JETI"}


@pytest.fixture
def meter_port(request: pytest.FixtureRequest) -> tuple[str, str]:
    port = request.config.getoption("--port")
    meter = request.config.getoption("--meter")
    if not port:
        pytest.skip("hardware test: give --port PORT --meter NAME")
    if meter not in COLORIMETERS:
        pytest.fail(f"--meter must be one of {', '.join(COLORIMETERS)}, got {meter!r}")
    return str(meter), str(port)


def test_identity(meter_port: tuple[str, str]) -> None:
    name, port = meter_port
    with open_colorimeter(name, port) as meter:
        assert meter.identity.startswith(IDENTITY_PREFIX[name])
    assert colorimeter_class(name).probe(port, timeout_s=2.0) is not None


def test_readings(meter_port: tuple[str, str]) -> None:
    name, port = meter_port
    with open_colorimeter(name, port) as meter:
        first, second = meter.measure(), meter.measure()
    for reading in (first, second):
        assert all(math.isfinite(v) for v in reading.XYZ_cd_m2)
        assert reading.XYZ_cd_m2[1] > 0.0, "point the meter at a lit patch"
        assert reading.integration_time_s > 0.0
        assert reading.instrument == meter.identity
    assert second.timestamp_s > first.timestamp_s
    assert second.XYZ_cd_m2[1] == pytest.approx(first.XYZ_cd_m2[1], rel=0.05)


def test_port_is_closed_afterwards(meter_port: tuple[str, str]) -> None:
    name, port = meter_port
    with open_colorimeter(name, port) as meter:
        meter.measure()
    assert not meter.is_open
    if os.path.exists(port):
        assert open_fd_count(port) == 0
