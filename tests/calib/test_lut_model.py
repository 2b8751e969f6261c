"""The ``lut`` display model: accuracy on non-additive displays, its ICC profile, stability.

Readings come from the simulated displays through :class:`calib.sequence.Runner`
(white ×2, black ×2, 6-step primary ramps, 9 greys and 256 Sobol patches: 287
readings, 6 duplicates); the truth is the display's noise-free XYZ on 2000
fresh 8-bit patches. Measured when this was written (mean / p95 / max ΔE2000):

=========  ====================  ====================
display    lut                   matrix-shaper
=========  ====================  ====================
woled      0.089 / 0.19 / 0.32   3.05 / 6.49 / 8.77
crosstalk  0.059 / 0.15 / 0.82   0.24 / 0.48 / 0.84
ips        0.044 / 0.090 / 0.29  0.037 / 0.083 / 0.31
=========  ====================  ====================
"""

from __future__ import annotations

import re
import subprocess
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_relative, delta_E2000
from calib.errors import CalibError
from calib.model import FitWarning
from calib.model.lut import LUT_MIN_PATCHES, LutDisplayModel, fit_lut
from calib.model.matrix import fit_matrix_shaper, interaction_terms
from calib.patches import make_patch_set
from calib.report import display_report
from calib.sequence import Runner
from calib.verify import model_delta_E, select_model
from drivers.sim import make_simulation
from profiles import lcms
from profiles.argyll import write_ti3
from profiles.icc import read_profile, write_profile
from tests.helpers import TOLERANCE_FLOAT, require_tool

FRESH_RGB = np.round(np.random.default_rng(99).random((2000, 3)) * 255) / 255


def plan(count: int = 256, seed: int = 0) -> np.ndarray:
    return np.vstack(
        [
            np.ones((2, 3)),
            np.zeros((2, 3)),
            make_patch_set("primaries", 6),
            make_patch_set("grey", 9),
            make_patch_set("space-filling", count, seed=seed),
        ]
    )


def measure(preset: str, RGB: np.ndarray, seed: int = 0):
    display, meter, generator = make_simulation(preset, seed=seed)
    runner = Runner(generator, meter, display.clock, settle_time_s=display.settle_time_s())
    patches = runner.run(RGB, [str(i + 1) for i in range(len(RGB))])
    return display, np.array([p.reading.XYZ_cd_m2 for p in patches])


def truth_delta_E(model, display, RGB=FRESH_RGB) -> np.ndarray:
    white = display.XYZ_cd_m2(np.ones(3))
    Lab_model = XYZ_to_Lab_relative(model.XYZ_cd_m2(RGB), white)
    return delta_E2000(Lab_model, XYZ_to_Lab_relative(display.XYZ_cd_m2(RGB), white))


def PCS_Lab(XYZ: np.ndarray) -> np.ndarray:
    return XYZ_to_Lab_relative(XYZ, D50_XYZ)


@pytest.fixture(scope="module")
def fitted():
    """preset → (display, RGB, readings, lut model, matrix-shaper, seconds of the lut fit)."""
    out = {}
    RGB = plan()
    for preset in ("woled", "crosstalk", "ips"):
        display, XYZ = measure(preset, RGB)
        start = time.perf_counter()
        model = fit_lut(RGB, XYZ)
        seconds = time.perf_counter() - start
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FitWarning)
            shaper = fit_matrix_shaper(RGB, XYZ)
        out[preset] = (display, RGB, XYZ, model, shaper, seconds)
    return out


@pytest.fixture(scope="module")
def profiles_written(fitted, tmp_path_factory):
    """(preset, version) → path of the lut model's profile."""
    root = tmp_path_factory.mktemp("lut-profiles")
    paths = {}
    for preset in ("woled", "crosstalk"):
        model = fitted[preset][3]
        for version in (4, 2):
            profile = model.to_icc_profile(description=f"tristim lut {preset}", version=version)
            paths[preset, version] = write_profile(profile, root / f"{preset}-v{version}.icc")
    return paths


# -- accuracy against the truth -----------------------------------------------------


@pytest.mark.parametrize("preset, factor", [("woled", 0.2), ("crosstalk", 0.5)])
def test_much_better_than_matrix_shaper_on_non_additive_displays(fitted, preset, factor):
    display, _, _, model, shaper, _ = fitted[preset]
    lut, matrix = truth_delta_E(model, display), truth_delta_E(shaper, display)
    assert lut.mean() < factor * matrix.mean(), (lut.mean(), matrix.mean())
    assert np.percentile(lut, 95) < factor * np.percentile(matrix, 95) * 1.5


def test_not_worse_than_matrix_shaper_on_an_additive_display(fitted):
    display, _, _, model, shaper, _ = fitted["ips"]
    lut, matrix = truth_delta_E(model, display), truth_delta_E(shaper, display)
    assert lut.mean() <= matrix.mean() + 0.01
    assert np.percentile(lut, 95) <= np.percentile(matrix, 95) + 0.02
    assert max(model.smoothing) >= 1.0  # the correction is smoothed away
    assert model.interaction is None  # white and the secondaries add: no interaction terms
    woled = fitted["woled"][3]
    # the white sub-pixel: white is 1, the primaries add up to 0.55 of it (ABL aside)
    assert woled.interaction is not None and 0.35 < woled.interaction[1, 0] < 0.6
    assert "white sub-pixel and pairwise terms" in woled.describe_curves()[0]


def test_auto_prefers_the_lut_only_where_it_holds(fitted):
    for preset, expect_lut in (("woled", True), ("ips", False)):
        _, RGB, XYZ, _, _, _ = fitted[preset]
        choice = select_model(RGB[::2], XYZ[::2])  # 144 readings: a quicker check
        assert (choice.method == "lut") == expect_lut, (preset, choice.reason)


# -- the model's interface ------------------------------------------------------------


def test_interface_used_by_the_report_and_the_pipeline(fitted):
    display, RGB, XYZ, model, shaper, _ = fitted["crosstalk"]
    assert isinstance(model, LutDisplayModel) and model.method == "lut"
    np.testing.assert_allclose(model.white_XYZ_cd_m2, XYZ[0], rtol=0.01)
    # black: as the matrix-shaper's (0.127 vs a true 0.150 cd/m²: its toe compromise)
    assert model.black_XYZ_cd_m2[1] == pytest.approx(shaper.black_XYZ_cd_m2[1], rel=0.02)
    primaries = model.XYZ_cd_m2(np.eye(3)) - model.black_XYZ_cd_m2
    np.testing.assert_allclose(model.matrix_cd_m2, primaries.T)
    curves = model.describe_curves()
    assert len(curves) == 3 and all("9³ CLUT" in text for text in curves)
    assert isinstance(model.notes, tuple) and model.parameter_count > 48
    fit = {"mean": 0.1, "p95": 0.2, "max": 0.3, "count": len(RGB)}
    report = display_report(model, requested_model="lut", heldout=fit, fit=fit)
    assert report.model == "lut" and report.contrast is not None and report.contrast > 100


def test_n_dimensional_and_nan_input(fitted, rng):
    model = fitted["ips"][3]
    RGB = rng.random((4, 5, 3))
    out = model.XYZ_cd_m2(RGB)
    assert out.shape == (4, 5, 3)
    np.testing.assert_allclose(out[1, 2], model.XYZ_cd_m2(RGB[1, 2]))
    odd = model.XYZ_cd_m2([[np.nan, 0.5, 0.5], [-np.inf, 0.5, 2.0], [0.0, 0.5, 1.0]])
    assert np.all(np.isnan(odd[0]))
    np.testing.assert_allclose(odd[1], odd[2])  # outside [0, 1] is clipped


def test_the_model_is_its_profile(fitted, profiles_written, rng):
    model = fitted["woled"][3]
    RGB = rng.random((300, 3))
    for version in (4, 2):
        profile = read_profile(profiles_written["woled", version])
        assert profile.validate() == []
        np.testing.assert_allclose(
            profile.tags["A2B0"].evaluate(RGB), model.a2b.evaluate(RGB), atol=TOLERANCE_FLOAT
        )
        assert profile.luminance_cd_m2 == pytest.approx(model.white_XYZ_cd_m2[1], rel=1e-4)
        assert profile.profile_id_valid is (True if version == 4 else None)
        # the matrix/TRC fallback adds up to the model's white
        np.testing.assert_allclose(profile.RGB_to_XYZ([1, 1, 1]), D50_XYZ, atol=2e-4)


# -- referees: LittleCMS (v4, v2), ArgyllCMS (v2) --------------------------------------


def grid_RGB(model) -> np.ndarray:
    """Device values that land on the CLUT's nodes (the A curves inverted)."""
    axis = np.linspace(0.0, 1.0, model.grid_points)
    per_channel = [curve.evaluate_inverse(axis) for curve in model.a2b.a_curves]
    return np.stack(np.meshgrid(*per_channel, indexing="ij"), axis=-1).reshape(-1, 3)


def as_littlecms_computes(model, RGB):
    """The model at LittleCMS's 16-bit precision: inputs, curve outputs, CLUT outputs."""
    x = np.round(np.clip(RGB, 0, 1) * 65535) / 65535
    a = np.stack([np.round(c.evaluate(x[:, i]) * 65535) / 65535
                  for i, c in enumerate(model.a2b.a_curves)], axis=-1)  # fmt: skip
    return np.round(model.a2b.clut.evaluate(a) * 65535) / 32768


@pytest.mark.lcms
@pytest.mark.parametrize("version", [4, 2])
@pytest.mark.parametrize("preset", ["woled", "crosstalk"])
def test_littlecms_agrees_with_the_model(fitted, profiles_written, preset, version, rng):
    model = fitted[preset][3]
    path = profiles_written[preset, version]
    nodes = grid_RGB(model)
    RGB = np.vstack([nodes, rng.random((2000, 3))])
    theirs = lcms.transform_RGB_to_XYZ(path, RGB)
    dE = delta_E2000(PCS_Lab(model.PCS_XYZ(RGB)), PCS_Lab(theirs))
    on_grid, random = dE[: len(nodes)], dE[len(nodes) :]
    assert on_grid.max() <= 0.1
    assert random.mean() < 0.01 and np.percentile(random, 99) < 0.1
    # the rare larger differences are LittleCMS's 16-bit rounding, near black only
    dark = PCS_Lab(theirs)[len(nodes) :, 0] < 10
    assert random[~dark].max() <= 0.1
    emulated = delta_E2000(PCS_Lab(as_littlecms_computes(model, RGB)), PCS_Lab(theirs))
    assert emulated.max() <= 0.1
    # B2A: LittleCMS evaluates the inverse table as we do
    XYZ = model.PCS_XYZ(RGB[len(nodes) :])
    back = lcms.transform_XYZ_to_RGB(path, XYZ)
    dE_back = delta_E2000(PCS_Lab(model.PCS_XYZ(back)), PCS_Lab(model.PCS_XYZ(
        model.b2a.evaluate(np.clip(XYZ / (65535 / 32768), 0, 1)))))  # fmt: skip
    assert np.percentile(dE_back, 99) < 0.1


def run_tool(args, stdin_text=None):
    result = subprocess.run(
        ["timeout", "30", *args],
        input=stdin_text,
        stdin=None if stdin_text is not None else subprocess.DEVNULL,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout + result.stderr


def xicclu(path, values, direction):
    lines = "\n".join(" ".join(f"{v:.10f}" for v in row) for row in values) + "\n"
    output = run_tool([require_tool("xicclu"), "-v0", f"-f{direction}", "-ir", "-px", str(path)],
                      lines)  # fmt: skip
    return np.array([[float(v) for v in line.split()[:3]] for line in output.splitlines()])


@pytest.mark.argyll
@pytest.mark.parametrize("preset", ["woled", "crosstalk"])
def test_argyll_reads_and_agrees_with_the_v2_profile(fitted, profiles_written, preset, rng):
    model = fitted[preset][3]
    path = profiles_written[preset, 2]
    dump = run_tool([require_tool("iccdump"), "-v3", str(path)])
    assert not re.search(r"warning|error|unable", dump, re.IGNORECASE), dump
    for tag in ("A2B0", "A2B1", "B2A0", "B2A1"):
        assert f"sig      '{tag}'\n  type     'mft2'" in dump
    RGB = np.vstack([grid_RGB(model), rng.random((500, 3))])
    dE = delta_E2000(PCS_Lab(model.PCS_XYZ(RGB)), PCS_Lab(xicclu(path, RGB, "f")))
    assert dE.max() <= 0.01  # ArgyllCMS interpolates in floating point, as we do
    XYZ = model.PCS_XYZ(rng.random((300, 3)))
    ours = model.b2a.evaluate(np.clip(XYZ / (65535 / 32768), 0, 1))
    np.testing.assert_allclose(xicclu(path, XYZ, "b"), ours, atol=1e-4)


@pytest.mark.argyll
def test_profcheck_finds_the_error_we_compute(fitted, profiles_written, tmp_path):
    display, _, _, model, _, _ = fitted["woled"]
    RGB = np.vstack([np.ones((1, 3)), make_patch_set("verification", 64, seed=5)])
    _, XYZ = measure("woled", RGB, seed=8)
    ti3 = write_ti3(tmp_path / "fresh.ti3", RGB, XYZ)
    output = run_tool([require_tool("profcheck"), "-k", str(ti3),
                       str(profiles_written["woled", 2])])  # fmt: skip
    match = re.search(r"max\. = ([\d.]+), avg\. = ([\d.]+)", output)
    assert match, output
    ours = model_delta_E(model, RGB, XYZ, XYZ[0])
    assert float(match.group(2)) == pytest.approx(ours.mean(), abs=0.01)
    assert float(match.group(1)) == pytest.approx(ours.max(), abs=0.02)


# -- the inverse table ----------------------------------------------------------------


@pytest.mark.parametrize("preset, mean, p95", [("woled", 0.15, 0.5), ("crosstalk", 0.05, 0.2),
                                                ("ips", 0.01, 0.05)])  # fmt: skip
def test_b2a_round_trip_in_gamut(fitted, preset, mean, p95):
    """Measured (mean / p95 / max): woled 0.077 / 0.26 / 0.66, crosstalk 0.020 / 0.083 / 0.70,
    ips 0.002 / 0.005 / 0.14."""
    model = fitted[preset][3]
    dE = model.round_trip_delta_E(np.random.default_rng(7).random((2000, 3)))
    assert dE.mean() < mean and np.percentile(dE, 95) < p95 and dE.max() < 1.5


def test_b2a_clips_out_of_gamut_colours_to_the_nearest_shown(fitted):
    import colour

    model = fitted["crosstalk"][3]
    Lab_primaries = PCS_Lab(model.PCS_XYZ(np.eye(3)))
    Lab_beyond = Lab_primaries * [1.0, 1.3, 1.3]  # 30 % more chroma than the display has
    beyond = colour.Lab_to_XYZ(Lab_beyond, colour.XYZ_to_xy(D50_XYZ))
    targets = np.vstack([1.15 * D50_XYZ, np.zeros(3), beyond])
    RGB = model.b2a.evaluate(np.clip(targets / (65535 / 32768), 0, 1))
    assert np.all(np.isfinite(RGB)) and RGB.min() >= 0 and RGB.max() <= 1
    np.testing.assert_allclose(RGB[0], 1.0, atol=0.02)  # brighter than white → white
    np.testing.assert_allclose(RGB[1], 0.0, atol=0.02)  # darker than black → black

    # the rest: the nearest colour the display shows (ΔE76, ΔL* counted twice)
    def distance(device, target):
        return np.linalg.norm((PCS_Lab(model.PCS_XYZ(device)) - PCS_Lab(target)) * [2, 1, 1])

    steps = np.stack(np.meshgrid(*[[-0.03, 0, 0.03]] * 3, indexing="ij"), -1).reshape(-1, 3)
    for target, device in zip(targets[2:], RGB[2:], strict=True):
        nearest = min(distance(other, target) for other in np.clip(device + steps, 0, 1))
        assert distance(device, target) <= 1.02 * nearest + 0.1  # the table interpolates
        assert np.max(device) > 0.95  # a primary, clipped to the gamut's surface


# -- stability ------------------------------------------------------------------------


def test_a_targen_sized_chart_of_ten_colours_is_enough_for_woled():
    # 4 white, 4 black, the primaries, the secondaries and two mixes: 10 distinct colours
    mixes = [[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0], [0.66, 0.54, 0.49], [1, 0.19, 0.81]]
    RGB = np.vstack([np.ones((4, 3)), np.zeros((4, 3)), np.eye(3), mixes])
    display, XYZ = measure("woled", RGB)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        lut, shaper = fit_lut(RGB, XYZ), fit_matrix_shaper(RGB, XYZ)
    # measured: 0.93 against 6.5 (the white sub-pixel term of the base does most of it)
    assert truth_delta_E(lut, display).mean() < 0.2 * truth_delta_E(shaper, display).mean()
    assert truth_delta_E(lut, display).mean() < 1.5


def test_interaction_terms_vanish_on_black_and_on_each_primary_alone(rng):
    ramps = np.vstack([np.zeros((1, 3)), *(np.outer(rng.random(5), axis) for axis in np.eye(3))])
    assert np.all(interaction_terms(ramps) == 0.0)
    grey = np.full((1, 3), 0.5)
    assert interaction_terms(grey).tolist() == [[0.5, 0.25, 0.25, 0.25]]


def test_too_few_patches_is_a_clear_error():
    RGB = np.unique(plan(0), axis=0)[: LUT_MIN_PATCHES - 1]
    _, XYZ = measure("woled", RGB)
    with pytest.raises(
        CalibError, match=rf"^too few patches for the lut model: {LUT_MIN_PATCHES - 1} distinct"
    ):
        fit_lut(RGB, XYZ)


def test_few_patches_warn_and_stay_finite():
    RGB = plan(16)  # 45 distinct patches
    display, XYZ = measure("woled", RGB)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = fit_lut(RGB, XYZ)
    messages = [str(w.message) for w in caught if issubclass(w.category, FitWarning)]
    assert any("only 45 distinct patches" in text for text in messages), messages
    assert np.all(np.isfinite(model.XYZ_cd_m2(FRESH_RGB)))
    assert any("45 distinct" in note for note in model.notes)
    assert np.all(np.isfinite(model.round_trip_delta_E(FRESH_RGB[:200])))


def test_noisy_non_monotone_readings_give_a_finite_model(rng):
    RGB = plan(64)
    display, XYZ = measure("crosstalk", RGB)
    XYZ = XYZ * rng.lognormal(0.0, 0.15, size=XYZ.shape)  # 15 % noise
    XYZ[40:60] = XYZ[40:60][::-1]  # readings in the wrong order: not monotone at all
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        model = fit_lut(RGB, XYZ)
    assert np.all(np.isfinite(model.XYZ_cd_m2(FRESH_RGB)))
    data = model.to_icc_profile(description="noisy", version=2).to_bytes()
    assert read_profile(data).validate() == []


def test_bad_readings_are_clear_errors():
    RGB = plan(32)
    _, XYZ = measure("ips", RGB)
    bad = XYZ.copy()
    bad[7, 1] = np.nan
    with pytest.raises(CalibError, match="reading 8 is not a finite number"):
        fit_lut(RGB, bad)
    with pytest.raises(CalibError, match="positive X, Y and Z"):
        fit_lut(RGB, XYZ * [1, 1, 0])
    with pytest.raises(CalibError, match="grid_points"):
        fit_lut(RGB, XYZ, grid_points=33)


@settings(max_examples=8, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(0.01, 1000), noise=st.floats(0, 0.5))
def test_any_finite_readings_give_a_finite_model_or_a_clear_error(seed, scale, noise):
    rng = np.random.default_rng(seed)
    RGB = np.vstack([np.ones((1, 3)), np.zeros((1, 3)), np.eye(3), rng.random((45, 3))])
    XYZ = (np.clip(RGB, 0, 1) ** 2.2 @ rng.random((3, 3)).T + 0.01) * scale
    XYZ = XYZ * rng.lognormal(0.0, noise, size=XYZ.shape) - noise * scale * 0.01
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = fit_lut(RGB, XYZ)
    except CalibError:
        return
    assert np.all(np.isfinite(model.XYZ_cd_m2(FRESH_RGB[:100])))
    assert np.all(np.isfinite(model.matrix_cd_m2))
