"""``--black-hue auto``: the black's hue corrected as much as dispcal's default ``-k``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.calibration.refine import REFINE_LEVELS, _pass_levels
from calib.calibration.targets import AUTO_BLACK_HUE, auto_black_hue, parse_black_hue, parse_target
from calib.devices import Devices
from calib.errors import CalibError
from calib.specs import run_specs
from drivers.sim import make_simulation
from tests.helpers import run_calib_in_process

QUIET = {"noise_fraction": 0.0, "noise_floor_cd_m2": 0.0}
SMALL = {"patches": 8, "verify": 4, "ramp_steps": 3, "grey_steps": 3, "settle_time_s": 1.0}


@pytest.mark.parametrize(
    ("black_cd_m2", "share"),
    [
        (0.0, 1.0),
        (0.02, 1.0),  # a good black: full correction
        (0.16, 1.0 - math.sqrt(0.5)),  # halfway in r = (Yk - 0.02) / 0.28
        (0.2, 1.0 - math.sqrt(0.18 / 0.28)),  # the simulated ips display: 0.198
        (0.3, 0.0),
        (2.0, 0.0),  # a poor black: the native one kept
    ],
)
def test_auto_black_hue_is_dispcals_rule(black_cd_m2: float, share: float) -> None:
    assert auto_black_hue(black_cd_m2) == pytest.approx(share, abs=1e-12)


@pytest.mark.parametrize(
    ("text", "value"), [("auto", AUTO_BLACK_HUE), (" AUTO", -1.0), ("0.3", 0.3)]
)
def test_parse_black_hue(text: str, value: float) -> None:
    assert parse_black_hue(text) == value


@pytest.mark.parametrize("text", ["1.5", "-1", "nan", "some"])
def test_bad_black_hue_is_refused(text: str) -> None:
    with pytest.raises(CalibError, match="--black-hue .*0..1 or auto"):
        parse_black_hue(text)


def test_a_moved_black_takes_the_place_of_one_white_in_each_pass() -> None:
    native, native_extra = _pass_levels(REFINE_LEVELS, 3, native_black=True)
    moved, moved_extra = _pass_levels(REFINE_LEVELS, 3, native_black=False)
    assert len(moved) == len(native) == 14 and moved_extra == native_extra == 3
    assert moved[0] == 0.0 and np.count_nonzero(moved == 1.0) == 2
    assert np.count_nonzero(native == 1.0) == 3 and 0.0 not in native


def test_the_command_takes_auto_and_refuses_nonsense_in_one_line(tmp_path: Path) -> None:
    result = run_calib_in_process("calibrate", "--black-hue", "much", "-o", "x.icc", cwd=tmp_path)
    assert result.returncode == 2
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "--black-hue" in lines[0] and "auto" in lines[0], result.stderr
    assert not list(tmp_path.iterdir())


def test_auto_moves_the_ips_black_part_of_the_way_in_two_passes(tmp_path: Path) -> None:
    display, meter, generator = make_simulation("ips", seed=3, colorimeter_kwargs=QUIET)
    specs = run_specs(
        output=tmp_path / "ips.icc", preset="ips", calibration=True, tone="gamma:2.2",
        white="0.3127,0.3290", black_hue=AUTO_BLACK_HUE, **SMALL,
    )  # fmt: skip
    assert "black hue auto" in parse_target("D65", "native", "gamma:2.2", 1.0, -1.0).describe()
    calibration = run_calibration(specs, devices=Devices(generator, meter, display.clock))
    refinement = calibration.calibration
    assert refinement is not None
    notes = refinement.resolved.notes
    assert any("black hue auto (dispcal's -k): 0.20 for a black of 0.2 cd/m²" in n for n in notes)
    assert any("black's hue moved 0.198" in n for n in notes), notes
    # the black raised a little, not to the white's hue: between the native and K = 1
    native_Y = float(display.XYZ_cd_m2(np.zeros(3))[1])
    assert native_Y * 1.02 < refinement.resolved.black_cd_m2 < native_Y * 1.5
    # the first pass reads the moved black in place of a white: 17 greys, as without it,
    # so the default budget (31) leaves room for a second pass of 14
    passes = refinement.refinement.passes
    assert len(passes[0].v) == 17 and all(p.v[0] == 0.0 for p in passes)
    assert [len(p.v) for p in passes[1:]] in ([], [14])
    # the report's "after" black and contrast are the moved black's, read through the curves
    last_black = passes[-1].XYZ_cd_m2[passes[-1].v == 0.0][0]
    assert refinement.after["black_cd_m2"] == pytest.approx(last_black[1], abs=1e-4)
    assert refinement.after["black_cd_m2"] > native_Y * 1.02
    assert refinement.before["black_cd_m2"] == pytest.approx(native_Y, rel=0.01)


class _Additive:
    """An additive display model: sRGB primaries at 100 cd/m², gamma 2.2, a bluish leak."""

    def __init__(self, leak_cd_m2: float) -> None:
        import colour

        self._M = colour.models.RGB_COLOURSPACE_sRGB.matrix_RGB_to_XYZ * 100.0
        self._leak = np.array([0.9, 1.0, 2.0]) * leak_cd_m2

    @property
    def white_XYZ_cd_m2(self) -> np.ndarray:
        return self.XYZ_cd_m2(np.ones(3))

    def XYZ_cd_m2(self, RGB: object) -> np.ndarray:
        drive = np.clip(np.asarray(RGB, dtype=np.float64), 0.0, 1.0) ** 2.2
        return drive @ self._M.T + self._leak


def test_the_black_is_raised_no_further_than_twice_dispcals_least() -> None:
    from calib.calibration.curves import resolve_target

    target = parse_target("0.3127,0.3290", "native", "gamma:2.2", 1.0, 1.0)
    model = _Additive(0.2)
    black = model.XYZ_cd_m2(np.zeros(3))
    direction = np.array([0.3127 / 0.3290, 1.0, (1 - 0.3127 - 0.3290) / 0.3290])
    least = float(np.max(black / direction))  # dispcal's: each of X, Y, Z at least the black's
    resolved = resolve_target(model, target, black_XYZ_cd_m2=black)
    assert not resolved.native_black
    assert least <= resolved.black_cd_m2 <= 1.1 * least  # an additive model reaches it
    # a measured black 100 times darker than the model's: the model cannot reach the moved
    # hue within twice the least that black needs, so the display's own black is kept
    dark = black / 100.0
    kept = resolve_target(model, target, black_XYZ_cd_m2=dark)
    assert kept.native_black and kept.black_cd_m2 == pytest.approx(dark[1])
    assert any("cannot be moved" in note for note in kept.notes)


def test_a_black_read_as_nothing_keeps_its_place_without_a_warning() -> None:
    import warnings

    from calib.calibration.curves import resolve_target
    from calib.calibration.run import CHARACTERISATION_RGB, CURVE_MODEL
    from calib.model import fit_display_model
    from drivers.sim.display import SimulatedDisplay

    # an OLED's black under the meter's noise reads 0 (negative readings are clipped):
    # it has no chromaticity to move, so the display's own black stays (it divided by 0)
    display = SimulatedDisplay("woled")
    XYZ = display.XYZ_cd_m2(CHARACTERISATION_RGB)
    model = fit_display_model(CHARACTERISATION_RGB, XYZ, method=CURVE_MODEL)
    target = parse_target("0.3127,0.3290", "native", "gamma:2.2", 1.0, AUTO_BLACK_HUE)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resolved = resolve_target(model, target, black_XYZ_cd_m2=np.zeros(3))
    assert resolved.native_black
    assert resolved.black_XYZ_cd_m2 == (0.0, 0.0, 0.0)
    assert any("cannot be moved" in note for note in resolved.notes)
