"""Contracts every meter and pattern generator meets, the driver error tree, and ``resolve``."""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import TracebackType
from typing import TYPE_CHECKING, Any, Protocol, Self, runtime_checkable

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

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
    "VideoLUTLoader",
    "resolve",
    "resolve_entry",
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


class _Closable(Protocol):
    def close(self) -> None: ...


class Closing:
    """``with`` support for a device or link: entering gives it, leaving closes it.

    For classes with a ``close()`` method; ``with open_colorimeter(...) as meter:``.
    Servers override ``__enter__`` to start first.
    """

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self: _Closable,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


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


@runtime_checkable
class VideoLUTLoader(Protocol):
    """Something that applies per-channel calibration curves to what it shows.

    The simulator's video-LUT stage, a screen's gamma ramps, or software that maps code
    values through the curves before sending them (:mod:`drivers.generators.calibrated`).
    """

    def load_video_lut(self, curves: NDArray[np.float64] | None) -> None:
        """Load per-channel curves into the display pipeline; ``None`` is the identity.

        ``curves`` has shape (N, 3) on [0, 1] at N evenly spaced inputs, non-decreasing
        (see :func:`drivers.curves.check_curves`). Each call replaces the curves loaded
        before; ``close()`` restores what was loaded before the first call.
        """
        ...


class DriverError(Exception):
    """Base of every error raised by :mod:`drivers`."""


class ProtocolError(DriverError):
    """The device answered something that does not follow its protocol."""


class InstrumentTimeout(DriverError):
    """The device did not answer within the deadline."""


class InstrumentError(DriverError):
    """The instrument reported an error of its own (e.g. too dark for range)."""


def resolve(target: str) -> Any:
    """Return the object a ``"module:attr"`` reference names, importing the module.

    The registries (:data:`drivers.registry.COLORIMETERS`,
    :data:`drivers.generators.registry.GENERATORS`) hold such references, so naming the
    drivers imports none of them.

    Examples
    --------
    >>> resolve("drivers.clock:SystemClock").__name__
    'SystemClock'
    """
    module_name, sep, attr = target.partition(":")
    if not sep or not module_name or not attr:
        raise ValueError(f"a reference must be 'module:attr', got {target!r}")
    return getattr(importlib.import_module(module_name), attr)


def resolve_entry(
    registry: Mapping[str, str], name: str, *, what: str, error: type[Exception]
) -> Any:
    """Return the object ``registry[name]`` names (see :func:`resolve`).

    Raises
    ------
    Exception
        ``error`` for a name not in ``registry``, listing the valid ones.
    """
    try:
        target = registry[name]
    except (KeyError, TypeError):
        valid = ", ".join(sorted(registry))
        raise error(f"unknown {what} {name!r}: choose one of {valid}") from None
    return resolve(target)
