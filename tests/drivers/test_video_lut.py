"""Calibration curves while measuring: the simulator's video LUT, software curves, load_curves.

The simulator's stage is checked literally (what reaches the panel for given code
values); the software curves by the code values a real Resolve or PGenerator link carries
to the simulated client and server over TCP.
"""

from __future__ import annotations

import socket

import numpy as np
import pytest

from calib.video_lut import describe, load_curves
from drivers.base import PatternGenerator, VideoLUTLoader
from drivers.curves import CurvesError, check_curves, curves_to_ramp, identity_curves
from drivers.generators.calibrated import SoftwareVideoLUT, max_bit_depth
from drivers.generators.manual import ManualPatternGenerator
from drivers.generators.pgenerator import PGeneratorPatternGenerator
from drivers.generators.registry import GeneratorError, PatchLayout
from drivers.generators.resolve import ResolvePatternGenerator
from drivers.sim import SimulatedDisplay, make_simulation
from drivers.sim.pgenerator_server import SimulatedPGenerator
from drivers.sim.resolve_client import SimulatedResolveClient

HALVE_RED = np.array([[0.0, 0.0, 0.0], [0.5, 1.0, 1.0]])
DEADLINE_S = 5.0
LOOPBACK = "127.0.0.1"


def compressing(entries: int = 1024) -> np.ndarray:
    """Curves that map [0, 1] onto [0.1, 0.9]: 8-bit outputs cannot keep 256 levels."""
    return 0.1 + 0.8 * identity_curves(entries)


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind((LOOPBACK, 0))
        return int(sock.getsockname()[1])


# -- the simulator's stage -----------------------------------------------------------------


def test_halving_red_halves_reds_code_value_before_the_panel() -> None:
    display, _, generator = make_simulation("ips")
    generator.load_video_lut(HALVE_RED)
    assert display.video_lut.apply([1.0, 1.0, 1.0]).tolist() == [32768 / 65535, 1.0, 1.0]
    # The panel then gets red 32768/65535: a 16-bit panel without a LUT shows the same.
    native = SimulatedDisplay("ips", bit_depth=16)
    expected = native.XYZ_cd_m2([32768 / 65535, 1.0, 1.0])
    assert display.XYZ_cd_m2([1.0, 1.0, 1.0]) == pytest.approx(expected, rel=1e-12)
    assert display.linear_drive([1.0, 1.0, 1.0]) == pytest.approx(
        native.linear_drive([32768 / 65535, 1.0, 1.0]), rel=1e-12
    )
    # through_video_lut=False is the native display.
    unloaded = SimulatedDisplay("ips")
    assert display.XYZ_cd_m2([1.0, 1.0, 1.0], through_video_lut=False) == pytest.approx(
        unloaded.XYZ_cd_m2([1.0, 1.0, 1.0]), rel=1e-12
    )


def test_the_curve_is_read_at_the_quantised_input_code_value() -> None:
    display, _, generator = make_simulation("ips", bit_depth=8, video_lut_bits=16)
    generator.load_video_lut(identity_curves(1024) ** 2)
    # 0.5 is code 128 on an 8-bit input: the curve at 128/255, not at 0.5.
    reached = round((128 / 255) ** 2 * 65535) / 65535
    assert display.video_lut.apply([128 / 255] * 3).tolist() == [reached] * 3
    native = SimulatedDisplay("ips", bit_depth=16)
    assert display.XYZ_cd_m2([0.5] * 3) == pytest.approx(native.XYZ_cd_m2([reached] * 3))
    assert display.XYZ_cd_m2([0.5] * 3) != pytest.approx(native.XYZ_cd_m2([0.25] * 3))


@pytest.mark.parametrize(("lut_bits", "levels_kept"), [(8, 205), (16, 256)])
def test_an_8_bit_lut_loses_levels_and_a_16_bit_one_does_not(
    lut_bits: int, levels_kept: int
) -> None:
    display, _, generator = make_simulation("ips", video_lut_bits=lut_bits)
    generator.load_video_lut(compressing())
    grey = np.repeat((np.arange(256) / 255)[:, np.newaxis], 3, axis=1)
    Y = display.XYZ_cd_m2(grey)[:, 1]
    assert len(np.unique(Y)) == levels_kept
    assert display.video_lut.bits == lut_bits == generator.video_lut_bits


def test_loading_changes_what_the_panel_emits_and_close_restores_the_identity() -> None:
    display, _, generator = make_simulation("ips", seed=3)
    generator.show((1.0, 1.0, 1.0))
    display.clock.sleep(display.settle_time_s())
    white = display.emitted_XYZ_cd_m2()
    generator.load_video_lut(HALVE_RED)
    display.clock.sleep(display.settle_time_s())
    assert display.emitted_XYZ_cd_m2()[0] < 0.8 * white[0]
    assert display.emitted_XYZ_cd_m2() == pytest.approx(
        display.XYZ_cd_m2((1.0, 1.0, 1.0)), rel=2e-3
    )
    generator.load_video_lut(None)  # the identity
    assert display.video_lut.curves is None
    generator.load_video_lut(HALVE_RED)
    generator.close()
    assert display.video_lut.curves is None
    display.clock.sleep(display.settle_time_s())
    assert display.current_RGB.tolist() == [0.0, 0.0, 0.0]  # what it showed before
    # Settled to within 0.1 % of the step from white.
    assert display.emitted_XYZ_cd_m2() == pytest.approx(
        display.XYZ_cd_m2(display.current_RGB), abs=0.25
    )


@pytest.mark.parametrize(
    ("curves", "message"),
    [
        (np.zeros((4, 2)), "shape"),
        (np.array([[0, 0, 0], [1, 0.5, 1], [1, 0.4, 1]]), "G curve falls at entry 2"),
        (np.array([[0, 0, 0], [1, np.nan, 1]]), "entry 1 of the G curve"),
        (np.array([[0, 0, 0], [1.5, 1, 1]]), "not in [0, 1]"),
        ([[0, 0, 0]], "shape"),
        ("nonsense", "not an array of numbers"),
    ],
)
def test_malformed_curves_are_refused_naming_the_fault(curves: object, message: str) -> None:
    _, _, generator = make_simulation("ips")
    with pytest.raises(CurvesError, match="video LUT curves: .*" + message.replace("[", r"\[")):
        generator.load_video_lut(curves)  # type: ignore[arg-type]
    with pytest.raises(CurvesError, match=message.replace("[", r"\[")):
        check_curves(curves, "x.cal")  # type: ignore[arg-type]


def test_ramps_resample_the_curves_to_the_ramp_size() -> None:
    ramp = curves_to_ramp(identity_curves(1024) ** 2, 256)
    assert ramp.shape == (256, 3) and ramp.dtype == np.uint16
    exact = np.array([round((i / 255) ** 2 * 65535) for i in range(256)])
    # Linear interpolation between the 1024 entries of x**2: within 2/65535 of the square.
    assert np.abs(ramp[:, 1].astype(int) - exact).max() <= 2
    assert ramp[[0, -1], 0].tolist() == [0, 65535]


# -- software curves over real links ---------------------------------------------------------


def test_software_curves_send_the_curved_codes_to_a_resolve_client() -> None:
    port = free_port()
    display = SimulatedDisplay("ips", bit_depth=10)
    with (
        SimulatedResolveClient(display, f"{LOOPBACK}:{port}") as client,
        ResolvePatternGenerator(f"{LOOPBACK}:{port}", wait_timeout_s=DEADLINE_S) as link,
    ):
        assert max_bit_depth(link) == 10
        generator = load_curves(link, compressing(), link_bits=max_bit_depth(link))
        assert isinstance(generator, SoftwareVideoLUT)
        assert describe(generator) == "software, 10-bit link"
        generator.show((1.0, 0.5, 0.0), background=(0.0, 0.0, 0.0))
        assert client.wait_for_patches(1, DEADLINE_S)
        patch = client.patches[-1]
        # 8-bit nominal values 255, 128, 0 through 0.1 + 0.8 v, sent at 10 bits.
        expected = [round((0.1 + 0.8 * v) * 1023) for v in (1.0, 128 / 255, 0.0)]
        assert patch.bits == 10
        assert list(patch.RGB_codes) == expected == [921, 513, 102]
        assert list(patch.background_codes) == [102, 102, 102]
        # New curves replace the old ones: no wrapper is stacked.
        again = load_curves(generator, HALVE_RED, link_bits=10)
        assert again is generator and again.generator is link
        generator.show((1.0, 1.0, 1.0))
        assert client.wait_for_patches(2, DEADLINE_S)
        assert list(client.patches[-1].RGB_codes) == [512, 1023, 1023]
        load_curves(generator, None, link_bits=10)
        generator.show((1.0, 1.0, 1.0))  # no curves: as given, at the depth asked
        assert client.wait_for_patches(3, DEADLINE_S)
        assert (client.patches[-1].RGB_codes, client.patches[-1].bits) == ((255,) * 3, 8)


def test_software_curves_over_pgenerator_at_10_bits_under_a_patch_layout() -> None:
    display = SimulatedDisplay("ips", bit_depth=10)
    with SimulatedPGenerator(display, f"{LOOPBACK}:0", resolution=(1920, 1080)) as server:
        link = PGeneratorPatternGenerator(server.where)
        layout = PatchLayout(link, window_percent=10.0, background=(0.2, 0.2, 0.2))
        assert isinstance(layout, VideoLUTLoader)
        with pytest.raises(GeneratorError, match="no video LUT"):
            layout.load_video_lut(HALVE_RED)
        generator = load_curves(layout, HALVE_RED, link_bits=max_bit_depth(layout))
        assert generator is layout and isinstance(layout.generator, SoftwareVideoLUT)
        assert describe(generator) == "software, 10-bit link"
        generator.show((1.0, 0.6, 0.0))
        command = server.commands[-1]
        # Red halved (255 -> 0.5 -> 512 of 1023), green and blue as given, background 0.2
        # quantised to 8 bits (51/255) then through the curves: red 0.1, 10-bit.
        red_background = round(0.5 * 51 / 255 * 1023)
        assert command.startswith("RGB=RECTANGLE10bit;")
        assert f";512,{round(153 / 255 * 1023)},0;" in command
        assert f";{red_background},{round(51 / 255 * 1023)},{round(51 / 255 * 1023)};" in command
        load_curves(generator, compressing(), link_bits=10)
        assert isinstance(layout.generator, SoftwareVideoLUT)
        assert not isinstance(layout.generator.generator, SoftwareVideoLUT)
        generator.close()


def test_load_curves_uses_the_simulators_own_lut() -> None:
    display, _, sim = make_simulation("ips", video_lut_bits=12)
    layout = PatchLayout(sim, window_percent=50.0)
    returned = load_curves(layout, HALVE_RED, link_bits=8)
    assert returned is layout and layout.generator is sim
    assert describe(layout) == "simulator video LUT (12-bit)"
    assert display.video_lut.curves is not None
    layout.close()
    assert display.video_lut.curves is None


def test_max_bit_depth_and_manual_curves() -> None:
    asked: list[str] = []
    manual = ManualPatternGenerator(asked.append)
    _, _, sim = make_simulation("ips")
    assert (max_bit_depth(manual), max_bit_depth(sim)) == (8, 16)
    generator: PatternGenerator = load_curves(manual, HALVE_RED, link_bits=max_bit_depth(manual))
    assert max_bit_depth(generator) == 8
    generator.show((1.0, 1.0, 1.0))
    assert asked[-1].startswith("Show RGB 128, 255, 255 (8-bit)")
    assert describe(manual) == "none (code values shown as given)"
    with pytest.raises(GeneratorError, match="1..16"):
        SoftwareVideoLUT(manual, link_bits=17)
