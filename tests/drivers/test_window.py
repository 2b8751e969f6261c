"""The Tk patch window under Xvfb, checked by reading back the screen's pixels with xwd.

Xvfb (Debian ``xvfb``) and xwd (Debian ``x11-apps``) are installed by ``.ci/run``; Tk comes
with Python (Debian ``python3-tk``). The fixture starts one Xvfb with three screens (24-bit,
24-bit, 30-bit) on a display number Xvfb picks itself (``-displayfd``), without TCP.
"""

from __future__ import annotations

import os
import select
import struct
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pytest

from drivers.base import PatternGenerator, Reading
from drivers.generators.registry import GeneratorOptionError, open_generator
from drivers.generators.window import (
    UnsupportedBitDepth,
    WindowClosed,
    WindowError,
    WindowPatternGenerator,
    parse_geometry,
    patch_rectangle,
)
from tests.helpers import require_tool

START_S = 10.0
SCREENS = {0: (320, 240, 24), 1: (160, 120, 24), 2: (160, 120, 30)}


@dataclass(frozen=True)
class Xvfb:
    display: str

    def screen(self, number: int) -> str:
        return f"{self.display}.{number}"


@pytest.fixture(scope="module")
def xvfb() -> Iterator[Xvfb]:
    try:
        import tkinter  # noqa: F401
    except ImportError:
        pytest.fail("Tk is missing (apt-get install python3-tk)")
    executable = require_tool("Xvfb")
    require_tool("xwd")
    read_fd, write_fd = os.pipe()
    arguments = [executable, "-displayfd", str(write_fd), "-nolisten", "tcp", "-noreset"]
    for number, (width, height, depth) in SCREENS.items():
        arguments += ["-screen", str(number), f"{width}x{height}x{depth}"]
    process = subprocess.Popen(
        arguments, pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    os.close(write_fd)
    text = b""
    deadline = time.monotonic() + START_S
    while not text.endswith(b"\n"):
        remaining = deadline - time.monotonic()
        ready, _, _ = select.select([read_fd], [], [], max(remaining, 0))
        chunk = os.read(read_fd, 16) if ready else b""
        if not chunk:
            process.kill()
            pytest.fail(f"Xvfb did not start: {process.communicate(timeout=START_S)[1]!r}")
        text += chunk
    os.close(read_fd)
    try:
        yield Xvfb(":" + text.decode().strip())
    finally:
        process.terminate()
        process.wait(START_S)
        if process.stderr is not None:
            process.stderr.close()


def grab(xvfb: Xvfb, screen: int = 0) -> np.ndarray:
    """Return the screen as ``(height, width, 3)`` integer code values, read with xwd."""
    data = subprocess.run(
        ["xwd", "-root", "-silent", "-display", xvfb.screen(screen)],
        capture_output=True,
        check=True,
        timeout=START_S,
    ).stdout
    header = struct.unpack(">25I", data[:100])
    header_size, width, height = header[0], header[4], header[5]
    byte_order, bits_per_pixel, bytes_per_line = header[7], header[11], header[12]
    masks, colours = header[14:17], header[19]
    assert bits_per_pixel == 32, header
    start = header_size + 12 * colours
    pixels = np.frombuffer(
        data[start : start + bytes_per_line * height], dtype="<u4" if byte_order == 0 else ">u4"
    ).reshape(height, bytes_per_line // 4)[:, :width]
    channels = []
    for mask in masks:
        shift = (mask & -mask).bit_length() - 1
        channels.append((pixels & mask) >> shift)
    return np.stack(channels, axis=-1).astype(np.int64)


def test_geometry_and_rectangles() -> None:
    assert parse_geometry("100x50+10+20") == (100, 50, 10, 20)
    assert patch_rectangle(25.0, (320, 240)) == (80, 60, 240, 180)
    x0, y0, x1, y1 = patch_rectangle(10.0, (1920, 1080))
    assert (x1 - x0) * (y1 - y0) / (1920 * 1080) == pytest.approx(0.10, abs=0.001)
    for bad in ("100", "0x10", "axb+1+2"):
        with pytest.raises(GeneratorOptionError):
            parse_geometry(bad)


def test_full_screen_patches_show_exact_8_bit_code_values(xvfb: Xvfb) -> None:
    with WindowPatternGenerator(screen=xvfb.screen(0)) as generator:
        assert isinstance(generator, PatternGenerator)
        assert generator.area == (320, 240, 0, 0) and generator.bits_per_channel == 8
        for codes in [(0, 0, 0), (255, 255, 255), (1, 128, 254), (127, 64, 3)]:
            generator.show(tuple(c / 255 for c in codes))
            pixels = grab(xvfb)
            assert (pixels == codes).all(), (codes, np.unique(pixels.reshape(-1, 3), axis=0))


def test_a_window_patch_has_its_area_centred_on_the_background(xvfb: Xvfb) -> None:
    with open_generator("window", screen=xvfb.screen(0)) as generator:
        generator.show((1.0, 0.5, 0.25), window_percent=25.0, background=(0.1, 0.1, 0.1))
        pixels = grab(xvfb)
    patch = (pixels == (255, 128, 64)).all(axis=-1)
    ys, xs = np.nonzero(patch)
    assert (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1) == (80, 60, 240, 180)
    assert patch.sum() == 160 * 120  # a filled rectangle, 25 % of the screen
    assert (pixels[~patch] == (26, 26, 26)).all()


def test_windowed_mode_draws_inside_its_geometry(xvfb: Xvfb) -> None:
    with WindowPatternGenerator(
        screen=xvfb.screen(0), fullscreen=False, geometry="100x60+30+40"
    ) as generator:
        assert "windowed" in generator.identity
        generator.show((0.0, 1.0, 0.0), window_percent=100.0)
        pixels = grab(xvfb)
    green = (pixels == (0, 255, 0)).all(axis=-1)
    ys, xs = np.nonzero(green)
    assert (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1) == (30, 40, 130, 100)


def test_close_restores_what_the_screen_showed_before(xvfb: Xvfb) -> None:
    # Something on the screen first: a small window of its own.
    with WindowPatternGenerator(
        screen=xvfb.screen(0), fullscreen=False, geometry="50x50+5+5"
    ) as underneath:
        underneath.show((0.0, 0.0, 1.0))
        before = grab(xvfb)
        generator = WindowPatternGenerator(screen=xvfb.screen(0))
        generator.show((1.0, 1.0, 0.0))
        assert (grab(xvfb) == (255, 255, 0)).all()
        generator.close()
        # The window underneath repaints when its Tk thread next runs (a compositor would
        # keep its pixels); wait for that, within a deadline.
        deadline = time.monotonic() + START_S
        while not (after := grab(xvfb)[5:55, 5:55] == (0, 0, 255)).all():
            assert time.monotonic() < deadline, "the window underneath never came back"
        after = grab(xvfb)
        generator.close()  # idempotent
    assert (after == before).all()
    assert (before[5:55, 5:55] == (0, 0, 255)).all()


def test_the_chosen_screen_and_only_it_shows_the_patches(xvfb: Xvfb) -> None:
    untouched = grab(xvfb, 0)
    with WindowPatternGenerator(screen=xvfb.screen(1)) as generator:
        assert generator.area[:2] == (160, 120)
        generator.show((0.5, 0.0, 1.0))
        assert (grab(xvfb, 1) == (128, 0, 255)).all()
        assert (grab(xvfb, 0) == untouched).all()


def test_10_bit_code_values_on_a_30_bit_screen(xvfb: Xvfb) -> None:
    with WindowPatternGenerator(screen=xvfb.screen(2)) as generator:
        assert generator.bits_per_channel == 10
        generator.show((513 / 1023, 2 / 1023, 1.0), bit_depth=10)
        assert (grab(xvfb, 2) == (513, 2, 1023)).all()


def test_10_bit_on_a_24_bit_screen_is_refused(xvfb: Xvfb) -> None:
    with WindowPatternGenerator(screen=xvfb.screen(0)) as generator:
        with pytest.raises(UnsupportedBitDepth, match="8-bit colour.*--bit-depth 8"):
            generator.show((0.5, 0.5, 0.5), bit_depth=10)
        generator.show((0.5, 0.5, 0.5))  # still usable


def test_a_person_closing_the_window_stops_the_run(xvfb: Xvfb) -> None:
    with WindowPatternGenerator(screen=xvfb.screen(0)) as generator:
        generator.show((0.2, 0.2, 0.2))
        generator._on_user_close()  # what Escape and the close button call
        with pytest.raises(WindowClosed, match="Escape or its close button"):
            generator.show((0.3, 0.3, 0.3))
    with pytest.raises(WindowClosed):
        generator.show((0.3, 0.3, 0.3))


def test_no_x_server_is_a_clear_error(tmp_path) -> None:
    start = time.monotonic()
    with pytest.raises(WindowError, match="cannot open a window on :4731.*X server"):
        WindowPatternGenerator(screen=":4731")
    assert time.monotonic() - start < START_S


class ScreenMeter:
    """A meter looking at the centre of an Xvfb screen through a simulated display's physics.

    It reads the pixel values the X server holds (xwd) and turns them into the light a
    simulated panel would emit for them.
    """

    def __init__(self, xvfb: Xvfb, display) -> None:
        self.xvfb = xvfb
        self.display = display
        self.identity = "xwd screen meter"

    def measure(self) -> Reading:
        pixels = grab(self.xvfb)
        height, width = pixels.shape[:2]
        centre = pixels[height // 2 - 5 : height // 2 + 5, width // 2 - 5 : width // 2 + 5]
        codes = np.unique(centre.reshape(-1, 3), axis=0)
        assert len(codes) == 1, codes  # a uniform patch under the meter
        XYZ = self.display.XYZ_cd_m2(codes[0] / 255.0)
        return Reading((float(XYZ[0]), float(XYZ[1]), float(XYZ[2])), time.monotonic(), 0.0, "xwd")

    def close(self) -> None:
        return None


def test_a_whole_calibration_through_the_window(xvfb: Xvfb, tmp_path) -> None:
    from calib.calibrate import run_calibration
    from calib.devices import Devices
    from calib.specs import run_specs
    from drivers.clock import SystemClock
    from drivers.sim import SimulatedDisplay

    display = SimulatedDisplay("ips")
    generator = WindowPatternGenerator(screen=xvfb.screen(0))
    devices = Devices(generator, ScreenMeter(xvfb, display), SystemClock())
    settings = run_specs(
        output=tmp_path / "w.icc", patches=12, verify=8, settle_time_s=0.0, grey_steps=5
    )
    report = run_calibration(settings, devices=devices).to_json()
    assert report["heldout_dE2000"]["mean"] < 1.0
    assert not generator._thread.is_alive()  # the run closed the window


class RampedScreenMeter(ScreenMeter):
    """The screen meter seeing the pixels through the CRTC's gamma ramps, as a panel does."""

    def measure(self) -> Reading:
        from drivers.screen.randr import read_ramps

        pixels = grab(self.xvfb)
        height, width = pixels.shape[:2]
        centre = pixels[height // 2 - 5 : height // 2 + 5, width // 2 - 5 : width // 2 + 5]
        codes = np.unique(centre.reshape(-1, 3), axis=0)
        assert len(codes) == 1, codes
        (ramps,) = read_ramps(display_name=self.xvfb.screen(0)).values()
        index = np.round(codes[0] / 255.0 * (len(ramps) - 1)).astype(int)
        signal = np.array([ramps[index[c], c] for c in range(3)]) / 65535.0
        XYZ = self.display.XYZ_cd_m2(signal)
        return Reading((float(XYZ[0]), float(XYZ[1]), float(XYZ[2])), time.monotonic(), 0.0, "xwd")


def test_a_whole_calibration_through_the_window_and_its_gamma_ramps(xvfb: Xvfb, tmp_path) -> None:
    """calibrate --pattern window: the curves go into the RandR ramps for the run (the meter
    sees the pixels through them), the target is reached, the ramps come back after."""
    from calib.calibrate import run_calibration
    from calib.devices import Devices
    from calib.specs import run_specs
    from drivers.clock import SystemClock
    from drivers.screen.randr import read_ramps
    from drivers.sim import SimulatedDisplay

    before = read_ramps(display_name=xvfb.screen(0))
    display = SimulatedDisplay("ips", bit_depth=16)
    generator = WindowPatternGenerator(screen=xvfb.screen(0))
    devices = Devices(generator, RampedScreenMeter(xvfb, display), SystemClock())
    settings = run_specs(
        output=tmp_path / "r.icc", patches=12, verify=8, settle_time_s=0.0, grey_steps=5,
        calibration=True, white="0.3127,0.3290", tone="gamma:2.2",
    )  # fmt: skip
    report = run_calibration(settings, devices=devices)
    calibration = report.calibration
    assert calibration is not None and "gamma ramps" in calibration.applied
    assert calibration.after["white_delta_E2000"] < 0.5 < calibration.before["white_delta_E2000"]
    after = read_ramps(display_name=xvfb.screen(0))
    assert after.keys() == before.keys()
    assert all(np.array_equal(after[k], before[k]) for k in before)  # restored


def calib_cli(*args: str) -> subprocess.CompletedProcess[str]:
    import sys

    return subprocess.run(
        [sys.executable, "-m", "calib", *args],
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )


def test_the_window_pattern_from_the_command_line(xvfb: Xvfb) -> None:
    from drivers.sim.serve import start_simulation

    with start_simulation("k10", speed=50.0) as served:
        # no X server there: one line saying so
        result = calib_cli(
            "calibrate",
            "--meter",
            "k10",
            "--port",
            served.path,
            "--pattern",
            "window",
            "--window-screen",
            ":4731",
            "--settle",
            "0",
        )
        assert result.returncode == 1
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(
            "calib: error: cannot open a window on :4731"
        ), result.stderr
        # the window opens, but this meter reads another (simulated) display: the
        # latency measurement says where to look
        result = calib_cli(
            "latency",
            "--meter",
            "k10",
            "--port",
            served.path,
            "--pattern",
            "window",
            "--window-screen",
            xvfb.screen(1),
            "--windowed",
            "--max-wait",
            "1",
        )
        assert result.returncode == 1
        assert "calib: error: no change seen within 1 s of switching the patch" in result.stderr
        assert "is the meter on the screen the generator drives" in result.stderr
    assert (grab(xvfb, 1) == 0).all()  # the window is gone
