"""The calibration benchmark's scorer (bench/calibration_score.py) on literal cases."""

from __future__ import annotations

import colour
import numpy as np
import pytest

from bench.calibration_score import (
    D65_XY,
    levels_kept,
    parse_tone,
    score_cal_file,
    score_calibration,
    tone_bt1886,
    tone_gamma,
)
from drivers.sim.display import SimulatedDisplay
from drivers.sim.presets import DISPLAY_PRESETS
from profiles.argyll import write_cal

IDENTITY = np.repeat(np.linspace(0.0, 1.0, 256)[:, None], 3, axis=1)


def test_tone_targets_are_the_formulas() -> None:
    V = np.array([0.0, 0.25, 0.5, 1.0])
    np.testing.assert_allclose(tone_gamma(V, 100.0, 1.0, 2.2), 1.0 + 99.0 * V**2.2)
    Lw, Lb = 200.0, 0.05
    root_w, root_b = Lw ** (1 / 2.4), Lb ** (1 / 2.4)
    a, b = (root_w - root_b) ** 2.4, root_b / (root_w - root_b)
    np.testing.assert_allclose(tone_bt1886(V, Lw, Lb), a * (V + b) ** 2.4)
    np.testing.assert_allclose(tone_bt1886([0.0, 1.0], Lw, Lb), [Lb, Lw])
    np.testing.assert_allclose(tone_bt1886(V, 100.0, 0.0), 100.0 * V**2.4)


def test_parse_tone() -> None:
    assert parse_tone("gamma:2.2").gamma == 2.2
    assert parse_tone("bt1886").name == "bt1886"
    for bad in ("gamma:0", "gamma:x", "srgb", "gamma:nan"):
        with pytest.raises(ValueError):
            parse_tone(bad)


def test_levels_kept() -> None:
    assert levels_kept(IDENTITY) == (256, 256, 256)
    halved_red = IDENTITY * [0.5, 1.0, 1.0]
    assert levels_kept(halved_red) == (129, 256, 256)
    # a 1024-entry identity keeps every level too
    assert levels_kept(np.repeat(np.linspace(0, 1, 1024)[:, None], 3, axis=1)) == (256,) * 3


def test_identity_on_a_display_that_is_the_target() -> None:
    # "wide" is D65 with a BT.1886 (2.4) tone per channel, Lb = 0.05, no black leak.
    score = score_calibration("wide", IDENTITY, D65_XY, "bt1886")
    assert score.white_delta_E < 1e-6
    assert score.grey_balance_max < 1e-6
    assert score.tone_delta_E_max < 1e-3
    assert score.white_cd_m2 == pytest.approx(200.0)
    assert score.black_cd_m2 == pytest.approx(0.05)
    assert score.levels_kept == (256, 256, 256)
    assert len(score.tone_delta_E) == 256
    # its black is lifted against a gamma target with the offset on the output
    gamma = score_calibration("wide", IDENTITY, D65_XY, "gamma:2.4")
    assert gamma.white_delta_E < 1e-6 and gamma.tone_delta_E_max > 0.5


def _white_delta_E(XYZ: np.ndarray, white_xy: tuple[float, float]) -> float:
    Lab = colour.XYZ_to_Lab(XYZ / XYZ[1], np.asarray(white_xy))
    return float(colour.delta_E(Lab, [100.0, 0.0, 0.0], method="CIE 2000"))


def test_halved_red_moves_the_white_by_a_computable_amount() -> None:
    preset = DISPLAY_PRESETS["wide"]
    root_w = preset.white_luminance_cd_m2 ** (1 / 2.4)
    root_b = preset.bt1886_black_cd_m2 ** (1 / 2.4)
    b = root_b / (root_w - root_b)
    red_code = round(0.5 * 65535) / 65535  # the 16-bit gamma table's output for 0.5
    red_drive = ((red_code + b) / (1 + b)) ** 2.4
    NPM = colour.normalised_primary_matrix(np.asarray(preset.primaries_xy), np.asarray(D65_XY))
    XYZ_white = NPM @ np.array([red_drive, 1.0, 1.0]) * preset.white_luminance_cd_m2
    score = score_calibration("wide", IDENTITY * [0.5, 1.0, 1.0], D65_XY, "bt1886")
    assert score.white_cd_m2 == pytest.approx(XYZ_white[1], rel=1e-6)
    assert score.white_delta_E == pytest.approx(_white_delta_E(XYZ_white, D65_XY), abs=1e-6)
    assert score.white_delta_E > 10.0
    assert score.levels_kept == (129, 256, 256)
    # every grey is as far off in hue as the white: grey balance is large all the way down
    assert score.grey_balance_mean > 10.0


def test_uncalibrated_ips_white_is_its_native_white() -> None:
    preset = DISPLAY_PRESETS["ips"]
    XYZ_white = colour.xyY_to_XYZ([*preset.white_xy, preset.white_luminance_cd_m2])
    XYZ_white = XYZ_white + colour.xyY_to_XYZ([*preset.black_xy, preset.black_luminance_cd_m2])
    score = score_calibration("ips", IDENTITY, D65_XY, "gamma:2.2")
    assert score.white_delta_E == pytest.approx(_white_delta_E(XYZ_white, D65_XY), abs=1e-6)
    assert score.white_xy == pytest.approx(tuple(colour.XYZ_to_xy(XYZ_white)), abs=1e-9)
    # the same display scored against its own white has a neutral white
    native = score_calibration("ips", IDENTITY, tuple(colour.XYZ_to_xy(XYZ_white)), "gamma:2.2")
    assert native.white_delta_E < 1e-6
    assert 0 < score.grey_balance_mean < 5


def test_a_display_object_keeps_its_own_curves() -> None:
    display = SimulatedDisplay("ips", video_lut_bits=16)
    own = IDENTITY * 0.9
    display.load_video_lut(own)
    by_object = score_calibration(display, IDENTITY * [0.5, 1.0, 1.0])
    by_name = score_calibration("ips", IDENTITY * [0.5, 1.0, 1.0])
    assert by_object.white_delta_E == pytest.approx(by_name.white_delta_E)
    np.testing.assert_array_equal(display.video_lut.curves, own)


def test_cal_file_scores_as_its_curves(tmp_path) -> None:
    curves = IDENTITY**1.1
    path = write_cal(tmp_path / "x.cal", curves)
    from_file = score_cal_file("crosstalk", path, D65_XY, "gamma:2.2")
    direct = score_calibration("crosstalk", curves, D65_XY, "gamma:2.2")
    assert from_file.tone_delta_E_mean == pytest.approx(direct.tone_delta_E_mean, abs=1e-6)
    assert from_file.to_dict()["levels_kept"] == direct.levels_kept
    assert "tone_delta_E" not in from_file.to_dict()


def test_the_scorer_examples() -> None:
    import doctest

    import bench.calibration_score

    assert doctest.testmod(bench.calibration_score).failed == 0
