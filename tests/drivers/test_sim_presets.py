"""Simulated display presets: white, black, primaries, additivity, ABL, toe, quantisation."""

from __future__ import annotations

import colour
import numpy as np
import pytest

from drivers.sim import DISPLAY_PRESETS, DisplayPreset, SimulatedDisplay
from tests.helpers import TOLERANCE_FLOAT

WHITE = (1.0, 1.0, 1.0)
BLACK = (0.0, 0.0, 0.0)

# (preset, white luminance range at a 10 % window in cd/m², CCT range in K, black range in cd/m²)
EXPECTED = {
    "ips": ((150.0, 170.0), (6300.0, 6900.0), (0.15, 0.25)),
    "wide": ((190.0, 210.0), (6200.0, 6800.0), (0.03, 0.07)),
    "woled": ((230.0, 270.0), (6200.0, 6800.0), (0.0, 0.001)),
    "crosstalk": ((100.0, 130.0), (6200.0, 6900.0), (0.10, 0.20)),
}


def test_required_presets_exist() -> None:
    assert {"ips", "wide", "woled", "crosstalk"} <= set(DISPLAY_PRESETS)
    for key, preset in DISPLAY_PRESETS.items():
        assert preset.name == key
        assert preset.description


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_white_and_black_in_range(name: str) -> None:
    (Y_low, Y_high), (CCT_low, CCT_high), (black_low, black_high) = EXPECTED[name]
    display = SimulatedDisplay(name)
    white = display.XYZ_cd_m2(WHITE, window_percent=10.0)
    black = display.XYZ_cd_m2(BLACK)
    assert Y_low <= white[1] <= Y_high
    assert CCT_low <= colour.xy_to_CCT(colour.XYZ_to_xy(white)) <= CCT_high
    assert black_low <= black[1] <= black_high


def test_ips_primaries_and_bluish_black() -> None:
    display = SimulatedDisplay("ips")
    black = display.XYZ_cd_m2(BLACK)
    red_xy = colour.XYZ_to_xy(display.XYZ_cd_m2((1.0, 0.0, 0.0)) - black)
    np.testing.assert_allclose(red_xy, (0.645, 0.335), atol=1e-6)
    black_xy = colour.XYZ_to_xy(black)
    white_xy = colour.XYZ_to_xy(display.XYZ_cd_m2(WHITE))
    assert black_xy[0] < white_xy[0] - 0.03 and black_xy[1] < white_xy[1] - 0.03


def test_ips_gammas_differ_per_channel() -> None:
    display = SimulatedDisplay("ips")
    black = display.XYZ_cd_m2(BLACK)
    code = 128 / 255
    exponents = []
    for channel in range(3):
        full, half = np.zeros(3), np.zeros(3)
        full[channel], half[channel] = 1.0, code
        ratio = (display.XYZ_cd_m2(half) - black)[1] / (display.XYZ_cd_m2(full) - black)[1]
        exponents.append(np.log(ratio) / np.log(code))
    np.testing.assert_allclose(exponents, (2.15, 2.22, 2.30), atol=1e-9)


def test_wide_follows_bt1886() -> None:
    """ITU-R BT.1886 Annex 1: L = a · max(V + b, 0)^2.4 with L(0) = Lb, L(1) = Lw."""
    display = SimulatedDisplay("wide", bit_depth=10)
    L_white, L_black = 200.0, 0.05
    root_white, root_black = L_white ** (1 / 2.4), L_black ** (1 / 2.4)
    a = (root_white - root_black) ** 2.4
    b = root_black / (root_white - root_black)
    codes = np.arange(0, 1024, 31) / 1023
    Y = display.XYZ_cd_m2(np.repeat(codes[:, np.newaxis], 3, axis=1))[:, 1]
    np.testing.assert_allclose(Y, a * (codes + b) ** 2.4, rtol=1e-9)


def _additivity_error(name: str) -> float:
    """Relative luminance error of white − black against Σ (primary − black)."""
    display = SimulatedDisplay(name)
    black = display.XYZ_cd_m2(BLACK)
    primaries_sum = (display.XYZ_cd_m2(np.eye(3)) - black).sum(axis=0)
    white = display.XYZ_cd_m2(WHITE) - black
    return float(np.max(np.abs(white - primaries_sum) / primaries_sum))


@pytest.mark.parametrize("name", ["ips", "wide"])
def test_additive_presets_are_additive(name: str) -> None:
    assert _additivity_error(name) < 1e-9


@pytest.mark.parametrize(("name", "margin"), [("woled", 0.30), ("crosstalk", 0.03)])
def test_non_additive_presets_fail_additivity(name: str, margin: float) -> None:
    assert _additivity_error(name) > margin


def test_woled_primaries_dimmer_than_white() -> None:
    display = SimulatedDisplay("woled")
    white = display.XYZ_cd_m2(WHITE, window_percent=10.0)
    primaries = display.XYZ_cd_m2(np.eye(3), window_percent=10.0)
    assert primaries[:, 1].sum() < 0.7 * white[1]


def test_woled_abl_dims_full_field_white() -> None:
    display = SimulatedDisplay("woled")
    full = display.XYZ_cd_m2(WHITE, window_percent=100.0)[1]
    window = display.XYZ_cd_m2(WHITE, window_percent=10.0)[1]
    assert full < 0.85 * window
    np.testing.assert_allclose(full / window, 0.8, rtol=1e-3)
    # A bright background loads the panel too.
    bright_surround = display.XYZ_cd_m2(WHITE, window_percent=10.0, background=WHITE)[1]
    np.testing.assert_allclose(bright_surround, full, rtol=TOLERANCE_FLOAT)


@pytest.mark.parametrize("name", ["ips", "wide", "crosstalk"])
def test_no_abl_on_lcds(name: str) -> None:
    display = SimulatedDisplay(name)
    np.testing.assert_allclose(
        display.XYZ_cd_m2(WHITE, window_percent=100.0),
        display.XYZ_cd_m2(WHITE, window_percent=10.0),
        rtol=TOLERANCE_FLOAT,
    )


def test_crosstalk_toe_crushes_near_black() -> None:
    display = SimulatedDisplay("crosstalk")
    black = display.XYZ_cd_m2(BLACK)
    for code in range(1, 9):
        np.testing.assert_allclose(
            display.XYZ_cd_m2((code / 255,) * 3), black, rtol=TOLERANCE_FLOAT
        )
    assert display.XYZ_cd_m2((12 / 255,) * 3)[1] > black[1]


def test_crosstalk_red_drive_falls_with_green() -> None:
    display = SimulatedDisplay("crosstalk")
    red_alone = display.linear_drive((1.0, 0.0, 0.0))[0]
    red_with_green = display.linear_drive((1.0, 1.0, 0.0))[0]
    assert red_with_green < red_alone - 0.03


def test_quantisation_to_bit_depth() -> None:
    code = 100 / 255
    within_half_code = code + 0.4 / 255
    display_8 = SimulatedDisplay("ips", bit_depth=8)
    display_10 = SimulatedDisplay("ips", bit_depth=10)
    np.testing.assert_array_equal(
        display_8.XYZ_cd_m2((within_half_code,) * 3), display_8.XYZ_cd_m2((code,) * 3)
    )
    assert not np.array_equal(
        display_10.XYZ_cd_m2((within_half_code,) * 3), display_10.XYZ_cd_m2((code,) * 3)
    )


def test_unknown_preset_lists_valid_keys() -> None:
    with pytest.raises(ValueError, match="crosstalk.*ips.*wide.*woled"):
        SimulatedDisplay("plasma")


def test_custom_preset_accepted_and_validated() -> None:
    preset = DisplayPreset(
        name="custom",
        description="test",
        primaries_xy=((0.64, 0.33), (0.30, 0.60), (0.15, 0.06)),
        white_xy=(0.3127, 0.3290),
        white_luminance_cd_m2=100.0,
    )
    display = SimulatedDisplay(preset)
    assert display.name == "custom"
    np.testing.assert_allclose(display.XYZ_cd_m2(WHITE)[1], 100.0, rtol=TOLERANCE_FLOAT)
    with pytest.raises(ValueError, match="tone_curve"):
        DisplayPreset(
            name="bad",
            description="bad",
            primaries_xy=preset.primaries_xy,
            white_xy=preset.white_xy,
            white_luminance_cd_m2=100.0,
            tone_curve="log",
        )
