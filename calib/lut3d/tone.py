"""Tone curves of a video 3-D LUT: source code values to relative linear light.

Each curve turns a full-range code value V (0..1) of one channel into linear light
relative to the display white (Y = 1), using what the profile says of the display: its
black (the profile's prediction for RGB 0, relative Y) and, for ``pq``, its white
luminance (``lumi``). The curve applies to each channel (as a display applies its EOTF).

* ``bt1886``: ITU-R BT.1886 Annex 1 with the display's black, L = a·max(V + b, 0)^2.4,
  a and b such that L(0) is the black and L(1) the white (the black offset is all on
  the input, as BT.1886 defines it); ``bt1886:G`` with another exponent.
* ``gamma:G``: a pure power V^G with the display's black added on the output,
  L = Lb + (1 − Lb)·V^G (DisplayCAL's "black output offset 100 %").
* ``srgb``: the IEC 61966-2-1 curve with the black added on the output, as ``gamma``.
* ``pq``, ``pq:clip``, ``pq:rolloff``: SMPTE ST 2084 absolute luminance over the
  display's white luminance; what lies above the display's peak is clipped to it, or
  (``rolloff``) brought under it by the ITU-R BT.2390 EETF (a Hermite knee from 1.5·peak
  − 0.5 in PQ, the display's black lifted in by its (1 − E)^4 term).
* ``native``: the display's own grey response: a grey V is shown with the luminance
  the display gives to RGB (V, V, V) (the tone passes through).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError

__all__ = [
    "TONE_HELP",
    "DisplayTone",
    "Tone",
    "decode",
    "eotf_ST2084",
    "eotf_inverse_ST2084",
    "eotf_sRGB",
    "parse_lut_tone",
]

TONE_HELP = "bt1886, bt1886:G, gamma:G, srgb, pq, pq:clip, pq:rolloff or native"


@dataclass(frozen=True)
class Tone:
    """A parsed ``--tone``: its kind, its parameter, and how reports name it."""

    kind: str
    value: float | None
    label: str


@dataclass(frozen=True, eq=False)
class DisplayTone:
    """What the tone curves need of the display.

    Attributes
    ----------
    black_Y
        The display black, Y relative to the white (0 ≤ black_Y < 1).
    white_cd_m2
        The white luminance, cd/m² (``pq`` only), or None when the profile has no ``lumi``.
    grey_Y
        The display's grey luminance (relative, black included) at a code value (for
        ``native``).
    """

    black_Y: float
    white_cd_m2: float | None
    grey_Y: Callable[[NDArray[np.float64]], NDArray[np.float64]]


def parse_lut_tone(text: str) -> Tone:
    """Parse ``--tone`` of ``calib lut3d``.

    >>> parse_lut_tone("gamma:2.2")
    Tone(kind='gamma', value=2.2, label='gamma 2.2')
    >>> parse_lut_tone("pq").kind
    'pq-clip'
    >>> parse_lut_tone("hlg")
    Traceback (most recent call last):
    calib.errors.CalibError: --tone hlg: not a tone curve: give bt1886, bt1886:G, gamma:G, \
srgb, pq, pq:clip, pq:rolloff or native
    """
    word = text.strip().lower()
    fixed = {
        "bt1886": Tone("bt1886", 2.4, "BT.1886"),
        "srgb": Tone("srgb", None, "sRGB"),
        "pq": Tone("pq-clip", None, "PQ (ST 2084), clipped at the peak"),
        "pq:clip": Tone("pq-clip", None, "PQ (ST 2084), clipped at the peak"),
        "pq:rolloff": Tone("pq-rolloff", None, "PQ (ST 2084), BT.2390 roll-off"),
        "native": Tone("native", None, "native"),
    }
    if word in fixed:
        return fixed[word]
    kind, sep, value = word.partition(":")
    if sep and kind in ("gamma", "bt1886"):
        from calib.calibration.targets import parse_tone

        try:  # the exponent as calib calibrate's --tone gamma:G checks it
            exponent = parse_tone(f"gamma:{value}").value or math.nan
        except CalibError:
            raise CalibError(f"--tone {text}: the exponent must be 0.5..5") from None
        label = f"gamma {exponent:g}" if kind == "gamma" else f"BT.1886 ({exponent:g})"
        return Tone(kind, exponent, label)
    raise CalibError(f"--tone {text}: not a tone curve: give {TONE_HELP}")


def _bt1886(V: NDArray[np.float64], gamma: float, black_Y: float) -> NDArray[np.float64]:
    """ITU-R BT.1886 with Lw = 1 and Lb = black_Y: L = a·max(V + b, 0)^γ."""
    root_white, root_black = 1.0, black_Y ** (1.0 / gamma)
    a = (root_white - root_black) ** gamma
    b = root_black / (root_white - root_black)
    return a * np.maximum(V + b, 0.0) ** gamma


#: SMPTE ST 2084 constants (m1, m2, c1, c2, c3).
_PQ_M1, _PQ_M2 = 2610.0 / 16384.0, 2523.0 / 4096.0 * 128.0
_PQ_C1, _PQ_C2, _PQ_C3 = 3424.0 / 4096.0, 2413.0 / 4096.0 * 32.0, 2392.0 / 4096.0 * 32.0

#: ST 2084's peak, cd/m².
_PQ_PEAK_CD_M2 = 10000.0


def eotf_ST2084(E: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Return the luminance, cd/m², of PQ code values ``E`` (0..1): SMPTE ST 2084's EOTF.

    >>> eotf_ST2084(np.array([0.0, 0.508, 1.0])).round(1).tolist()
    [0.0, 99.9, 10000.0]
    """
    power = np.clip(np.asarray(E, dtype=np.float64), 0.0, 1.0) ** (1.0 / _PQ_M2)
    linear = np.maximum(power - _PQ_C1, 0.0) / (_PQ_C2 - _PQ_C3 * power)
    return np.asarray(_PQ_PEAK_CD_M2 * linear ** (1.0 / _PQ_M1), dtype=np.float64)


def eotf_inverse_ST2084(L_cd_m2: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Return the PQ code value of luminance ``L_cd_m2``: ST 2084's inverse EOTF."""
    Y = (np.maximum(np.asarray(L_cd_m2, dtype=np.float64), 0.0) / _PQ_PEAK_CD_M2) ** _PQ_M1
    return np.asarray(((_PQ_C1 + _PQ_C2 * Y) / (1.0 + _PQ_C3 * Y)) ** _PQ_M2, dtype=np.float64)


def eotf_sRGB(V: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the linear light of sRGB code values (IEC 61966-2-1's decoding)."""
    return np.where(V <= 0.04045, V / 12.92, ((V + 0.055) / 1.055) ** 2.4)


def _pq_rolloff(
    V: NDArray[np.float64], white_cd_m2: float, black_cd_m2: float
) -> NDArray[np.float64]:
    """ITU-R BT.2390 EETF (source range 0..10000 cd/m²) to the display's black..white, cd/m²."""

    def pq(L: float) -> float:
        return float(eotf_inverse_ST2084(L))

    max_lum, min_lum = pq(white_cd_m2), pq(black_cd_m2)
    knee = 1.5 * max_lum - 0.5
    E = np.clip(V, 0.0, 1.0)
    if knee > 0.0:
        T = np.clip((E - knee) / (1.0 - knee), 0.0, 1.0)
        spline = (
            (2 * T**3 - 3 * T**2 + 1) * knee
            + (T**3 - 2 * T**2 + T) * (1.0 - knee)
            + (-2 * T**3 + 3 * T**2) * max_lum
        )
        E = np.where(E > knee, spline, E)
    else:  # a display this dim: BT.2390 has no knee below 0; scale in PQ
        E = E * max_lum
    E = E + min_lum * np.clip(1.0 - E / max_lum, 0.0, 1.0) ** 4  # zero at the peak
    return eotf_ST2084(E)


def _pq(tone: Tone, V: NDArray[np.float64], display: DisplayTone) -> NDArray[np.float64]:
    if display.white_cd_m2 is None:
        raise CalibError(
            "--tone pq needs the display's white luminance, and the profile has no lumi tag"
        )
    white = display.white_cd_m2
    if tone.kind == "pq-rolloff":
        L_cd_m2 = _pq_rolloff(V, white, display.black_Y * white)
    else:
        L_cd_m2 = np.minimum(eotf_ST2084(V), white)
    return L_cd_m2 / white


def decode(tone: Tone, V: NDArray[np.float64], display: DisplayTone) -> NDArray[np.float64]:
    """Return the linear light (relative, display white Y = 1) of code values ``V`` (...).

    >>> flat = DisplayTone(0.001, 100.0, lambda v: v)
    >>> decode(parse_lut_tone("bt1886"), np.array([0.0, 1.0]), flat).round(6).tolist()
    [0.001, 1.0]
    >>> decode(parse_lut_tone("pq"), np.array([0.508, 0.9]), flat).round(3).tolist()
    [0.999, 1.0]
    """
    V = np.clip(np.asarray(V, dtype=np.float64), 0.0, 1.0)
    black = display.black_Y
    if tone.kind == "bt1886":
        return _bt1886(V, tone.value or 2.4, black)
    if tone.kind == "gamma":
        return black + (1.0 - black) * V ** (tone.value or 2.2)
    if tone.kind == "srgb":
        return black + (1.0 - black) * eotf_sRGB(V)
    if tone.kind in ("pq-clip", "pq-rolloff"):
        return _pq(tone, V, display)
    if tone.kind == "native":
        return display.grey_Y(V)
    raise CalibError(f"--tone {tone.kind}: not a tone curve: give {TONE_HELP}")
