"""Accuracy and compute time of ``calib profile`` against ArgyllCMS ``colprof``.

Run by hand (not part of the test suite)::

    python bench/colprof_compare.py [--out TABLES.md] [--json RAW.json] [--quick]

For each simulated display and each chart size, the chart (``targen -d3 -f N``)
is measured on the simulated display with the simulated colorimeter's noise,
written as a .ti3, and the same file is profiled by ``colprof -qm -a<type>``
for every type in :data:`COLPROF_TYPES` and by ``calib profile --model NAME``
for ``auto`` and the single models. Every profile is then scored against the
simulated display's noise-free truth on 1000 fresh random colours plus a
32-step grey ramp, through LittleCMS (relative colorimetric, ΔE2000 in the D50
PCS), so both tools are judged by the same independent reader.

Times are wall-clock seconds of each command in the same run, one after the
other (nothing runs in parallel). ``calib profile`` is timed as a command, so
its time includes interpreter start-up and imports; the in-process time of the
same work (read the .ti3, fit with cross-validation, encode the ICC profile;
no start-up, no imports, no gamut report) is measured separately for ``auto``.
calib runs with one BLAS thread (``OPENBLAS_NUM_THREADS=1`` unless set), as
``colprof`` runs on one core: on a shared two-core machine OpenBLAS's default
threads oversubscribe the cores and make the fit many times slower. Goal (c)
also times ``calib profile`` with the default threading, for comparison.
The calib commands run the code next to this script (``PYTHONPATH``), so a
snapshot of the repository can be benchmarked while the tree changes.

The goals of issue 5 are evaluated from the same measurements:

(a) per file, ``auto`` at least as accurate (mean ΔE2000) as the best colprof
    type on that file;
(b) patch counts to reach a target mean ΔE2000, for ``auto`` and for the best
    colprof type per file, from the patch-count sweep: the smallest count from
    which every larger count in the sweep stays at or below the target
    (the first count that reaches it is shown too when it differs); and for the
    adaptive run, ``calib measure --accuracy T --verify 0`` on the simulated
    display (``--adaptive-seeds``, two by default), profiled with ``calib
    profile`` and scored the same way: it reaches T when every seed's profile
    is at or below T against the truth, with the largest seed's patch count.
    The goal is a ratio colprof / calib of 3 or more;
(c) ``calib profile`` on the 500-patch files against ``colprof -qm`` (its
    default type), ``colprof -qm -aX`` and ``colprof -qm -as``, timed in
    ``--repeats`` interleaved rounds (median reported).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
DEFAULT_ENV = dict(os.environ)
for _var in BLAS_THREAD_VARS:  # before numpy is imported
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from calib.colorimetry import D50_XYZ, delta_E2000  # noqa: E402
from calib.sequence import Runner  # noqa: E402
from drivers.sim import SimulatedDisplay, make_simulation  # noqa: E402
from profiles import lcms  # noqa: E402
from profiles.argyll import read_ti1, write_ti3  # noqa: E402

COLPROF_TYPES = ("G", "g", "S", "s", "X", "l")
CALIB_MODELS = (
    "matrix-gamma",
    "matrix-gog-shared",
    "matrix-para-shared",
    "matrix-gog",
    "matrix-para",
    "matrix-shaper",
    "lut-para",
    "lut",
    "auto",
)
#: Models run at every sweep size; the others only at the table sizes.
SWEEP_MODELS = ("lut", "auto")
PRESETS = ("ips", "wide", "woled", "crosstalk")
#: No 12: targen's default 4 white and 4 black patches leave 6 distinct colours.
SWEEP_SIZES = (16, 20, 26, 34, 45, 64, 100, 160, 250, 500)
TABLE_SIZES = (34, 64, 100, 250, 500)
TARGETS = (1.0, 0.5, 0.3, 0.2, 0.15)
TIMING_SIZE = 500


def calib_env(default_threads=False):
    env = dict(DEFAULT_ENV if default_threads else os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return env


def timed(cmd, cwd, timeout, env=None):
    """Run ``cmd`` with stdin closed; return (status, seconds, stdout, stderr)."""
    start = time.perf_counter()
    try:
        result = subprocess.run(
            cmd,
            cwd=cwd,
            env=env,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - start, "", ""
    elapsed = time.perf_counter() - start
    status = "ok" if result.returncode == 0 else "failed"
    return status, elapsed, result.stdout, result.stderr


def truth_Lab(display, RGB):
    import colour

    white = display.XYZ_cd_m2(np.ones(3))
    XYZ = display.XYZ_cd_m2(RGB) / white[1]
    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], D50_XYZ, transform="Bradford"
    )
    return colour.XYZ_to_Lab(XYZ @ cat.T, colour.XYZ_to_xy(D50_XYZ))


def score(profile_path, RGB, Lab_truth):
    Lab = lcms.transform_RGB_to_Lab(Path(profile_path).read_bytes(), RGB)
    dE = delta_E2000(Lab, Lab_truth)
    return {
        "mean": float(dE.mean()),
        "p95": float(np.percentile(dE, 95)),
        "max": float(dE.max()),
    }


def measure_chart(preset, RGB, seed):
    display, meter, generator = make_simulation(preset, seed=seed)
    patches = Runner(generator, meter, display.clock).run(
        RGB, [str(i + 1) for i in range(len(RGB))]
    )
    return display, np.array([p.reading.XYZ_cd_m2 for p in patches])


def first_line(text):
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:200] if lines else ""


def run_colprof(work, name, kind, timeout, eval_RGB, Lab_truth):
    """``colprof -qm [-a<kind>]`` on a copy of ``name``.ti3; ``kind`` None is the default."""
    tag = kind or "default"
    shutil.copy(work / f"{name}.ti3", work / f"{name}-{tag}.ti3")
    cmd = ["colprof", "-qm", *([f"-a{kind}"] if kind else []), f"{name}-{tag}"]
    status, elapsed, _, stderr = timed(cmd, work, timeout)
    record = {"status": status, "time_s": elapsed}
    if status == "ok" and Lab_truth is not None:
        record |= score(work / f"{name}-{tag}.icc", eval_RGB, Lab_truth)
    elif status == "failed":
        record["message"] = first_line(stderr)
    return record


def run_calib(work, name, model, timeout, eval_RGB=None, Lab_truth=None, default_threads=False):
    """``calib profile --model MODEL`` as a command (interpreter start-up included)."""
    out = f"{name}-calib-{model}.icc"
    cmd = [sys.executable, "-m", "calib", "profile", f"{name}.ti3", "-o", out]
    cmd += ["--model", model, "--json"]
    status, elapsed, stdout, stderr = timed(cmd, work, timeout, calib_env(default_threads))
    record = {"status": status, "time_s": elapsed}
    if status == "ok":
        record["picked"] = json.loads(stdout)["model"]
        if Lab_truth is not None:
            record |= score(work / out, eval_RGB, Lab_truth)
    elif status == "failed":
        record["status"] = "refused" if "too few patches" in stderr else "failed"
        record["message"] = first_line(stderr)
    return record


def run_adaptive(work, preset, target, seed, timeout, eval_RGB, Lab_truth):
    """``calib measure --accuracy TARGET --verify 0`` on the simulated display, then profiled.

    The measuring runs in process (the simulator's clock, the measured settle model, the
    same meter noise as the charts); the readings it kept go to a .ti3 that ``calib
    profile`` turns into the profile that is scored, as for the charts.
    """
    from calib.calibrate import measure
    from calib.specs import run_specs

    name = f"{preset}-adaptive-{target:g}-seed{seed}"
    settings = run_specs(
        output=work / f"{name}-journal.icc",
        preset=preset,
        seed=seed,
        accuracy=target,
        verify=0,
        settle_time_s=None,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        measured = measure(settings)
    fit = measured.plan.mask("fit")
    RGB, XYZ = measured.plan.RGB[fit], measured.XYZ_cd_m2[fit]
    write_ti3(work / f"{name}.ti3", RGB, XYZ, description=f"bench {name}")
    record = run_calib(work, name, "auto", timeout, eval_RGB, Lab_truth)
    record |= {
        "patches": int(fit.sum()),
        "distinct": int(len(np.unique(RGB.round(6), axis=0))),
        "measuring_time_s": float(measured.measuring_time_s),
        "stopped": measured.adaptive.stopped_because if measured.adaptive else "",
    }
    return record


def inprocess_fit_s(ti3_path, model, out_path):
    """Seconds for what ``calib profile`` does minus start-up, imports and gamut report."""
    from calib.fit import file_scale_readings, fit_readings
    from profiles.argyll import read_ti3
    from profiles.icc import write_profile

    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ti3 = read_ti3(ti3_path)
        XYZ, white = file_scale_readings(ti3)
        result = fit_readings(
            ti3.RGB, XYZ, model=model, white_XYZ_cd_m2=white, description=out_path.stem
        )
        write_profile(result.profile, out_path)
    return time.perf_counter() - start


def fmt_cell(record):
    if record is None:
        return "–"
    if record["status"] == "ok":
        return f"{record['mean']:.3f} / {record['p95']:.3f} / {record['max']:.2f}"
    if record["status"] == "timeout":
        return f"timeout (> {record['time_s']:.0f} s)"
    return record["status"]


def fmt_time(record):
    if record is None:
        return "–"
    if record["status"] == "timeout":
        return f"> {record['time_s']:.0f}"
    if record["status"] != "ok":
        return record["status"]
    return f"{record['time_s']:.2f}"


def ratio(a, b):
    if a is None or b is None or a["status"] not in ("ok", "timeout") or b["status"] != "ok":
        return "–"
    prefix = "> " if a["status"] == "timeout" else ""
    return f"{prefix}{a['time_s'] / b['time_s']:.2f}"


def best_colprof(results):
    scored = [(v["mean"], k) for k, v in results.items() if k.startswith("colprof")]
    scored = [s for s in scored if np.isfinite(s[0])]
    return min(scored) if scored else (float("inf"), None)


def mean_or_inf(record):
    return record["mean"] if record and record["status"] == "ok" else float("inf")


def patches_to_reach(curve, target):
    """(sustained, first): smallest count from which all larger stay ≤ target; first hit."""
    counts = sorted(curve)
    first = next((n for n in counts if curve[n] <= target), None)
    sustained = None
    for n in reversed(counts):
        if curve[n] <= target:
            sustained = n
        else:
            break
    return sustained, first


def fmt_reach(sustained, first, largest):
    if sustained is None:
        text = f"not reached (≤ {largest})"
        if first is not None:
            text += f"; first hit {first}"
        return text
    return f"{sustained}" + (f" (first hit {first})" if first != sustained else "")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="write the markdown tables here")
    parser.add_argument("--json", type=Path, default=None, help="write the raw results here")
    parser.add_argument("--quick", action="store_true", help="two displays, two chart sizes")
    parser.add_argument("--presets", default=None, help="comma separated (default: all four)")
    parser.add_argument("--sizes", default=None, help="sweep patch counts, comma separated")
    parser.add_argument("--repeats", type=int, default=2, help="timing rounds for goal (c)")
    parser.add_argument("--timeout", type=float, default=600.0, help="per command, seconds")
    parser.add_argument(
        "--adaptive-seeds", default="0,1", help="seeds of the adaptive runs (goal b); '' for none"
    )
    args = parser.parse_args()
    if args.quick:
        presets, sizes, table_sizes = ("ips", "crosstalk"), (34, 100), (34, 100)
        timing_size, repeats = 100, 1
    else:
        presets, sizes, table_sizes = PRESETS, SWEEP_SIZES, TABLE_SIZES
        timing_size, repeats = TIMING_SIZE, args.repeats
    if args.presets:
        presets = tuple(args.presets.split(","))
    if args.sizes:
        sizes = tuple(int(v) for v in args.sizes.split(","))
        table_sizes = tuple(s for s in table_sizes if s in sizes) or sizes
        timing_size = max(sizes)
    rng = np.random.default_rng(2026)
    eval_RGB = np.vstack([rng.random((1000, 3)), np.repeat(np.linspace(0, 1, 32)[:, None], 3, 1)])
    work = Path(tempfile.mkdtemp(prefix="tristim-bench-"))
    version = subprocess.run(
        ["colprof"], stdin=subprocess.DEVNULL, capture_output=True, text=True
    ).stderr.splitlines()[0]
    blas = {v: os.environ[v] for v in BLAS_THREAD_VARS}
    load = "load average at start {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    print(f"{version}; code {ROOT}; {blas}; {load}; work directory {work}", flush=True)
    wall_start = time.perf_counter()
    files = {}  # (preset, size) → {"patches", "distinct", "results"}
    warmed = False
    for preset in presets:
        for size in sizes:
            name = f"{preset}-{size}"
            status, _, _, stderr = timed(["targen", "-v0", "-d3", f"-f{size}", name], work, 120)
            if status != "ok":
                raise RuntimeError(f"targen failed: {stderr[-300:]}")
            RGB = read_ti1(work / f"{name}.ti1").RGB
            display, XYZ = measure_chart(preset, RGB, seed=size)
            write_ti3(work / f"{name}.ti3", RGB, XYZ, description=f"bench {name}")
            Lab_truth = truth_Lab(display, eval_RGB)
            results = {}
            for kind in COLPROF_TYPES:
                results[f"colprof -a{kind}"] = run_colprof(
                    work, name, kind, args.timeout, eval_RGB, Lab_truth
                )
            models = CALIB_MODELS if size in table_sizes else SWEEP_MODELS
            for model in CALIB_MODELS:
                if model in models:
                    results[f"calib {model}"] = run_calib(
                        work, name, model, args.timeout, eval_RGB, Lab_truth
                    )
            if not warmed:  # the first in-process call pays for lazy imports
                inprocess_fit_s(work / f"{name}.ti3", "auto", work / "warm.icc")
                warmed = True
            if results["calib auto"]["status"] == "ok":
                results["calib auto"]["inprocess_s"] = inprocess_fit_s(
                    work / f"{name}.ti3", "auto", work / f"{name}-inproc.icc"
                )
            files[(preset, size)] = {
                "patches": len(RGB),
                "distinct": int(len(np.unique(RGB.round(6), axis=0))),
                "results": results,
            }
            best, kind = best_colprof(results)
            auto = results["calib auto"]
            print(
                f"{name}: calib auto ({auto.get('picked')}) {mean_or_inf(auto):.3f} "
                f"[{auto['time_s']:.1f} s]  best colprof {kind} {best:.3f}  "
                f"(-aX {fmt_time(results['colprof -aX'])} s, "
                f"-al {fmt_time(results['colprof -al'])} s)  "
                f"elapsed {time.perf_counter() - wall_start:.0f} s",
                flush=True,
            )
    # Goal (b), adaptive: measure until the cross-validated error reaches each target.
    adaptive = {}  # (preset, target, seed) → record
    seeds = [int(v) for v in args.adaptive_seeds.split(",") if v.strip()]
    for preset in presets:
        Lab_truth = truth_Lab(SimulatedDisplay(preset), eval_RGB)
        for target in TARGETS:
            for seed in seeds:
                record = run_adaptive(work, preset, target, seed, args.timeout, eval_RGB, Lab_truth)
                adaptive[(preset, target, seed)] = record
                print(
                    f"adaptive {preset} --accuracy {target:g} seed {seed}: {record['patches']} "
                    f"patches, {mean_or_inf(record):.3f} against the truth "
                    f"({record.get('picked')}; {record['stopped'].split(':')[0]})  "
                    f"elapsed {time.perf_counter() - wall_start:.0f} s",
                    flush=True,
                )
    # Goal (c): interleaved timing rounds on the largest files.
    timing = {}
    for preset in presets:
        name = f"{preset}-{timing_size}"
        rounds = {"calib auto": [], "calib auto, default BLAS threads": []}
        rounds |= {"calib auto in-process": [], "colprof -qm": []}
        rounds |= {"colprof -qm -aX": [], "colprof -qm -as": []}
        for _ in range(repeats):
            rounds["calib auto"].append(run_calib(work, name, "auto", args.timeout)["time_s"])
            rounds["calib auto, default BLAS threads"].append(
                run_calib(work, name, "auto", args.timeout, default_threads=True)["time_s"]
            )
            rounds["calib auto in-process"].append(
                inprocess_fit_s(work / f"{name}.ti3", "auto", work / f"{name}-inproc.icc")
            )
            for kind, key in ((None, "colprof -qm"), ("X", "colprof -qm -aX")):
                record = run_colprof(work, name, kind, args.timeout, None, None)
                rounds[key].append(record["time_s"] if record["status"] == "ok" else None)
            record = run_colprof(work, name, "s", args.timeout, None, None)
            rounds["colprof -qm -as"].append(record["time_s"] if record["status"] == "ok" else None)
        timing[preset] = rounds
        print(
            f"timing {name}: "
            + ", ".join(f"{k} {[round(t, 2) if t else t for t in v]}" for k, v in rounds.items()),
            flush=True,
        )
    wall = time.perf_counter() - wall_start
    table = report(files, adaptive, timing, presets, sizes, table_sizes, timing_size, repeats)
    load = "load average at end {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    header = f"{version}; {len(files)} files; wall time {wall / 60:.1f} min; {load}."
    print(header)
    print(table)
    if args.out:
        args.out.write_text(header + "\n\n" + table + "\n")
    if args.json:
        raw = {
            "colprof": version,
            "wall_time_s": wall,
            "blas_threads": blas,
            "files": [{"display": p, "size": s, **v} for (p, s), v in files.items()],
            "adaptive": [
                {"display": p, "target": t, "seed": seed, **v}
                for (p, t, seed), v in adaptive.items()
            ],
            "timing": timing,
        }
        args.json.write_text(json.dumps(raw, indent=1) + "\n")


def issue13_lines(files, presets, sizes, table_sizes):
    """Issue 13's goal (auto at most half the best colprof type) and how often auto picked
    the single model best against the truth (on the files where every model ran)."""
    half = [
        f"{p}-{s}"
        for p in presets
        for s in sizes
        if mean_or_inf(files[(p, s)]["results"]["calib auto"])
        <= 0.5 * best_colprof(files[(p, s)]["results"])[0]
    ]
    hits = total = 0
    for p in presets:
        for s in table_sizes:
            r = files[(p, s)]["results"]
            singles = {m: mean_or_inf(r.get(f"calib {m}")) for m in CALIB_MODELS if m != "auto"}
            picked = r["calib auto"].get("picked")
            total += 1
            hits += picked in singles and singles[picked] <= min(singles.values()) + 0.005
    count = len(presets) * len(sizes)
    return [
        f"Issue 13: auto at most half the best colprof type's mean ΔE2000 on {len(half)} of "
        f"{count} files; auto picked the model best against the truth (within 0.005) on "
        f"{hits} of {total} files where every model ran."
    ]


def report(files, adaptive, timing, presets, sizes, table_sizes, timing_size, repeats):
    lines = []
    tools = [f"colprof -a{k}" for k in COLPROF_TYPES] + [f"calib {m}" for m in CALIB_MODELS]
    lines.append("#### Accuracy: ΔE2000 against the truth, mean / 95th percentile / max")
    lines.append("")
    lines.append("| display | patches | " + " | ".join(tools) + " | auto picked |")
    lines.append("|---|---|" + "---|" * (len(tools) + 1))
    for preset in presets:
        for size in table_sizes:
            results = files[(preset, size)]["results"]
            cells = [fmt_cell(results.get(t)) for t in tools]
            picked = results["calib auto"].get("picked", "–")
            lines.append(f"| {preset} | {size} | " + " | ".join(cells) + f" | {picked} |")
    lines.append("")
    lines.append("#### Compute time, seconds (one run each), and ratios colprof / calib auto")
    lines.append("")
    shown = [f"colprof -a{k}" for k in COLPROF_TYPES] + ["calib lut", "calib auto"]
    lines.append(
        "| display | patches | "
        + " | ".join(shown)
        + " | calib auto in-process fit | -as / auto | -aX / auto | -al / auto |"
    )
    lines.append("|---|---|" + "---|" * (len(shown) + 4))
    for preset in presets:
        for size in table_sizes:
            r = files[(preset, size)]["results"]
            auto = r["calib auto"]
            inproc = f"{auto['inprocess_s']:.2f}" if "inprocess_s" in auto else "–"
            cells = [fmt_time(r.get(t)) for t in shown] + [inproc]
            cells += [ratio(r.get(f"colprof -a{k}"), auto) for k in "sXl"]
            lines.append(f"| {preset} | {size} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("#### Goal (a): auto against the best colprof type on each file (mean ΔE2000)")
    lines.append("")
    lines.append(
        "| display | patches (distinct) | best colprof | calib auto (picked) "
        "| calib lut | auto ≤ best colprof? |"
    )
    lines.append("|---|---|---|---|---|---|")
    met = total = 0
    misses = []
    for preset in presets:
        for size in sizes:
            entry = files[(preset, size)]
            r = entry["results"]
            best, kind = best_colprof(r)
            auto = mean_or_inf(r["calib auto"])
            lut = r.get("calib lut")
            lut_text = fmt_cell(lut).split(" / ")[0]
            ok = auto <= best
            met += ok
            total += 1
            if not ok:
                misses.append(f"{preset}-{size}")
            lines.append(
                f"| {preset} | {size} ({entry['distinct']}) | {best:.3f} ({kind[8:]}) "
                f"| {auto:.3f} ({r['calib auto'].get('picked', '–')}) | {lut_text} "
                f"| {'yes' if ok else f'**no** (+{auto - best:.3f})'} |"
            )
    lines.append("")
    lines.append(
        f"Goal (a): met on {met} of {total} files"
        + (f"; not met on {', '.join(misses)}." if misses else ".")
    )
    lines.append("")
    lines.extend(issue13_lines(files, presets, sizes, table_sizes))
    lines.append("")
    lines.append("#### Goal (b): patches needed to reach a mean ΔE2000 target")
    lines.append("")
    lines.append(
        "| display | target | calib auto (charts) | best colprof | colprof / calib "
        "| calib adaptive: patches, truth mean | colprof / adaptive |"
    )
    lines.append("|---|---|---|---|---|---|---|")
    largest = max(sizes)
    for preset in presets:
        auto_curve = {s: mean_or_inf(files[(preset, s)]["results"]["calib auto"]) for s in sizes}
        colprof_curve = {s: best_colprof(files[(preset, s)]["results"])[0] for s in sizes}
        for target in TARGETS:
            a_sus, a_first = patches_to_reach(auto_curve, target)
            c_sus, c_first = patches_to_reach(colprof_curve, target)
            if a_sus is None and c_sus is None:
                rat = "neither reaches it"
            elif a_sus is None:
                rat = "calib does not reach it"
            elif c_sus is None:
                rat = f"> {largest / a_sus:.1f} (colprof does not reach it)"
            else:
                rat = f"{c_sus / a_sus:.2f}"
            runs = [v for (p, t, _), v in sorted(adaptive.items()) if p == preset and t == target]
            runs_text = "; ".join(f"{v['patches']}, {mean_or_inf(v):.3f}" for v in runs) or "–"
            reached = [v["patches"] for v in runs if mean_or_inf(v) <= target]
            if not runs:
                ad_rat = "–"
            elif len(reached) < len(runs):
                ad_rat = f"adaptive misses it ({len(runs) - len(reached)} of {len(runs)} runs)"
            elif c_sus is None:
                ad_rat = f"> {largest / max(reached):.1f} (colprof does not reach it)"
            else:
                ad_rat = f"{c_sus / max(reached):.2f}"
            lines.append(
                f"| {preset} | {target} | {fmt_reach(a_sus, a_first, largest)} "
                f"| {fmt_reach(c_sus, c_first, largest)} | {rat} | {runs_text} | {ad_rat} |"
            )
    lines.append("")
    lines.append(
        f"#### Goal (c): compute time on the {timing_size}-patch files, "
        f"median of {repeats} interleaved rounds, seconds"
    )
    lines.append("")
    lines.append(
        "| display | calib profile (auto, command) | same, default BLAS threads "
        "| in-process fit | colprof -qm (default) | colprof -qm -aX | colprof -qm -as "
        "| -qm / calib | -aX / calib | -as / calib |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|---|")

    def med(values):
        values = [v for v in values if v is not None]
        return statistics.median(values) if values else None

    for preset in presets:
        t = {k: med(v) for k, v in timing[preset].items()}
        calib_s = t["calib auto"]
        cells = [
            f"{v:.2f}" if v is not None else "failed"
            for v in (
                calib_s,
                t["calib auto, default BLAS threads"],
                t["calib auto in-process"],
                t["colprof -qm"],
                t["colprof -qm -aX"],
                t["colprof -qm -as"],
            )
        ]
        for key in ("colprof -qm", "colprof -qm -aX", "colprof -qm -as"):
            cells.append(f"{t[key] / calib_s:.2f}" if t[key] else "–")
        lines.append(f"| {preset} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
