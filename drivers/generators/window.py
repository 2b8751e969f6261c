"""A local patch window (Tk, from the standard library): the screen being measured shows it.

Full screen (the default: the whole screen, or the area ``geometry`` names, e.g. one
monitor of a desktop spanning several) or a normal window. The patch is centred, its area
a percentage of the window's, with the screen's shape, on a background level. Tk runs in a
thread of its own, so the window keeps answering the window manager while the meter reads
(a window that stops answering is greyed out by some desktops). Closing the generator
destroys the window and the screen shows again what it showed before; Escape or the
window's close button stop the run at the next patch.

Code values go to the X server as they are (no colour management, no dithering), so the
window shows 8-bit values exactly on a 24-bit screen and 10-bit values on a 30-bit one.
Calibration curves (:meth:`WindowPatternGenerator.load_video_lut`) go into the screen's
RandR gamma ramps (:mod:`drivers.screen.randr`); closing the generator restores them.
"""

from __future__ import annotations

import logging
import math
import os
import queue
import re
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from drivers.base import Closing
from drivers.generators.registry import GeneratorDisconnected, GeneratorError, GeneratorOptionError
from drivers.generators.resolve import code_values

__all__ = [
    "UnsupportedBitDepth",
    "WindowClosed",
    "WindowError",
    "WindowPatternGenerator",
    "parse_geometry",
    "patch_rectangle",
]

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from drivers.screen.randr import GammaRampLoader

log = logging.getLogger(__name__)

_POLL_S = 0.02  # how often the Tk thread services its events while idle


class WindowError(GeneratorError):
    """The patch window cannot be opened or drawn."""


class WindowClosed(WindowError, GeneratorDisconnected):
    """The person closed the patch window (Escape or the close button)."""


class UnsupportedBitDepth(WindowError, GeneratorOptionError):
    """The screen cannot show code values of the depth asked."""


def parse_geometry(text: str) -> tuple[int, int, int, int]:
    """Return ``(width, height, x, y)`` from an X geometry ``WxH+X+Y`` (``+X+Y`` optional).

    Examples
    --------
    >>> parse_geometry("1920x1080+1920+0")
    (1920, 1080, 1920, 0)
    >>> parse_geometry("800x600")
    (800, 600, 0, 0)
    """
    match = re.fullmatch(r"\s*(\d+)[xX](\d+)(?:([+-]\d+)([+-]\d+))?\s*", str(text))
    if match is None or int(match[1]) < 1 or int(match[2]) < 1:
        raise GeneratorOptionError(
            f"bad window geometry {text!r}: write WIDTHxHEIGHT+X+Y, e.g. 1920x1080+1920+0"
        )
    x = int(match[3]) if match[3] else 0
    y = int(match[4]) if match[4] else 0
    return int(match[1]), int(match[2]), x, y


def patch_rectangle(window_percent: float, size: tuple[int, int]) -> tuple[int, int, int, int]:
    """Return ``(x0, y0, x1, y1)`` (x1, y1 exclusive) of a centred patch in a window.

    The patch has the window's shape and ``window_percent`` of its area.

    Examples
    --------
    >>> patch_rectangle(100.0, (320, 240))
    (0, 0, 320, 240)
    >>> patch_rectangle(25.0, (320, 240))
    (80, 60, 240, 180)
    """
    window_percent = float(window_percent)
    if not (math.isfinite(window_percent) and 0.0 < window_percent <= 100.0):
        raise GeneratorOptionError(f"window size must be in (0, 100] %, got {window_percent}")
    width, height = size
    side = math.sqrt(window_percent / 100.0)
    w = min(width, max(1, round(side * width)))
    h = min(height, max(1, round(side * height)))
    x0 = (width - w) // 2
    y0 = (height - h) // 2
    return (x0, y0, x0 + w, y0 + h)


@dataclass(frozen=True)
class _Shown:
    fill: str
    background: str
    window_percent: float


class WindowPatternGenerator(Closing):
    """Show patches in a local Tk window; meets :class:`drivers.base.PatternGenerator`.

    Also a :class:`drivers.base.VideoLUTLoader`: :meth:`load_video_lut` puts curves in the
    gamma ramps of the window's X screen, and :meth:`close` restores the ramps found.

    Parameters
    ----------
    fullscreen
        Cover the whole screen (or ``geometry``) with no decorations and no cursor;
        ``False`` opens a normal window.
    screen
        X display and screen to open on (``":0.1"``, ``"host:0"``); ``None`` uses
        ``$DISPLAY``.
    geometry
        ``WxH+X+Y``: with ``fullscreen``, the area to cover (one monitor); otherwise the
        window's size and place. ``None``: the whole screen, or half of it, centred.
    title
        Window title.
    timeout_s
        How long opening the window and drawing a patch may take, s.
    output
        The RandR output whose gamma ramps :meth:`load_video_lut` sets (``"HDMI-1"``);
        ``None``: every output of the screen.

    Attributes
    ----------
    area
        ``(width, height, x, y)`` of the window on its screen, pixels.
    bits_per_channel
        Code value depth the screen shows exactly (8 on a 24-bit screen).
    shown
        How many patches were shown.

    Raises
    ------
    WindowError
        If Tk is missing or no window can be opened on the screen (no X server, bad
        ``screen``), with what to do about it.
    """

    def __init__(
        self,
        *,
        fullscreen: bool = True,
        screen: str | None = None,
        geometry: str | None = None,
        title: str = "tristim patches",
        timeout_s: float = 10.0,
        output: str | None = None,
    ) -> None:
        if not (math.isfinite(timeout_s) and timeout_s > 0):
            raise GeneratorOptionError(f"timeout_s must be > 0, got {timeout_s!r}")
        self.fullscreen = bool(fullscreen)
        self.screen = screen
        self._geometry = None if geometry is None else parse_geometry(geometry)
        self.title = title
        self.timeout_s = float(timeout_s)
        self.area: tuple[int, int, int, int] = (0, 0, 0, 0)
        self.bits_per_channel = 8
        self.shown = 0
        self.output = output
        self._ramps: GammaRampLoader | None = None
        self._user_closed = threading.Event()
        self._closed = False
        self._commands: queue.Queue[Any] = queue.Queue()
        self._ready = threading.Event()
        self._failure: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="tristim patch window", daemon=True)
        self._thread.start()
        if not self._ready.wait(self.timeout_s):
            self._closed = True
            self._commands.put(None)
            raise WindowError(
                f"the patch window did not open within {self.timeout_s:g} s on "
                f"{self._screen_name()}: is the X server answering?"
            )
        if self._failure is not None:
            self._closed = True
            self._thread.join(self.timeout_s)
            raise self._failure

    def __repr__(self) -> str:
        return f"WindowPatternGenerator({self.identity})"

    @property
    def identity(self) -> str:
        """Get ``Tk window on SCREEN (WxH+X+Y, full screen)``."""
        w, h, x, y = self.area
        mode = "full screen" if self.fullscreen else "windowed"
        return f"Tk window on {self._screen_name()} ({w}x{h}+{x}+{y}, {mode})"

    def _screen_name(self) -> str:
        return self.screen or os.environ.get("DISPLAY") or "no $DISPLAY"

    # -- the Tk thread ---------------------------------------------------------------------

    def _run(self) -> None:
        root = None
        try:
            root, canvas, rectangle = self._open()
        except BaseException as exc:
            self._failure = (
                exc
                if isinstance(exc, WindowError)
                else WindowError(f"cannot open the patch window: {exc}")
            )
            if root is not None:
                _quietly(root.destroy)
            self._ready.set()
            return
        self._ready.set()
        try:
            while True:
                try:
                    command = self._commands.get(timeout=_POLL_S)
                except queue.Empty:
                    root.update()
                    continue
                if command is None:
                    break
                shown, done = command
                try:
                    self._draw(root, canvas, rectangle, shown)
                except BaseException as exc:
                    done["error"] = exc
                done["event"].set()
        except BaseException as exc:  # the Tk thread must never die silently
            log.exception("the patch window failed")
            self._failure = WindowError(f"the patch window failed: {exc}")
        finally:
            _quietly(lambda: _unmap(root))
            _quietly(root.destroy)

    def _open(self) -> tuple[Any, Any, Any]:
        try:
            import tkinter
        except ImportError:
            raise WindowError(
                "the window generator needs Tk (Debian/Ubuntu: apt-get install python3-tk)"
            ) from None
        try:
            root = tkinter.Tk(screenName=self.screen, className="tristim")
        except tkinter.TclError as exc:
            raise WindowError(
                f"cannot open a window on {self._screen_name()}: {exc} (is an X server "
                "running there? set DISPLAY or --window-screen, or use --pattern resolve / "
                "pgenerator / manual)"
            ) from None
        try:
            root.title(self.title)
            depth = int(root.winfo_depth())
            self.bits_per_channel = {24: 8, 32: 8, 30: 10, 48: 16}.get(depth, depth // 3)
            screen_w, screen_h = int(root.winfo_screenwidth()), int(root.winfo_screenheight())
            if self._geometry is not None:
                w, h, x, y = self._geometry
            elif self.fullscreen:
                w, h, x, y = screen_w, screen_h, 0, 0
            else:
                w, h = max(1, screen_w // 2), max(1, screen_h // 2)
                x, y = (screen_w - w) // 2, (screen_h - h) // 2
            root.geometry(f"{w}x{h}+{x}+{y}")
            root.configure(background="#000000")
            if self.fullscreen:
                root.attributes("-fullscreen", True)  # a window manager fits it to the monitor
                root.attributes("-topmost", True)
                root.configure(cursor="none")
            canvas = tkinter.Canvas(
                root,
                width=w,
                height=h,
                highlightthickness=0,
                borderwidth=0,
                background="#000000",
                cursor="none" if self.fullscreen else "",
            )
            canvas.pack(fill="both", expand=True)
            rectangle = canvas.create_rectangle(0, 0, w, h, width=0, fill="#000000")
            root.protocol("WM_DELETE_WINDOW", self._on_user_close)
            root.bind("<Escape>", lambda event: self._on_user_close())
            root.update()
            self.area = (w, h, x, y)
            log.info("patch window on %s", self.identity)
            return root, canvas, rectangle
        except BaseException:
            _quietly(root.destroy)
            raise

    def _on_user_close(self) -> None:
        self._user_closed.set()

    def _draw(self, root: Any, canvas: Any, rectangle: Any, shown: _Shown) -> None:
        width = max(int(canvas.winfo_width()), 1)
        height = max(int(canvas.winfo_height()), 1)
        if (width, height) == (1, 1):  # not laid out yet
            width, height = self.area[0], self.area[1]
        x0, y0, x1, y1 = patch_rectangle(shown.window_percent, (width, height))
        canvas.configure(background=shown.background)
        canvas.itemconfigure(rectangle, fill=shown.fill)
        # Canvas rectangles with no outline fill x0..x1-1 and y0..y1-1.
        canvas.coords(rectangle, x0, y0, x1, y1)
        root.update_idletasks()
        root.winfo_pointerxy()  # a round trip: the X server has drawn everything before it

    # -- the contract ----------------------------------------------------------------------

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Draw a patch and return when the X server has it.

        Parameters
        ----------
        RGB, background
            Normalised code values ``(3,)`` in [0, 1] of the patch and of the rest of the
            window.
        bit_depth
            Depth of the code values; at most :attr:`bits_per_channel`.
        window_percent
            Patch area, percent of the window (100 = the whole window).

        Raises
        ------
        UnsupportedBitDepth
            For a depth the screen cannot show exactly.
        WindowClosed
            If the person closed the window, or the generator was closed.
        WindowError
            If drawing fails or takes longer than ``timeout_s``.
        """
        if self._closed:
            raise WindowClosed("the patch window is closed")
        if self._user_closed.is_set():
            raise WindowClosed(
                "the patch window was closed (Escape or its close button): the run stops here"
            )
        if not self._thread.is_alive():
            raise self._failure or WindowError("the patch window's thread has stopped")
        if bit_depth > self.bits_per_channel:
            raise UnsupportedBitDepth(
                f"the screen {self._screen_name()} shows {self.bits_per_channel}-bit colour: it "
                f"cannot show {bit_depth}-bit code values exactly (use --bit-depth "
                f"{self.bits_per_channel}, or a pattern generator that can)"
            )
        fill = _tk_colour(code_values(RGB, bit_depth), bit_depth)
        surround = _tk_colour(code_values(background, bit_depth), bit_depth)
        patch_rectangle(window_percent, (1, 1))  # validates
        done: dict[str, Any] = {"event": threading.Event()}
        self._commands.put((_Shown(fill, surround, float(window_percent)), done))
        if not done["event"].wait(self.timeout_s):
            raise WindowError(f"the patch window did not draw within {self.timeout_s:g} s")
        if "error" in done:
            raise WindowError(f"the patch window cannot draw: {done['error']}")
        self.shown += 1

    def load_video_lut(self, curves: NDArray[np.float64] | None) -> None:
        """Load curves ``(N, 3)`` into the screen's gamma ramps (``None``: linear ramps).

        The first call saves the ramps found; :meth:`close` writes them back (and so do
        SIGTERM, SIGHUP and the interpreter's exit until then).

        Raises
        ------
        WindowClosed
            If the generator was closed.
        drivers.screen.NotSupportedHere
            Off X11 or without RandR 1.2.
        drivers.screen.ScreenError
            For an output the screen does not have, or ramps the server refuses.
        """
        if self._closed:
            raise WindowClosed("the patch window is closed")
        if self._ramps is None:
            from drivers.screen.randr import GammaRampLoader

            self._ramps = GammaRampLoader(display_name=self.screen, output=self.output)
        self._ramps.load(curves)

    @property
    def video_lut_description(self) -> str:
        """Get ``X11 gamma ramps of output NAME on SCREEN``."""
        if self._ramps is not None:
            return self._ramps.description
        which = f"output {self.output}" if self.output else "the outputs"
        return f"X11 gamma ramps of {which} on {self._screen_name()}"

    def close(self) -> None:
        """Destroy the window and restore the gamma ramps; the screen is as it was."""
        if self._closed:
            return
        self._closed = True
        try:
            self._commands.put(None)
            if threading.current_thread() is not self._thread:
                self._thread.join(self.timeout_s)
        finally:
            ramps, self._ramps = self._ramps, None
            if ramps is not None:
                ramps.close()


def _tk_colour(codes: tuple[int, int, int], bits: int) -> str:
    """Return a Tk colour: ``#rrggbb`` up to 8 bits, ``#rrrrggggbbbb`` beyond."""
    top = 2**bits - 1
    if bits <= 8:
        r, g, b = (round(c * 255 / top) for c in codes)
        return f"#{r:02x}{g:02x}{b:02x}"
    r, g, b = (round(c * 65535 / top) for c in codes)
    return f"#{r:04x}{g:04x}{b:04x}"


def _unmap(root: Any) -> None:
    """Take the window off the screen and wait until the X server has done so."""
    root.withdraw()
    root.update_idletasks()
    root.winfo_pointerxy()


def _quietly(action: Callable[[], Any]) -> None:
    try:
        action()
    except Exception as exc:  # closing a window that is already gone
        log.debug("ignored while closing the patch window: %s", exc)
