"""The screen itself: its video card gamma ramps and the profile property (X11 for now).

:mod:`drivers.screen.randr` loads calibration curves into an X screen's RandR gamma ramps
and always restores them; :mod:`drivers.screen.icc` sets the ``_ICC_PROFILE`` property;
:mod:`drivers.screen.xlib` is the ctypes layer under both. Elsewhere (Wayland without
X, macOS, Windows) they raise :class:`NotSupportedHere`.
"""

from __future__ import annotations

from drivers.screen.errors import NotSupportedHere, ScreenError

__all__ = ["NotSupportedHere", "ScreenError"]
