"""The simulated display's LUT box, and the same LUT applied in software by the generator."""

from __future__ import annotations

import colour
import numpy as np
import pytest

from drivers.generators.lut3d import SoftwareLUT3D
from drivers.sim import make_simulation
from drivers.sim.lut_box import LUTBoxStage
from profiles.lut3d import LUT3D, identity_table

NOISE_FREE = {"noise_fraction": 0.0, "noise_floor_cd_m2": 0.0}


def bent_lut(size: int = 17) -> LUT3D:
    """A LUT that mixes the channels and bends the tone: not separable, not the identity."""
    grid = identity_table(size)
    mix = np.array([[0.8, 0.15, 0.05], [0.1, 0.85, 0.05], [0.05, 0.1, 0.85]])
    return LUT3D(np.clip((grid @ mix.T) ** 1.1, 0.0, 1.0))


def test_the_box_interpolates_as_colour_science_does_at_its_depth() -> None:
    lut = bent_lut()
    stage = LUTBoxStage(bits=12)
    stage.load(lut)
    RGB = np.random.default_rng(3).random((200, 3))
    reference = colour.LUT3D(table=lut.table).apply(
        RGB, interpolator=colour.algebra.table_interpolation_tetrahedral
    )
    out = stage.apply(RGB)
    assert np.max(np.abs(out - reference)) <= 0.5 / 4095 + 1e-9
    assert np.allclose(out * 4095, np.round(out * 4095))  # 12-bit codes
    stage.load(None)
    assert np.array_equal(stage.apply(RGB), RGB)
    with pytest.raises(TypeError, match="LUT3D or None"):
        stage.load(lut.table)  # type: ignore[arg-type]


def test_loading_changes_what_is_shown_at_once_and_none_restores_it() -> None:
    display, _, generator = make_simulation("ips", bit_depth=16)
    generator.show((0.8, 0.4, 0.2))
    display.clock.sleep(1.0)
    native = display.emitted_XYZ_cd_m2()
    display.load_lut3d(LUT3D(identity_table(5) * 0.5))
    display.clock.sleep(1.0)  # simulated: fully settled
    halved = display.emitted_XYZ_cd_m2()
    assert halved[1] < 0.5 * native[1]  # half the code values: far less than half the light
    boxed = np.round(np.array([0.8, 0.4, 0.2]) * 0.5 * 4095) / 4095
    direct = display.XYZ_cd_m2(boxed, through_video_lut=False)
    assert np.allclose(halved, direct, rtol=1e-3)
    assert np.allclose(display.XYZ_cd_m2((0.8, 0.4, 0.2), through_video_lut=False), native)
    display.load_lut3d(None)
    display.clock.sleep(1.0)
    assert np.allclose(display.emitted_XYZ_cd_m2(), native)


def test_the_box_sits_before_the_video_lut() -> None:
    display, _, _ = make_simulation("ips", bit_depth=16)
    display.load_lut3d(LUT3D(identity_table(2) * 0.5))  # halves every code value
    display.load_video_lut(np.array([[0.0] * 3, [0.5] * 3, [1.0] * 3]) ** 2)  # V → V²
    both = display.XYZ_cd_m2((1.0, 1.0, 1.0))
    boxed = round(0.5 * 4095) / 4095  # the box's 12-bit output
    curved = float(np.interp(boxed, [0.0, 0.5, 1.0], [0.0, 0.25, 1.0]))  # the curves' entries
    expected = display.XYZ_cd_m2((curved,) * 3, through_video_lut=False)
    assert both == pytest.approx(expected, rel=1e-4)  # (1 · 0.5)², not 1² · 0.5


def test_in_the_display_and_in_software_the_readings_agree_within_quantisation() -> None:
    lut = bent_lut()
    RGB = np.random.default_rng(5).random((60, 3))
    box_display, box_meter, box_generator = make_simulation(
        "ips", bit_depth=10, colorimeter_kwargs=NOISE_FREE
    )
    box_display.load_lut3d(lut)
    soft_display, soft_meter, inner = make_simulation(
        "ips", bit_depth=10, colorimeter_kwargs=NOISE_FREE
    )
    software = SoftwareLUT3D(inner, lut)
    assert software.link_bits == 16 and "3-D LUT in software" in software.identity
    for values in RGB:
        patch = tuple(float(v) for v in values)
        readings = []
        for display, meter, generator in (
            (box_display, box_meter, box_generator),
            (soft_display, soft_meter, software),
        ):
            generator.show(patch, bit_depth=10)
            display.clock.sleep(display.settle_time_s())
            readings.append(np.asarray(meter.measure().XYZ_cd_m2))
        # one 10-bit panel code of difference at most (the box rounds to 12 bits first)
        step = box_display.XYZ_cd_m2(np.clip(values + 1 / 1023, 0, 1)) - box_display.XYZ_cd_m2(
            values
        )
        assert np.all(np.abs(readings[0] - readings[1]) <= np.abs(step) + 0.02), patch
    assert soft_display.lut_box.lut is None and box_display.lut_box.lut is lut
