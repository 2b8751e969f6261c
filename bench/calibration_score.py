"""Score display calibration curves against a simulated display's truth (one scorer for all tools).

The curves are applied as a GPU gamma table, by the simulator's own video-LUT stage
(:meth:`drivers.sim.display.SimulatedDisplay.load_video_lut`): each 8-bit input code v
(0-255) is looked up in the curves (linear interpolation between evenly spaced entries;
exact for a 256-entry ``.cal``), the value is rounded to the LUT's output depth (16 bits by
default) and reaches the panel, whose noise-free steady-state XYZ is the truth. Nothing is measured:
no meter noise, no settle transient, full-field patches.

All colour work is in CIELAB relative to the **target white at the achieved white
luminance**: reference white = the target chromaticity with Y = Lw, where Lw is the
luminance of input (1, 1, 1) through the curves and Lb that of (0, 0, 0).

Targets (tone curves of the grey axis, input V = v / 255):

- ``gamma:G``: the technical exponent with the black offset fully on the output
  (as ``dispcal -G G -f1``)::

      L(V) = Lb + (Lw - Lb) * V**G

- ``bt1886``: ITU-R BT.1886 Annex 1 with the achieved Lw and Lb (as ``dispcal -G2.4 -f0``)::

      L(V) = a * max(V + b, 0)**2.4
      a = (Lw**(1/2.4) - Lb**(1/2.4))**2.4
      b = Lb**(1/2.4) / (Lw**(1/2.4) - Lb**(1/2.4))

Figures (:class:`CalibrationScore`):

- white ΔE2000: the achieved white against the target white (L* = 100 for both, so it is
  the chromatic error only);
- grey balance: ΔC*ab = sqrt(a*² + b*²) of each grey step with Y >= 1 % of Lw (the target
  grey has a* = b* = 0), mean and max;
- tone ΔE2000 per grey step: each grey's L*a*b* against the target's at that input (target
  white chromaticity, target luminance L(V)), over every step, mean and max (also over the
  steps >= 1 % of Lw);
- levels kept: distinct 8-bit output codes per channel over the 256 inputs, as an 8-bit
  LUT output would keep them.

Usable from tests (``import bench.calibration_score``) and from the bench scripts.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import colour
import numpy as np
from numpy.typing import ArrayLike, NDArray

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from drivers.sim.display import SimulatedDisplay  # noqa: E402
from drivers.sim.presets import DisplayPreset  # noqa: E402

__all__ = [
    "D65_XY",
    "GREY_BALANCE_MIN_FRACTION",
    "CalibrationScore",
    "ToneTarget",
    "curves_at_codes",
    "levels_kept",
    "parse_tone",
    "score_cal_file",
    "score_calibration",
    "tone_bt1886",
    "tone_gamma",
]

D65_XY: tuple[float, float] = (0.3127, 0.3290)
GREY_BALANCE_MIN_FRACTION = 0.01
"""Grey steps darker than this fraction of the achieved white are left out of grey balance."""

INPUT_CODES = 256


def tone_gamma(V: ArrayLike, Lw: float, Lb: float, gamma: float) -> NDArray[np.float64]:
    """Return ``Lb + (Lw - Lb) * V**gamma`` (black offset all on the output, ``dispcal -f1``).

    Examples
    --------
    >>> tone_gamma([0.0, 0.5, 1.0], 100.0, 0.0, 2.0).tolist()
    [0.0, 25.0, 100.0]
    """
    V = np.clip(np.asarray(V, dtype=np.float64), 0.0, 1.0)
    return Lb + (Lw - Lb) * V**gamma


def tone_bt1886(V: ArrayLike, Lw: float, Lb: float, gamma: float = 2.4) -> NDArray[np.float64]:
    """Return the ITU-R BT.1886 EOTF ``a * max(V + b, 0)**gamma`` for white Lw and black Lb.

    Examples
    --------
    >>> [round(x, 9) for x in tone_bt1886([0.0, 1.0], 100.0, 0.1).tolist()]
    [0.1, 100.0]
    >>> tone_bt1886([0.5], 100.0, 0.0).round(4).tolist()  # Lb = 0: a pure power
    [18.9465]
    """
    V = np.clip(np.asarray(V, dtype=np.float64), 0.0, 1.0)
    root_w = Lw ** (1.0 / gamma)
    root_b = max(Lb, 0.0) ** (1.0 / gamma)
    a = (root_w - root_b) ** gamma
    b = root_b / (root_w - root_b)
    return a * np.maximum(V + b, 0.0) ** gamma


@dataclass(frozen=True)
class ToneTarget:
    """A grey-axis tone target: ``kind`` is ``"gamma"`` or ``"bt1886"``, with its exponent."""

    kind: str
    gamma: float

    @property
    def name(self) -> str:
        """Return the target as written on the command line (``gamma:2.2``, ``bt1886``)."""
        return "bt1886" if self.kind == "bt1886" else f"gamma:{self.gamma:g}"

    def luminance(self, V: ArrayLike, Lw: float, Lb: float) -> NDArray[np.float64]:
        """Return the target luminance at inputs V (same unit as Lw and Lb)."""
        if self.kind == "bt1886":
            return tone_bt1886(V, Lw, Lb, self.gamma)
        return tone_gamma(V, Lw, Lb, self.gamma)


def parse_tone(tone: str | ToneTarget) -> ToneTarget:
    """Return the :class:`ToneTarget` for ``gamma:G`` or ``bt1886``.

    Examples
    --------
    >>> parse_tone("gamma:2.2")
    ToneTarget(kind='gamma', gamma=2.2)
    >>> parse_tone("bt1886").name
    'bt1886'
    """
    if isinstance(tone, ToneTarget):
        return tone
    text = tone.strip().lower()
    if text in ("bt1886", "bt.1886"):
        return ToneTarget("bt1886", 2.4)
    if text.startswith("gamma:"):
        gamma = float(text.split(":", 1)[1])
        if math.isfinite(gamma) and 0.1 <= gamma <= 10.0:
            return ToneTarget("gamma", gamma)
    raise ValueError(f"unknown tone target {tone!r}; use gamma:G (0.1..10) or bt1886")


def curves_at_codes(curves: ArrayLike, codes: int = INPUT_CODES) -> NDArray[np.float64]:
    """Return the curves (N, 3) on [0, 1] at evenly spaced inputs, looked up at ``codes`` inputs.

    Linear interpolation between entries; exact when N == codes.
    """
    table = np.asarray(curves, dtype=np.float64)
    if table.ndim != 2 or table.shape[1] != 3 or len(table) < 2:
        raise ValueError(f"curves must have shape (N >= 2, 3), got {table.shape}")
    if not np.all(np.isfinite(table)):
        raise ValueError("curves hold non-finite values")
    table = np.clip(table, 0.0, 1.0)
    if len(table) == codes:
        return table.copy()
    x_table = np.linspace(0.0, 1.0, len(table))
    x = np.linspace(0.0, 1.0, codes)
    return np.column_stack([np.interp(x, x_table, table[:, c]) for c in range(3)])


def levels_kept(curves: ArrayLike) -> tuple[int, int, int]:
    """Return the distinct 8-bit output codes per channel over the 256 inputs (8-bit LUT output).

    Examples
    --------
    >>> identity = np.repeat(np.linspace(0, 1, 256)[:, None], 3, axis=1)
    >>> levels_kept(identity)
    (256, 256, 256)
    >>> levels_kept(identity * 0.5)
    (129, 129, 129)
    """
    codes = np.round(curves_at_codes(curves) * 255.0).astype(int)
    return tuple(int(len(np.unique(codes[:, c]))) for c in range(3))  # type: ignore[return-value]


@dataclass(frozen=True)
class CalibrationScore:
    """What :func:`score_calibration` returns (ΔE are CIEDE2000; luminances cd/m²).

    ``tone_delta_E`` holds one value per 8-bit grey input (0-255); ``tone_delta_E_max_code``
    is the input code of the largest.
    """

    target_white_xy: tuple[float, float]
    tone: str
    white_xy: tuple[float, float]
    white_cd_m2: float
    black_cd_m2: float
    white_delta_E: float
    grey_balance_mean: float
    grey_balance_max: float
    tone_delta_E_mean: float
    tone_delta_E_max: float
    tone_delta_E_max_code: int
    tone_delta_E_mean_above_1pc: float
    tone_delta_E_max_above_1pc: float
    levels_kept: tuple[int, int, int]
    grey_steps: int
    grey_steps_balanced: int
    tone_delta_E: tuple[float, ...]

    def to_dict(self, *, per_step: bool = False) -> dict[str, object]:
        """Return the figures as plain JSON types (``per_step`` adds ``tone_delta_E``)."""
        out = asdict(self)
        if not per_step:
            del out["tone_delta_E"]
        return out

    def summary(self) -> str:
        """Return one line: white ΔE, grey balance mean/max, tone ΔE mean/max, levels."""
        return (
            f"white {self.white_delta_E:.2f}  grey C* {self.grey_balance_mean:.2f}/"
            f"{self.grey_balance_max:.2f}  tone {self.tone_delta_E_mean:.2f}/"
            f"{self.tone_delta_E_max:.2f}  levels {'/'.join(map(str, self.levels_kept))}"
        )


def _grey_XYZ(
    display: str | DisplayPreset | SimulatedDisplay, curves: ArrayLike, output_bits: int
) -> NDArray[np.float64]:
    """Return the truth (256, 3) of the 8-bit greys through the curves (the sim's video LUT)."""
    codes = np.repeat((np.arange(INPUT_CODES) / (INPUT_CODES - 1.0))[:, None], 3, axis=1)
    table = curves_at_codes(curves, max(len(np.asarray(curves)), 2))
    if not isinstance(display, SimulatedDisplay):
        panel = SimulatedDisplay(display, bit_depth=8, video_lut_bits=output_bits)
        panel.load_video_lut(table)
        return np.asarray(panel.XYZ_cd_m2(codes), dtype=np.float64)
    previous = display.video_lut.curves
    display.video_lut.load(table)
    try:
        return np.asarray(display.XYZ_cd_m2(codes), dtype=np.float64)
    finally:
        display.video_lut.load(previous)


def _Lab(XYZ: NDArray[np.float64], white_xy: tuple[float, float], Lw: float) -> NDArray:
    return np.asarray(colour.XYZ_to_Lab(XYZ / Lw, np.asarray(white_xy)), dtype=np.float64)


def score_calibration(
    display: str | DisplayPreset | SimulatedDisplay,
    curves: ArrayLike,
    white_xy: tuple[float, float] = D65_XY,
    tone: str | ToneTarget = "gamma:2.2",
    *,
    output_bits: int = 16,
) -> CalibrationScore:
    """Score calibration curves on the true simulated display.

    Parameters
    ----------
    display
        A preset name or :class:`DisplayPreset` (8-bit input codes, the curves in the
        simulator's video LUT at ``output_bits``), or a :class:`SimulatedDisplay` used as it
        is (its depths; the curves it had loaded are put back afterwards).
    curves
        Calibration curves (N, 3) on [0, 1] at N evenly spaced inputs (a ``.cal``'s curves).
    white_xy
        Target white chromaticity, CIE 1931 xy.
    tone
        ``"gamma:G"`` or ``"bt1886"`` (or a :class:`ToneTarget`).
    output_bits
        Depth of the gamma table's output.

    Returns
    -------
    CalibrationScore
    """
    target = parse_tone(tone)
    white_xy = (float(white_xy[0]), float(white_xy[1]))
    XYZ = _grey_XYZ(display, curves, output_bits)  # (256, 3) greys, full field
    Lw, Lb = float(XYZ[-1, 1]), float(XYZ[0, 1])
    if not Lw > max(Lb, 0.0):
        raise ValueError(f"the calibrated white ({Lw:g} cd/m²) is not brighter than black")
    Lab = _Lab(XYZ, white_xy, Lw)
    white_Lab = np.array([100.0, 0.0, 0.0])
    white_dE = float(colour.delta_E(Lab[-1], white_Lab, method="CIE 2000"))
    V = np.arange(INPUT_CODES) / (INPUT_CODES - 1.0)
    Y_target = target.luminance(V, Lw, Lb)
    XYZ_target = np.asarray(
        colour.xyY_to_XYZ(
            np.column_stack([np.full_like(V, white_xy[0]), np.full_like(V, white_xy[1]), Y_target])
        ),
        dtype=np.float64,
    )
    tone_dE = np.asarray(
        colour.delta_E(Lab, _Lab(XYZ_target, white_xy, Lw), method="CIE 2000"), dtype=np.float64
    )
    bright = XYZ[:, 1] >= GREY_BALANCE_MIN_FRACTION * Lw
    chroma = np.hypot(Lab[bright, 1], Lab[bright, 2])
    xy = colour.XYZ_to_xy(XYZ[-1])
    return CalibrationScore(
        target_white_xy=white_xy,
        tone=target.name,
        white_xy=(float(xy[0]), float(xy[1])),
        white_cd_m2=Lw,
        black_cd_m2=Lb,
        white_delta_E=white_dE,
        grey_balance_mean=float(chroma.mean()),
        grey_balance_max=float(chroma.max()),
        tone_delta_E_mean=float(tone_dE.mean()),
        tone_delta_E_max=float(tone_dE.max()),
        tone_delta_E_max_code=int(np.argmax(tone_dE)),
        tone_delta_E_mean_above_1pc=float(tone_dE[bright].mean()),
        tone_delta_E_max_above_1pc=float(tone_dE[bright].max()),
        levels_kept=levels_kept(curves),
        grey_steps=INPUT_CODES,
        grey_steps_balanced=int(bright.sum()),
        tone_delta_E=tuple(float(x) for x in tone_dE),
    )


def score_cal_file(
    display: str | DisplayPreset | SimulatedDisplay,
    path: str | os.PathLike[str],
    white_xy: tuple[float, float] = D65_XY,
    tone: str | ToneTarget = "gamma:2.2",
    *,
    output_bits: int = 16,
) -> CalibrationScore:
    """Score an ArgyllCMS ``.cal`` (read with :func:`profiles.argyll.read_cal`); see above."""
    from profiles.argyll import read_cal

    cal = read_cal(path)
    expected = np.linspace(0.0, 1.0, len(cal.RGB_input))
    if not np.allclose(cal.RGB_input, expected, atol=1e-4):
        raise ValueError(f"{path}: RGB_I is not evenly spaced on [0, 1]")
    return score_calibration(display, cal.curves, white_xy, tone, output_bits=output_bits)
