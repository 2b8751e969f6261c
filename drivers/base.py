"""Contracts every meter and pattern generator meets, and the driver error tree."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from types import TracebackType
from typing import Protocol, Self, runtime_checkable

__all__ = [
    "Closing",
    "Clock",
    "Colorimeter",
    "DriverError",
    "InstrumentError",
    "InstrumentTimeout",
    "PatternGenerator",
    "ProtocolError",
    "Reading",
]


@dataclass(frozen=True)
class Reading:
    """One reading of a meter.

    Attributes
    ----------
    XYZ_cd_m2
        Absolute tristimulus values, cd/m² (Y is the luminance).
    timestamp_s
        Clock time (``Clock.monotonic``) when the reading completed, s.
    integration_time_s
        Integration (exposure) time the instrument used, s.
    instrument
        Identity of the instrument (model, serial, firmware where known).
    warnings
        Anything the instrument flagged (over-range, low light, averaging).
    """

    XYZ_cd_m2: tuple[float, float, float]
    timestamp_s: float
    integration_time_s: float
    instrument: str
    warnings: tuple[str, ...] = field(default_factory=tuple)


class Closing:
    """``with`` support for a device or link: entering gives it, leaving closes it.

    For classes with a ``close()`` method; ``with open_colorimeter(...) as meter:``.
    Servers override ``__enter__`` to start first.
    """

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()  # type: ignore[attr-defined]


@runtime_checkable
class Clock(Protocol):
    """Time source; injected everywhere so tests never sleep."""

    def monotonic(self) -> float:
        """Return the current time, s."""
        ...

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` (a simulated clock just advances)."""
        ...


@runtime_checkable
class Colorimeter(Protocol):
    """A meter that reads what the display currently shows."""

    @property
    def identity(self) -> str:
        """Get the instrument identity string."""
        ...

    def measure(self) -> Reading:
        """Take one reading of the current patch."""
        ...

    def close(self) -> None:
        """Release the instrument (port closed, lights off)."""
        ...


@runtime_checkable
class PatternGenerator(Protocol):
    """Something that shows test patches on the display being measured."""

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Show a patch.

        ``RGB`` and ``background`` are normalised code values in [0, 1]; the
        generator sends ``round(RGB * (2**bit_depth - 1))``. ``window_percent``
        is the patch area as a percentage of the screen (100 = full field).
        """
        ...

    def close(self) -> None:
        """Stop showing patches and restore what was shown before."""
        ...


class DriverError(Exception):
    """Base of every error raised by :mod:`drivers`."""


class ProtocolError(DriverError):
    """The device answered something that does not follow its protocol."""


class InstrumentTimeout(DriverError):
    """The device did not answer within the deadline."""


class InstrumentError(DriverError):
    """The instrument reported an error of its own (e.g. too dark for range)."""
