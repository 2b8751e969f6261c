"""``calib read`` against simulated meters on real ptys: JSON lines, spotread-style text, errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from calib.commands.read import reading_record, xy_to_CCT_Robertson1968
from drivers.base import Reading
from drivers.sim.pty_server import PtyServer
from drivers.sim.serve import make_wire
from drivers.testing import FixedSource

ROOT = Path(__file__).resolve().parents[2]
# Values each wire format carries exactly (CR prints %.3e, the K-10 a 15-bit mantissa).
VALUES = {
    "k10": (46.67578125, 51.337890625, 38.58203125),
    "cr": (1.737, 1.685, 1.83),
    "specbos": (46.676, 51.338, 38.582),
}


def calib_read(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "calib", "read", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
        stdin=subprocess.DEVNULL,
    )


@pytest.mark.parametrize("meter", sorted(VALUES))
def test_json_lines(meter: str) -> None:
    XYZ = VALUES[meter]
    with PtyServer(make_wire(meter, FixedSource(XYZ, 0.1)), speed=50.0) as server:
        result = calib_read("--meter", meter, "--port", server.path, "--count", "3", "--json")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 3
    for index, line in enumerate(lines, start=1):
        record = json.loads(line)
        assert record["reading"] == index
        assert (record["X"], record["Y"], record["Z"]) == XYZ
        assert record["x"] == pytest.approx(XYZ[0] / sum(XYZ))
        assert record["y"] == pytest.approx(XYZ[1] / sum(XYZ))
        assert record["cct_K"] == pytest.approx(xy_to_CCT_Robertson1968(record["x"], record["y"]))
        assert record["luminance_cd_m2"] == XYZ[1]
        assert record["integration_time_s"] > 0
        assert record["instrument"].split()[0] in ("Klein", "Colorimetry", "JETI")


def test_spotread_style_text() -> None:
    with PtyServer(make_wire("k10", FixedSource(VALUES["k10"])), speed=50.0) as server:
        result = calib_read("--meter", "k10", "--port", server.path, "--count", "2")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == f"Klein K-10-A S/N 10001234 on {server.path}"
    assert lines[1] == lines[2]
    assert lines[1].startswith(
        "Result is XYZ: 46.6758 51.3379 38.582 cd/m², xyY: 0.3417 0.3758 51.3379, "
    )
    assert "CCT: 5186 K" in lines[1] and lines[1].endswith("luminance: 51.3379 cd/m²")


def test_driver_options_and_black() -> None:
    with PtyServer(make_wire("k10", FixedSource((0.0, 0.0, 0.0))), speed=50.0) as server:
        result = calib_read(
            "--meter", "k10", "--port", server.path, "--json", "-o", "averaging=false"
        )
        assert server.requests.count("N5") == 1
    record = json.loads(result.stdout)
    assert (record["X"], record["x"], record["y"], record["cct_K"]) == (0.0, None, None, None)


def test_unknown_driver_option() -> None:
    result = calib_read("--meter", "cr", "--port", "loop://", "-o", "speed=fast")
    assert result.returncode == 1
    assert result.stderr.strip() == (
        "calib: error: unknown option speed for cr: valid options are measure_timeout_s, "
        "exposure_ms, max_auto_exposure_ms, exposure_multiplier, range_id"
    )


def test_missing_port_is_a_one_line_error() -> None:
    result = calib_read("--meter", "k10", "--port", "/dev/ttyUSB-not-here")
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        "calib: error: cannot open /dev/ttyUSB-not-here: no such device (is the instrument "
        "plugged in? `calib devices` lists ports)"
    ]


def test_no_reply_is_a_one_line_error() -> None:
    wire = make_wire("k10", FixedSource(VALUES["k10"]))
    with PtyServer(wire, speed=50.0, faults=["drop#1x2"]) as server:
        result = calib_read("--meter", "k10", "--port", server.path, "--timeout", "0.3")
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        f"calib: error: no reply from K-10-A on {server.path} within 0.3 s to 'N5': check that "
        "it is switched on and connected to this port"
    ]


def test_instrument_error_is_a_one_line_error() -> None:
    wire = make_wire("cr", FixedSource(VALUES["cr"]))
    with PtyServer(wire, speed=50.0, faults=["error=-304"]) as server:
        result = calib_read("--meter", "cr", "--port", server.path)
    assert result.returncode == 1
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(
        "calib: error: too dark for range: enlarge the patch or lower the ambient light"
    )


def test_usage_errors() -> None:
    assert calib_read("--meter", "pr655", "--port", "x").returncode == 2
    assert calib_read("--meter", "k10").returncode == 2
    assert calib_read("--meter", "k10", "--port", "x", "--count", "0").returncode == 2


def test_robertson_cct_matches_colour() -> None:
    import colour
    import numpy as np

    for xy in ((0.3127, 0.3290), (0.4476, 0.4074), (0.25, 0.25), (0.55, 0.41), (0.3, 0.33)):
        uv = colour.xy_to_UCS_uv(np.array(xy))
        expected = colour.temperature.uv_to_CCT_Robertson1968(uv)[0]
        assert xy_to_CCT_Robertson1968(*xy) == pytest.approx(expected, abs=0.5)


def test_cct_outside_the_table() -> None:
    assert xy_to_CCT_Robertson1968(0.70, 0.29) is None  # deep red: below 1667 K
    assert xy_to_CCT_Robertson1968(float("nan"), 0.3) is None


def test_reading_record() -> None:
    reading = Reading((95.047, 100.0, 108.883), 12.5, 0.2, "meter", ("low light",))
    record = reading_record(reading, 7)
    assert record["reading"] == 7
    assert record["cct_K"] == pytest.approx(6502, abs=1)  # D65 white: 6502 K (Robertson)
    assert record["warnings"] == ["low light"]
    assert (record["timestamp_s"], record["integration_time_s"]) == (12.5, 0.2)
