"""Calibration curves in an X11 screen's RandR gamma ramps: read, write, always restore.

Each output that shows something (has a CRTC) has 16-bit gamma ramps of the CRTC's gamma
size (1024 on most GPUs, 256 under Xvfb); curves are resampled to it by linear
interpolation. RandR 1.2 CRTC gamma works on every X server tristim was tried on, Xvfb
included (whose ramps start all zero); Xvfb has no XF86VidMode, so there is no fallback
to it.

:class:`GammaRampLoader` keeps the ramps it found before its first load and writes them
back on :meth:`~GammaRampLoader.restore`; while it has curves loaded, SIGTERM and SIGHUP
restore them and then exit (status 128 + the signal), and so does the interpreter's exit.
:func:`loaded_ramps` is the ``with`` form.
"""

from __future__ import annotations

import atexit
import logging
import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from drivers.curves import check_curves, curves_to_ramp, identity_curves
from drivers.screen.errors import NotSupportedHere, ScreenError
from drivers.screen.xlib import XDisplay

__all__ = [
    "GammaRampLoader",
    "check_supported",
    "loaded_ramps",
    "read_ramps",
    "write_ramps",
]

log = logging.getLogger(__name__)

_SIGNALS = (signal.SIGTERM, signal.SIGHUP)
_active: list[GammaRampLoader] = []  # loaders with curves loaded, oldest first
_saved_handlers: dict[int, Any] = {}
_lock = threading.RLock()


def check_supported(display_name: str | None = None) -> None:
    """Raise :class:`NotSupportedHere` unless curves can be loaded here (X11).

    Parameters
    ----------
    display_name
        The X display asked for; ``None`` means ``$DISPLAY``.
    """
    if sys.platform == "darwin":
        raise NotSupportedHere("loading calibration curves is not supported on macOS yet")
    if sys.platform in ("win32", "cygwin"):
        raise NotSupportedHere("loading calibration curves is not supported on Windows yet")
    if display_name is None and not os.environ.get("DISPLAY"):
        if os.environ.get("WAYLAND_DISPLAY"):
            raise NotSupportedHere(
                "loading calibration curves is not supported under Wayland yet (no X display:"
                " use an X11 session, or your desktop's colour settings)"
            )
        raise NotSupportedHere(
            "no X display to load calibration curves into: set DISPLAY or give --screen"
        )


class GammaRampLoader:
    """The gamma ramps of a screen's outputs, with the originals kept to restore.

    Parameters
    ----------
    display_name
        X display and screen (``":0"``, ``":0.1"``); ``None`` is ``$DISPLAY``.
    output
        The RandR output (``"HDMI-1"``, ``"screen"`` under Xvfb); ``None`` is every output
        of the screen that shows something.

    Attributes
    ----------
    display_name
        As given.
    outputs
        ``{output name: CRTC}`` driven.
    curves
        The curves loaded, or ``None`` (nothing loaded yet, or restored).

    Raises
    ------
    NotSupportedHere
        Off X11, or without RandR 1.2.
    ScreenError
        For a display that cannot be opened or an output it does not have (listing them).
    """

    def __init__(self, *, display_name: str | None = None, output: str | None = None) -> None:
        check_supported(display_name)
        self.display_name = display_name
        self._x = XDisplay(display_name)
        try:
            self._x.check_randr()
            found = dict(self._x.outputs())
            if not found:
                raise ScreenError(f"the X screen {self.where} has no output showing anything")
            if output is not None and output not in found:
                raise ScreenError(
                    f"the X screen {self.where} has no output {output!r}: "
                    f"it has {', '.join(sorted(found))}"
                )
        except BaseException:
            self._x.close()
            raise
        self.outputs = {output: found[output]} if output is not None else found
        self.curves: NDArray[np.float64] | None = None
        self._originals: dict[str, NDArray[np.uint16]] | None = None

    def __repr__(self) -> str:
        return f"GammaRampLoader({self.where}, outputs={sorted(self.outputs)})"

    def __enter__(self) -> GammaRampLoader:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def where(self) -> str:
        """Get the display name (``$DISPLAY``'s value when none was given)."""
        return self.display_name or os.environ.get("DISPLAY") or "$DISPLAY"

    @property
    def description(self) -> str:
        """Get ``X11 gamma ramps of output NAME`` (outputs, if several)."""
        names = ", ".join(sorted(self.outputs))
        plural = "s" if len(self.outputs) > 1 else ""
        return f"X11 gamma ramps of output{plural} {names} on {self.where}"

    def read(self) -> dict[str, NDArray[np.uint16]]:
        """Return the ramps now in each output, ``{name: (size, 3) uint16}``."""
        ramps = {}
        for name, crtc in self.outputs.items():
            red, green, blue = self._x.get_gamma(crtc)
            ramps[name] = np.column_stack([red, green, blue]).astype(np.uint16)
        return ramps

    def write(self, ramps: NDArray[np.uint16] | dict[str, NDArray[np.uint16]]) -> None:
        """Write ramps ``(size, 3)`` (the same to every output, or one per output name)."""
        for name, crtc in self.outputs.items():
            ramp = np.asarray(ramps[name] if isinstance(ramps, dict) else ramps)
            size = self._x.gamma_size(crtc)
            if ramp.shape != (size, 3):
                raise ScreenError(f"output {name} takes ramps of {size} entries, got {ramp.shape}")
            columns = [[int(v) for v in ramp[:, c]] for c in range(3)]
            self._x.set_gamma(crtc, columns[0], columns[1], columns[2])

    def ramps_for(self, curves: ArrayLike | None) -> dict[str, NDArray[np.uint16]]:
        """Return the 16-bit ramps of each output for curves (``None``: linear)."""
        values = identity_curves(2) if curves is None else check_curves(curves)
        return {
            name: curves_to_ramp(values, self._x.gamma_size(crtc))
            for name, crtc in self.outputs.items()
        }

    def load(self, curves: ArrayLike | None) -> None:
        """Load curves ``(N, 3)`` into the ramps (``None``: linear), keeping the originals.

        The first load saves the ramps found and arms the restore on SIGTERM, SIGHUP and
        exit; later loads replace the curves.

        Raises
        ------
        drivers.curves.CurvesError
            For curves that are not (N, 3), on [0, 1] and non-decreasing.
        ScreenError
            If the X server refuses the ramps.
        """
        ramps = self.ramps_for(curves)
        with _lock:
            if self._originals is None:
                self._originals = self.read()
                _arm(self)
            self.write(ramps)
            self.curves = None if curves is None else check_curves(curves)

    def restore(self) -> None:
        """Write back the ramps found before the first load (nothing if none was loaded)."""
        with _lock:
            originals, self._originals = self._originals, None
            self.curves = None
            _disarm(self)
            if originals is not None:
                self.write(originals)
                log.info("gamma ramps of %s restored", self.description)

    def close(self) -> None:
        """Restore the ramps and close the connection to the X server."""
        try:
            self.restore()
        finally:
            self._x.close()


# -- restoring on signals and at exit ----------------------------------------------------


def _restore_all() -> None:
    for loader in reversed(list(_active)):
        try:
            loader.restore()
        except Exception as exc:  # the others still get theirs back
            log.error("could not restore the gamma ramps of %s: %s", loader.description, exc)


def _on_signal(signum: int, frame: FrameType | None) -> None:
    with _lock:
        previous = _saved_handlers.get(signum)
        _restore_all()
    if callable(previous):
        previous(signum, frame)
    raise SystemExit(128 + signum)


def _arm(loader: GammaRampLoader) -> None:
    if not _active:
        atexit.register(_restore_all)
        if threading.current_thread() is threading.main_thread():
            for signum in _SIGNALS:
                current = signal.getsignal(signum)
                if current is signal.SIG_IGN or current is None:
                    continue
                _saved_handlers[signum] = current
                signal.signal(signum, _on_signal)
    _active.append(loader)


def _disarm(loader: GammaRampLoader) -> None:
    if loader not in _active:
        return
    _active.remove(loader)
    if _active:
        return
    atexit.unregister(_restore_all)
    if threading.current_thread() is threading.main_thread():
        for signum, handler in list(_saved_handlers.items()):
            if signal.getsignal(signum) is _on_signal:
                signal.signal(signum, handler)
            del _saved_handlers[signum]


# -- the short forms ---------------------------------------------------------------------


@contextmanager
def loaded_ramps(
    curves: ArrayLike | None, *, display_name: str | None = None, output: str | None = None
) -> Iterator[GammaRampLoader]:
    """Load curves into the gamma ramps for the ``with`` block; always restore them.

    The original ramps come back on leaving the block whatever way (an exception,
    Ctrl-C), on SIGTERM or SIGHUP (then the process exits) and at interpreter exit.

    Parameters
    ----------
    curves
        ``(N, 3)`` on [0, 1] at evenly spaced inputs; ``None`` loads linear ramps.
    display_name, output
        As :class:`GammaRampLoader` takes them.

    Yields
    ------
    GammaRampLoader
        The loader (its ``load`` replaces the curves within the block).
    """
    with GammaRampLoader(display_name=display_name, output=output) as loader:
        loader.load(curves)
        yield loader


def read_ramps(
    *, display_name: str | None = None, output: str | None = None
) -> dict[str, NDArray[np.uint16]]:
    """Return the gamma ramps now in the outputs, ``{name: (size, 3) uint16}``."""
    with GammaRampLoader(display_name=display_name, output=output) as loader:
        return loader.read()


def write_ramps(
    curves: ArrayLike | None, *, display_name: str | None = None, output: str | None = None
) -> dict[str, NDArray[np.uint16]]:
    """Set curves into the ramps for good (``None``: linear ramps); return what was written.

    This is ``calib load``: the ramps stay after the process ends, as ``dispwin`` leaves
    them.
    """
    with GammaRampLoader(display_name=display_name, output=output) as loader:
        ramps = loader.ramps_for(curves)
        loader.write(ramps)  # not a load: closing restores nothing
        return ramps
