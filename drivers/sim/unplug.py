"""Fault injection for whole runs: a meter that stops after N readings, or glitches.

Used by tests and demos of ``calib calibrate --resume``: ``unplug`` raises
:class:`drivers.base.InstrumentTimeout` as a meter pulled out of its port
would; ``interrupt`` raises :class:`KeyboardInterrupt` as Ctrl-C would; ``kill`` ends
the process with SIGKILL, as ``kill -9`` or a power cut would (nothing is cleaned up).
:class:`GlitchAt` returns a wrong reading now and then (a flash, a bump of the
meter), which the adaptive run's reading check must catch and re-read.
"""

from __future__ import annotations

import os
import signal

from drivers.base import Colorimeter, InstrumentTimeout, Reading

__all__ = ["STOP_KINDS", "GlitchAt", "StopAfter"]

#: How :class:`StopAfter` stops: a meter pulled out, Ctrl-C, or the process killed.
STOP_KINDS = ("unplug", "interrupt", "kill")


class StopAfter:
    """Wrap a meter so that reading number ``count + 1`` fails."""

    def __init__(self, meter: Colorimeter, count: int, kind: str = "unplug") -> None:
        if kind not in STOP_KINDS:
            raise ValueError(f"unknown stop kind {kind!r}: {', '.join(STOP_KINDS)}")
        self._meter = meter
        self._left = int(count)
        self._kind = kind

    @property
    def identity(self) -> str:
        return self._meter.identity

    def measure(self) -> Reading:
        if self._left <= 0:
            if self._kind == "interrupt":
                raise KeyboardInterrupt
            if self._kind == "kill":
                os.kill(os.getpid(), signal.SIGKILL)
            raise InstrumentTimeout(
                f"no reply from {self._meter.identity} (simulated unplug after the last reading)"
            )
        self._left -= 1
        return self._meter.measure()

    def close(self) -> None:
        self._meter.close()


class GlitchAt:
    """Wrap a meter so that the readings numbered in ``factors`` (1-based) come out scaled.

    Parameters
    ----------
    meter
        The meter to wrap.
    factors
        Reading number → factor on X, Y and Z of that reading.
    """

    def __init__(self, meter: Colorimeter, factors: dict[int, float]) -> None:
        self._meter = meter
        self._factors = dict(factors)
        self.count = 0

    @property
    def identity(self) -> str:
        return self._meter.identity

    def measure(self) -> Reading:
        reading = self._meter.measure()
        self.count += 1
        factor = self._factors.get(self.count)
        if factor is None:
            return reading
        X, Y, Z = reading.XYZ_cd_m2
        return Reading(
            (factor * X, factor * Y, factor * Z),
            reading.timestamp_s,
            reading.integration_time_s,
            reading.instrument,
            reading.warnings,
        )

    def close(self) -> None:
        self._meter.close()
