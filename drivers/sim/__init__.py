"""Simulated display, colorimeter and pattern generator with known physics.

The colorimeter reads what the display emits and the generator sets what it shows, so a
measure, fit, calibrate and verify loop runs against a known answer with an injected clock.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from drivers.base import Clock, resolve
from drivers.sim.presets import (
    DISPLAY_PRESETS,
    TONE_CURVES,
    DisplayPreset,
    MeterNoise,
    parse_meter_noise,
)

if TYPE_CHECKING:
    from drivers.sim.colorimeter import SimulatedColorimeter
    from drivers.sim.display import SimulatedDisplay
    from drivers.sim.generator import SimulatedPatternGenerator
    from drivers.sim.patch import (
        CodeValueClippedWarning,
        ShownPatch,
        as_code_values,
        quantise_code_values,
    )

__all__ = [
    "DISPLAY_PRESETS",
    "TONE_CURVES",
    "CodeValueClippedWarning",
    "DisplayPreset",
    "MeterNoise",
    "ShownPatch",
    "SimulatedColorimeter",
    "SimulatedDisplay",
    "SimulatedPatternGenerator",
    "as_code_values",
    "make_simulation",
    "parse_meter_noise",
    "quantise_code_values",
]

#: Names imported on first use: the presets (:data:`DISPLAY_PRESETS`) import no numpy.
_LAZY = {
    "CodeValueClippedWarning": "drivers.sim.patch:CodeValueClippedWarning",
    "ShownPatch": "drivers.sim.patch:ShownPatch",
    "SimulatedColorimeter": "drivers.sim.colorimeter:SimulatedColorimeter",
    "SimulatedDisplay": "drivers.sim.display:SimulatedDisplay",
    "SimulatedPatternGenerator": "drivers.sim.generator:SimulatedPatternGenerator",
    "as_code_values": "drivers.sim.patch:as_code_values",
    "quantise_code_values": "drivers.sim.patch:quantise_code_values",
}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return resolve(_LAZY[name])


def make_simulation(
    preset: str | DisplayPreset = "ips",
    *,
    seed: int = 0,
    bit_depth: int = 8,
    video_lut_bits: int = 16,
    clock: Clock | None = None,
    meter_noise: str | MeterNoise | None = None,
    white_cd_m2: float | None = None,
    colorimeter_kwargs: Mapping[str, Any] | None = None,
    **display_kwargs: Any,
) -> tuple[SimulatedDisplay, SimulatedColorimeter, SimulatedPatternGenerator]:
    """Build a fresh simulated display with a colorimeter and a pattern generator on it.

    Parameters
    ----------
    preset
        A key of :data:`DISPLAY_PRESETS` or a :class:`DisplayPreset`.
    seed
        Seed of the colorimeter's noise.
    bit_depth
        Panel bit depth.
    video_lut_bits
        Output depth of the display's video LUT (the generator's ``load_video_lut``).
    clock
        Shared clock; defaults to a new :class:`SimulatedClock` starting at 0 s.
    meter_noise
        The colorimeter's noise: a :class:`~drivers.sim.presets.MeterNoise` or its text
        (:func:`~drivers.sim.presets.parse_meter_noise`: ``default``, ``argyll-fake``,
        ``none``, ``FRACTION[,FLOOR_CD_M2]``), scaled to this display's white where it is
        relative to it; ``None`` leaves the colorimeter's defaults.
    white_cd_m2
        The display's full-field white, cd/m² (:func:`~drivers.sim.presets.with_white_luminance`).
    colorimeter_kwargs
        Further keyword arguments of :class:`SimulatedColorimeter` (noise, integration);
        they win over ``meter_noise``.
    **display_kwargs
        Further keyword arguments of :class:`SimulatedDisplay` (``pipeline_delay_s``,
        ``response_time_s``, ``initial_RGB``).

    Returns
    -------
    tuple
        ``(display, colorimeter, generator)`` sharing one clock.

    Examples
    --------
    >>> display, meter, generator = make_simulation("ips", seed=1)
    >>> generator.show((1.0, 1.0, 1.0))
    >>> display.clock.sleep(display.settle_time_s())
    >>> reading = meter.measure()
    >>> round(float(reading.XYZ_cd_m2[1] / display.XYZ_cd_m2((1.0, 1.0, 1.0))[1]), 2)
    1.0
    >>> reading.integration_time_s
    0.2
    """
    from drivers.clock import SimulatedClock
    from drivers.sim.colorimeter import SimulatedColorimeter
    from drivers.sim.display import SimulatedDisplay
    from drivers.sim.generator import SimulatedPatternGenerator
    from drivers.sim.presets import with_white_luminance

    if white_cd_m2 is not None:
        preset = with_white_luminance(preset, white_cd_m2)
    shared_clock: Clock = clock if clock is not None else SimulatedClock()
    display = SimulatedDisplay(
        preset,
        bit_depth=bit_depth,
        video_lut_bits=video_lut_bits,
        clock=shared_clock,
        **display_kwargs,
    )
    meter_kwargs: dict[str, Any] = {}
    if meter_noise is not None:
        noise = parse_meter_noise(meter_noise) if isinstance(meter_noise, str) else meter_noise
        white_Y_cd_m2 = float(display.XYZ_cd_m2((1.0, 1.0, 1.0), through_video_lut=False)[1])
        meter_kwargs = noise.colorimeter_kwargs(white_Y_cd_m2)
    meter_kwargs.update(colorimeter_kwargs or {})
    colorimeter = SimulatedColorimeter(display, seed=seed, clock=shared_clock, **meter_kwargs)
    return display, colorimeter, SimulatedPatternGenerator(display)
