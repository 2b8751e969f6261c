"""A patch too dark for the meter: an OLED's black under a CR-100's floor.

The real CR driver reads the simulated CR-100 over a real pty; the simulated meter answers
``ER:-305`` (light intensity too low or unmeasurable) below 0.0005 cd/m², as the
instrument does, and the driver raises :class:`TooDarkError`.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

from calib.sequence import BELOW_RANGE_WARNING, Runner
from drivers.colorimeters.errors import TooDarkError
from drivers.registry import open_colorimeter
from drivers.sim.serve import start_simulation

PATCHES = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.5, 0.5, 0.5], [0.02, 0.02, 0.02]])
IDS = ["white", "black", "grey", "dark"]


def test_a_black_under_the_meters_floor_reads_as_zero_and_says_so(
    caplog: pytest.LogCaptureFixture,
) -> None:
    # woled at 100 cd/m²: its black is 0.0002 cd/m², under the CR-100's 0.0005
    with start_simulation("cr", display="woled", white_cd_m2=100.0, speed=500.0) as served:
        assert served.display.XYZ_cd_m2((0, 0, 0))[1] < 0.0005
        with open_colorimeter("cr", served.path, timeout_s=5.0) as meter:
            runner = Runner(served.generator, meter, served.display.clock, settle_time_s=0.05)
            with caplog.at_level(logging.INFO, logger="calib"):
                white, black, grey, dark = runner.run(PATCHES, IDS)
    assert black.reading.XYZ_cd_m2 == (0.0, 0.0, 0.0)
    assert black.reading.warnings == (BELOW_RANGE_WARNING,)
    assert runner.below_range == ["black"]
    # the readable patches are read as usual: white about 100, the others above the floor
    assert white.reading.XYZ_cd_m2[1] == pytest.approx(100.0, rel=0.02)
    assert 0.0005 < dark.reading.XYZ_cd_m2[1] < grey.reading.XYZ_cd_m2[1]
    assert not white.reading.warnings
    (line,) = [r.getMessage() for r in caplog.records if "meter's range" in r.getMessage()]
    assert "patch black (RGB 0,0,0)" in line and "-305" in line


def test_a_bright_patch_the_meter_cannot_read_still_stops_the_run() -> None:
    # a display far too dim for the meter (or a meter not on the screen): white fails
    with (
        start_simulation("cr", display="ips", white_cd_m2=0.0004, speed=500.0) as served,
        open_colorimeter("cr", served.path, timeout_s=5.0) as meter,
    ):
        runner = Runner(served.generator, meter, served.display.clock, settle_time_s=0.05)
        with pytest.raises(TooDarkError, match="-305"):
            runner.run(PATCHES, IDS)
    assert runner.below_range == []
