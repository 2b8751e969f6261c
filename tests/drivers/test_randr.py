"""X11 gamma ramps under Xvfb: written, read back, and always restored.

Xvfb has RandR 1.2 CRTC gamma (256 entries per ramp, all zero at start) and no
XF86VidMode. The fixture is the patch window tests' own Xvfb (three screens).
"""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drivers.curves import curves_to_ramp, identity_curves
from drivers.generators.window import WindowPatternGenerator
from drivers.screen import NotSupportedHere, ScreenError
from drivers.screen.randr import (
    GammaRampLoader,
    check_supported,
    loaded_ramps,
    read_ramps,
    write_ramps,
)
from tests.drivers import test_window
from tests.drivers.test_window import Xvfb

#: The patch window tests' Xvfb (a fixture of this module too: one server for its tests).
xvfb = test_window.xvfb

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 20.0
CURVES = np.column_stack(
    [np.linspace(0.0, 0.5, 1024), np.linspace(0.0, 1.0, 1024) ** 2, np.linspace(0.1, 0.9, 1024)]
)


def known_start(screen: str) -> dict[str, np.ndarray]:
    """Write a recognisable ramp (reversed blue) and return what the outputs hold."""
    start = curves_to_ramp(identity_curves(256), 256)
    start[:, 2] = start[::-1, 2]
    with GammaRampLoader(display_name=screen) as loader:
        loader.write(start)
        return loader.read()


def test_curves_are_resampled_into_the_ramps_and_restored(xvfb: Xvfb) -> None:
    screen = xvfb.screen(0)
    before = known_start(screen)
    assert list(before) == ["screen"]
    with loaded_ramps(CURVES, display_name=screen) as loader:
        assert loader.description == f"X11 gamma ramps of output screen on {screen}"
        ramps = read_ramps(display_name=screen, output="screen")["screen"]
        assert ramps.shape == (256, 3)
        assert np.array_equal(ramps, curves_to_ramp(CURVES, 256))
        assert ramps[-1].tolist() == [32768, 65535, round(0.9 * 65535)]
        loader.load(None)  # linear, still restored at the end
        assert np.array_equal(read_ramps(display_name=screen)["screen"][:, 0], np.arange(256) * 257)
    assert np.array_equal(read_ramps(display_name=screen)["screen"], before["screen"])


def test_the_ramps_are_restored_after_an_exception_and_ctrl_c(xvfb: Xvfb) -> None:
    screen = xvfb.screen(1)
    before = known_start(screen)["screen"]
    for interruption in (RuntimeError("the meter failed"), KeyboardInterrupt()):
        with pytest.raises(type(interruption)), loaded_ramps(CURVES, display_name=screen):
            assert not np.array_equal(read_ramps(display_name=screen)["screen"], before)
            raise interruption
        assert np.array_equal(read_ramps(display_name=screen)["screen"], before)
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler went with it


def test_sigterm_restores_the_ramps_then_exits(xvfb: Xvfb) -> None:
    screen = xvfb.screen(0)
    before = known_start(screen)["screen"]
    child = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, numpy as np\n"
            "from drivers.screen.randr import loaded_ramps\n"
            f"with loaded_ramps(np.array([[0.0] * 3, [0.5] * 3]), display_name={screen!r}):\n"
            "    print('loaded', flush=True)\n"
            "    sys.stdin.readline()\n"
            "print('not reached', flush=True)\n",
        ],
        cwd=ROOT,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None and child.stdout.readline() == "loaded\n"
        assert read_ramps(display_name=screen)["screen"][-1].tolist() == [32768] * 3
        child.send_signal(signal.SIGTERM)
        assert child.wait(TIMEOUT_S) == 128 + signal.SIGTERM
        assert child.stdout.read() == ""
    finally:
        child.kill()
        child.wait(TIMEOUT_S)
        for stream in (child.stdin, child.stdout):
            if stream is not None:
                stream.close()
    assert np.array_equal(read_ramps(display_name=screen)["screen"], before)


def test_the_window_generator_loads_its_screens_ramps_and_close_restores_them(
    xvfb: Xvfb,
) -> None:
    screen = xvfb.screen(1)
    before = known_start(screen)["screen"]
    generator = WindowPatternGenerator(screen=screen)
    try:
        assert generator.video_lut_description == f"X11 gamma ramps of the outputs on {screen}"
        generator.load_video_lut(CURVES)
        generator.show((0.5, 0.5, 0.5))
        assert np.array_equal(
            read_ramps(display_name=screen)["screen"], curves_to_ramp(CURVES, 256)
        )
        generator.load_video_lut(identity_curves(16) ** 2.2)  # replaced, not stacked
        assert read_ramps(display_name=screen)["screen"][128, 0] == round(
            65535 * float(np.interp(128 / 255, np.linspace(0, 1, 16), np.linspace(0, 1, 16) ** 2.2))
        )
        assert generator.video_lut_description == f"X11 gamma ramps of output screen on {screen}"
    finally:
        generator.close()
    assert np.array_equal(read_ramps(display_name=screen)["screen"], before)


def test_a_missing_output_and_unsupported_sessions_are_named(
    xvfb: Xvfb, monkeypatch: pytest.MonkeyPatch
) -> None:
    with pytest.raises(ScreenError, match="no output 'HDMI-9': it has screen"):
        write_ramps(None, display_name=xvfb.screen(0), output="HDMI-9")
    with pytest.raises(ScreenError, match="cannot open the X display :98765"):
        read_ramps(display_name=":98765")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setenv("WAYLAND_DISPLAY", "wayland-0")
    with pytest.raises(NotSupportedHere, match="not supported under Wayland"):
        read_ramps()
    monkeypatch.delenv("WAYLAND_DISPLAY")
    with pytest.raises(NotSupportedHere, match="set DISPLAY or give --screen"):
        check_supported()
    for platform, name in (("darwin", "macOS"), ("win32", "Windows")):
        monkeypatch.setattr(sys, "platform", platform)
        with pytest.raises(NotSupportedHere, match=f"not supported on {name}"):
            check_supported(":0")
