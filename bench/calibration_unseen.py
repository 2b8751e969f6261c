"""``calib calibrate`` through the Resolve protocol and a serial meter, on displays it was not
tuned on, against ``dispcal -dfake`` on the same displays: issue 10's check, by hand.

Run by hand (not a test)::

    python bench/calibration_unseen.py [--displays crosstalk2,unequal-gamma] [--seeds 0,1]

The displays are those of ``bench/unseen_displays.py`` (written for the model benchmarks;
the calibration code was never run on them before this bench). For each display:

* ArgyllCMS sees ``fake.icc`` (``bench/fake_display.py``: a dense noise-free chart of the
  display profiled by colprof) through ``dispcal -dfake -q{l,m}``, readings counted exactly.
* tristim sees the same display served by ``calib sim serve``'s machinery in this process:
  a simulated colorimeter (``--meter``, default ``cr``) on a real pseudo-terminal and a
  simulated Resolve client that connects over TCP to ``calib calibrate --pattern resolve
  --listen``, which runs as its own process with its defaults (latency measured, curves
  applied in software over the 10-bit link). The served display is scaled to 120.4 cd/m²
  and its meter has the fake display's noise (``--luminance``, ``--noise`` of
  ``calib sim serve``) unless ``--own-display`` is given: then both are the display's own
  (the simulator's default meter). Readings are counted at the served meter.

Every ``.cal`` is scored by ``bench/calibration_score.py`` on the display's truth (as in
``bench/calibration_compare.py``): white ΔE2000 to the target, grey ΔC* max over greys at
≥ 1 % of white, tone ΔE2000 mean and max over the 256 greys.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from calibration_score import D65_XY, score_cal_file  # noqa: E402
from fake_display import (  # noqa: E402
    DEFAULT_CACHE,
    FAKE_WHITE_CD_M2,
    make_fake_icc,
    run_dispcal,
    shim_library,
)
from unseen_displays import DISPLAYS  # noqa: E402

from drivers.sim.presets import DISPLAY_PRESETS  # noqa: E402
from drivers.sim.serve import start_simulation  # noqa: E402

#: Displays with a preset form (srgb-xtalk's linear-toe curves are patched into a display
#: instance, which fake_display's chart would not see).
DEFAULT_DISPLAYS = ("crosstalk2", "unequal-gamma", "wide-gog", "bt1886-low", "woled2")
TONES = ("gamma:2.2", "bt1886")
WHITE_ARG = "0.3127,0.3290"
LOOPBACK = "127.0.0.1"
SPEED = 100.0
TRISTIM_TIMEOUT_S = 1200.0
FIGURES = ("white_delta_E", "grey_balance_max", "tone_delta_E_mean", "tone_delta_E_max")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind((LOOPBACK, 0))
        return int(sock.getsockname()[1])


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return env


def run_tristim(
    name: str, tone: str, seed: int, work: Path, meter: str, own: bool, bit_depth: int = 8
) -> dict:
    """Calibrate the served display ``name`` through Resolve and ``meter``; score the .cal."""
    work.mkdir(parents=True, exist_ok=True)
    port = _free_port()
    options = {} if own else {"noise": "argyll-fake", "white_cd_m2": FAKE_WHITE_CD_M2}
    profile = work / f"{name}.icc"
    start = time.perf_counter()
    with start_simulation(
        meter, display=name, seed=seed, speed=SPEED, generator="resolve",
        connect=f"{LOOPBACK}:{port}", bit_depth=bit_depth, **options,
    ) as served:  # fmt: skip
        command = [
            sys.executable, "-m", "calib", "calibrate", "--white", WHITE_ARG, "--tone", tone,
            "--meter", meter, "--port", served.path, "--pattern", "resolve",
            "--listen", f"{LOOPBACK}:{port}", "-o", str(profile), "--json",
        ]  # fmt: skip
        result = subprocess.run(
            command, cwd=work, env=_env(), stdin=subprocess.DEVNULL, capture_output=True,
            text=True, timeout=TRISTIM_TIMEOUT_S,
        )  # fmt: skip
        readings_at_meter = served.colorimeter.measurement_count
        display = served.display.preset
    if result.returncode != 0:
        raise RuntimeError(f"calib calibrate failed: {result.stderr.strip()[-400:]}")
    report = json.loads(result.stdout)
    phases = report["calibration"]["readings"]
    score = score_cal_file(display, profile.with_suffix(".cal"), D65_XY, tone)
    return {
        "display": name, "tone": tone, "tool": "tristim", "seed": seed,
        "display_as": ("own" if own else "120.4 cd/m², argyll-fake noise")
        + f", {bit_depth}-bit panel",
        "readings_at_meter": readings_at_meter, "phases": phases,
        "readings_profile": int(report.get("readings", {}).get("profile", 0)),
        "seconds": round(time.perf_counter() - start, 1), "score": score.to_dict(),
    }  # fmt: skip


def run_argyll(name: str, tone: str, quality: str, fake_icc: Path, work: Path) -> dict:
    """``dispcal -dfake -q{quality}`` on the display's fake.icc; its .cal scored on the truth."""
    run = run_dispcal(fake_icc, work, quality=quality, tone=tone, white_xy=D65_XY)
    score = score_cal_file(DISPLAY_PRESETS[name], run.cal, D65_XY, tone)
    return {
        "display": name, "tone": tone, "tool": f"dispcal -q{quality}",
        "readings_at_meter": run.readings, "seconds": round(run.seconds, 1),
        "score": score.to_dict(),
    }  # fmt: skip


def _range(values: list[float]) -> str:
    low, high = min(values), max(values)
    return f"{low:.2f}" if f"{low:.2f}" == f"{high:.2f}" else f"{low:.2f}–{high:.2f}"


def table(rows: list[dict]) -> str:
    """Per display and target: tristim's range over seeds against dispcal -qm, within counts."""
    head = (
        "| display | tone | tristim display | seeds | readings: tristim all told / -ql calibration "
        "| white ΔE00 | grey ΔC* max | tone ΔE00 mean | tone ΔE00 max | figures within -qm + 0.05 |"
    )
    lines = [head, "|" + "---|" * 10]
    keys = sorted({(r["display"], r["tone"]) for r in rows})
    for display, tone in keys:
        cell = [r for r in rows if (r["display"], r["tone"]) == (display, tone)]
        argyll = {r["tool"]: r for r in cell if r["tool"].startswith("dispcal")}
        if "dispcal -qm" not in argyll or "dispcal -ql" not in argyll:
            continue
        qm, ql = argyll["dispcal -qm"]["score"], argyll["dispcal -ql"]
        for kind in sorted({r["display_as"] for r in cell if r["tool"] == "tristim"}):
            runs = [r for r in cell if r["tool"] == "tristim" and r["display_as"] == kind]
            within = sum(r["score"][f] <= qm[f] + 0.05 for r in runs for f in FIGURES)
            figures = [f"{_range([r['score'][f] for r in runs])} / {qm[f]:.2f}" for f in FIGURES]
            readings = _range([float(r["readings_at_meter"]) for r in runs]).replace(".00", "")
            lines.append(
                f"| {display} | {tone} | {kind} | {len(runs)} | {readings} / "
                f"{ql['readings_at_meter']} | "
                + " | ".join(figures)
                + f" | {within} of {len(runs) * len(FIGURES)} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--displays", default=",".join(DEFAULT_DISPLAYS))
    parser.add_argument("--tones", default=",".join(TONES))
    parser.add_argument("--seeds", default="0,1")
    parser.add_argument("--meter", default="cr", choices=("cr", "k10", "specbos"))
    parser.add_argument(
        "--own-display",
        action="store_true",
        help="also run tristim on the display's own luminance and meter noise",
    )
    parser.add_argument("--jobs", type=int, default=2, help="dispcal / colprof runs at once")
    parser.add_argument("--work", type=Path, default=Path("/tmp/tristim-calibration-unseen"))
    parser.add_argument("--out", type=Path, default=None, help="raw rows as JSON")
    parser.add_argument(
        "--bit-depths",
        default="8",
        help="served panel depths to run tristim on (the link is 10-bit)",
    )
    parser.add_argument(
        "--dispcal-from",
        type=Path,
        default=None,
        help="reuse the dispcal rows of an earlier --out (they do not depend on tristim)",
    )
    args = parser.parse_args(argv)
    names = [n for n in args.displays.split(",") if n]
    tones = [t for t in args.tones.split(",") if t]
    seeds = [int(s) for s in args.seeds.split(",") if s]
    for name in names:
        DISPLAY_PRESETS[name] = DISPLAYS[name]  # the served display and fake.icc find it
    start = time.perf_counter()
    rows: list[dict] = []
    shim_library(DEFAULT_CACHE)
    bit_depths = [int(b) for b in args.bit_depths.split(",") if b]
    with ThreadPoolExecutor(args.jobs) as pool:
        argyll = []
        if args.dispcal_from is not None:
            rows += [
                r for r in json.loads(args.dispcal_from.read_text())["rows"]
                if r["tool"].startswith("dispcal") and r["display"] in names and r["tone"] in tones
            ]  # fmt: skip
        else:
            fakes = dict(zip(names, pool.map(make_fake_icc, names), strict=True))
            print(f"fake.icc ready ({time.perf_counter() - start:.0f} s)", file=sys.stderr)
            argyll = [
                pool.submit(run_argyll, n, t, q, fakes[n], args.work / f"{n}-{t[:5]}-q{q}")
                for n in names for t in tones for q in ("l", "m")
            ]  # fmt: skip
        for name in names:  # one served display at a time, beside the dispcal runs
            for tone in tones:
                runs = [(own, bits) for own in ([False, True] if args.own_display else [False])
                        for bits in bit_depths]  # fmt: skip
                for (own, bits), seed in ((run, seed) for run in runs for seed in seeds):
                    where = args.work / f"t-{name}-{tone[:5]}-{int(own)}-{bits}-s{seed}"
                    try:
                        row = run_tristim(name, tone, seed, where, args.meter, own, bits)
                    except (RuntimeError, subprocess.SubprocessError, ValueError) as error:
                        print(f"tristim {name} {tone} s{seed}: {error}", file=sys.stderr)
                        continue
                    rows.append(row)
                    elapsed = time.perf_counter() - start
                    print(f"{name} {tone} s{seed}: {row['readings_at_meter']} readings, "
                              f"{row['seconds']} s ({elapsed:.0f} s)", file=sys.stderr)  # fmt: skip
        for future in argyll:
            rows.append(future.result())
    seconds = time.perf_counter() - start
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    if args.out is not None:
        args.out.write_text(json.dumps({"commit": commit, "seconds": seconds, "rows": rows}))
    print(f"tristim at {commit}, {seconds / 60:.1f} min, meter {args.meter} over Resolve\n")
    print(table(rows))


if __name__ == "__main__":
    main()
