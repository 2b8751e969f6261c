"""``calib lut3d`` then ``calib verify --lut3d`` through the Resolve protocol, end to end.

The simulated display is served as ``calib sim serve`` serves it (a K-10 on a pty, a
Resolve client connecting over TCP); ``calib verify --pattern resolve`` sends LUT(patch)
at the protocol's 10 bits over a real socket. The reported mean ΔE2000 is checked against
the display's noise-free truth of the same patches through the same LUT.
"""

from __future__ import annotations

import json
import socket
from pathlib import Path

import colour
import numpy as np

from calib.calibrate import run_calibration
from calib.colorimetry import delta_E2000
from calib.specs import run_specs
from calib.verification.charts import load_chart
from calib.verification.figures import PCS_to_Lab, measured_to_PCS
from drivers.sim.serve import start_simulation
from tests.helpers import run_calib_in_process

SPEED = 200.0
LOOPBACK = "127.0.0.1"
RESOLVE_BITS = 10
SMALL_PLAN = {"patches": 8, "verify": 4, "grey_steps": 5, "ramp_steps": 4, "settle_time_s": 0.1}


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind((LOOPBACK, 0))
        return sock.getsockname()[1]


def through_lut(cube: Path, RGB: np.ndarray) -> np.ndarray:
    """What is sent for 8-bit code values: colour-science's tetrahedral lookup, at 10 bits."""
    table = colour.io.read_LUT(str(cube))
    nominal = np.round(np.clip(RGB, 0, 1) * 255) / 255
    looked_up = table.apply(nominal, interpolator=colour.algebra.table_interpolation_tetrahedral)
    top = 2**RESOLVE_BITS - 1
    return np.round(np.clip(looked_up, 0, 1) * top) / top


def test_verify_through_the_lut_over_resolve_reports_the_truth_within_a_third(tmp_path):
    profile = tmp_path / "ips.icc"
    run_calibration(run_specs(output=profile, preset="ips", model="matrix-gog", **SMALL_PLAN))
    cube = tmp_path / "rec709.cube"
    made = run_calib_in_process("lut3d", str(profile), "-o", str(cube), "--size", "33")
    assert made.returncode == 0, made.stderr
    port = free_port()
    with start_simulation(
        "k10", generator="resolve", connect=f"{LOOPBACK}:{port}", speed=SPEED, seed=7
    ) as served:
        result = run_calib_in_process(
            "verify", str(profile), "--lut3d", str(cube), "--source", "rec709",
            "--meter", "k10", "--port", served.path,
            "--pattern", "resolve", "--listen", f"{LOOPBACK}:{port}", "--settle", "0.05",
            "-o", str(tmp_path / "v.ti3"), "--json",
        )  # fmt: skip
        assert result.returncode == 0, result.stderr
        display = served.display
        chart = load_chart("extended")
        truth = display.XYZ_cd_m2(through_lut(cube, chart.RGB))
        white = display.XYZ_cd_m2(through_lut(cube, np.ones((1, 3))))[0]
        patches = served.endpoint.patches
    report = json.loads(result.stdout)
    assert report["against"] == "rec709 through the 3-D LUT"
    assert any("10-bit link" in note for note in report["notes"])
    # the patches went over the wire as LUT(patch), at 10 bits
    sent = through_lut(cube, chart.RGB)
    received = np.array([patch.RGB for patch in patches])
    assert len(received) >= len(chart)
    assert np.any(np.all(np.abs(received[:, None, :] - sent[None, 10]) < 1e-6, axis=2))
    expected_Lab = np.array([row["expected_Lab"] for row in report["patches"]])
    true_Lab = PCS_to_Lab(measured_to_PCS(truth, white))
    true_mean = float(delta_E2000(expected_Lab, true_Lab).mean())
    reported = report["figures"]["delta_E"]["2000"]["mean"]
    assert 0.05 < true_mean < 3.0, true_mean
    assert abs(reported - true_mean) <= true_mean / 3, (reported, true_mean)
    print(f"reported mean ΔE2000 {reported:.3f}, true {true_mean:.3f}")
