"""Wall time of ``calib profile`` against ArgyllCMS ``colprof -qm -as`` (run by hand, not a test).

    python bench/profile_time.py                  # ips and woled, 500 patches, 3 rounds
    python bench/profile_time.py --rounds 5 --ti3 a.ti3 --ti3 b.ti3

Each .ti3 (by default measured here on the simulator: ``calib calibrate --no-calibration
--patches 500``, i.e. 500 space-filling patches plus the fixed plan's ramps and
verification patches) is profiled in every round by ``colprof -qm -as`` and by ``calib
profile`` with ``--model auto`` and with one matrix model, one command after the other
(nothing in parallel), and the wall time of each command is taken: interpreter start-up,
imports, fit, profile writing and gamut report included. The medians over the rounds are
printed as a table with the ratio colprof / calib (the issue 13 goal: 10 or more for
``auto``). ``calib`` runs with one BLAS thread, as ``calib.cli.main`` sets it, and as
colprof runs on one core. Then, once, where ``calib profile auto`` spends its time: the
interpreter with the imports alone, and the fits per model (in process).

The calib commands run the code next to this script (``PYTHONPATH``). On a shared machine
other jobs change every figure; the ratios of one run are comparable, the absolute times
only with the machine's load (printed).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MATRIX_MODEL = "matrix-gog"
IMPORTS = (
    "import calib.commands.profile, calib.calibrate, calib.fit, calib.model, calib.verify, "
    "calib.gamut, calib.report, profiles.icc, profiles.lcms, scipy.optimize, scipy.spatial"
)


def environment() -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(variable, "1")
    return env


def run(command: list[str], cwd: Path) -> str:
    """Run ``command`` with stdin closed; return its output (fails loudly)."""
    result = subprocess.run(
        command,
        cwd=cwd,
        env=environment(),
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed: {result.stderr.strip()[-400:]}")
    return result.stdout


def timed(command: list[str], cwd: Path) -> float:
    """Run ``command``; return its wall time, s."""
    start = time.perf_counter()
    run(command, cwd)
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


def commands(ti3: Path, out: Path) -> dict[str, list[str]]:
    calib = [sys.executable, "-m", "calib", "profile", str(ti3)]
    return {
        "colprof -qm -as": ["timeout", "300", "colprof", "-qm", "-as", "-O"]
        + [str(out / f"{ti3.stem}-colprof.icc"), str(ti3.with_suffix(""))],
        "calib auto": calib + ["-o", str(out / f"{ti3.stem}-auto.icc")],
        f"calib {MATRIX_MODEL}": calib
        + ["--model", MATRIX_MODEL, "-o", str(out / f"{ti3.stem}-matrix.icc")],
    }


def where_the_time_goes(ti3: Path, folder: Path) -> list[str]:
    """One run's breakdown: start-up with the imports alone, and the fits per model."""
    lines = [
        f"  interpreter + imports alone: {timed([sys.executable, '-c', IMPORTS], folder):.2f} s"
    ]
    script = (
        "import collections, sys, time, warnings\n"
        "from pathlib import Path\n"
        "import calib.model, calib.verify\n"
        "from calib.calibrate import profile_file\n"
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
        "warnings.simplefilter('ignore')\n"
        "start = time.perf_counter()\n"
        f"profile_file(Path({str(ti3)!r}), Path({str(folder / 'breakdown.icc')!r}), FitSpec())\n"
        "total = time.perf_counter() - start\n"
        "print(f'  in process (read, fit, write, gamut report): {total:.2f} s, of which fits:')\n"
        "for name, s in spent.most_common():\n"
        "    print(f'    {name:20s} {calls[name]:2d} fits {s:6.2f} s')\n"
    )
    return lines + run([sys.executable, "-c", script], folder).rstrip().splitlines()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ti3", type=Path, action="append", help="files to profile")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    if shutil.which("colprof") is None:
        raise SystemExit("colprof (ArgyllCMS) is not installed")
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        files = args.ti3 or [measured_ti3(folder, display) for display in ("ips", "woled")]
        files = [shutil.copy(f, folder / Path(f).name) for f in files]
        times: dict[tuple[str, str], list[float]] = {}
        for _ in range(args.rounds):
            for ti3 in map(Path, files):
                for label, command in commands(ti3, folder).items():
                    times.setdefault((ti3.stem, label), []).append(timed(command, folder))
        print(f"load average before the breakdown: {os.getloadavg()[0]:.2f}")
        print(f"| file | command | median wall (s), {args.rounds} rounds | colprof / this |")
        print("|---|---|---|---|")
        for (stem, label), values in times.items():
            colprof = statistics.median(times[(stem, "colprof -qm -as")])
            median = statistics.median(values)
            print(f"| {stem} | {label} | {median:.2f} | {colprof / median:.2f} |")
        for ti3 in map(Path, files):
            print(f"{ti3.stem}: where calib profile auto spends its time")
            print("\n".join(where_the_time_goes(ti3, folder)))


if __name__ == "__main__":
    main()
