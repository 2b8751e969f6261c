"""Calibration against ArgyllCMS ``dispcal``: readings and accuracy on the simulated displays.

Run by hand (not part of the test suite)::

    python bench/calibration_compare.py [--presets ips,wide] [--qualities l,m] [--no-docs]
    python bench/calibration_compare.py --sim-noise argyll-fake --dispcal-from OLD.json

For each built-in simulated display, ArgyllCMS's fake display gets a ``fake.icc`` made from
a dense noise-free chart of it (``bench/fake_display.py``; cached, about 3 minutes of colprof
per display the first time). For each target (white x,y 0.3127,0.3290 with ``gamma:2.2`` =
``dispcal -G2.2 -f1``, and with BT.1886 = ``dispcal -G2.4 -f0``) ``dispcal -dfake -m -q{l,m}``
calibrates it (readings counted exactly), and ``calib calibrate --white 0.3127,0.3290 --tone
T --display PRESET`` does the same on the simulator (when ``calib calibrate --help`` lists
``--tone``; its readings from ``--json``: ``readings.characterisation + refinement`` for the
calibration, ``readings.profile`` for the profile measured afterwards). Every ``.cal`` is
scored on the true display by ``bench/calibration_score.py`` (the same scorer for both).

``--sim-noise MODEL`` (repeatable) runs tristim with that simulated meter noise
(``calib calibrate --sim-noise``; ``argyll-fake`` is the fake display's own uniform noise,
scaled to the simulated white); ``--dispcal-from RAW.json`` reuses an earlier run's dispcal
and uncalibrated rows and fake.icc errors (they do not depend on tristim) and runs only
tristim, without building the fake displays.

Writes the table into ``docs/benchmarks.md`` (section "Calibration (dispcal)"), the chart
``docs/calibration_benchmark.png`` and the raw figures as
``bench/results/calibration_compare-DATE.json`` (``--no-docs`` writes none of them).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from bench.calibration_score import (  # noqa: E402
    D65_XY,
    CalibrationScore,
    score_cal_file,
    score_calibration,
)
from bench.fake_display import (  # noqa: E402
    DEFAULT_CACHE,
    fake_icc_error,
    make_fake_icc,
    run_dispcal,
    shim_library,
)

PRESETS = ("ips", "wide", "woled", "crosstalk")
QUALITIES = ("l", "m")
TONES = ("gamma:2.2", "bt1886")
WHITE_ARG = "0.3127,0.3290"
SECTION = "## Calibration (dispcal)"
DOC = ROOT / "docs" / "benchmarks.md"
CHART = ROOT / "docs" / "calibration_benchmark.png"
TRISTIM_TIMEOUT_S = 900.0
#: The white ArgyllCMS's fake display scales its fake.icc to (``dispcal -dfake``), cd/m²:
#: tristim's runs see the simulated display scaled to it too (``--sim-luminance``), so
#: both tools calibrate the same absolute display.
FAKE_WHITE_CD_M2 = 120.4


def _calib_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def tristim_available() -> bool:
    """Return whether ``calib calibrate --help`` lists ``--tone``."""
    result = subprocess.run(
        [sys.executable, "-m", "calib", "calibrate", "--help"],
        env=_calib_env(),
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=120,
    )
    return result.returncode == 0 and "--tone" in result.stdout


def _row(preset: str, tone: str, tool: str, quality: str, score: CalibrationScore, **more):
    return {"display": preset, "tone": tone, "tool": tool, "quality": quality,
            **more, "score": score.to_dict()}  # fmt: skip


def run_tristim(
    preset: str,
    tone: str,
    work: Path,
    seed: int,
    noise: str = "default",
    luminance: float | None = FAKE_WHITE_CD_M2,
    *more: str,
) -> dict[str, object]:
    """Run ``calib calibrate`` on the simulator (its meter noise by ``seed``); score the .cal.

    ``noise`` is ``--sim-noise``; ``luminance`` ``--sim-luminance`` (the simulated display
    scaled to that white, None: the preset's own), on which the .cal is scored too;
    ``more`` further options (e.g. ``--black-hue``)."""
    from drivers.sim.presets import with_white_luminance

    work.mkdir(parents=True, exist_ok=True)
    profile = work / f"{preset}.icc"
    scaled = [] if luminance is None else ["--sim-luminance", f"{luminance:g}"]
    command = [
        sys.executable, "-m", "calib", "calibrate", "--white", WHITE_ARG, "--tone", tone,
        "--display", preset, "--seed", str(seed), "-o", str(profile), "--json",
        "--sim-noise", noise, *scaled, *more,
    ]  # fmt: skip
    start = time.perf_counter()
    result = subprocess.run(
        command, env=_calib_env(), stdin=subprocess.DEVNULL, capture_output=True, text=True,
        timeout=TRISTIM_TIMEOUT_S, check=True,
    )  # fmt: skip
    seconds = time.perf_counter() - start
    report = json.loads(result.stdout)
    phases = report["calibration"]["readings"]
    readings = int(phases["characterisation"]) + int(phases["refinement"])
    latency_readings = int(phases.get("latency", 0))  # the settle-time measurement first
    profile_readings = int(report.get("readings", {}).get("profile", 0))
    display = preset if luminance is None else with_white_luminance(preset, luminance)
    score = score_cal_file(display, profile.with_suffix(".cal"), D65_XY, tone)
    return _row(preset, tone, "tristim", f"s{seed}", score, readings=readings,
                profile_readings=profile_readings, latency_readings=latency_readings,
                phases=phases, seconds=round(seconds, 1), noise=noise,
                sim_luminance=luminance, options=" ".join(more),
                met=report["calibration"].get("met"))  # fmt: skip


def run_argyll(
    preset: str, tone: str, quality: str, fake_icc: Path, work: Path, cache_dir: Path
) -> dict:
    """Run ``dispcal -dfake -q{quality}`` on the preset's fake.icc; score its ``.cal``."""
    run = run_dispcal(
        fake_icc, work, quality=quality, tone=tone, white_xy=D65_XY, cache_dir=cache_dir
    )
    score = score_cal_file(preset, run.cal, D65_XY, tone)
    return _row(preset, tone, "dispcal", quality, score, readings=run.readings,
                seconds=round(run.seconds, 1), command=" ".join(run.command))  # fmt: skip


def _jobs(args: argparse.Namespace, work: Path, fakes: dict[str, Path]) -> list[tuple]:
    jobs: list[tuple] = []
    for preset in args.presets:
        for tone in args.tones:
            for quality in args.qualities if fakes else ():
                where = work / f"{preset}-{tone.replace(':', '')}-q{quality}"
                jobs.append(
                    (run_argyll, preset, tone, quality, fakes[preset], where, args.cache_dir)
                )
            for noise in args.sim_noise if args.tristim else ():
                for seed in args.seeds:
                    name = f"tristim-{preset}-{tone.replace(':', '')}-{noise}-s{seed}"
                    where = work / name.replace(",", "_")
                    jobs.append((run_tristim, preset, tone, where, seed, noise,
                                 args.sim_luminance, *args.calib_args))  # fmt: skip
    return jobs


def _reused_rows(args: argparse.Namespace) -> list[dict]:
    """Return the dispcal and uncalibrated rows of ``--dispcal-from`` for these displays."""
    raw = json.loads(args.dispcal_from.read_text())
    args.fake_errors = {p: raw["fake_icc_error"][p] for p in args.presets}
    args.dispcal_commit = raw.get("commit", "")
    return [
        r for r in raw["rows"]
        if r["tool"] in ("dispcal", "none") and r["display"] in args.presets
        and r["tone"] in args.tones
    ]  # fmt: skip


def collect(args: argparse.Namespace, work: Path) -> list[dict]:
    """Build the fake displays, run every tool on every display and target; the rows.

    With ``--dispcal-from`` only tristim runs; the other rows are the earlier run's."""
    identity = np.repeat(np.linspace(0.0, 1.0, 256)[:, None], 3, axis=1)
    with ThreadPoolExecutor(args.jobs) as pool:
        if args.dispcal_from is not None:
            reused, fakes = _reused_rows(args), {}
        else:
            reused = []
            shim_library(args.cache_dir)
            fakes = dict(zip(args.presets, pool.map(
                lambda p: make_fake_icc(p, args.cache_dir), args.presets)))  # fmt: skip
            print(f"fake.icc ready ({time.perf_counter() - START:.0f} s)", file=sys.stderr)
            args.fake_errors = {p: fake_icc_error(p, fakes[p]) for p in args.presets}
        jobs = _jobs(args, work, fakes)
        futures = [pool.submit(job[0], *job[1:]) for job in jobs]
        rows = []
        for job, future in zip(jobs, futures):
            try:
                rows.append(future.result())
            except (subprocess.SubprocessError, KeyError, ValueError, OSError) as error:
                print(f"{job[0].__name__} {job[1:]} failed: {error}", file=sys.stderr)
    if reused:
        return reused + rows
    for preset in args.presets:
        for tone in args.tones:
            rows.append(_row(preset, tone, "none", "", score_calibration(
                preset, identity, D65_XY, tone), readings=0))  # fmt: skip
    return rows


def _variant(row: dict) -> str:
    """Return what a tristim row ran with beyond the defaults ("" for the defaults)."""
    parts = [row.get("options", "")]
    luminance = row.get("sim_luminance")
    if luminance != FAKE_WHITE_CD_M2:
        parts.insert(0, "the preset's luminance" if luminance is None else f"{luminance:g} cd/m²")
    if row.get("noise", "default") != "default":
        parts.insert(0, f"noise {row['noise']}")
    return ", ".join(p for p in parts if p)


def _label(row: dict) -> str:
    if row["tool"] == "dispcal":
        return f"dispcal -q{row['quality']}"
    if row["tool"] == "tristim":
        variant = _variant(row)
        return f"tristim {variant + ', ' if variant else ''}seed {row['quality'][1:]}"
    return "uncalibrated"


def _cells(row: dict) -> list[str]:
    s = row["score"]
    readings = str(row["readings"])
    if row.get("profile_readings"):
        readings += f" (+{row['profile_readings']} profile)"
    return [
        row["display"], row["tone"], _label(row), readings,
        f"{s['white_delta_E']:.2f}",
        f"{s['grey_balance_mean']:.2f} / {s['grey_balance_max']:.2f}",
        f"{s['tone_delta_E_mean']:.2f} / {s['tone_delta_E_max']:.2f} @{s['tone_delta_E_max_code']}",
        f"{s['tone_delta_E_mean_above_1pc']:.2f} / {s['tone_delta_E_max_above_1pc']:.2f}",
        "/".join(map(str, s["levels_kept"])),
        f"{s['white_cd_m2']:.1f} / {s['black_cd_m2']:.3f}",
    ]  # fmt: skip


HEADER = [
    "display", "tone", "tool", "readings", "white ΔE00", "grey ΔC* mean / max",
    "tone ΔE00 mean / max @code", "tone ΔE00 ≥ 1 % mean / max", "levels kept R/G/B",
    "Lw / Lb cd/m²",
]  # fmt: skip

ORDER = {"none": 0, "dispcal": 1, "tristim": 2}


def _order(row: dict) -> tuple:
    return (row["display"], row["tone"], ORDER[row["tool"]], _variant(row),
            int(row["quality"][1:]) if row["tool"] == "tristim" else row["quality"])  # fmt: skip


def table(rows: list[dict]) -> str:
    """Return the Markdown table, rows by display, target, tool."""
    rows = sorted(rows, key=_order)
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(_cells(r)) + " |" for r in rows]
    return "\n".join(lines)


EXTRA_COLOURS = ("tab:green", "tab:purple", "tab:brown", "tab:olive")


def _chart_label(row: dict) -> str:
    if row["tool"] != "tristim":
        return _label(row)
    variant = _variant(row)
    return f"tristim ({variant})" if variant else "tristim"


def chart(rows: list[dict], path: Path) -> None:
    """Draw readings against calibration error (one point per tool/quality/display/target)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    colours = {"dispcal -ql": "tab:orange", "dispcal -qm": "tab:red", "tristim": "tab:blue"}
    markers = {"gamma:2.2": "o", "bt1886": "s"}
    for axis, key, title in (
        (axes[0], "tone_delta_E_mean", "tone ΔE2000 mean over the 256 greys"),
        (axes[1], "grey_balance_mean", "grey balance ΔC*ab mean (greys ≥ 1 % of white)"),
    ):
        for row in rows:
            label = _chart_label(row)
            if row["tool"] == "tristim":
                colours.setdefault(label, EXTRA_COLOURS[(len(colours) - 3) % len(EXTRA_COLOURS)])
            if label not in colours:
                continue
            axis.scatter(row["readings"], row["score"][key], c=colours[label],
                         marker=markers.get(row["tone"], "^"), s=36)  # fmt: skip
            # many seeds: tristim's whole run as a hollow marker, unlabelled
            if label.startswith("tristim"):
                whole = (row["readings"] + row.get("latency_readings", 0)
                         + row.get("profile_readings", 0))  # fmt: skip
                axis.scatter(whole, row["score"][key], facecolors="none", s=36,
                             edgecolors=colours[label],
                             marker=markers.get(row["tone"], "^"))  # fmt: skip
                continue
            axis.annotate(row["display"], (row["readings"], row["score"][key]),
                          fontsize=7, xytext=(3, 3), textcoords="offset points")  # fmt: skip
        axis.set_xlabel(
            "readings for the calibration (tristim hollow: the whole run, profile included)"
        )
        axis.set_title(title, fontsize=10)
        axis.grid(alpha=0.3)
    handles = [plt.Line2D([], [], color=c, marker="o", ls="", label=k) for k, c in colours.items()
               if any(_chart_label(r) == k for r in rows)]  # fmt: skip
    handles += [plt.Line2D([], [], color="grey", marker=m, ls="", label=t)
                for t, m in markers.items()]  # fmt: skip
    axes[0].legend(handles=handles, fontsize=8)
    figure.suptitle("Calibration: readings against error on the true simulated display")
    figure.savefig(path, dpi=110)
    plt.close(figure)


METHOD = """\
Method (`bench/calibration_compare.py`; the scorer `bench/calibration_score.py`, the fake
display `bench/fake_display.py`). ArgyllCMS's fake display (`dispcal -dfake`) reads
`fake.icc` in its working directory; for each built-in simulated display that profile is
made from a dense noise-free chart of the display (a 12³ cube, a 65-step grey ramp and 198
near-neutral points, 1989 patches: the simulator's steady-state truth, full field, no meter)
by `colprof -qh -bl -r 0.1 -ax` (an XYZ cLUT, so it follows the non-additive displays too).
The fake display scales the profile's white to 120.4 cd/m² and adds its own small noise
(±0.01 cd/m² in Y), seeded from `time()`, fixed here by the shim
(`../shared/tools/argyll-shim`), which also counts the readings exactly (one stdin poll per
reading). dispcal runs as `dispcal -v -dfake -m -q{l,m} -w 0.3127,0.3290` with `-G2.2 -f1`
for `gamma:2.2` (technical exponent, black offset all on the output) and `-G2.4 -f0` for
BT.1886 (`dispcal.html`: 'Use "-G2.4 -f0" for BT.1886'), native luminance, `-k` left at
its automatic default. tristim runs `calib calibrate --white 0.3127,0.3290 --tone T
--display PRESET -o P.icc --json` on its own simulator (meter noise included) and writes
`P.cal`, with `--seed 0`, `1`, … (one row each); its calibration readings are
`readings.characterisation + readings.refinement` from `--json`, the profile measured
afterwards is shown separately. tristim runs with `--sim-luminance 120.4` (since the
run of 2026-12-22 at 3c3702e; `bench/calibration_compare.py --sim-luminance native` leaves
it out): the simulated display's light output, black included, scaled so that its white is
the fake display's 120.4 cd/m², so both tools calibrate the same absolute display (the
same black in cd/m², the same absolute noise with `--sim-noise argyll-fake`, the same
automatic black hue: dispcal's `-k` rule and tristim's `--black-hue auto` read the black
in cd/m²); its `.cal` is scored on that scaled display (relative colorimetry: the same
figures as on the unscaled one but for the black's share of noise and hue).

The two tools do not see equally noisy readings. dispcal's fake display adds uniform noise
of ±0.02 X, ±0.01 Y, ±0.04 Z cd/m² at a 120.4 cd/m² white (about 0.01 % of white, and
nothing proportional), while tristim's simulated colorimeter adds 0.2 % proportional
Gaussian noise per component plus a 0.003 cd/m² floor, so a single white reading of it is
off by 0.59 ΔE2000 in chromaticity on average (95th percentile 1.37; the mean of n readings
about 0.59/√n: Monte Carlo, 20 000 draws; the same seed gives the same relative errors
on every display, which is why some tristim rows agree across displays). dispcal's figures
include instead the error of the fake.icc (table below), which it calibrates to.

Every `.cal` is scored by the same scorer on the *true* display: the curves go into the
simulator's video LUT (8-bit input codes, 16-bit LUT output, no meter noise) and the 256
grey inputs are evaluated in CIELAB relative to the target white at the achieved white
luminance Lw (Lb is the achieved black). Targets: `gamma:2.2` is
L(V) = Lb + (Lw − Lb)·V^2.2; `bt1886` is L(V) = a·max(V + b, 0)^2.4 with
a = (Lw^(1/2.4) − Lb^(1/2.4))^2.4 and b = Lb^(1/2.4) / (Lw^(1/2.4) − Lb^(1/2.4)).
Columns: white ΔE2000 to the target white; grey balance ΔC*ab (a* = b* = 0 is the target)
over the greys at ≥ 1 % of Lw; tone ΔE2000 of each grey against the target colour at its
input (the target chromaticity at L(V)), over all 256 greys and over those ≥ 1 % of Lw;
levels kept: distinct 8-bit output codes per channel over the 256 inputs (as an 8-bit LUT
output would keep them). "uncalibrated" is the identity curve on the same scorer.
"""


def fake_table(errors: dict[str, dict[str, float]]) -> str:
    """Return the table of how far each fake.icc is from the display's truth."""
    lines = [
        "| display | greys ΔE00 mean / max | near-neutral ΔE00 mean / max |",
        "|---|---|---|",
    ]
    for preset, e in errors.items():
        lines.append(
            f"| {preset} | {e['grey_mean']:.3f} / {e['grey_max']:.3f} | "
            f"{e['near_neutral_mean']:.3f} / {e['near_neutral_max']:.3f} |"
        )
    return "\n".join(lines)


GOAL_FIGURES = (
    ("white_delta_E", "white"),
    ("grey_balance_mean", "grey mean"),
    ("grey_balance_max", "grey max"),
    ("tone_delta_E_mean", "tone mean"),
    ("tone_delta_E_max", "tone max"),
)
GOAL_MARGIN = 0.05


def goals(rows: list[dict]) -> str:
    """Return issue 10's goals per display and target as a Markdown table (or "").

    Readings: the whole tristim run (latency + calibration + profile) under ``dispcal -ql``'s
    calibration, and the calibration part at most a third of it. Accuracy: every figure of
    :data:`GOAL_FIGURES` at most ``dispcal -qm``'s + 0.05.
    """
    by_key = {(r["display"], r["tone"], _label(r)): r for r in rows}
    lines = [
        "| display | tone | tristim | latency + calibration + profile | dispcal -ql "
        "| readings goal | figures worse than dispcal -qm + 0.05 |",
        "|---|---|---|---|---|---|---|",
    ]
    for display, tone, label in sorted(by_key):
        low, medium = (
            by_key.get((display, tone, "dispcal -ql")),
            by_key.get((display, tone, "dispcal -qm")),
        )
        if not label.startswith("tristim") or low is None or medium is None:
            continue
        ours = by_key[(display, tone, label)]
        latency = ours.get("latency_readings", 0)
        total = latency + ours["readings"] + ours.get("profile_readings", 0)
        met = total < low["readings"] and 3 * ours["readings"] <= low["readings"]
        worse = [
            f"{name} {ours['score'][key]:.2f} vs {medium['score'][key]:.2f}"
            for key, name in GOAL_FIGURES
            if ours["score"][key] > medium["score"][key] + GOAL_MARGIN
        ]
        lines.append(
            f"| {display} | {tone} | {label[8:]} | {latency} + {ours['readings']} + "
            f"{ours.get('profile_readings', 0)} = {total} | {low['readings']} | "
            f"{'met' if met else 'missed'} | {'; '.join(worse) or 'none'} |"
        )
    return "\n".join(lines) if len(lines) > 2 else ""


SUMMARY_FIGURES = (
    ("white_delta_E", "white ΔE00"),
    ("grey_balance_max", "grey ΔC* max"),
    ("tone_delta_E_max", "tone ΔE00 max"),
    ("tone_delta_E_mean", "tone ΔE00 mean"),
)


def summary(rows: list[dict]) -> str:
    """Return, per display, target and tristim variant, each figure's range over the seeds
    against ``dispcal -qm``'s, with how many seeds are within it + 0.05 (or "")."""
    groups: dict[tuple[str, str, str], list[dict]] = {}
    reference: dict[tuple[str, str, str], dict] = {}
    for row in rows:
        if row["tool"] == "tristim":
            groups.setdefault((row["display"], row["tone"], _variant(row)), []).append(row)
        elif row["tool"] == "dispcal":
            reference[(row["display"], row["tone"], row["quality"])] = row
    header = ["display", "tone", "tristim", "seeds"]
    header += [f"{name}: tristim / -qm (within)" for _, name in SUMMARY_FIGURES]
    header += ["whole run readings / -ql"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for (display, tone, variant), ours in sorted(groups.items()):
        medium = reference.get((display, tone, "m"))
        low = reference.get((display, tone, "l"))
        if medium is None or low is None:
            continue
        cells = [display, tone, variant or "defaults", str(len(ours))]
        for key, _ in SUMMARY_FIGURES:
            values = [r["score"][key] for r in ours]
            within = sum(v <= medium["score"][key] + GOAL_MARGIN for v in values)
            cells.append(
                f"{min(values):.2f}–{max(values):.2f} / {medium['score'][key]:.2f} "
                f"({within}/{len(values)})"
            )
        totals = [r.get("latency_readings", 0) + r["readings"] + r.get("profile_readings", 0)
                  for r in ours]  # fmt: skip
        cells.append(f"{min(totals)}–{max(totals)} / {low['readings']}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) if len(lines) > 2 else ""


def write_section(text: str, doc: Path = DOC) -> None:
    """Put ``text`` (starting with the section heading) into ``doc``, replacing an old one."""
    old = doc.read_text(encoding="utf-8")
    if SECTION in old:
        start = old.index(SECTION)
        end = old.find("\n## ", start + len(SECTION))
        new = old[:start] + text.rstrip() + "\n" + (old[end:] if end >= 0 else "")
    else:
        new = old.rstrip() + "\n\n" + text.rstrip() + "\n"
    doc.write_text(new, encoding="utf-8")


def _per_run(rows: list[dict]) -> list[dict]:
    """Return the rows the per-run tables show: tristim's with its defaults (or, when none
    ran with them, every row), dispcal's and the uncalibrated ones."""
    plain = [r for r in rows if r["tool"] != "tristim" or not _variant(r)]
    return plain if any(r["tool"] == "tristim" for r in plain) else rows


def _per_run_note(rows: list[dict]) -> str:
    shown = _per_run(rows)
    left = [r for r in rows if r not in shown]
    if not left:
        return ""
    variants = sorted({_variant(r) for r in left})
    return (
        "Per run, tristim with its defaults (the runs with "
        + "; ".join(f"`{v}`" for v in variants)
        + " are in the summary above and in the raw figures):\n\n"
    )


def _noise_note(rows: list[dict]) -> str:
    """Return what the tristim rows' simulated meter noise was, when not only the default."""
    noises = sorted({r.get("noise", "default") for r in rows if r["tool"] == "tristim"})
    if noises in ([], ["default"]):
        return ""
    return (
        "\ntristim's simulated meter noise in this run: "
        + ", ".join(f"`--sim-noise {n}`" for n in noises)
        + " (`argyll-fake`: no Gaussian noise, uniform ±0.02 X, ±0.01 Y, ±0.04 Z cd/m² scaled "
        "from the fake display's 120.4 cd/m² white to the simulated display's, as "
        "`dispcal -dfake` adds it; rows without a noise named have the default).\n"
    )


def section(rows: list[dict], seconds: float, args: argparse.Namespace) -> str:
    """Return the docs section: how to run, method, the run's facts, the table, the chart."""
    git = ["git", "rev-parse", "--short", "HEAD"]
    commit = args.commit or subprocess.run(git, cwd=ROOT, capture_output=True, text=True).stdout
    commit = commit.strip() or "(unknown)"
    tristim = (
        ""
        if args.tristim
        else "\ntristim: not available (no `--tone` in `calib calibrate --help`).\n"
    )
    return f"""{SECTION}

```sh
python bench/calibration_compare.py            # all displays, -ql and -qm, both targets
python bench/calibration_compare.py --presets ips --qualities l --no-docs   # a quick look
```

{METHOD}
Run of {dt.date.today().isoformat()}: ArgyllCMS 2.3.1, tristim at commit {commit},
{len(args.presets)} displays, {seconds / 60:.1f} min wall time on 2 shared cores
(`--jobs {args.jobs}`; the fake.icc profiles were {args.fake_note}; building the four
takes one `colprof` run each, 3 min on an idle core, 12 min for all four two at a time on
the shared machine).
Raw figures: `{args.json_rel}`.
{getattr(args, "note", "")}
{tristim}{_noise_note(rows)}
How far each `fake.icc` is from its display's truth (`xicclu -ff -ia` against the simulator
on 52 greys and 200 near-neutral colours off the chart; a floor under dispcal's figures, since
dispcal calibrates what the fake display shows):

{fake_table(args.fake_errors)}

Per display and target, each figure's range over tristim's seeds against `dispcal -qm`'s,
with how many seeds are within `-qm` + 0.05 ΔE2000; the whole run's readings (latency +
calibration + profile) against `dispcal -ql`'s calibration alone:

{summary(rows) or "(no tristim rows)"}

{_per_run_note(rows)}{table(_per_run(rows))}

Issue 10's goals (readings: the whole tristim run under `dispcal -ql`'s calibration alone,
the calibration part at most a third of it; accuracy: each of white ΔE, grey ΔC* mean and
max, tone ΔE mean and max at most `dispcal -qm`'s + 0.05):

{goals(_per_run(rows)) or "(no tristim rows)"}

![readings against calibration error](calibration_benchmark.png)
"""


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Return the command-line options."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", default=",".join(PRESETS))
    parser.add_argument("--qualities", default=",".join(QUALITIES))
    parser.add_argument("--tones", default=",".join(TONES))
    parser.add_argument("--cache-dir", type=Path, default=DEFAULT_CACHE)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seeds", default="0,1,2", help="tristim's simulator seeds")
    parser.add_argument("--commit", default="", help="the commit run (from a snapshot)")
    parser.add_argument("--from-json", type=Path, help="write docs and chart from a raw file")
    parser.add_argument(
        "--sim-noise", action="append", default=None, metavar="MODEL",
        help="tristim's simulated meter noise (calib calibrate --sim-noise; repeatable) "
        "[default]",
    )  # fmt: skip
    parser.add_argument(
        "--sim-luminance", default=f"{FAKE_WHITE_CD_M2:g}", metavar="CD_M2|native",
        help="tristim's simulated display scaled to this white (calib calibrate "
        "--sim-luminance), as dispcal's fake display is; native: the preset's own "
        "[%(default)s]",
    )  # fmt: skip
    parser.add_argument(
        "--json-suffix", default="", help='appended to the raw file\'s name, e.g. "-noise"'
    )
    parser.add_argument(
        "--calib-args", default="", help='further calib calibrate options, e.g. "--black-hue 0.3"'
    )
    parser.add_argument(
        "--dispcal-from", type=Path, default=None, metavar="RAW.json",
        help="reuse this earlier run's dispcal and uncalibrated rows; run only tristim",
    )  # fmt: skip
    parser.add_argument("--no-tristim", action="store_true")
    parser.add_argument("--no-docs", action="store_true", help="write no docs, chart or JSON")
    parser.add_argument(
        "--out-root", type=Path, default=ROOT, help="the checkout docs/ and bench/results/ are in"
    )
    args = parser.parse_args(argv)
    args.presets = [p for p in args.presets.split(",") if p]
    args.qualities = [q for q in args.qualities.split(",") if q]
    args.tones = [t for t in args.tones.split(",") if t]
    args.seeds = [int(x) for x in args.seeds.split(",") if x]
    args.sim_noise = args.sim_noise or ["default"]
    try:
        args.sim_luminance = None if args.sim_luminance == "native" else float(args.sim_luminance)
    except ValueError:
        parser.error(f"--sim-luminance {args.sim_luminance}: give cd/m² or native")
    args.calib_args = shlex.split(args.calib_args)
    return args


START = time.perf_counter()


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the table; write docs, chart and JSON unless ``--no-docs``."""
    args = parse_args(argv)
    cached = all(any(args.cache_dir.glob(f"fake-{p}-*.icc")) for p in args.presets)
    args.fake_note = "cached from an earlier run" if cached else "built in this run"
    args.tristim = not args.no_tristim and tristim_available()
    if not args.tristim:
        print("tristim: not run" if args.no_tristim else "tristim: not available", file=sys.stderr)
    if args.from_json:
        raw = json.loads(args.from_json.read_text())
        rows, seconds, args.fake_errors = raw["rows"], raw["seconds"], raw["fake_icc_error"]
        args.commit = args.commit or raw.get("commit", "")
        args.tristim = any(r["tool"] == "tristim" for r in rows)
        args.note = raw.get("note", "")  # e.g. which rows an earlier run measured
        args.fake_note = raw.get("fake_note", args.fake_note)
    else:
        with tempfile.TemporaryDirectory(prefix="calibration-compare-") as work:
            rows = collect(args, Path(work))
        seconds = time.perf_counter() - START
    print(fake_table(args.fake_errors), table(rows), goals(rows), summary(rows), sep="\n\n")
    print(f"\n{seconds:.0f} s", file=sys.stderr)
    if args.no_docs:
        return 0
    out = args.out_root.resolve()
    name = f"calibration_compare-{dt.date.today()}{args.json_suffix}.json"
    json_path = out / "bench" / "results" / name
    if args.from_json and args.from_json.resolve().is_relative_to(out):
        json_path = args.from_json.resolve()  # the figures shown are that file's
    args.json_rel = json_path.relative_to(out).as_posix()
    if getattr(args, "dispcal_from", None) is not None:
        args.fake_note = f"not needed: the dispcal rows are those of {args.dispcal_from.name}"
    raw = {"seconds": round(seconds, 1), "commit": args.commit, "fake_icc_error": args.fake_errors,
           "rows": rows, "fake_note": args.fake_note}  # fmt: skip
    if not args.from_json:
        json_path.write_text(json.dumps(raw, indent=1))
    chart(rows, out / CHART.relative_to(ROOT))
    write_section(section(rows, seconds, args), out / DOC.relative_to(ROOT))
    return 0


if __name__ == "__main__":
    sys.exit(main())
