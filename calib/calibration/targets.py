"""Calibration targets: the white, the luminance and the tone curve a calibration aims at.

Parsed from the ``calibrate`` options (``--white``, ``--luminance``, ``--tone``,
``--black-output``) and checked before anything is measured; :func:`tone_Y_cd_m2` gives
the target luminance of each grey once the display's black and white are known. The
definitions, with their formulas, are in ``docs/calibration.md``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from calib.errors import CalibError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Target",
    "ToneTarget",
    "WhiteTarget",
    "parse_luminance",
    "parse_target",
    "parse_tone",
    "parse_white",
    "tone_Y_cd_m2",
]

#: CIE 1931 chromaticities of the named whites (CIE 15:2004, as ArgyllCMS and colour use).
NAMED_WHITES = {"D65": (0.3127, 0.3290), "D50": (0.3457, 0.3585)}

_CCT_RANGE_K = (1667.0, 25000.0)


@dataclass(frozen=True)
class WhiteTarget:
    """The target white: ``xy`` chromaticity, or ``None`` for the display's native white."""

    xy: tuple[float, float] | None
    label: str

    @property
    def native(self) -> bool:
        """Whether the white is the display's own."""
        return self.xy is None


@dataclass(frozen=True)
class ToneTarget:
    """The target tone curve.

    ``kind`` is ``native``, ``gamma`` (the technical exponent ``value``), ``advertised``
    (the exponent that gives the ideal power ``value``'s output at 50 % input), ``srgb``,
    ``bt1886`` or ``lstar``.
    """

    kind: str
    value: float | None
    label: str


@dataclass(frozen=True)
class Target:
    """Everything a calibration aims at."""

    white: WhiteTarget
    luminance_cd_m2: float | None
    tone: ToneTarget
    black_output: float
    #: Share of the way from the native black's hue to the white's; AUTO_BLACK_HUE (−1):
    #: chosen from the measured black as dispcal's default ``-k`` does (auto_black_hue).
    black_hue: float = 0.0

    @property
    def calibrates(self) -> bool:
        """Whether there is anything to do (else: profile without curves)."""
        return not (
            self.white.native and self.tone.kind == "native" and self.luminance_cd_m2 is None
        )

    def describe(self) -> str:
        """Return one line naming the target, as the report prints it."""
        luminance = "native" if self.luminance_cd_m2 is None else f"{self.luminance_cd_m2:g} cd/m²"
        black = (
            ""
            if self.tone.kind in ("bt1886", "native")
            else f", black output {self.black_output:g}"
        )
        hue = (
            ", black hue auto"
            if self.black_hue == AUTO_BLACK_HUE
            else f", black hue {self.black_hue:g}"
            if self.black_hue > 0.0
            else ""
        )
        return (
            f"white {self.white.label}, luminance {luminance}, tone {self.tone.label}{black}{hue}"
        )


def parse_white(text: str) -> WhiteTarget:
    """Parse ``--white``: native, D65, D50, <CCT>K (daylight), <CCT>K:planckian or x,y.

    >>> parse_white("D65").xy
    (0.3127, 0.329)
    >>> [round(v, 4) for v in parse_white("6500K").xy]
    [0.3128, 0.3292]
    >>> parse_white("0.9,0.9")
    Traceback (most recent call last):
    calib.errors.CalibError: --white 0.9,0.9: x + y must be below 1 (a chromaticity)
    """
    word = text.strip()
    if word.lower() == "native":
        return WhiteTarget(None, "native")
    if word.upper() in NAMED_WHITES:
        return WhiteTarget(NAMED_WHITES[word.upper()], word.upper())
    match = re.fullmatch(r"(\d+(?:\.\d*)?)\s*K(?::(daylight|planckian))?", word, re.IGNORECASE)
    if match:
        return _cct_white(float(match.group(1)), (match.group(2) or "daylight").lower(), text)
    parts = word.split(",")
    if len(parts) == 2:
        try:
            x, y = (float(p) for p in parts)
        except ValueError:
            pass
        else:
            return WhiteTarget(_checked_xy(x, y, text), f"x,y {x:.4f},{y:.4f}")
    raise CalibError(
        f"--white {text}: not a white: give native, D65, D50, <CCT>K, <CCT>K:planckian or x,y"
    )


def _cct_white(cct_K: float, locus: str, text: str) -> WhiteTarget:
    import colour

    low, high = _CCT_RANGE_K
    if locus == "daylight":
        low = 4000.0  # the CIE daylight locus is defined from 4000 K
    if not low <= cct_K <= high:
        raise CalibError(f"--white {text}: {locus} CCT must be {low:g}..{high:g} K")
    if locus == "daylight":
        xy = colour.temperature.CCT_to_xy_CIE_D(cct_K)
    else:
        xy = colour.temperature.CCT_to_xy_Kang2002(cct_K)
    return WhiteTarget((float(xy[0]), float(xy[1])), f"{cct_K:g} K ({locus})")


def _checked_xy(x: float, y: float, text: str) -> tuple[float, float]:
    from calib.colorimetry import xy_outside_locus

    if not (math.isfinite(x) and math.isfinite(y)) or x <= 0.0 or y <= 0.0:
        raise CalibError(f"--white {text}: x and y must be positive numbers")
    if x + y >= 1.0:
        raise CalibError(f"--white {text}: x + y must be below 1 (a chromaticity)")
    if float(xy_outside_locus([x, y])) > 0.0:
        raise CalibError(f"--white {text}: outside the spectral locus (no light has it)")
    return (x, y)


def parse_luminance(text: str) -> float | None:
    """Parse ``--luminance``: ``native`` (None) or a white luminance in cd/m².

    >>> parse_luminance("native"), parse_luminance("120")
    (None, 120.0)
    """
    if text.strip().lower() == "native":
        return None
    try:
        value = float(text)
    except ValueError:
        raise CalibError(f"--luminance {text}: give native or a luminance in cd/m²") from None
    if not (math.isfinite(value) and 0.0 < value <= 100_000.0):
        raise CalibError(f"--luminance {text}: must be above 0 and at most 100000 cd/m²")
    return value


def parse_tone(text: str) -> ToneTarget:
    """Parse ``--tone``: native, gamma:G, gamma-advertised:G, srgb, bt1886 or lstar.

    >>> parse_tone("gamma:2.2")
    ToneTarget(kind='gamma', value=2.2, label='gamma 2.2')
    >>> parse_tone("gamma:0")
    Traceback (most recent call last):
    calib.errors.CalibError: --tone gamma:0: the exponent must be 0.5..5
    """
    word = text.strip().lower()
    fixed = {"native": "native", "srgb": "sRGB", "bt1886": "BT.1886", "lstar": "L*"}
    if word in fixed:
        return ToneTarget(word, None, fixed[word])
    kind, sep, value = word.partition(":")
    names = {
        "gamma": ("gamma", "gamma {}"),
        "gamma-advertised": ("advertised", "gamma {} (advertised)"),
    }
    if sep and kind in names:
        try:
            exponent = float(value)
        except ValueError:
            exponent = math.nan
        if not (math.isfinite(exponent) and 0.5 <= exponent <= 5.0):
            raise CalibError(f"--tone {text}: the exponent must be 0.5..5")
        name, label = names[kind]
        return ToneTarget(name, exponent, label.format(f"{exponent:g}"))
    raise CalibError(
        f"--tone {text}: not a tone curve: give native, gamma:G, gamma-advertised:G, srgb, "
        "bt1886 or lstar"
    )


#: ``Target.black_hue`` for ``--black-hue auto`` (dispcal's own marker for an automatic -k).
AUTO_BLACK_HUE = -1.0


def parse_black_hue(text: str) -> float:
    """Parse ``--black-hue``: a share 0..1, or ``auto`` (:data:`AUTO_BLACK_HUE`).

    >>> parse_black_hue("0.3"), parse_black_hue("auto")
    (0.3, -1.0)
    """
    if text.strip().lower() == "auto":
        return AUTO_BLACK_HUE
    try:
        value = float(text)
    except ValueError:
        raise CalibError(f"--black-hue {text}: give a share 0..1 or auto") from None
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise CalibError(f"--black-hue {text}: must be 0..1 or auto")
    return value


def auto_black_hue(black_cd_m2: float) -> float:
    """Return the black hue share dispcal's automatic ``-k`` picks for this black.

    ArgyllCMS 2.3 ``dispcal.c``: r = clip((Yk − 0.02) / (0.3 − 0.02), 0, 1) with Yk the
    measured black luminance in cd/m², K = 1 − √r: full correction for a black of
    0.02 cd/m² or less, none from 0.3 cd/m² up (its white is not taken into account).

    >>> auto_black_hue(0.01), round(auto_black_hue(0.2), 3), auto_black_hue(0.5)
    (1.0, 0.198, 0.0)
    """
    share = min(max((float(black_cd_m2) - 0.02) / (0.3 - 0.02), 0.0), 1.0)
    return 1.0 - math.sqrt(share)


def parse_target(
    white: str, luminance: str, tone: str, black_output: float, black_hue: float = 0.0
) -> Target:
    """Parse and check the target options together (before anything is measured)."""
    if not (math.isfinite(black_output) and 0.0 <= black_output <= 1.0):
        raise CalibError(f"--black-output {black_output:g}: must be 0..1")
    if not (math.isfinite(black_hue) and (0.0 <= black_hue <= 1.0 or black_hue == AUTO_BLACK_HUE)):
        raise CalibError(f"--black-hue {black_hue:g}: must be 0..1 or auto")
    parsed = parse_tone(tone)
    if parsed.kind == "bt1886":
        black_output = 0.0  # ITU-R BT.1886 puts all of the black offset on the input
    return Target(
        parse_white(white), parse_luminance(luminance), parsed, float(black_output), black_hue
    )


def _shape(kind: str, value: float | None, v: NDArray[np.float64]) -> NDArray[np.float64]:
    """The normalised curve C(v) on [0, 1] with C(0) = 0 and C(1) = 1."""
    import colour

    if kind in ("gamma", "advertised", "bt1886"):
        return np.power(v, 2.4 if value is None else value)
    if kind == "srgb":
        return np.asarray(colour.models.eotf_sRGB(v), dtype=np.float64)
    if kind == "lstar":
        return np.asarray(colour.colorimetry.luminance_CIE1976(100.0 * v) / 100.0, dtype=np.float64)
    raise ValueError(f"no shape for tone {kind!r}")


def _shape_inverse(kind: str, value: float | None, C: float) -> float:
    from scipy.optimize import brentq

    if C <= 0.0:
        return 0.0
    return float(brentq(lambda v: float(_shape(kind, value, np.array([v]))[0]) - C, 0.0, 1.0))


def _with_black(
    kind: str,
    value: float | None,
    v: NDArray[np.float64],
    white_cd_m2: float,
    black_cd_m2: float,
    f: float,
) -> NDArray[np.float64]:
    """Y(v) = Lo + (Lw − Lo)·C(b + (1 − b)·v), Lo = f·Lb, C(b) = (Lb − Lo)/(Lw − Lo)."""
    output_cd_m2 = f * black_cd_m2
    span = white_cd_m2 - output_cd_m2
    b = _shape_inverse(kind, value, (black_cd_m2 - output_cd_m2) / span)
    return output_cd_m2 + span * _shape(kind, value, b + (1.0 - b) * v)


def tone_Y_cd_m2(
    tone: ToneTarget,
    v: ArrayLike,
    *,
    white_cd_m2: float,
    black_cd_m2: float,
    black_output: float,
    native_Y_cd_m2: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Return the target luminance of the grey at input ``v`` (…), cd/m².

    ``native_Y_cd_m2`` is the display's own grey luminance at ``v`` (for ``native``).
    Every curve starts at the black (``Y(0) = black_cd_m2``) and ends at the white.

    >>> tone = parse_tone("gamma:2.2")
    >>> y = tone_Y_cd_m2(tone, [0, 0.5, 1], white_cd_m2=100, black_cd_m2=0.5, black_output=1)
    >>> [round(float(t), 3) for t in y]
    [0.5, 22.155, 100.0]
    """
    v = np.clip(np.asarray(v, dtype=np.float64), 0.0, 1.0)
    if not white_cd_m2 > black_cd_m2 >= 0.0:
        raise CalibError(f"the white ({white_cd_m2:g} cd/m²) must be brighter than the black")
    if tone.kind == "native":
        if native_Y_cd_m2 is None:
            raise ValueError("the native tone needs the display's own grey luminances")
        native = np.asarray(native_Y_cd_m2, dtype=np.float64)
        low, high = float(native.min()), float(native.max())
        return black_cd_m2 + (white_cd_m2 - black_cd_m2) * (native - low) / (high - low)
    if tone.kind == "advertised":
        exponent = _advertised_exponent(tone.value or 2.2, white_cd_m2, black_cd_m2, black_output)
        return _with_black("gamma", exponent, v, white_cd_m2, black_cd_m2, black_output)
    f = 0.0 if tone.kind == "bt1886" else black_output
    return _with_black(tone.kind, tone.value, v, white_cd_m2, black_cd_m2, f)


def _advertised_exponent(gamma: float, white_cd_m2: float, black_cd_m2: float, f: float) -> float:
    """The technical exponent whose curve gives Lw·0.5^gamma at 50 % input (``dispcal -g``)."""
    from scipy.optimize import brentq

    goal = 0.5**gamma * white_cd_m2
    half = np.array([0.5])

    def miss(exponent: float) -> float:
        return float(_with_black("gamma", exponent, half, white_cd_m2, black_cd_m2, f)[0]) - goal

    try:
        return float(brentq(miss, 0.05, 20.0))
    except ValueError:
        raise CalibError(
            f"gamma {gamma:g} (advertised) cannot be met with this black "
            f"({black_cd_m2:.3g} of {white_cd_m2:.4g} cd/m²): give --tone gamma:{gamma:g}"
        ) from None
