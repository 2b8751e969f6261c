"""RGB → XYZ → RGB through ``calib lookup``'s Python API on profiles of the simulator.

Run by hand: ``.venv/bin/python bench/lookup_round_trip.py [--displays woled,crosstalk]
[--models lut,lut-para,matrix-para]`` (v2 and v4 profiles of any ``--model`` fitted to
simulated readings; the fitted tone curves printed first), or ``... --profiles A.icc
B.icc`` (any display profiles). Prints, per profile and grid, the worst round trip in
16-bit codes and where it is, how many rows the lookup flags as not unique
(``same_colour_codes``), and how many channels are off by more than a code without their
code in the run flagged.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

CODES = np.array([0, 1, 2, 3, 5, 10, 17, 30, 64, 100, 300, 1000, 3277, 30000, 65535])


def readings(name: str, patches: int = 256):
    from calib.patches import make_patch_set
    from calib.sequence import Runner
    from drivers.sim import make_simulation

    RGB = np.vstack(
        [
            np.ones((2, 3)),
            np.zeros((2, 3)),
            make_patch_set("primaries", 6),
            make_patch_set("grey", 9),
            make_patch_set("space-filling", patches, seed=0),
        ]
    )
    display, meter, generator = make_simulation(name, seed=0)
    runner = Runner(generator, meter, display.clock, settle_time_s=display.settle_time_s())
    XYZ = np.array(
        [p.reading.XYZ_cd_m2 for p in runner.run(RGB, [str(i) for i in range(len(RGB))])]
    )
    return RGB, XYZ


def grids() -> dict[str, np.ndarray]:
    near = CODES[np.array(list(np.ndindex(len(CODES), len(CODES), len(CODES))))] / 65535.0
    low = np.arange(65) / 65535.0
    rng = np.random.default_rng(1)
    rand_low = rng.integers(0, 65, (2000, 3)) / 65535.0
    one_low = rng.random((3000, 3))
    one_low[np.arange(3000), np.arange(3000) % 3] = rng.integers(0, 2000, 3000) / 65535.0
    greys = np.repeat(np.arange(0, 2049)[:, None], 3, axis=1) / 65535.0
    ramp = np.zeros((65536, 3))
    ramp[:, 0] = np.arange(65536) / 65535.0
    ramp_g = np.zeros((65536, 3))
    ramp_g[:, 1] = np.arange(65536) / 65535.0
    ramp_b_on_grey = np.full((65536, 3), 1000 / 65535.0)
    ramp_b_on_grey[:, 2] = np.arange(65536) / 65535.0
    return {
        "near-black 15^3": near,
        "0..64 random": rand_low,
        "random cube": rng.random((5000, 3)),
        "one channel 0..2000": one_low,
        "0..64 per channel": np.column_stack([low, np.zeros(65), np.zeros(65)]),
        "greys 0..2048": greys,
        "R all codes": ramp,
        "G all codes": ramp_g,
        "B all codes, R=G=1000": ramp_b_on_grey,
    }


def round_trip(path: Path, RGB: np.ndarray):
    from calib.lookup import CHANNELS, read_lookup

    lookup = read_lookup(str(path))
    XYZ = lookup.colour.RGB_to_PCS(RGB)
    back, outside = lookup.colour.PCS_to_RGB(XYZ)
    back = np.clip(back, 0, 1)
    off = np.abs(back - RGB) * 65535.0
    same = lookup.same_colour_codes(back)
    missed = 0
    for row, codes, runs in zip(off, np.round(RGB * 65535.0), same, strict=True):
        for channel, name in enumerate(CHANNELS):
            low, high = (runs or {}).get(name, (np.inf, -np.inf))
            missed += row[channel] > 1.0 and not low <= codes[channel] <= high
    flagged = sum(runs is not None for runs in same)
    return off.max(axis=1), back, outside, flagged, missed


def report(label: str, path: Path, chosen: dict[str, np.ndarray]) -> None:
    for grid_name, grid in chosen.items():
        start = time.perf_counter()
        off, back, outside, flagged, missed = round_trip(path, grid)
        worst = int(np.argmax(off))
        print(
            f"{label} {grid_name:22s} worst {off[worst]:8.2f} codes at "
            f"{np.round(grid[worst] * 65535).astype(int)} -> {np.round(back[worst] * 65535, 1)};"
            f" {int(np.sum(off > 1.0 + 1e-9))}/{len(grid)} > 1 code; {flagged} not unique;"
            f" {missed} off unflagged; {int(outside.sum())} out of gamut;"
            f" {time.perf_counter() - start:.1f} s",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--displays", default="woled,crosstalk")
    parser.add_argument("--models", default="lut,lut-para")
    parser.add_argument("--grids", default="")
    parser.add_argument("--profiles", nargs="*", default=[])
    args = parser.parse_args()
    chosen = grids()
    if args.grids:
        chosen = {k: v for k, v in chosen.items() if any(g in k for g in args.grids.split(","))}
    if args.profiles:
        for given in args.profiles:
            report(Path(given).name, Path(given), chosen)
        return
    from calib.model import fit_display_model
    from profiles.icc import write_profile

    root = Path(tempfile.mkdtemp())
    for name in args.displays.split(","):
        RGB, XYZ = readings(name)
        for model_name in args.models.split(","):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model = fit_display_model(RGB, XYZ, method=model_name)
            for line in getattr(model, "describe_curves", list)():
                print(f"{name:9s} {model_name:8s} {line}", flush=True)
            for version in (2, 4):
                path = write_profile(
                    model.to_icc_profile(description=name, version=version),
                    root / f"{name}-{model_name}-v{version}.icc",
                )
                report(f"{name:9s} {model_name:8s} v{version}", path, chosen)


if __name__ == "__main__":
    main()
