"""Wall time of ``calib profile`` against ArgyllCMS ``colprof -qm -as`` (run by hand, not a test).

    python bench/profile_time.py                  # ips and woled, 500 patches, 3 rounds
    python bench/profile_time.py --rounds 5 --ti3 a.ti3 --ti3 b.ti3
    python bench/profile_time.py --baseline /tmp/old   # also an older tree, same rounds

Each .ti3 (by default measured here on the simulator: ``calib calibrate --no-calibration
--patches 500``, i.e. 500 space-filling patches plus the fixed plan's ramps and
verification patches) is profiled in every round by ``colprof -qm -as`` and by ``calib
profile`` with ``--model auto`` and with one matrix model, one command after the other
(nothing in parallel), and the wall time of each command is taken: interpreter start-up,
imports, fit, profile writing and gamut report included. The medians over the rounds are
printed as a table with the ratio colprof / calib (the issue 13 goal: 10 or more for
``auto``), and beside them the medians of each command's CPU time (user + system, of the
process and its children), which other jobs on the machine move far less. ``calib``
runs with one BLAS thread, as ``calib.cli.main`` sets it, and as colprof runs on one
core. Then, once, where ``calib profile auto`` spends its time: the interpreter with the
imports alone, and the fits per model (in process).

Both trees are byte-compiled first (``compileall``), as an installed tree is.
The calib commands run the code next to this script (``PYTHONPATH``); with ``--baseline``
(a folder holding an older ``calib``, ``drivers`` and ``profiles``, e.g. ``git archive``
of a commit) its two commands run too, in the same rounds, labelled "(baseline)". On a
shared machine other jobs change every figure; the ratios of one run are comparable, the
absolute times only with the machine's load (printed, with the profiles' agreement).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MATRIX_MODEL = "matrix-gog"
#: What the commands import: none of scipy (the fits are calib/model/solve.py, the matrix
#: gamut report calib/gamut/hull.py, the lut's inverse table its own k-d tree,
#: calib/model/lut/nearest.py, and its mesh report calib/gamut/hull.py's planes).
IMPORTS = (
    "import calib.commands.profile, calib.profiling, calib.fit, calib.model, calib.verify, "
    "calib.gamut, calib.report, profiles.icc, profiles.lcms"
)
#: ``auto``'s: the lut modules too (the lut is its choice on these files).
IMPORTS_AUTO = IMPORTS + ", calib.model.lut, calib.model.lut.inverse, calib.gamut.mesh"


def environment(root: Path = ROOT) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(root))
    for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(variable, "1")
    return env


def compiled(root: Path) -> None:
    """Byte-compile a tree's packages, as an installed tree is, before anything is timed.

    A ``git archive`` snapshot has no ``__pycache__``, and with ``PYTHONDONTWRITEBYTECODE``
    set (as in some sessions' environments) none is ever written, so every command would
    compile each module it imports again: about 0.1 s a command.
    """
    folders = [str(root / name) for name in ("calib", "profiles", "drivers")]
    subprocess.run(
        [sys.executable, "-m", "compileall", "-q", *folders],
        check=True,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        timeout=600,
    )


def run(command: list[str], cwd: Path, root: Path = ROOT) -> str:
    """Run ``command`` with stdin closed, ``root``'s code; return its output (fails loudly)."""
    result = subprocess.run(
        command,
        cwd=cwd,
        env=environment(root),
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed: {result.stderr.strip()[-400:]}")
    return result.stdout


def _children_cpu_s() -> float:
    """User and system CPU time of the finished child processes so far, s.

    On a shared machine a command's wall time grows with the other jobs; its CPU time
    far less (caches and frequency aside), so both are printed.
    """
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    return used.ru_utime + used.ru_stime


def timed(command: list[str], cwd: Path, root: Path = ROOT) -> float:
    """Run ``command``; return its wall time, s."""
    start = time.perf_counter()
    run(command, cwd, root)
    return time.perf_counter() - start


def measured_ti3(folder: Path, display: str) -> Path:
    """Measure 500 space-filling patches (and the plan's ramps) on a simulated display."""
    output = folder / f"{display}.icc"
    timed(
        [sys.executable, "-m", "calib", "calibrate", "--no-calibration", "--patches", "500"]
        + ["--settle", "0.05", "--display", display, "-o", str(output)],
        folder,
    )
    return output.with_suffix(".ti3")


def commands(ti3: Path, out: Path, baseline: Path | None) -> dict[str, tuple[list[str], Path]]:
    """Each command of a round by label, with the tree whose code it runs."""
    calib = [sys.executable, "-m", "calib", "profile", str(ti3), "--json"]
    calib += ["--description", "profile_time"]  # the same in both trees' profiles
    trees = [("", ROOT)] + ([] if baseline is None else [(" (baseline)", baseline)])
    found: dict[str, tuple[list[str], Path]] = {
        "colprof -qm -as": (
            ["timeout", "300", "colprof", "-qm", "-as", "-O"]
            + [str(out / f"{ti3.stem}-colprof.icc"), str(ti3.with_suffix(""))],
            ROOT,
        )
    }
    for suffix, root in trees:
        tag = "-baseline" if suffix else ""
        found[f"calib auto{suffix}"] = (
            calib + ["-o", str(out / f"{ti3.stem}-auto{tag}.icc")],
            root,
        )
        found[f"calib {MATRIX_MODEL}{suffix}"] = (
            calib + ["--model", MATRIX_MODEL, "-o", str(out / f"{ti3.stem}-matrix{tag}.icc")],
            root,
        )
    return found


def _colours_apart(a: bytes, b: bytes) -> float:
    """Return the largest ΔE2000 between two profiles' colours of 4096 random RGB (LittleCMS)."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    import numpy as np

    from calib.colorimetry import delta_E2000
    from profiles import lcms

    RGB = np.random.default_rng(0).random((4096, 3))
    return float(
        delta_E2000(lcms.transform_RGB_to_Lab(a, RGB), lcms.transform_RGB_to_Lab(b, RGB)).max()
    )


def agreement(stem: str, out: Path, reports: dict[tuple[str, str], str]) -> list[str]:
    """How the last round's profiles of this tree and the baseline's differ."""
    import json

    lines = []
    for label, name in (("calib auto", "auto"), (f"calib {MATRIX_MODEL}", "matrix")):
        new = json.loads(reports[(stem, label)])
        old = json.loads(reports[(stem, f"{label} (baseline)")])
        a = bytearray((out / f"{stem}-{name}.icc").read_bytes())
        b = bytearray((out / f"{stem}-{name}-baseline.icc").read_bytes())
        for profile in (a, b):  # the header's creation date and profile ID differ anyway
            profile[24:36] = bytes(12)
            profile[84:100] = bytes(16)
        differing = sum(x != y for x, y in zip(a, b, strict=False)) + abs(len(a) - len(b))
        lines.append(
            f"  {label}: model {new['model']} (baseline {old['model']}), held-out mean "
            f"{new['heldout_dE2000']['mean']} (baseline {old['heldout_dE2000']['mean']}), "
            f"self-fit mean {new['fit_dE2000']['mean']} (baseline "
            f"{old['fit_dE2000']['mean']}); {differing} of {len(a)} profile bytes differ, "
            f"colours at most {_colours_apart(bytes(a), bytes(b)):.4f} ΔE2000 apart"
        )
    return lines


def where_the_time_goes(ti3: Path, folder: Path) -> list[str]:
    """One run's breakdown: start-up with the imports alone, and the fits per model."""
    lines = [
        f"  interpreter + imports alone: {timed([sys.executable, '-c', IMPORTS], folder):.2f} s "
        f"({MATRIX_MODEL}'s), {timed([sys.executable, '-c', IMPORTS_AUTO], folder):.2f} s "
        "(auto's, with the lut modules)"
    ]
    script = (
        "import collections, sys, time, warnings\n"
        "from pathlib import Path\n"
        "import calib.model, calib.verify, calib.model.lut.inverse  # times without imports\n"
        "from calib.profiling import profile_file\n"
        "from calib.specs import FitSpec\n"
        "real = calib.model.fit_display_model\n"
        "spent = collections.Counter(); calls = collections.Counter()\n"
        "def fit(RGB, XYZ, method='matrix-shaper', **options):\n"
        "    start = time.perf_counter()\n"
        "    try:\n"
        "        return real(RGB, XYZ, method=method, **options)\n"
        "    finally:\n"
        "        spent[method] += time.perf_counter() - start; calls[method] += 1\n"
        "calib.verify.fit_display_model = fit\n"
        "import calib.fit\n"
        "calib.fit.fit_display_model = fit\n"
        "def timed(module, name, label):\n"
        "    real = getattr(module, name)\n"
        "    def run(*args, **options):\n"
        "        start = time.perf_counter()\n"
        "        try:\n"
        "            return real(*args, **options)\n"
        "        finally:\n"
        "            spent[label] += time.perf_counter() - start; calls[label] += 1\n"
        "    setattr(module, name, run)\n"
        "import calib.gamut, calib.model.lut.model\n"
        "timed(calib.model.lut.model, 'inverse_lut', '(the lut inverse table)')\n"
        "timed(calib.gamut, 'gamut_report', '(the gamut report)')\n"
        "warnings.simplefilter('ignore')\n"
        "start = time.perf_counter()\n"
        f"profile_file(Path({str(ti3)!r}), Path({str(folder / 'breakdown.icc')!r}), FitSpec())\n"
        "total = time.perf_counter() - start\n"
        "print(f'  in process (read, fit, write, gamut report): {total:.2f} s, of which:')\n"
        "for name, s in spent.most_common():\n"
        "    what = 'fits' if name in calib.model.DISPLAY_MODEL_METHODS else 'call'\n"
        "    print(f'    {name:24s} {calls[name]:2d} {what} {s:6.2f} s')\n"
    )
    return lines + run([sys.executable, "-c", script], folder).rstrip().splitlines()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ti3", type=Path, action="append", help="files to profile")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--baseline", type=Path, help="an older tree to time alongside")
    args = parser.parse_args()
    if shutil.which("colprof") is None:
        raise SystemExit("colprof (ArgyllCMS) is not installed")
    for root in [ROOT] + ([] if args.baseline is None else [args.baseline]):
        compiled(root)
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        files = args.ti3 or [measured_ti3(folder, display) for display in ("ips", "woled")]
        files = [shutil.copy(f, folder / Path(f).name) for f in files]
        times: dict[tuple[str, str], list[float]] = {}
        cpu_times: dict[tuple[str, str], list[float]] = {}
        reports: dict[tuple[str, str], str] = {}
        loads = [os.getloadavg()[0]]
        for _ in range(args.rounds):
            for ti3 in map(Path, files):
                for label, (command, root) in commands(ti3, folder, args.baseline).items():
                    used = _children_cpu_s()
                    start = time.perf_counter()
                    reports[(ti3.stem, label)] = run(command, folder, root)
                    seconds = time.perf_counter() - start
                    times.setdefault((ti3.stem, label), []).append(seconds)
                    cpu_times.setdefault((ti3.stem, label), []).append(_children_cpu_s() - used)
            loads.append(os.getloadavg()[0])
        print(
            "load average (1 min) at the start and after each round: "
            + ", ".join(f"{load:.2f}" for load in loads)
        )
        print(
            f"| file | command | median wall (s), {args.rounds} rounds | colprof / this | "
            "median CPU (s) | colprof / this, CPU |"
        )
        print("|---|---|---|---|---|---|")
        for (stem, label), values in times.items():
            colprof = statistics.median(times[(stem, "colprof -qm -as")])
            colprof_cpu = statistics.median(cpu_times[(stem, "colprof -qm -as")])
            median, cpu = statistics.median(values), statistics.median(cpu_times[(stem, label)])
            print(
                f"| {stem} | {label} | {median:.2f} | {colprof / median:.2f} | {cpu:.2f} | "
                f"{colprof_cpu / cpu:.2f} |"
            )
        if args.baseline is not None:
            for ti3 in map(Path, files):
                print(f"{ti3.stem}: this tree against the baseline")
                print("\n".join(agreement(ti3.stem, folder, reports)))
        for ti3 in map(Path, files):
            print(f"{ti3.stem}: where calib profile auto spends its time")
            print("\n".join(where_the_time_goes(ti3, folder)))


if __name__ == "__main__":
    main()
