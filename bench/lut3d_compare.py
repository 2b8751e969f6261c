"""Accuracy and build time of ``calib lut3d`` against ArgyllCMS ``collink`` (Rec.709, BT.1886).

Run by hand (not part of the test suite)::

    python bench/lut3d_compare.py [--presets ips,wide,woled,crosstalk] [--patches 250]
        [--size 65] [--repeat N] [--json RAW.json] [--chart docs/lut3d_benchmark.png]
        [--markdown OUT.md]

``--presets`` also takes the displays of ``bench/unseen_displays.py`` (not built in, not
tuned on: ``srgb-xtalk``, ``unequal-gamma``, ``wide-bt1886`` ...).

For each simulated display: ``targen -d3 -f N`` makes a chart, the simulated colorimeter
measures it (with its noise) into one ``.ti3``; from that file tristim builds a profile
(``calib profile``) and the LUT (``calib lut3d --source rec709 --tone bt1886``), and
ArgyllCMS builds its profile (``colprof -qm``) and its LUT (``collink -3 c -I B -G -i r``,
Rec.709 source ``Rec709.icm``, relative colorimetric gamut mapping on the inverse A2B,
BT.1886 from the display's black, the same grid size). Each LUT is applied
(tetrahedral) to random Rec.709 code values; what it sends is shown on the simulated
display's noise-free truth (16-bit panel, no video LUT) and scored against the Rec.709 /
BT.1886 target with the true display's black, relative colorimetric (the source white on
the true white, Bradford to D50), ΔE2000. Colours are split by the true display's gamut
(an Oklab chroma table of the truth's RGB-cube surface, :func:`calib.lut3d.gamut_map.
surface_table_boundary`): in gamut (inside with 2 % chroma to spare), out of gamut
(outside), and the thin band between (not scored). Times are wall-clock seconds of each
command, one after the other; tristim's LUT time is also given in process (start-up and
imports excluded), from the command's own ``--json`` summary. With ``--repeat N`` both LUT
commands are timed N times, alternately (tristim, collink, tristim, ...), and the medians
are reported (every run in the JSON): on a shared machine the load moves both.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast, delta_E2000  # noqa: E402
from calib.lut3d.gamut_map import PCS_to_Oklab, surface_table_boundary  # noqa: E402
from calib.lut3d.spaces import adaptation_to_PCS  # noqa: E402
from calib.lut3d.tone import DisplayTone, decode, parse_lut_tone  # noqa: E402
from calib.sequence import Runner  # noqa: E402
from drivers.sim import SimulatedDisplay, make_simulation  # noqa: E402
from profiles.argyll import read_ti1, write_ti3  # noqa: E402
from profiles.lut3d import read_lut3d  # noqa: E402

PRESETS = ("ips", "wide", "woled", "crosstalk")
REC709_ICC = Path("/usr/share/color/argyll/ref/Rec709.icm")
COLLINK_ARGS = ("-3", "c", "-I", "B", "-G", "-i", "r", "-q", "m")
#: Chroma to spare for a colour to count as in gamut (the table boundary is approximate).
IN_GAMUT_MARGIN = 1.02
TIMEOUT_S = 900.0


def _unseen(name: str) -> Any:
    """Return bench/unseen_displays.py as a module when ``name`` is one of its displays
    (not built in: the models were not tuned on them), else None."""
    if name in PRESETS:
        return None
    sys.path.insert(0, str(ROOT / "bench"))
    import unseen_displays

    if name not in unseen_displays.DISPLAYS:
        raise SystemExit(
            f"lut3d_compare: unknown display {name!r} (built in: {', '.join(PRESETS)}; "
            f"unseen: {', '.join(unseen_displays.DISPLAYS)})"
        )
    return unseen_displays


def timed(cmd: list[str], cwd: Path) -> tuple[float, str]:
    """Run ``cmd`` (stdin closed); return its seconds and stdout, raise on failure."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    start = time.perf_counter()
    run = subprocess.run(
        cmd, cwd=cwd, env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True,
        timeout=TIMEOUT_S, check=False,
    )  # fmt: skip
    elapsed = time.perf_counter() - start
    if run.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {(run.stderr or run.stdout)[-500:]}")
    return elapsed, run.stdout


def measure(work: Path, preset: str, patches: int, seed: int) -> Path:
    """Make the chart, measure it on the simulated display (noisy), write ``preset.ti3``."""
    timed(["targen", "-v0", "-d3", f"-f{patches}", preset], work)
    RGB = read_ti1(work / f"{preset}.ti1").RGB
    unseen = _unseen(preset)
    if unseen is None:
        display, meter, generator = make_simulation(preset, seed=seed)
    else:
        display, meter, generator = unseen.simulate(preset, unseen.DISPLAYS[preset], seed)
    readings = Runner(generator, meter, display.clock).run(
        RGB, [str(i + 1) for i in range(len(RGB))]
    )
    XYZ = np.array([p.reading.XYZ_cd_m2 for p in readings])
    return write_ti3(work / f"{preset}.ti3", RGB, XYZ, description=f"bench {preset}")


def build_tristim(work: Path, preset: str, size: int, profile: bool = True) -> dict[str, object]:
    profile_s = float("nan")
    if profile:
        profile_s, _ = timed(
            [sys.executable, "-m", "calib", "profile", f"{preset}.ti3", "-o",
             f"{preset}-calib.icc"],
            work,
        )  # fmt: skip
    lut_s, out = timed(
        [sys.executable, "-m", "calib", "lut3d", f"{preset}-calib.icc", "-o",
         f"{preset}-calib.cube", "--source", "rec709", "--tone", "bt1886", "--size", str(size),
         "--json"],
        work,
    )  # fmt: skip
    summary = json.loads(out)
    return {
        "profile_s": profile_s,
        "lut_s": lut_s,
        "lut_in_process_s": summary["time_s"],
        "cube": work / f"{preset}-calib.cube",
    }


def build_argyll(work: Path, preset: str, size: int, profile: bool = True) -> dict[str, object]:
    profile_s = float("nan")
    if profile:
        shutil.copy(work / f"{preset}.ti3", work / f"{preset}-argyll.ti3")
        profile_s, _ = timed(["colprof", "-qm", f"{preset}-argyll"], work)
    lut_s, _ = timed(
        ["collink", *COLLINK_ARGS, "-r", str(size), str(REC709_ICC), f"{preset}-argyll.icc",
         f"{preset}-link.icm"],
        work,
    )  # fmt: skip
    return {"profile_s": profile_s, "lut_s": lut_s, "cube": work / f"{preset}-link.cube"}


class Truth:
    """The simulated display's noise-free colours in the PCS (relative, D50) and its target."""

    def __init__(self, preset: str) -> None:
        import colour

        unseen = _unseen(preset)
        if unseen is None:
            self.display = SimulatedDisplay(preset, bit_depth=16)
        else:
            self.display = SimulatedDisplay(unseen.DISPLAYS[preset], bit_depth=16)
            if preset in unseen.LINEAR_TOE_CURVES:
                unseen.with_linear_toe(self.display, unseen.LINEAR_TOE_CURVES[preset])
        white = self.display.XYZ_cd_m2(np.ones(3))
        self.white_Y = float(white[1])
        self.to_PCS = adaptation_to_PCS(white / white[1])
        self.black_Y = float(self.display.XYZ_cd_m2(np.zeros(3))[1]) / self.white_Y
        space = colour.RGB_COLOURSPACES["ITU-R BT.709"]
        self.source = adaptation_to_PCS(colour.xy_to_XYZ(space.whitepoint)) @ np.asarray(
            space.matrix_RGB_to_XYZ
        )
        self.inside = surface_table_boundary(self.RGB_to_PCS)

    def RGB_to_PCS(self, RGB: np.ndarray) -> np.ndarray:
        XYZ = self.display.XYZ_cd_m2(np.clip(RGB, 0.0, 1.0), through_video_lut=False)
        return (XYZ / self.white_Y) @ self.to_PCS.T

    def target(self, V: np.ndarray) -> np.ndarray:
        tone = DisplayTone(self.black_Y, None, lambda v: v)
        return decode(parse_lut_tone("bt1886"), V, tone) @ self.source.T

    def classes(self, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (in gamut with margin, out of gamut) masks of target colours."""
        Lab = PCS_to_Oklab(target)
        from calib.lut3d.gamut_map import Oklab_to_PCS

        wider = Oklab_to_PCS(Lab * np.array([1.0, IN_GAMUT_MARGIN, IN_GAMUT_MARGIN]))
        return self.inside(wider), ~self.inside(target)


def _stats(dE: np.ndarray) -> dict[str, float]:
    if len(dE) == 0:
        return {"count": 0, "mean": float("nan"), "p95": float("nan"), "max": float("nan")}
    return {
        "count": int(len(dE)),
        "mean": float(dE.mean()),
        "p95": float(np.percentile(dE, 95)),
        "max": float(dE.max()),
    }


def score(truth: Truth, cube: Path, V: np.ndarray, target: np.ndarray) -> np.ndarray:
    shown = truth.RGB_to_PCS(read_lut3d(cube).apply(V, "tetrahedral"))
    D50 = np.asarray(D50_XYZ)
    return delta_E2000(XYZ_to_Lab_fast(shown, D50), XYZ_to_Lab_fast(target, D50))


def retime(work: Path, preset: str, size: int, ours: dict, theirs: dict, repeat: int) -> None:
    """Time both LUT commands ``repeat - 1`` more times, alternately; keep every time and
    put the medians in ``lut_s`` (and ``lut_in_process_s``)."""
    ours["lut_runs_s"], theirs["lut_runs_s"] = [ours["lut_s"]], [theirs["lut_s"]]
    ours["lut_in_process_runs_s"] = [ours["lut_in_process_s"]]
    for _ in range(repeat - 1):
        again = build_tristim(work, preset, size, profile=False)
        ours["lut_runs_s"].append(again["lut_s"])
        ours["lut_in_process_runs_s"].append(again["lut_in_process_s"])
        theirs["lut_runs_s"].append(build_argyll(work, preset, size, profile=False)["lut_s"])
    ours["lut_s"] = float(np.median(ours["lut_runs_s"]))
    ours["lut_in_process_s"] = float(np.median(ours["lut_in_process_runs_s"]))
    theirs["lut_s"] = float(np.median(theirs["lut_runs_s"]))


def run_preset(work: Path, preset: str, args: argparse.Namespace) -> dict[str, Any]:
    measure(work, preset, args.patches, args.seed)
    ours = build_tristim(work, preset, args.size)
    theirs = build_argyll(work, preset, args.size)
    if args.repeat > 1:
        retime(work, preset, args.size, ours, theirs, args.repeat)
    truth = Truth(preset)
    V = np.random.default_rng(args.seed + 1).random((args.colours, 3))
    target = truth.target(V)
    inside, outside = truth.classes(target)
    dE = {name: score(truth, Path(str(r["cube"])), V, target) for name, r in
          (("tristim", ours), ("collink", theirs))}  # fmt: skip
    gap = dE["tristim"][outside] - dE["collink"][outside]
    record: dict[str, Any] = {"preset": preset, "in_gamut_share": float(inside.mean()),
                                 "out_of_gamut_share": float(outside.mean())}  # fmt: skip
    for name, built in (("tristim", ours), ("collink", theirs)):
        record[name] = {
            "in": _stats(dE[name][inside]),
            "out": _stats(dE[name][outside]),
            **{k: v for k, v in built.items() if k != "cube"},
        }
    record["out_worst_excess_dE"] = float(gap.max()) if len(gap) else 0.0
    return record


def _cell(stats: dict[str, float]) -> str:
    return f"{stats['mean']:.3f} / {stats['p95']:.3f} / {stats['max']:.2f}"


def markdown(records: list[dict], args: argparse.Namespace, commit: str) -> str:
    runs = f"; LUT times the medians of {args.repeat} alternate runs" if args.repeat > 1 else ""
    lines = [
        f"Run of {time.strftime('%Y-%m-%d')}, tristim at {commit}; {args.patches}-patch "
        f"charts, {args.size}³ LUTs, {args.colours} random Rec.709 colours per display{runs}.",
        "",
        "| display | in gamut | tristim in gamut | collink in gamut | tristim out | "
        "collink out | worst excess out |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in records:
        t, c = r["tristim"], r["collink"]
        lines.append(
            f"| {r['preset']} | {100 * r['in_gamut_share']:.0f} % | {_cell(t['in'])} | "
            f"{_cell(c['in'])} | {_cell(t['out'])} | {_cell(c['out'])} | "
            f"{r['out_worst_excess_dE']:+.2f} |"
        )
    lines += [
        "",
        "| display | calib profile | calib lut3d (command) | calib lut3d (in process) | "
        "colprof -qm | collink | collink / lut3d command | collink / lut3d in process |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        t, c = r["tristim"], r["collink"]
        lines.append(
            f"| {r['preset']} | {t['profile_s']:.2f} | {t['lut_s']:.2f} | "
            f"{t['lut_in_process_s']:.2f} | {c['profile_s']:.2f} | {c['lut_s']:.2f} | "
            f"{c['lut_s'] / t['lut_s']:.1f} | {c['lut_s'] / t['lut_in_process_s']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def chart(records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [r["preset"] for r in records]
    x = np.arange(len(names))
    figure, axes = plt.subplots(1, 3, figsize=(13, 4))
    for axis, part, title in ((axes[0], "in", "in gamut"), (axes[1], "out", "out of gamut")):
        for offset, tool in ((-0.2, "tristim"), (0.2, "collink")):
            means = [r[tool][part]["mean"] for r in records]
            p95 = [r[tool][part]["p95"] for r in records]
            axis.bar(x + offset, means, 0.4, label=f"{tool} mean")
            axis.scatter(x + offset, p95, marker="_", s=200, color="black")
        axis.set_title(f"ΔE2000 {title} (bar: mean, tick: p95)")
        axis.set_xticks(x, names)
        axis.legend()
    for offset, tool, key in ((-0.2, "tristim", "lut_s"), (0.2, "collink", "lut_s")):
        axes[2].bar(x + offset, [r[tool][key] for r in records], 0.4, label=f"{tool} LUT build")
    axes[2].set_title("LUT build time, s (command)")
    axes[2].set_xticks(x, names)
    axes[2].legend()
    figure.tight_layout()
    figure.savefig(path, dpi=90)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", default=",".join(PRESETS))
    parser.add_argument("--patches", type=int, default=250)
    parser.add_argument("--size", type=int, default=65)
    parser.add_argument("--colours", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--repeat", type=int, default=1,
        help="time both LUT commands this many times, alternately, and report the medians",
    )  # fmt: skip
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--chart", type=Path, default=None)
    parser.add_argument("--markdown", type=Path, default=None)
    args = parser.parse_args()
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
        check=False,
    ).stdout.strip()  # fmt: skip
    records: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="lut3d-bench-") as folder:
        for preset in args.presets.split(","):
            records.append(run_preset(Path(folder), preset, args))
            r = records[-1]
            print(
                f"{preset}: in gamut tristim {_cell(r['tristim']['in'])} collink "
                f"{_cell(r['collink']['in'])}; out tristim {_cell(r['tristim']['out'])} "
                f"collink {_cell(r['collink']['out'])}; LUT s tristim "
                f"{r['tristim']['lut_s']:.2f} ({r['tristim']['lut_in_process_s']:.2f} in "
                f"process) collink {r['collink']['lut_s']:.2f} "
                f"(ratio {r['collink']['lut_s'] / r['tristim']['lut_s']:.1f})",
                flush=True,
            )
    text = markdown(records, args, commit)
    print(text)
    if args.markdown:
        args.markdown.write_text(text)
    if args.json:
        args.json.write_text(json.dumps(records, indent=1))
    if args.chart:
        chart(records, args.chart)


if __name__ == "__main__":
    main()
