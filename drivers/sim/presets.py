"""Parameters of the simulated displays (primaries, tone, black, crosstalk, ABL, response)
and of the simulated colorimeter's noise (:class:`MeterNoise`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = [
    "ARGYLL_FAKE_NOISE_CD_M2",
    "ARGYLL_FAKE_WHITE_CD_M2",
    "DISPLAY_PRESETS",
    "METER_NOISE_NAMES",
    "TONE_CURVES",
    "DisplayPreset",
    "MeterNoise",
    "parse_meter_noise",
    "with_white_luminance",
]

TONE_CURVES: tuple[str, ...] = ("gog", "bt1886")
"""Valid :attr:`DisplayPreset.tone_curve` values."""

_NO_CROSSTALK = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class DisplayPreset:
    """Physics of one simulated display (the simulator's own model, never a fitted one).

    The code value pipeline of :class:`drivers.sim.display.SimulatedDisplay` is: quantise to
    the bit depth, toe, per-channel tone curve to a linear drive in [0, 1], channel
    interaction (crosstalk), optional white sub-pixel, primaries matrix, ABL scaling, plus a
    constant black leak.

    Attributes
    ----------
    name
        Short key, e.g. ``"ips"``.
    description
        One line for people.
    primaries_xy
        CIE 1931 xy chromaticities of the R, G, B (sub-pixel) primaries.
    white_xy
        xy chromaticity of the full-drive white (of the white sub-pixel when there is one).
    white_luminance_cd_m2
        Luminance of full-drive white without the black leak and without ABL, cd/m².
    tone_curve
        ``"gog"`` (gain-offset-gamma: drive = max(gain·V + offset, 0)^gamma with
        gain = 1 − offset) or ``"bt1886"`` (ITU-R BT.1886 Annex 1 EOTF shape per channel,
        with its black ``bt1886_black_cd_m2``).
    gamma
        Per-channel exponents (R, G, B).
    offset
        Per-channel GOG offsets, normalised code value (``"gog"`` only).
    bt1886_black_cd_m2
        Black luminance Lb of the BT.1886 curve, cd/m² (``"bt1886"`` only).
    black_xy
        xy chromaticity of the constant black leak.
    black_luminance_cd_m2
        Luminance of the constant black leak added to every colour, cd/m².
    toe_code
        Normalised code value below which codes are crushed to zero drive:
        V' = max(V − toe, 0) / (1 − toe).
    crosstalk
        3×3 interaction coefficients K (zero diagonal); the effective linear drive is
        d'_i = d_i · (1 − Σ_j K_ij d_j), clipped to ≥ 0 (non-additive when non-zero).
    white_subpixel
        Whether a white sub-pixel carries the common part min(d_R, d_G, d_B) of the drives
        (WOLED); R, G, B then carry only the remainder.
    rgb_white_fraction
        Luminance of R + G + B at full drive relative to ``white_luminance_cd_m2`` (1 for an
        additive display; < 1 with a white sub-pixel).
    abl_knee_load
        Load (mean linear drive × window area fraction, background included) above which
        the automatic brightness limiter scales the output down.
    abl_full_load_reduction
        Fractional reduction of the output at load 1 (full-field white); linear in the load
        between the knee and 1.
    rise_time_constant_s, fall_time_constant_s
        Exponential response time constants of the panel when getting brighter / darker, s.
    """

    name: str
    description: str
    primaries_xy: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    white_xy: tuple[float, float]
    white_luminance_cd_m2: float
    tone_curve: str = "gog"
    gamma: tuple[float, float, float] = (2.2, 2.2, 2.2)
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bt1886_black_cd_m2: float = 0.0
    black_xy: tuple[float, float] = (0.3127, 0.3290)
    black_luminance_cd_m2: float = 0.0
    toe_code: float = 0.0
    crosstalk: tuple[
        tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]
    ] = _NO_CROSSTALK
    white_subpixel: bool = False
    rgb_white_fraction: float = 1.0
    abl_knee_load: float = 1.0
    abl_full_load_reduction: float = 0.0
    rise_time_constant_s: float = 0.020
    fall_time_constant_s: float = 0.030

    def __post_init__(self) -> None:
        if self.tone_curve not in TONE_CURVES:
            raise ValueError(
                f"unknown tone_curve {self.tone_curve!r}; valid: {', '.join(TONE_CURVES)}"
            )
        if self.white_luminance_cd_m2 <= 0:
            raise ValueError(f"white_luminance_cd_m2 must be > 0, got {self.white_luminance_cd_m2}")
        if not 0.0 <= self.toe_code < 1.0:
            raise ValueError(f"toe_code must be in [0, 1), got {self.toe_code}")
        if not 0.0 < self.abl_knee_load <= 1.0:
            raise ValueError(f"abl_knee_load must be in (0, 1], got {self.abl_knee_load}")
        if not 0.0 <= self.abl_full_load_reduction < 1.0:
            raise ValueError(
                f"abl_full_load_reduction must be in [0, 1), got {self.abl_full_load_reduction}"
            )
        if min(self.rise_time_constant_s, self.fall_time_constant_s) < 0:
            raise ValueError("response time constants must be >= 0")
        if self.tone_curve == "bt1886" and not (
            0.0 <= self.bt1886_black_cd_m2 < self.white_luminance_cd_m2
        ):
            raise ValueError("bt1886_black_cd_m2 must be in [0, white_luminance_cd_m2)")


#: White of a 6600 K daylight illuminant (CIE D series), a little bluer than D65.
_WHITE_6600K_XY = (0.3111, 0.3275)
_D65_XY = (0.3127, 0.3290)

DISPLAY_PRESETS: dict[str, DisplayPreset] = {
    "ips": DisplayPreset(
        name="ips",
        description="additive IPS LCD, sRGB-like primaries, 6600 K, GOG tone, bluish black",
        primaries_xy=((0.645, 0.335), (0.305, 0.595), (0.153, 0.062)),
        white_xy=_WHITE_6600K_XY,
        white_luminance_cd_m2=160.0,
        tone_curve="gog",
        gamma=(2.15, 2.22, 2.30),
        black_xy=(0.255, 0.235),
        black_luminance_cd_m2=0.20,
        rise_time_constant_s=0.020,
        fall_time_constant_s=0.030,
    ),
    "wide": DisplayPreset(
        name="wide",
        description="additive wide-gamut LCD, P3-like primaries, D65, BT.1886 tone (2.4)",
        primaries_xy=((0.678, 0.321), (0.267, 0.686), (0.151, 0.058)),
        white_xy=_D65_XY,
        white_luminance_cd_m2=200.0,
        tone_curve="bt1886",
        gamma=(2.4, 2.4, 2.4),
        bt1886_black_cd_m2=0.05,
        rise_time_constant_s=0.015,
        fall_time_constant_s=0.025,
    ),
    "woled": DisplayPreset(
        name="woled",
        description="WOLED: RGB + white sub-pixel, ABL (-20 % at full-field white), black ~0",
        primaries_xy=((0.675, 0.318), (0.290, 0.655), (0.140, 0.058)),
        white_xy=_D65_XY,
        white_luminance_cd_m2=250.0,
        tone_curve="gog",
        gamma=(2.2, 2.2, 2.2),
        black_xy=_D65_XY,
        black_luminance_cd_m2=0.0005,
        white_subpixel=True,
        rgb_white_fraction=0.55,
        abl_knee_load=0.25,
        abl_full_load_reduction=0.20,
        rise_time_constant_s=0.001,
        fall_time_constant_s=0.001,
    ),
    "crosstalk": DisplayPreset(
        name="crosstalk",
        description="LCD with channel interaction (non-additive) and a crushed toe near black",
        primaries_xy=((0.640, 0.332), (0.310, 0.590), (0.152, 0.065)),
        white_xy=_D65_XY,
        white_luminance_cd_m2=120.0,
        tone_curve="gog",
        gamma=(2.2, 2.2, 2.2),
        black_xy=(0.265, 0.250),
        black_luminance_cd_m2=0.15,
        toe_code=0.035,
        crosstalk=((0.0, 0.06, 0.0), (0.02, 0.0, 0.03), (0.0, 0.04, 0.0)),
        rise_time_constant_s=0.020,
        fall_time_constant_s=0.030,
    ),
}
"""Built-in simulated displays, by :attr:`DisplayPreset.name`."""


#: ArgyllCMS's fake display (``dispcal -dfake``, dispsup.c ``disprd_fake_read_lu``) scales
#: its profile's white to this luminance, cd/m² ...
ARGYLL_FAKE_WHITE_CD_M2 = 120.4
#: ... and adds uniform noise of these half-widths to X, Y, Z, cd/m² (``2·FAKE_NOISE``,
#: ``FAKE_NOISE``, ``4·FAKE_NOISE`` with ``FAKE_NOISE`` 0.01), nothing proportional.
ARGYLL_FAKE_NOISE_CD_M2 = (0.02, 0.01, 0.04)

#: The named meter noise models of :func:`parse_meter_noise`.
METER_NOISE_NAMES = ("default", "argyll-fake", "none")


@dataclass(frozen=True)
class MeterNoise:
    """The simulated colorimeter's noise, independent of the display it reads.

    Attributes
    ----------
    fraction
        Standard deviation of the proportional Gaussian noise, fraction of each component.
    floor_cd_m2
        Standard deviation of the additive Gaussian noise at the shortest integration, cd/m².
    uniform_of_white
        Half-widths of additive uniform noise on X, Y, Z as fractions of the display's white
        luminance (``argyll-fake``: ArgyllCMS's ±0.02, ±0.01, ±0.04 cd/m² at 120.4 cd/m²).
    """

    fraction: float = 0.002
    floor_cd_m2: float = 0.003
    uniform_of_white: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def colorimeter_kwargs(self, white_Y_cd_m2: float) -> dict[str, Any]:
        """Return the :class:`SimulatedColorimeter` noise arguments on a display of this white.

        >>> MeterNoise(0.0, 0.0, (1e-4, 0.0, 0.0)).colorimeter_kwargs(200.0)["uniform_noise_cd_m2"]
        (0.02, 0.0, 0.0)
        """
        return {
            "noise_fraction": self.fraction,
            "noise_floor_cd_m2": self.floor_cd_m2,
            "uniform_noise_cd_m2": tuple(u * float(white_Y_cd_m2) for u in self.uniform_of_white),
        }


def parse_meter_noise(text: str) -> MeterNoise:
    """Return the meter noise ``text`` names: a model name or ``FRACTION[,FLOOR_CD_M2]``.

    ``default`` is 0.2 % proportional Gaussian noise plus a 0.003 cd/m² floor; ``argyll-fake``
    ArgyllCMS's fake display's uniform absolute noise scaled to the simulated white (no
    Gaussian noise); ``none`` no noise at all; ``0.0005,0.001`` Gaussian noise of that
    fraction and floor (the floor 0.003 cd/m² when left out).

    >>> parse_meter_noise("0.001")
    MeterNoise(fraction=0.001, floor_cd_m2=0.003, uniform_of_white=(0.0, 0.0, 0.0))
    >>> parse_meter_noise("argyll-fake").uniform_of_white[1] * 120.4
    0.01
    >>> parse_meter_noise("loud")
    Traceback (most recent call last):
    ValueError: meter noise 'loud': give default, argyll-fake, none or FRACTION[,FLOOR_CD_M2]
    """
    name = text.strip().lower()
    if name == "default":
        return MeterNoise()
    if name == "none":
        return MeterNoise(0.0, 0.0)
    if name == "argyll-fake":
        u = tuple(n / ARGYLL_FAKE_WHITE_CD_M2 for n in ARGYLL_FAKE_NOISE_CD_M2)
        return MeterNoise(0.0, 0.0, (u[0], u[1], u[2]))
    parts = name.split(",")
    try:
        if len(parts) > 2:
            raise ValueError
        values = [float(part) for part in parts]
    except ValueError:
        raise ValueError(
            f"meter noise {text!r}: give {', '.join(METER_NOISE_NAMES[:-1])}, "
            f"{METER_NOISE_NAMES[-1]} or FRACTION[,FLOOR_CD_M2]"
        ) from None
    if not all(math.isfinite(v) and v >= 0.0 for v in values) or values[0] >= 1.0:
        raise ValueError(
            f"meter noise {text!r}: the fraction must be in [0, 1) and the floor finite "
            "and >= 0 (cd/m²)"
        )
    return MeterNoise(values[0], values[1] if len(values) == 2 else MeterNoise.floor_cd_m2)


def with_white_luminance(preset: str | DisplayPreset, white_cd_m2: float) -> DisplayPreset:
    """Return ``preset`` with its light output scaled so full-field white reads ``white_cd_m2``.

    Every luminance of the preset (the white sub-pixel or primaries, the black leak, the
    BT.1886 black) scales by the same factor, so the display's shape, chromaticities and
    contrast are unchanged: the same panel with its backlight turned up or down, as
    ArgyllCMS's fake display scales its profile to 120.4 cd/m².

    >>> round(with_white_luminance("ips", 120.4).white_luminance_cd_m2, 2)
    120.25
    """
    import dataclasses

    from drivers.sim.display import SimulatedDisplay

    if isinstance(preset, str) and preset not in DISPLAY_PRESETS:
        raise ValueError(f"unknown display preset {preset!r}; valid: {', '.join(DISPLAY_PRESETS)}")
    base = DISPLAY_PRESETS[preset] if isinstance(preset, str) else preset
    if not (math.isfinite(white_cd_m2) and white_cd_m2 > 0.0):
        raise ValueError(f"the white luminance must be finite and > 0 cd/m², got {white_cd_m2}")
    white_Y_cd_m2 = float(SimulatedDisplay(base).XYZ_cd_m2((1.0, 1.0, 1.0))[1])
    factor = float(white_cd_m2) / white_Y_cd_m2
    return dataclasses.replace(
        base,
        white_luminance_cd_m2=base.white_luminance_cd_m2 * factor,
        black_luminance_cd_m2=base.black_luminance_cd_m2 * factor,
        bt1886_black_cd_m2=base.bt1886_black_cd_m2 * factor,
    )
