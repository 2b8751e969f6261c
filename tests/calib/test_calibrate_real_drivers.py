"""`calibrate` with each real serial driver, against the simulated meter on a pty.

The served simulation holds one simulated display; the runner shows patches
on it through the in-process generator handle (until a network pattern
generator connects the two processes) and reads it through the real driver
over a real pseudo-terminal.
"""

from __future__ import annotations

import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.devices import Devices
from calib.specs import run_specs
from drivers.registry import open_colorimeter
from drivers.sim.serve import start_simulation
from profiles import lcms


@pytest.mark.parametrize("meter", ["k10", "cr", "specbos"])
def test_calibrate_through_a_real_driver(tmp_path, meter):
    with start_simulation(meter, display="ips", seed=5, speed=200.0) as served:
        driver = open_colorimeter(meter, served.path)
        devices = Devices(served.generator, driver, served.display.clock)
        settings = run_specs(
            output=tmp_path / "k.icc", meter=meter, port=served.path, patches=16, verify=12
        )
        report = run_calibration(settings, devices=devices).to_json()
    assert report["meter"] == driver.identity
    assert report["patches"]["measured"] == report["patches"]["fit"] + report["patches"]["verify"]
    # the profile describes the served display: compare with its noise-free truth
    RGB = np.random.default_rng(3).random((200, 3))
    Lab = lcms.transform_RGB_to_Lab((tmp_path / "k.icc").read_bytes(), RGB, intent="absolute")
    import colour

    from calib.colorimetry import D50_XYZ, delta_E2000

    white = served.display.XYZ_cd_m2(np.ones(3))
    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], D50_XYZ, transform="Bradford"
    )
    truth = colour.XYZ_to_Lab(
        (served.display.XYZ_cd_m2(RGB) / white[1]) @ cat.T, colour.XYZ_to_xy(D50_XYZ)
    )
    dE = delta_E2000(Lab, truth)
    assert dE.mean() < 0.3, dE.mean()
    assert report["heldout_dE2000"]["mean"] < 0.6


def test_adaptive_calibration_through_a_real_driver(tmp_path):
    with start_simulation("k10", display="ips", seed=6, speed=200.0) as served:
        driver = open_colorimeter("k10", served.path)
        devices = Devices(served.generator, driver, served.display.clock)
        settings = run_specs(
            output=tmp_path / "a.icc", meter="k10", port=served.path, accuracy=0.5, verify=12
        )
        report = run_calibration(settings, devices=devices).to_json()
    assert report["meter"] == driver.identity
    assert report["adaptive"]["stopped_because"].startswith("target reached")
    assert report["patches"]["fit"] <= 40 and report["patches"]["verify"] == 12
    assert report["heldout_dE2000"]["mean"] < 0.6
