"""``calib profile`` against ``colprof`` on simulated displays the models were not tuned on.

Run by hand (not a test)::

    python bench/unseen_displays.py [--sizes 24,50,100,250] [--displays a,b]

The four built-in displays are the ones every model change was measured on; these are
not built in and were written after the models, to see whether ``auto`` holds beyond
them: a second WOLED (darker RGB share, stronger ABL, other gammas), an LCD with ABL
only, crosstalk of another pattern with gain-offset curves, wide primaries with very
different per-channel curves and a bluish black, a BT.1886 display with a low
contrast; and, added with the noise-aware choice and the linear-toe curves (issue 13)
and not tuned on: an LCD with sRGB-shaped curves (a power segment with a linear toe)
on a black offset and mild crosstalk, an additive display with very unequal channel
gammas, and a wide-gamut BT.1886 display. Each chart (``targen -d3 -f N``) is measured
with the simulated meter's noise and scored as in ``bench/colprof_compare.py``
(LittleCMS, relative colorimetric, against the noise-free truth on 1000 random colours
and a grey ramp; mean ΔE2000). Besides ``calib profile`` (``auto``, as a command), every
single model is fitted in process to the same file and scored the same way, to see
whether ``auto`` picked the one best against the truth.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import types
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import colprof_compare as bench  # noqa: E402

from calib.fit import file_scale_readings, fit_readings  # noqa: E402
from calib.model import DISPLAY_MODEL_METHODS  # noqa: E402
from calib.sequence import Runner  # noqa: E402
from drivers.sim import make_simulation  # noqa: E402
from drivers.sim.presets import DisplayPreset  # noqa: E402
from profiles import lcms  # noqa: E402
from profiles.argyll import read_ti1, read_ti3, write_ti3  # noqa: E402

D65_XY = (0.3127, 0.3290)
SRGB_PRIMARIES = ((0.64, 0.33), (0.30, 0.60), (0.15, 0.06))
DISPLAYS = {
    "woled2": DisplayPreset(
        name="woled2",
        description="WRGB, RGB share 0.35, ABL -35 % above a 0.4 load, gammas 2.3-2.4",
        primaries_xy=((0.68, 0.31), (0.265, 0.68), (0.145, 0.052)),
        white_xy=D65_XY,
        white_luminance_cd_m2=150.0,
        gamma=(2.3, 2.35, 2.4),
        white_subpixel=True,
        rgb_white_fraction=0.35,
        abl_knee_load=0.4,
        abl_full_load_reduction=0.35,
        black_luminance_cd_m2=0.0002,
    ),
    "abl-lcd": DisplayPreset(
        name="abl-lcd",
        description="additive LCD except an ABL of -25 % above a 0.15 load",
        primaries_xy=SRGB_PRIMARIES,
        white_xy=D65_XY,
        white_luminance_cd_m2=300.0,
        abl_knee_load=0.15,
        abl_full_load_reduction=0.25,
        black_luminance_cd_m2=0.3,
    ),
    "crosstalk2": DisplayPreset(
        name="crosstalk2",
        description="crosstalk of another pattern, gain-offset curves 2.4/2.3/2.2",
        primaries_xy=((0.655, 0.325), (0.29, 0.63), (0.15, 0.055)),
        white_xy=(0.305, 0.32),
        white_luminance_cd_m2=180.0,
        gamma=(2.4, 2.3, 2.2),
        offset=(0.02, 0.0, 0.03),
        crosstalk=((0.0, 0.03, 0.08), (0.05, 0.0, 0.02), (0.01, 0.07, 0.0)),
        black_luminance_cd_m2=0.1,
        black_xy=(0.27, 0.27),
    ),
    "wide-gog": DisplayPreset(
        name="wide-gog",
        description="additive, very wide primaries, gammas 2.6/2.4/2.0 with offsets",
        primaries_xy=((0.70, 0.29), (0.17, 0.79), (0.13, 0.046)),
        white_xy=(0.32, 0.335),
        white_luminance_cd_m2=400.0,
        gamma=(2.6, 2.4, 2.0),
        offset=(0.05, 0.02, 0.0),
        black_luminance_cd_m2=0.4,
        black_xy=(0.24, 0.22),
    ),
    "bt1886-low": DisplayPreset(
        name="bt1886-low",
        description="additive, BT.1886 γ 2.4 on every channel, 1000:1",
        primaries_xy=SRGB_PRIMARIES,
        white_xy=D65_XY,
        white_luminance_cd_m2=100.0,
        tone_curve="bt1886",
        gamma=(2.4, 2.4, 2.4),
        bt1886_black_cd_m2=0.1,
    ),
    "srgb-xtalk": DisplayPreset(
        name="srgb-xtalk",
        description="LCD, sRGB-shaped curves (linear toe) γ 2.35/2.4/2.45, mild crosstalk",
        primaries_xy=((0.635, 0.335), (0.305, 0.61), (0.152, 0.058)),
        white_xy=(0.311, 0.327),
        white_luminance_cd_m2=220.0,
        crosstalk=((0.0, 0.02, 0.01), (0.015, 0.0, 0.02), (0.01, 0.025, 0.0)),
        black_luminance_cd_m2=0.22,
        black_xy=(0.28, 0.29),
    ),
    "unequal-gamma": DisplayPreset(
        name="unequal-gamma",
        description="additive, sRGB primaries, gammas 1.9/2.4/2.9, no offsets",
        primaries_xy=SRGB_PRIMARIES,
        white_xy=(0.315, 0.33),
        white_luminance_cd_m2=250.0,
        gamma=(1.9, 2.4, 2.9),
        black_luminance_cd_m2=0.25,
    ),
    "wide-bt1886": DisplayPreset(
        name="wide-bt1886",
        description="additive, near-P3 primaries, BT.1886 γ 2.4 on every channel, 2000:1",
        primaries_xy=((0.68, 0.32), (0.265, 0.69), (0.15, 0.06)),
        white_xy=D65_XY,
        white_luminance_cd_m2=200.0,
        tone_curve="bt1886",
        gamma=(2.4, 2.4, 2.4),
        bt1886_black_cd_m2=0.1,
    ),
}

#: Tone curves the simulator has no preset form for: display → per channel (γ, α, toe)
#: of the IEC 61966-2-1 shape ((V + α) / (1 + α))^γ above the toe, a line from 0 below.
LINEAR_TOE_CURVES = {
    "srgb-xtalk": ((2.35, 0.055, 0.04), (2.4, 0.055, 0.04045), (2.45, 0.05, 0.042)),
}


def with_linear_toe(display, curves):
    """Replace the simulated display's tone curves by the linear-toe ``curves``."""
    gamma, alpha, toe = (np.array(v) for v in zip(*curves, strict=True))
    slope = ((toe + alpha) / (1 + alpha)) ** gamma / toe
    crosstalk = np.array(display.preset.crosstalk)

    def drive(self, V):
        d = np.where(V >= toe, ((V + alpha) / (1 + alpha)) ** gamma, V * slope)
        return np.maximum(d * (1.0 - np.einsum("ij,...j->...i", crosstalk, d)), 0.0)

    display._drive = types.MethodType(drive, display)
    return display


def simulate(name, preset, seed):
    display, meter, generator = make_simulation(preset, seed=seed)
    if name in LINEAR_TOE_CURVES:
        with_linear_toe(display, LINEAR_TOE_CURVES[name])
    return display, meter, generator


def on_panel_codes(work, chart, display, eval_RGB):
    """Mean ΔE2000 of the auto and colprof profiles on colours of 8-bit codes, by kind.

    The panel shows 8-bit codes only, so on the random colours the truth steps where a
    profile is smooth: 0.128 mean ΔE2000 between the 8- and 16-bit truth of
    ``wide-bt1886``, a floor under every profile. On codes the panel can show it is gone.
    """
    codes = np.round(np.asarray(eval_RGB) * 255) / 255
    truth = bench.truth_Lab(display, codes)
    means = {}
    for kind in (*bench.COLPROF_TYPES, "calib-auto"):
        path = work / f"{chart}-{kind}.icc"
        if path.exists() and path.stat().st_size:
            Lab = lcms.transform_RGB_to_Lab(path.read_bytes(), codes)
            means[kind] = float(bench.delta_E2000(Lab, truth).mean())
    return means


def every_model(ti3_path, eval_RGB, truth):
    """Fit every single model to the file in process; score each as the bench scores."""
    ti3 = read_ti3(ti3_path)
    XYZ, white = file_scale_readings(ti3)
    means = {}
    for method in DISPLAY_MODEL_METHODS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                result = fit_readings(
                    ti3.RGB, XYZ, model=method, white_XYZ_cd_m2=white, description=method
                )
            except Exception:  # a model the chart cannot determine
                continue
        Lab = lcms.transform_RGB_to_Lab(result.profile.to_bytes(), eval_RGB)
        means[method] = float(bench.delta_E2000(Lab, truth).mean())
    return means


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="24,50,100,250", help="chart sizes, comma separated")
    parser.add_argument("--displays", default=",".join(DISPLAYS), help="comma separated")
    parser.add_argument("--timeout", type=float, default=600.0, help="per command, seconds")
    args = parser.parse_args()
    sizes = [int(v) for v in args.sizes.split(",")]
    work = Path(tempfile.mkdtemp(prefix="tristim-unseen-"))
    rng = np.random.default_rng(7)
    eval_RGB = np.vstack([rng.random((1000, 3)), np.repeat(np.linspace(0, 1, 32)[:, None], 3, 1)])
    kinds = bench.COLPROF_TYPES
    print(f"work directory {work}", file=sys.stderr, flush=True)
    print(
        "| display | patches | calib auto (picked) | best colprof | auto / best | "
        + " | ".join(f"-a{k}" for k in kinds)
        + " | best calib model against the truth | auto picked it? "
        + "| on 8-bit codes: auto, best colprof, auto / best |"
    )
    print("|---|---|---|---|---|" + "---|" * (len(kinds) + 3))
    start = time.perf_counter()
    tally = {"cells": 0, "half": 0, "better": 0, "picked_best": 0}
    for name in args.displays.split(","):
        for size in sizes:
            tally["cells"] += 1
            cell(name, DISPLAYS[name], size, work, eval_RGB, args.timeout, tally)
    print(
        f"\nauto ≤ half the best colprof type on {tally['half']} of {tally['cells']} files, "
        f"≤ the best on {tally['better']}; auto picked the model best against the truth "
        f"(within 0.005) on {tally['picked_best']}."
    )
    print(f"\n{time.perf_counter() - start:.0f} s", file=sys.stderr)


def measured_chart(name, preset, size, work):
    """A ``targen -d3 -f size`` chart in ``work`` read on the simulated display (its meter
    seeded by ``size``): the chart's name, RGB, XYZ cd/m² and the display."""
    chart = f"{name}-{size}"
    subprocess.run(
        ["targen", "-v0", "-d3", f"-f{size}", chart],
        cwd=work,
        stdin=subprocess.DEVNULL,
        check=True,
        timeout=120,
    )
    RGB = read_ti1(work / f"{chart}.ti1").RGB
    display, meter, generator = simulate(name, preset, seed=size + 1)
    patches = Runner(generator, meter, display.clock).run(
        RGB, [str(i + 1) for i in range(len(RGB))]
    )
    return chart, RGB, np.array([p.reading.XYZ_cd_m2 for p in patches]), display


def cell(name, preset, size, work, eval_RGB, timeout, tally):
    """Measure one chart of one display; print its row of the table."""
    chart, RGB, XYZ, display = measured_chart(name, preset, size, work)
    write_ti3(work / f"{chart}.ti3", RGB, XYZ, description=f"unseen {chart}")
    truth = bench.truth_Lab(display, eval_RGB)
    kinds = bench.COLPROF_TYPES
    colprof = {
        k: bench.mean_or_inf(bench.run_colprof(work, chart, k, timeout, eval_RGB, truth))
        for k in kinds
    }
    auto = bench.run_calib(work, chart, "auto", timeout, eval_RGB, truth)
    models = every_model(work / f"{chart}.ti3", eval_RGB, truth)
    best = min(colprof, key=colprof.get)
    mean = bench.mean_or_inf(auto)
    top = min(models, key=models.get)
    picked = auto.get("picked")
    hit = picked in models and models[picked] <= models[top] + 0.005
    tally["half"] += mean <= 0.5 * colprof[best]
    tally["better"] += mean <= colprof[best]
    tally["picked_best"] += hit
    cells = " | ".join(f"{colprof[k]:.3f}" for k in kinds)
    verdict = "yes" if hit else f"no ({models.get(picked, float('nan')):.3f})"
    coded = on_panel_codes(work, chart, display, eval_RGB)
    best8 = min((k for k in coded if k != "calib-auto"), key=coded.get)
    auto8 = coded.get("calib-auto", float("inf"))
    print(
        f"| {name} | {size} | {mean:.3f} ({picked}) | {colprof[best]:.3f} (-a{best}) | "
        f"{mean / colprof[best]:.2f} | {cells} | {top} {models[top]:.3f} | "
        f"{verdict} | {auto8:.3f}, {coded[best8]:.3f} (-a{best8}), "
        f"{auto8 / coded[best8]:.2f} |",
        flush=True,
    )


if __name__ == "__main__":
    main()
