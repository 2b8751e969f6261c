"""``calib profile`` against ``colprof`` on simulated displays the models were not tuned on.

Run by hand (not a test)::

    python bench/unseen_displays.py [--sizes 16,26,64,160]     # about 15 min on 2 cores

The four built-in displays are the ones every model change was measured on; these five
are not built in and were written after the models, to see whether ``auto`` holds beyond
them: a second WOLED (darker RGB share, stronger ABL, other gammas), an LCD with ABL
only, crosstalk of another pattern with gain-offset curves, wide primaries with very
different per-channel curves and a bluish black, and a BT.1886 display with a low
contrast. Each chart (``targen -d3 -f N``) is measured with the simulated meter's noise
and scored as in ``bench/colprof_compare.py`` (LittleCMS, relative colorimetric, against
the noise-free truth on 1000 random colours and a grey ramp; mean ΔE2000).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import colprof_compare as bench  # noqa: E402

from calib.sequence import Runner  # noqa: E402
from drivers.sim import make_simulation  # noqa: E402
from drivers.sim.presets import DisplayPreset  # noqa: E402
from profiles.argyll import read_ti1, write_ti3  # noqa: E402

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
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="16,26,64,160", help="chart sizes, comma separated")
    parser.add_argument("--timeout", type=float, default=600.0, help="per command, seconds")
    args = parser.parse_args()
    sizes = [int(v) for v in args.sizes.split(",")]
    work = Path(tempfile.mkdtemp(prefix="tristim-unseen-"))
    rng = np.random.default_rng(7)
    eval_RGB = np.vstack([rng.random((1000, 3)), np.repeat(np.linspace(0, 1, 32)[:, None], 3, 1)])
    kinds = bench.COLPROF_TYPES
    print(f"work directory {work}", file=sys.stderr, flush=True)
    print(
        "| display | patches | calib auto (picked) | best colprof | "
        + " | ".join(f"-a{k}" for k in kinds)
        + " | auto ≤ best? |"
    )
    print("|---|---|---|---|" + "---|" * (len(kinds) + 1))
    start = time.perf_counter()
    for name, preset in DISPLAYS.items():
        for size in sizes:
            chart = f"{name}-{size}"
            subprocess.run(
                ["targen", "-v0", "-d3", f"-f{size}", chart],
                cwd=work,
                stdin=subprocess.DEVNULL,
                check=True,
                timeout=120,
            )
            RGB = read_ti1(work / f"{chart}.ti1").RGB
            display, meter, generator = make_simulation(preset, seed=size + 1)
            patches = Runner(generator, meter, display.clock).run(
                RGB, [str(i + 1) for i in range(len(RGB))]
            )
            XYZ = np.array([p.reading.XYZ_cd_m2 for p in patches])
            write_ti3(work / f"{chart}.ti3", RGB, XYZ, description=f"unseen {chart}")
            truth = bench.truth_Lab(display, eval_RGB)
            colprof = {
                k: bench.mean_or_inf(
                    bench.run_colprof(work, chart, k, args.timeout, eval_RGB, truth)
                )
                for k in kinds
            }
            auto = bench.run_calib(work, chart, "auto", args.timeout, eval_RGB, truth)
            best = min(colprof, key=colprof.get)
            mean = bench.mean_or_inf(auto)
            verdict = "yes" if mean <= colprof[best] else f"**no** (+{mean - colprof[best]:.3f})"
            cells = " | ".join(f"{colprof[k]:.3f}" for k in kinds)
            print(
                f"| {name} | {size} | {mean:.3f} ({auto.get('picked')}) | "
                f"{colprof[best]:.3f} (-a{best}) | {cells} | {verdict} |",
                flush=True,
            )
    print(f"\n{time.perf_counter() - start:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
