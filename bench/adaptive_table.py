"""Adaptive against the fixed plan on the simulated displays (run by hand, not a test).

    python bench/adaptive_table.py > /tmp/adaptive.md     # about 3 min on 2 cores

For each built-in display, target (``fixed`` = the fixed plan) and seed: ``measure`` with
the settle time measured (per-jump waits), ``fit_readings`` on the fitted patches with the
verification patches held out, and the chosen model scored against the display's
noise-free truth on 2000 fresh random colours. Prints the rows of the table in
``docs/adaptive.md``; ``readings`` are those the simulated meter took, the latency
measurement's included.

    python bench/adaptive_table.py ips wide        # only these displays
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")  # as calib.cli.main does, before numpy loads

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import drivers.sim  # noqa: E402
from calib.calibrate import measure  # noqa: E402
from calib.fit import fit_readings  # noqa: E402
from calib.specs import run_specs  # noqa: E402
from calib.verify import model_delta_E  # noqa: E402
from drivers.sim import SimulatedDisplay  # noqa: E402

TRUTH_RGB = np.random.default_rng(123).random((2000, 3))
TARGETS = {
    "ips": [None, 0.5, 0.3],
    "wide": [None, 0.5, 0.3],
    "crosstalk": [None, 0.5, 0.3],
    "woled": [None, 0.5, 0.3],
}


def truth(model, preset: str) -> tuple[float, float]:
    display = SimulatedDisplay(preset)
    white = display.XYZ_cd_m2(np.ones(3))
    errors = model_delta_E(model, TRUTH_RGB, display.XYZ_cd_m2(TRUTH_RGB), white)
    return float(errors.mean()), float(np.percentile(errors, 95))


_METERS: list = []
_make_simulation = drivers.sim.make_simulation


def _counted_simulation(*args, **kwargs):
    """``make_simulation``, keeping the meter so that its readings can be counted."""
    display, meter, generator = _make_simulation(*args, **kwargs)
    _METERS.append(meter)
    return display, meter, generator


drivers.sim.make_simulation = _counted_simulation


def row(preset: str, target: float | None, seed: int) -> str:
    _METERS.clear()
    with tempfile.TemporaryDirectory() as folder:
        settings = run_specs(
            output=Path(folder) / "x.icc",
            preset=preset,
            seed=seed,
            accuracy=target,
            settle_time_s=None,
        )
        start = time.perf_counter()
        measured = measure(settings)
        fit = measured.plan.mask("fit")
        result = fit_readings(
            measured.plan.RGB[fit],
            measured.XYZ_cd_m2[fit],
            verify_RGB=measured.plan.RGB[~fit],
            verify_XYZ_cd_m2=measured.XYZ_cd_m2[~fit],
        )
        compute_s = time.perf_counter() - start
    mean, p95 = truth(result.model, preset)
    adaptive = measured.adaptive
    stopped = adaptive.stopped_because.split(":")[0] if adaptive else "—"
    return (
        f"| {preset} | {'fixed plan' if target is None else target} | {seed} | "
        f"{int(fit.sum())} + {int((~fit).sum())} | {_METERS[0].measurement_count} | "
        f"{measured.measuring_time_s:.0f} | "
        f"{result.model.method} | {result.report.heldout_dE2000['mean']:.3f} | "
        f"{mean:.3f} / {p95:.3f} | {stopped} | {compute_s:.0f} |"
    )


def main() -> None:
    warnings.simplefilter("ignore")
    print(
        "| display | target | seed | patches | readings | time (s) | model | held-out mean | "
        "truth mean / p95 | stopped | compute (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    chosen = sys.argv[1:] or list(TARGETS)
    for preset, targets in TARGETS.items():
        if preset not in chosen:
            continue
        for target in targets:
            for seed in (0, 1):
                print(row(preset, target, seed), flush=True)


if __name__ == "__main__":
    main()
