"""Readings no model can be fitted to are refused before any fit; every fit is bounded.

Issue 12 item 9: a ``.ti3`` of nothing but ``-0`` fitted for 455 s and 1 GB and exited 0
with a white at xy (0.03, 0.06). Each bad chart below now ends ``calib profile`` with one
line naming the file and the problem, within 30 s and a 2 GB address space.

ArgyllCMS's ``colprof -v`` (and ``-as``, matrix-shaper) on the same files, stdin closed,
30 s timeout, as a referee: it refuses the two charts without a white patch in 0.05-0.08 s
("set_icxLuLut: can't handle test points without a white patch", "set_icxLuMatrix: …"
with ``-as``) and the NaN reading while reading the file ("Field 'XYZ_Y' has unexpected
type, should be 'real'"). It takes the rest: the white of -0 runs past the 30 s both ways
("Conjgrad failed to converge, residual error = nan", "Powell failed to converge"); the
white darker than black, the white at xy (0.03, 0.06) and the negative luminances run
past the 30 s as LUT profiles, and with ``-as`` exit 0 with a profile in 0.9-2.5 s (white
XYZ 0.93 1 1.45, 0.88 1 14.7 and 0.95 1 1.10).
"""

from __future__ import annotations

import re
import subprocess
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import calib.model.matrix as matrix
from calib.errors import CalibError, FitWarning
from calib.fit import fit_readings
from calib.model import fit_display_model
from drivers.sim import SimulatedDisplay
from tests.helpers import run_calib_cases

#: Address space a ``calib profile`` of a bad chart may take, bytes.
ADDRESS_SPACE_BYTES = 2 * 1024**3
#: Seconds it may take.
REFUSAL_TIMEOUT_S = 30


def chart() -> tuple[np.ndarray, np.ndarray]:
    """Return a sound chart of the ``ips`` preset: white, black, primaries, ramps, colours."""
    rng = np.random.default_rng(9)
    ramps = np.vstack([np.eye(3) * level for level in (0.25, 0.5, 0.75)])
    RGB = np.vstack([np.ones((1, 3)), np.zeros((1, 3)), np.eye(3), ramps, rng.random((30, 3))])
    return RGB, SimulatedDisplay("ips").XYZ_cd_m2(RGB)


def all_negative_zero(RGB, XYZ):
    return np.full_like(RGB, -0.0), np.full_like(XYZ, -0.0)


def no_white(RGB, XYZ):
    return RGB[1:], XYZ[1:]


def white_without_luminance(RGB, XYZ):
    return RGB, np.vstack([np.full((1, 3), -0.0), XYZ[1:]])


def white_darker_than_black(RGB, XYZ):
    return RGB, np.vstack([XYZ[1:2] * 0.5, XYZ[1:]])


def white_at_an_impossible_chromaticity(RGB, XYZ):
    Y = XYZ[0, 1]  # the white: xy (0.03, 0.06), left of the locus's blue end
    return RGB, np.vstack([[[0.03 / 0.06 * Y, Y, 0.91 / 0.06 * Y]], XYZ[1:]])


def negative_luminances(RGB, XYZ):
    return RGB, np.vstack([XYZ[:1], -XYZ[1:]])  # all but the white


def a_nan_reading(RGB, XYZ):
    XYZ = XYZ.copy()
    XYZ[7, 1] = np.nan
    return RGB, XYZ


#: Each bad chart, and what the error says (a regular expression).
BAD_CHARTS = {
    "all -0": (all_negative_zero, r"no white patch \(RGB 1, 1, 1\) among the 44 readings"),
    "no white": (no_white, r"no white patch \(RGB 1, 1, 1\) among the 43 readings"),
    "white -0": (white_without_luminance, r"the white patch has no positive luminance \(Y = -0 "),
    "white < black": (white_darker_than_black, "is not brighter than the black patch"),
    "white xy": (
        white_at_an_impossible_chromaticity,
        r"chromaticity xy \(0.0300, 0.0600\) is 0.084 outside the spectral locus",
    ),
    "negative": (negative_luminances, r"the red patch has no positive luminance \(Y = -"),
    "NaN": (a_nan_reading, "reading 8 is not a finite number"),
}
#: Where the file's reader refuses first, what it says instead.
READER_MESSAGES = {"NaN": r"line 22: non-finite value 'nan' in field XYZ_Y \(SAMPLE_ID 8\)"}


def write_ti3_text(path, RGB, XYZ):
    """Write readings as a plain ``.ti3`` as they are (write_ti3 refuses most of these)."""
    rows = "".join(
        f"{i + 1} " + " ".join(f"{v:.10g}" for v in (*rgb * 100.0, *xyz)) + "\n"
        for i, (rgb, xyz) in enumerate(zip(RGB, XYZ))
    )
    path.write_text(
        'CTI3\n\nDESCRIPTOR "bad readings"\nORIGINATOR "tristim tests"\n'
        'DEVICE_CLASS "DISPLAY"\nCOLOR_REP "RGB_XYZ"\n\nNUMBER_OF_FIELDS 7\n'
        "BEGIN_DATA_FORMAT\nSAMPLE_ID RGB_R RGB_G RGB_B XYZ_X XYZ_Y XYZ_Z\nEND_DATA_FORMAT\n\n"
        f"NUMBER_OF_SETS {len(RGB)}\nBEGIN_DATA\n{rows}END_DATA\n",
        encoding="ascii",
    )
    return path


@pytest.mark.parametrize("case", BAD_CHARTS)
def test_fit_readings_refuses_bad_readings_before_fitting(case):
    mutate, message = BAD_CHARTS[case]
    RGB, XYZ = mutate(*chart())
    started = time.monotonic()
    with pytest.raises(CalibError, match=message):
        fit_readings(RGB, XYZ)
    assert time.monotonic() - started < 5.0  # refused up front, not after a fit


@pytest.fixture(scope="module")
def refusals(
    tmp_path_factory: pytest.TempPathFactory,
) -> dict[str, tuple[Path, Path, subprocess.CompletedProcess[str]]]:
    """case -> (chart, output, result) of ``calib profile`` on each bad chart.

    All in one child process, each within REFUSAL_TIMEOUT_S (past it, returncode -1) and
    all under ADDRESS_SPACE_BYTES; each chart in a folder of its own.
    """
    folder = tmp_path_factory.mktemp("refusals")
    paths = {}
    for index, (case, (mutate, _message)) in enumerate(BAD_CHARTS.items()):
        (folder / str(index)).mkdir()
        path = write_ti3_text(folder / str(index) / "bad.ti3", *mutate(*chart()))
        paths[case] = (path, folder / str(index) / "bad.icc")
    results = run_calib_cases(
        folder,
        [["profile", str(path), "-o", str(output)] for path, output in paths.values()],
        case_timeout_s=REFUSAL_TIMEOUT_S,
        address_space_bytes=ADDRESS_SPACE_BYTES,
    )
    return {case: (*paths[case], result) for case, result in zip(paths, results)}


@pytest.mark.parametrize("case", BAD_CHARTS)
def test_calib_profile_refuses_bad_readings_in_one_line(case, refusals):
    message = READER_MESSAGES.get(case, BAD_CHARTS[case][1])
    path, output, done = refusals[case]
    assert done.returncode == 1, done.stderr  # -1: it ran past REFUSAL_TIMEOUT_S
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"calib: error: {path}: "), lines[0]
    assert re.search(message, lines[0]), lines[0]
    assert not output.exists()


def test_the_sound_chart_passes():
    RGB, XYZ = chart()
    with warnings.catch_warnings():
        warnings.simplefilter("error", FitWarning)
        result = fit_readings(RGB, XYZ, model="matrix-gog")
    assert result.report.to_json()["heldout_dE2000"]["mean"] < 1.0


def test_a_fit_that_reaches_its_evaluation_bound_warns(monkeypatch):
    monkeypatch.setattr(matrix, "MAX_FIT_EVALUATIONS", 2)
    with pytest.warns(FitWarning, match="did not converge within 2 evaluations"):
        model = fit_display_model(*chart(), method="matrix-gog")
    assert any("within 2 evaluations" in note for note in model.notes)


def test_a_fit_that_runs_past_its_time_bound_is_an_error(monkeypatch):
    monkeypatch.setattr(matrix, "MAX_FIT_SECONDS", 0.0)
    with pytest.raises(CalibError, match=r"matrix-gog: the fit ran for over 0 s and was stop"):
        fit_display_model(*chart(), method="matrix-gog")


def test_the_lut_correction_is_fitted_at_the_size_of_the_distinct_patches():
    """Repeated readings share one row; the result is the per-reading ridge regression's."""
    from calib.model.lut.correction import SMOOTHING_WEIGHTS, _merged, _prior_root, fit_correction
    from profiles.icc.clut import tetrahedral_weights

    rng = np.random.default_rng(0)  # a draw where a per-patch leave-one-out picks otherwise
    g = 5
    a = np.vstack([np.eye(3), rng.random((20, 3))])
    a = np.vstack([a, a[:10], a[:5]])  # 38 readings of 23 patches
    residual = rng.normal(0.0, 1.0, (len(a), 3))
    weight = rng.uniform(0.5, 2.0, len(a))
    node_scale = rng.uniform(0.8, 1.2, g**3)
    correction = fit_correction(a, residual, weight, node_scale, np.ones(g**3), g)
    assert len(_merged(a, residual, weight)[0]) == 23

    # The reference: one row per reading, the normal equations solved directly.
    indices, weights = tetrahedral_weights(a, g)
    rows = np.zeros((len(a), g**3))
    np.add.at(rows, (np.arange(len(a))[:, None], indices), weights)
    design = (rows * node_scale) @ _prior_root(g) * weight[:, None]
    target = weight[:, None] * residual
    for component, smoothing in enumerate(correction.smoothing):
        scores = []
        for mu in SMOOTHING_WEIGHTS:
            system = design.T @ design + len(a) * mu * np.eye(g**3)
            hat = design @ np.linalg.solve(system, design.T)
            held = (target[:, component] - hat @ target[:, component]) / (1 - np.diag(hat))
            scores.append(np.mean(held**2))
        assert SMOOTHING_WEIGHTS[int(np.argmin(scores))] == smoothing
        system = design.T @ design + len(a) * smoothing * np.eye(g**3)
        beta = np.linalg.solve(system, design.T @ target[:, component])
        expected = node_scale * (_prior_root(g) @ beta)
        np.testing.assert_allclose(correction.values[:, component], expected, atol=1e-8)
