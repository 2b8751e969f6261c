"""The errors of :mod:`drivers.screen`."""

from __future__ import annotations

from drivers.base import DriverError

__all__ = ["NotSupportedHere", "ScreenError"]


class ScreenError(DriverError):
    """The screen's gamma ramps or properties cannot be read or set."""


class NotSupportedHere(ScreenError):
    """This platform or session has no way tristim knows to load curves (yet)."""
