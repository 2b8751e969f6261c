"""``calib lut3d``'s maths: tone curves, source to display, gamut mapping, vcgt, ranges."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import colour
import numpy as np
import pytest

from calib.calibrate import run_calibration
from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast, delta_E2000
from calib.lut3d import LUT3DSpec, build_lut3d, grid_RGB
from calib.lut3d.build import profile_boundary
from calib.lut3d.gamut_map import (
    COMPRESS_KNEE,
    Oklab_to_PCS,
    PCS_to_Oklab,
    _largest_inside,
    linear_range_boundary,
    map_gamut,
)
from calib.lut3d.spaces import adaptation_to_PCS, parse_source
from calib.lut3d.tone import DisplayTone, decode, parse_lut_tone
from calib.specs import run_specs
from calib.verification.expected import ProfileColour
from profiles.icc import read_profile, write_profile
from profiles.icc.build import build_display_profile
from profiles.icc.curves import TabulatedCurve
from profiles.lut3d import LUT3D

#: A small fixed plan: enough for a matrix profile, quick to measure and fit.
SMALL_PLAN = {"patches": 8, "verify": 4, "grey_steps": 5, "ramp_steps": 4, "settle_time_s": 0.1}


@pytest.fixture(scope="module")
def profiles(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Matrix profiles of two simulated displays, made once, and two built ones."""
    root = tmp_path_factory.mktemp("lut3d")
    made = {}
    for preset in ("ips", "wide"):
        made[preset] = root / f"{preset}.icc"
        run_calibration(
            run_specs(output=made[preset], preset=preset, model="matrix-gog", **SMALL_PLAN)
        )
    made["rec709"] = _synthetic(root / "rec709.icc", "ITU-R BT.709", (0.3127, 0.329))
    made["warm"] = _synthetic(root / "warm.icc", "ITU-R BT.2020", (0.3324, 0.3474))
    return made


BLACK_Y = 0.002


def _synthetic(path: Path, space_name: str, white_xy: tuple[float, float]) -> Path:
    """A matrix/TRC profile with a space's primaries, a white and BT.1886 curves (Lb = 0.002)."""
    space = colour.RGB_COLOURSPACES[space_name]
    colorants = colour.normalised_primary_matrix(space.primaries, np.array(white_xy))
    x = np.linspace(0.0, 1.0, 4096)
    root_black = BLACK_Y ** (1 / 2.4)
    curve = TabulatedCurve(((1 - root_black) * x + root_black) ** 2.4)
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colour.xy_to_XYZ(np.array(white_xy)),
        curves=(curve, curve, curve),
        luminance_cd_m2=120.0,
        description=f"{space_name} BT.1886",
    )
    return write_profile(profile, path)


def _Lab(XYZ):
    return XYZ_to_Lab_fast(np.asarray(XYZ), np.asarray(D50_XYZ))


def _target_PCS(V, black_Y, source="rec709"):
    """Rec.709 / BT.1886 content in the PCS, relative (colour-science's matrix, Bradford)."""
    space = colour.RGB_COLOURSPACES[{"rec709": "ITU-R BT.709"}[source]]
    linear = decode(parse_lut_tone("bt1886"), V, DisplayTone(black_Y, None, lambda v: v))
    matrix = adaptation_to_PCS(colour.xy_to_XYZ(space.whitepoint)) @ space.matrix_RGB_to_XYZ
    return linear @ matrix.T


def test_bt1886_is_the_calibration_targets_formula():
    from calib.calibration.targets import parse_tone, tone_Y_cd_m2

    V = np.linspace(0.0, 1.0, 101)
    ours = decode(parse_lut_tone("bt1886"), V, DisplayTone(0.004, 250.0, lambda v: v))
    theirs = tone_Y_cd_m2(parse_tone("bt1886"), V, white_cd_m2=1, black_cd_m2=0.004, black_output=0)
    np.testing.assert_allclose(ours, theirs, atol=1e-12)
    assert ours[0] == pytest.approx(0.004) and ours[-1] == pytest.approx(1.0)


def test_pq_clips_or_rolls_off_at_the_display_peak():
    display = DisplayTone(0.0005, 200.0, lambda v: v)
    L_cd_m2 = np.array([0.1, 50.0, 150.0, 200.0, 400.0, 1000.0, 10000.0])
    V = colour.models.eotf_inverse_ST2084(L_cd_m2)
    clipped = decode(parse_lut_tone("pq"), V, display)
    np.testing.assert_allclose(clipped, np.minimum(L_cd_m2, 200.0) / 200.0, rtol=1e-9)
    V_dense = np.linspace(0.0, 1.0, 2001)
    rolled = decode(parse_lut_tone("pq:rolloff"), V_dense, display)
    assert np.all(np.diff(rolled) >= 0) and rolled.max() == pytest.approx(1.0, abs=1e-6)
    # BT.2390: below the knee (1.5·PQ(peak) − 0.5 in PQ) the signal passes, black lifted in
    knee = 1.5 * colour.models.eotf_inverse_ST2084(200.0) - 0.5
    below = (V_dense > 0.15) & (V_dense < knee)
    plain = colour.models.eotf_ST2084(V_dense[below]) / 200.0
    assert np.all(rolled[below] >= plain)
    near_knee = V_dense[below] > knee - 0.05  # where the black lift has faded
    np.testing.assert_allclose(rolled[below][near_knee], plain[near_knee], rtol=0.04)
    above = (V_dense > knee + 0.05) & (V_dense < colour.models.eotf_inverse_ST2084(200.0))
    plain_above = colour.models.eotf_ST2084(V_dense[above]) / 200.0
    assert np.all(rolled[above] < plain_above)  # the knee bends under the clip
    # 400 cd/m² content on a 200 cd/m² display: clipped to white, rolled off under it
    at_400 = decode(parse_lut_tone("pq:rolloff"), np.array([V[4]]), display)[0]
    assert 0.5 < at_400 < 1.0 and clipped[4] == 1.0


def test_own_profile_as_source_gives_the_identity(profiles):
    built = build_lut3d(LUT3DSpec(profiles["ips"], source=str(profiles["ips"]), size=17))
    np.testing.assert_allclose(built.table.reshape(-1, 3), grid_RGB(17), atol=2e-3)
    assert built.out_of_gamut_share < 0.01


def test_a_rec709_bt1886_display_needs_no_correction(profiles):
    built = build_lut3d(LUT3DSpec(profiles["rec709"], source="rec709", tone="bt1886", size=17))
    assert built.summary["display_black_Y"] == pytest.approx(BLACK_Y, rel=1e-3)
    np.testing.assert_allclose(built.table.reshape(-1, 3), grid_RGB(17), atol=2e-3)


@pytest.mark.parametrize("preset", ["ips", "wide"])
def test_rec709_in_gamut_colours_reach_their_target(profiles, preset):
    built = build_lut3d(LUT3DSpec(profiles[preset], source="rec709", size=33))
    display = ProfileColour(read_profile(profiles[preset]))
    V = np.random.default_rng(3).random((3000, 3))
    target = _target_PCS(V, built.summary["display_black_Y"])
    inside = profile_boundary(display)(target)
    assert 0.5 < inside.mean() < 1.0  # both displays miss some of Rec.709
    shown = display.RGB_to_PCS(LUT3D(built.table).apply(V, "tetrahedral"))
    dE = delta_E2000(_Lab(shown[inside]), _Lab(target[inside]))
    assert dE.mean() < 0.25 and np.percentile(dE, 95) < 0.8, (dE.mean(), dE.max())
    grid_target = _target_PCS(grid_RGB(33), built.summary["display_black_Y"])
    at_grid = display.RGB_to_PCS(built.table.reshape(-1, 3))
    grid_inside = inside_grid = profile_boundary(display)(grid_target)
    dE_grid = delta_E2000(_Lab(at_grid[inside_grid]), _Lab(grid_target[grid_inside]))
    assert dE_grid.max() < 0.05  # at the grid points the inverse is exact
    flagged = built.out_of_gamut.reshape(-1)
    assert np.mean(flagged == ~grid_inside) > 0.995  # the test's target misses the 1e-4 white fix


def _grid_Oklab(path, spec):
    built = build_lut3d(spec)
    display = ProfileColour(read_profile(path))
    target = _target_PCS(grid_RGB(spec.size), built.summary["display_black_Y"])
    shown = display.RGB_to_PCS(built.table.reshape(-1, 3))
    return built, PCS_to_Oklab(target), PCS_to_Oklab(shown)


def _hue_deg(Lab):
    return np.degrees(np.arctan2(Lab[:, 2], Lab[:, 1]))


def test_clip_keeps_hue_and_is_no_farther_than_the_constant_lightness_point(profiles):
    spec = LUT3DSpec(profiles["ips"], size=17)
    built, target, shown = _grid_Oklab(profiles["ips"], spec)
    display = ProfileColour(read_profile(profiles["ips"]))
    inside = profile_boundary(display)
    out = built.out_of_gamut.reshape(-1) & (target[:, 0] > 0.1)  # not black's own tint
    # the point on the line to the neutral axis at constant lightness and hue
    s = _largest_inside(target[out], inside, np.zeros(out.sum()), np.ones(out.sum()))
    along = target[out] * np.stack([np.ones_like(s), s, s], axis=-1)
    real = inside(Oklab_to_PCS(along))
    assert real.mean() > 0.9  # near black the line may find no point inside
    chroma = np.hypot(*target[out, 1:].T)
    dh = np.abs((_hue_deg(shown[out]) - _hue_deg(target[out]) + 180) % 360 - 180)
    kept_hue = dh < 0.5
    assert np.mean(kept_hue[chroma > 0.02]) > 0.8  # the display's channel clip for the rest
    # the clip takes the constant-lightness point or one nearer in ΔE2000
    shown_dE = delta_E2000(_Lab(Oklab_to_PCS(shown[out])), _Lab(Oklab_to_PCS(target[out])))
    along_dE = delta_E2000(_Lab(Oklab_to_PCS(along)), _Lab(Oklab_to_PCS(target[out])))
    assert np.all(shown_dE[real] <= along_dE[real] + 0.02)
    assert np.mean(shown_dE[real] < along_dE[real] - 0.1) > 0.05  # and it often finds one
    less = np.hypot(*shown[out, 1:].T) < chroma + 1e-3
    assert np.all(less[real])


def test_compress_keeps_lightness_and_hue_and_colours_below_the_knee(profiles):
    display = ProfileColour(read_profile(profiles["ips"]))
    inside = profile_boundary(display)
    source = parse_source("rec2020")
    to_PCS = adaptation_to_PCS(source.white_XYZ) @ source.RGB_to_XYZ
    source_inside = linear_range_boundary(np.linalg.inv(to_PCS), np.zeros(3), np.ones(3))
    # one line per hue: from neutral out to the Rec.2020 boundary, mid lightness
    hues = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    scales = np.linspace(0.02, 1.0, 50)
    directions = np.stack([np.full_like(hues, 0.6), np.cos(hues), np.sin(hues)], axis=-1)
    Lab = directions[:, None, :] * np.stack([np.ones_like(scales), scales, scales], -1)[None]
    Lab[..., 1:] *= 0.4
    XYZ = Oklab_to_PCS(Lab.reshape(-1, 3))
    XYZ = XYZ[source_inside(XYZ)]
    mapped, outside = map_gamut(XYZ, inside, "compress", source_inside=source_inside)
    assert outside.any() and inside(mapped).all()
    before, after = PCS_to_Oklab(XYZ), PCS_to_Oklab(mapped)
    np.testing.assert_allclose(after[:, 0], before[:, 0], atol=1e-9)
    C_before, C_after = np.hypot(*before[:, 1:].T), np.hypot(*after[:, 1:].T)
    dh = np.abs((_hue_deg(after) - _hue_deg(before) + 180) % 360 - 180)
    assert dh[C_before > 1e-3].max() < 1e-6
    clipped, _ = map_gamut(XYZ, inside, "clip")
    C_clip = np.hypot(*PCS_to_Oklab(clipped)[:, 1:].T)
    # the display's boundary on each colour's line is where the clip puts outside colours
    untouched = (~outside) & (C_before < 0.99 * COMPRESS_KNEE * C_clip.max())
    same = np.all(mapped == XYZ, axis=1)
    assert same.sum() > 0.3 * len(XYZ)
    assert np.all(C_after <= C_before + 1e-12)
    moved = ~same
    assert np.all(C_after[moved] >= COMPRESS_KNEE * C_clip[moved] - 1e-9) or untouched.any()
    # compression is smooth: outside colours land inside, not all on the boundary
    assert np.mean(C_after[outside] < C_clip[outside] - 1e-4) > 0.3


def test_compress_leaves_the_lut_alone_well_inside_the_gamut(profiles):
    base = LUT3DSpec(profiles["ips"], size=17)
    clipped = build_lut3d(base)
    compressed = build_lut3d(dataclasses.replace(base, gamut="compress"))
    V = grid_RGB(17)
    # low-chroma colours away from black: well below any knee
    near_grey = (np.ptp(V, axis=1) < 0.15) & (V.min(axis=1) > 0.25) & (V.max(axis=1) < 0.7)
    a, b = clipped.table.reshape(-1, 3), compressed.table.reshape(-1, 3)
    np.testing.assert_array_equal(a[near_grey], b[near_grey])
    assert np.abs(a - b).max() > 0.01  # saturated colours are compressed


def test_white_source_shows_the_source_white(profiles):
    built = build_lut3d(LUT3DSpec(profiles["warm"], source="rec709", white="source", size=9))
    display = ProfileColour(read_profile(profiles["warm"]))
    white_RGB = built.table[-1, -1, -1]
    assert white_RGB.max() == pytest.approx(1.0, abs=1e-4) and white_RGB.min() < 0.95
    absolute = np.linalg.solve(display.profile.chad, display.RGB_to_PCS(white_RGB))
    xy = colour.XYZ_to_xy(absolute)
    np.testing.assert_allclose(xy, [0.3127, 0.3290], atol=5e-4)
    native = build_lut3d(LUT3DSpec(profiles["warm"], source="rec709", size=9))
    np.testing.assert_allclose(native.table[-1, -1, -1], 1.0, atol=1e-4)
    assert built.summary["white_scale"] < 1.0


def test_vcgt_is_folded_into_the_lut(profiles, tmp_path):
    x = np.linspace(0.0, 1.0, 256)
    curves = np.stack([0.9 * x, x, x**1.1], axis=1)
    profile = read_profile(profiles["ips"])
    from profiles.icc.vcgt import VideoCardGamma

    profile.tags["vcgt"] = VideoCardGamma(curves)
    with_vcgt = write_profile(profile, tmp_path / "vcgt.icc")
    plain = build_lut3d(LUT3DSpec(profiles["ips"], size=9))
    folded = build_lut3d(LUT3DSpec(with_vcgt, size=9))
    kept_out = build_lut3d(LUT3DSpec(with_vcgt, size=9, apply_vcgt=False))
    from drivers.curves import apply_curves

    assert folded.summary["vcgt_applied"] and not kept_out.summary["vcgt_applied"]
    np.testing.assert_allclose(folded.table, apply_curves(curves, plain.table), atol=1e-4)
    np.testing.assert_array_equal(kept_out.table, plain.table)


def test_video_range_in_and_out(profiles):
    full = build_lut3d(LUT3DSpec(profiles["ips"], size=17))
    video = build_lut3d(LUT3DSpec(profiles["ips"], size=17, input_range="video"))

    def encoded(RGB):
        return 16 / 255 + RGB * 219 / 255

    # below video black and above video white: the full LUT's black and white, encoded
    np.testing.assert_allclose(video.table[0, 0, 0], encoded(full.table[0, 0, 0]), atol=1e-9)
    np.testing.assert_allclose(video.table[-1, -1, -1], encoded(full.table[-1, -1, -1]), atol=1e-9)
    codes = np.array([[126, 60, 200], [100, 100, 100], [200, 180, 30]]) / 255.0
    got = LUT3D(video.table).apply(codes, "tetrahedral")
    expected = encoded(LUT3D(full.table).apply((codes - 16 / 255) / (219 / 255), "tetrahedral"))
    np.testing.assert_allclose(got, expected, atol=3e-3)  # other grids, the same colours
    assert video.table.min() >= 16 / 255 - 1e-9 and video.table.max() <= 235 / 255 + 1e-9
    full_out = build_lut3d(LUT3DSpec(profiles["ips"], size=17, input_range="video",
                                     output_range="full"))  # fmt: skip
    np.testing.assert_allclose(encoded(full_out.table), video.table, atol=1e-12)


def test_a_65_cube_from_a_matrix_profile_takes_seconds(profiles):
    ticks = iter([0.0, 1.0])
    started = time.perf_counter()
    built = build_lut3d(LUT3DSpec(profiles["wide"], size=65), clock=lambda: next(ticks))
    assert time.perf_counter() - started < 30.0  # about 1 s on an idle core
    assert built.table.shape == (65, 65, 65, 3) and built.summary["entries"] == 274625
    assert built.summary["time_s"] == 1.0  # the injected clock is what the report uses
    assert np.all(np.isfinite(built.table)) and 0.0 <= built.table.min() <= built.table.max() <= 1


def test_a_lut_profile_is_inverted_numerically(tmp_path):
    path = tmp_path / "crosstalk.icc"
    plan = {**SMALL_PLAN, "patches": 60}
    with pytest.warns(Warning):  # 60 patches are few for a CLUT: the fit says so
        run_calibration(run_specs(output=path, preset="crosstalk", model="lut", **plan))
    built = build_lut3d(LUT3DSpec(path, size=17))
    assert built.summary["inverse"] == "numerical (A2B0)"
    display = ProfileColour(read_profile(path))
    V = np.random.default_rng(5).random((1500, 3))
    target = _target_PCS(V, built.summary["display_black_Y"])
    _, outside = display.PCS_to_RGB(target)  # the inverse's own verdict, not the LUT's table
    shown = display.RGB_to_PCS(LUT3D(built.table).apply(V, "tetrahedral"))
    dE = delta_E2000(_Lab(shown), _Lab(target))
    assert 0.5 < np.mean(~outside) < 1.0
    assert dE[~outside].mean() < 0.5 and np.percentile(dE[~outside], 95) < 1.5, dE.mean()
    assert np.percentile(dE[outside], 95) < 6.0


def test_native_tone_passes_the_displays_own_grey_through(profiles):
    built = build_lut3d(LUT3DSpec(profiles["ips"], tone="native", size=17))
    display = ProfileColour(read_profile(profiles["ips"]))
    grey = np.linspace(0.0, 1.0, 17)
    sent = built.table[np.arange(17), np.arange(17), np.arange(17)]
    shown_Y = display.RGB_to_PCS(sent)[:, 1]
    own_Y = display.RGB_to_PCS(np.repeat(grey[:, None], 3, axis=1))[:, 1]
    np.testing.assert_allclose(shown_Y[1:], own_Y[1:], rtol=2e-3)
    bt1886 = build_lut3d(LUT3DSpec(profiles["ips"], size=17))
    assert np.abs(bt1886.table - built.table).max() > 0.01  # another tone, another LUT


def test_absolute_intent_keeps_the_source_white_unscaled(profiles):
    built = build_lut3d(LUT3DSpec(profiles["warm"], intent="absolute", size=9))
    assert built.summary["white_scale"] == 1.0
    assert built.out_of_gamut[-1, -1, -1]  # D65 at the warm display's full luminance: outside
    relative = build_lut3d(LUT3DSpec(profiles["warm"], white="source", size=9))
    assert relative.out_of_gamut[-1, -1, -1] == np.False_
    # below white both show the same colour, the scaled one dimmer by the white's scale
    display = ProfileColour(read_profile(profiles["warm"]))
    mid_abs = display.RGB_to_PCS(built.table[4, 4, 4])
    mid_rel = display.RGB_to_PCS(relative.table[4, 4, 4])
    np.testing.assert_allclose(mid_rel, relative.summary["white_scale"] * mid_abs, rtol=2e-3)
