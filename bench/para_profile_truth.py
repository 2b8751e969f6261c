"""Truth error of the linear-toe (``para``) models and of their written profiles.

Run by hand: ``.venv/bin/python bench/para_profile_truth.py [--sizes 24,100]
[--displays srgb-xtalk,ips,wide,crosstalk,woled]``. For each display (the built-in ones
and ``bench/unseen_displays.py``'s) and ``targen -d3 -f N`` chart measured on the
simulator, ``matrix-para``, ``matrix-para-shared`` and ``lut-para`` are fitted to the
readings; printed: the mean ΔE2000 against the noise-free truth (1000 random colours and
a grey ramp, as ``bench/unseen_displays.py`` scores) of the model in process and of its
v2 and v4 profiles as LittleCMS evaluates them, and the largest fall of each written
``para`` curve (0 where every curve is non-decreasing).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import colprof_compare as bench  # noqa: E402
import unseen_displays as unseen  # noqa: E402

from calib.model import fit_display_model  # noqa: E402
from profiles import lcms  # noqa: E402
from profiles.icc import ParametricCurve, read_profile  # noqa: E402

MODELS = ("matrix-para", "matrix-para-shared", "lut-para")


def largest_fall(profile_bytes: bytes) -> float:
    """Return the largest fall between neighbouring 16-bit codes of the profile's para curves."""
    profile = read_profile(profile_bytes)
    x = np.arange(65536) / 65535.0
    falls = [0.0]
    for curve in profile.tags.values():
        if isinstance(curve, ParametricCurve):
            falls.append(float(-np.diff(curve.evaluate(x)).min()))
    return max(falls)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="24,100")
    parser.add_argument("--displays", default="srgb-xtalk,ips,wide,crosstalk,woled")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="tristim-para-"))
    rng = np.random.default_rng(7)
    eval_RGB = np.vstack([rng.random((1000, 3)), np.repeat(np.linspace(0, 1, 32)[:, None], 3, 1)])
    print("| display | patches | model | model ΔE | v2 ΔE | v4 ΔE | v4 para fall |")
    print("|---|---|---|---|---|---|---|")
    for name in args.displays.split(","):
        for size in (int(v) for v in args.sizes.split(",")):
            chart, RGB, XYZ, display = unseen.measured_chart(
                name, unseen.DISPLAYS.get(name, name), size, work
            )
            truth = bench.truth_Lab(display, eval_RGB)
            for method in MODELS:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    model = fit_display_model(RGB, XYZ, method=method)
                white = model.white_XYZ_cd_m2
                Lab_model = unseen_lab(model.XYZ_cd_m2(eval_RGB), white)
                cells = [float(bench.delta_E2000(Lab_model, truth).mean())]
                for version in (2, 4):
                    data = model.to_icc_profile(description=chart, version=version).to_bytes()
                    Lab = lcms.transform_RGB_to_Lab(data, eval_RGB)
                    cells.append(float(bench.delta_E2000(Lab, truth).mean()))
                fall = largest_fall(data)
                print(
                    f"| {name} | {size} | {method} | "
                    + " | ".join(f"{v:.4f}" for v in cells)
                    + f" | {fall * 65535:.2e} |",
                    flush=True,
                )


def unseen_lab(XYZ_cd_m2: np.ndarray, white: np.ndarray) -> np.ndarray:
    """CIELAB D50 of the model's colours relative to its white, Bradford-adapted."""
    import colour

    from calib.colorimetry import D50_XYZ

    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], D50_XYZ, transform="Bradford"
    )
    return colour.XYZ_to_Lab((XYZ_cd_m2 / white[1]) @ cat.T, colour.XYZ_to_xy(D50_XYZ))


if __name__ == "__main__":
    main()
