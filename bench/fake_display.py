"""ArgyllCMS's fake display for a simulated display: ``fake.icc``, and ``dispcal -dfake`` runs.

``dispcal -dfake`` reads ``fake.icc`` in its working directory (Linux; a ``fake.icm`` is
ignored), scales its white to 120.4 cd/m² and adds a little uniform noise, seeded from
``time()``. :func:`make_fake_icc` builds that profile from a dense noise-free chart of a
simulated display (the steady-state truth of :class:`drivers.sim.display.SimulatedDisplay`
on a 16-bit panel, full field), profiled by ``colprof`` as an XYZ cLUT so that it follows
non-additive displays too. :func:`run_dispcal` runs ``dispcal`` on it with the LD_PRELOAD
shim of ``../shared/tools/argyll-shim`` (no USB scan hang, fixed ``time()``, an exact
reading count: each fake reading polls stdin once).

Shim fact found here: the directory ``ARGYLL_SHIM_USBDIR`` points at must hold a bus
directory (``001``); an empty one makes ArgyllCMS fall back to opening every file in
``/dev`` and block on ``/dev/ttyS0`` as before.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from drivers.sim.display import SimulatedDisplay  # noqa: E402
from drivers.sim.presets import DISPLAY_PRESETS  # noqa: E402
from profiles.argyll import write_ti3  # noqa: E402

SHIM_SOURCE = ROOT.parent / "shared" / "tools" / "argyll-shim" / "shim.c"
if not SHIM_SOURCE.exists():  # a snapshot elsewhere: the machine's shared copy
    SHIM_SOURCE = Path("/work/shared/tools/argyll-shim/shim.c")
DEFAULT_CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "tristim-bench"

#: The chart: a GRID³ cube, GREYS greys, and near-neutral points around NEAR_GREYS greys.
GRID = 12
GREYS = 65
NEAR_GREYS = 33
NEAR_OFFSET = 0.03
COLPROF_ARGS = ("-qh", "-bl", "-r", "0.1", "-ax")
"""colprof options: high-quality XYZ cLUT, low-quality B2A (unused by the fake display), and an
assumed reading deviation of 0.1 % (the chart is noise-free; the default 0.5 % smooths more)."""
SHIM_TIME = "1700000000"
DISPCAL_TIMEOUT_S = 600.0
FAKE_WHITE_CD_M2 = 120.4


def chart_RGB() -> np.ndarray:
    """Return the fake-display chart: cube, grey ramp and near-neutral points, (N, 3) on [0, 1].

    Examples
    --------
    >>> chart_RGB().shape
    (1989, 3)
    """
    levels = np.linspace(0.0, 1.0, GRID)
    cube = np.stack(np.meshgrid(levels, levels, levels, indexing="ij"), -1).reshape(-1, 3)
    greys = np.repeat(np.linspace(0.0, 1.0, GREYS)[:, None], 3, axis=1)
    centres = np.linspace(NEAR_OFFSET, 1.0 - NEAR_OFFSET, NEAR_GREYS)
    steps = np.vstack([np.eye(3), -np.eye(3)]) * NEAR_OFFSET
    near = (centres[:, None, None] + steps[None, :, :]).reshape(-1, 3)
    chart = np.clip(np.vstack([cube, greys, near]), 0.0, 1.0)
    return np.unique(chart.round(8), axis=0)


def _cache_key(preset: str) -> str:
    text = repr((DISPLAY_PRESETS[preset], GRID, GREYS, NEAR_GREYS, NEAR_OFFSET, COLPROF_ARGS))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def make_fake_icc(
    preset: str, cache_dir: Path = DEFAULT_CACHE, *, timeout_s: float = 900.0
) -> Path:
    """Return the cached ``fake.icc`` of a preset, building it with ``colprof`` when missing.

    Parameters
    ----------
    preset
        A key of :data:`drivers.sim.presets.DISPLAY_PRESETS`.
    cache_dir
        Where profiles are kept, named by preset and a hash of the preset and chart.
    timeout_s
        colprof's time limit, s (it takes about 3 minutes on one core).
    """
    cache_dir.mkdir(parents=True, exist_ok=True)
    icc = cache_dir / f"fake-{preset}-{_cache_key(preset)}.icc"
    if icc.exists():
        return icc
    work = cache_dir / f"build-{preset}-{os.getpid()}"
    work.mkdir(exist_ok=True)
    try:
        RGB = chart_RGB()
        display = SimulatedDisplay(preset, bit_depth=16)
        write_ti3(
            work / "chart.ti3",
            RGB,
            display.XYZ_cd_m2(RGB),
            description=f"noise-free truth of simulated display {preset}",
            instrument="tristim simulated display truth (no meter)",
        )
        subprocess.run(
            ["colprof", *COLPROF_ARGS, "-D", f"tristim sim {preset} (fake display)", "chart"],
            cwd=work,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            check=True,
            timeout=timeout_s,
        )
        os.replace(work / "chart.icc", icc)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return icc


def shim_library(cache_dir: Path = DEFAULT_CACHE) -> Path:
    """Return the built shim (``shim.so``), compiling ``shim.c`` with gcc when needed."""
    cache_dir.mkdir(parents=True, exist_ok=True)
    library = cache_dir / "argyll-shim.so"
    if not library.exists() or library.stat().st_mtime < SHIM_SOURCE.stat().st_mtime:
        partial = cache_dir / f"argyll-shim.{os.getpid()}.{threading.get_ident()}.so"
        subprocess.run(
            ["gcc", "-shared", "-fPIC", "-O2", "-o", str(partial), str(SHIM_SOURCE), "-ldl"],
            check=True,
            stdin=subprocess.DEVNULL,
            timeout=120,
        )
        os.replace(partial, library)
    (cache_dir / "usb" / "001").mkdir(parents=True, exist_ok=True)
    return library


def dispcal_tone_flags(tone: str) -> list[str]:
    """Return dispcal's options for a tone target.

    ``gamma:G`` is ``-G G -f1`` (technical exponent, black offset all on the output);
    ``bt1886`` is ``-G2.4 -f0`` (ArgyllCMS ``dispcal.html``: 'Use "-G2.4 -f0" for BT.1886').

    Examples
    --------
    >>> dispcal_tone_flags("gamma:2.2"), dispcal_tone_flags("bt1886")
    (['-G2.2', '-f1'], ['-G2.4', '-f0'])
    """
    if tone == "bt1886":
        return ["-G2.4", "-f0"]
    if tone.startswith("gamma:"):
        return [f"-G{float(tone.split(':', 1)[1]):g}", "-f1"]
    raise ValueError(f"no dispcal flags for tone {tone!r}")


@dataclass(frozen=True)
class DispcalRun:
    """One dispcal run: the ``.cal`` it wrote, its exact reading count, time and command."""

    cal: Path
    readings: int
    seconds: float
    command: tuple[str, ...]
    log: Path


def run_dispcal(
    fake_icc: Path,
    workdir: Path,
    *,
    quality: str,
    tone: str,
    white_xy: tuple[float, float] = (0.3127, 0.3290),
    cache_dir: Path = DEFAULT_CACHE,
    timeout_s: float = DISPCAL_TIMEOUT_S,
) -> DispcalRun:
    """Run ``dispcal -dfake`` on a ``fake.icc`` (stdin closed, a timeout); see the module doc.

    Parameters
    ----------
    fake_icc
        The display ArgyllCMS sees (copied into ``workdir`` as ``fake.icc``).
    workdir
        An empty directory for this run (``out.cal``, ``dispcal.log``, the count file).
    quality
        dispcal's ``-q`` letter (``l``, ``m``, ...).
    tone
        ``gamma:G`` or ``bt1886`` (:func:`dispcal_tone_flags`).
    white_xy
        Target white chromaticity (``-w x,y``).
    """
    workdir.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(fake_icc, workdir / "fake.icc")
    count_file = workdir / "readings.txt"
    count_file.unlink(missing_ok=True)
    env = dict(os.environ)
    env.update(
        LD_PRELOAD=str(shim_library(cache_dir)),
        ARGYLL_SHIM_USBDIR=str(cache_dir / "usb"),
        ARGYLL_SHIM_TIME=SHIM_TIME,
        ARGYLL_SHIM_COUNT=str(count_file),
    )
    command = (
        "dispcal", "-v", "-dfake", "-m", f"-q{quality}",
        "-w", f"{white_xy[0]:.4f},{white_xy[1]:.4f}", *dispcal_tone_flags(tone), "out",
    )  # fmt: skip
    log = workdir / "dispcal.log"
    start = time.perf_counter()
    with log.open("w") as stream:
        subprocess.run(
            command,
            cwd=workdir,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=stream,
            stderr=subprocess.STDOUT,
            check=True,
            timeout=timeout_s,
        )
    seconds = time.perf_counter() - start
    if "Using profile 'fake.icc'" not in log.read_text(errors="replace"):
        raise RuntimeError(f"{log}: dispcal did not use fake.icc")
    counts = [int(m.group(1)) for m in re.finditer(r"^\d+ (\d+)$", count_file.read_text(), re.M)]
    return DispcalRun(workdir / "out.cal", sum(counts), seconds, command, log)


def fake_icc_error(preset: str, fake_icc: Path, *, seed: int = 1) -> dict[str, float]:
    """Return how far the fake display is from the truth: ΔE2000 on greys and near-neutrals.

    ``xicclu -ff -ia -pX`` looks the profile up (absolute, white Y = 100); the truth is the
    simulator's XYZ scaled to the same white; CIELAB relative to the display's white. 52
    greys and 200 random near-neutral colours (each channel within ±0.05 of a random grey),
    none of them on the chart's grid.
    """
    import colour

    rng = np.random.default_rng(seed)
    greys = np.repeat(((np.arange(52) + 0.5) / 52)[:, None], 3, axis=1)
    base = rng.uniform(0.05, 0.95, (200, 1))
    near = np.clip(base + rng.uniform(-0.05, 0.05, (200, 3)), 0.0, 1.0)
    RGB = np.vstack([greys, near])
    lines = "\n".join(" ".join(f"{v:.6f}" for v in rgb) for rgb in RGB)
    result = subprocess.run(
        ["xicclu", "-s1", "-ff", "-ia", "-pX", str(fake_icc)],
        input=lines, capture_output=True, text=True, check=True, timeout=120,
    )  # fmt: skip
    found = re.findall(r"->\s*([-\d.e+]+)\s+([-\d.e+]+)\s+([-\d.e+]+)\s*\[XYZ\]", result.stdout)
    profile_XYZ = np.array(found, dtype=float)
    display = SimulatedDisplay(preset, bit_depth=16)
    white = display.XYZ_cd_m2([1.0, 1.0, 1.0])
    truth = display.XYZ_cd_m2(RGB) / white[1]
    white_xy = colour.XYZ_to_xy(white)
    Lab_truth = colour.XYZ_to_Lab(truth, white_xy)
    Lab_profile = colour.XYZ_to_Lab(profile_XYZ / 100.0, white_xy)
    dE = np.asarray(colour.delta_E(Lab_truth, Lab_profile, method="CIE 2000"))
    return {
        "grey_mean": float(dE[:52].mean()),
        "grey_max": float(dE[:52].max()),
        "near_neutral_mean": float(dE[52:].mean()),
        "near_neutral_max": float(dE[52:].max()),
    }
