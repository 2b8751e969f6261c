"""The few Xlib and XRandR calls tristim needs, through ctypes (no compiled extension).

libX11.so.6 and libXrandr.so.2 are loaded on first use. X protocol errors on these
connections are caught by an error handler installed once (Xlib's default one exits the
process) and raised as :class:`XError` after the request that caused them is
synchronised; errors on other connections (Tk's) go to the handler that was there before.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from drivers.screen.errors import NotSupportedHere, ScreenError

__all__ = ["XDisplay", "XError", "XUnavailable"]

_c_ulong_p = ctypes.POINTER(ctypes.c_ulong)
_c_ushort_p = ctypes.POINTER(ctypes.c_ushort)


class XError(ScreenError):
    """An X server refused a request, or cannot be reached."""


class XUnavailable(XError, NotSupportedHere):
    """libX11 or libXrandr is missing, or the server has no RandR 1.2."""


class _ScreenResources(ctypes.Structure):
    _fields_ = [
        ("timestamp", ctypes.c_ulong),
        ("configTimestamp", ctypes.c_ulong),
        ("ncrtc", ctypes.c_int),
        ("crtcs", _c_ulong_p),
        ("noutput", ctypes.c_int),
        ("outputs", _c_ulong_p),
        ("nmode", ctypes.c_int),
        ("modes", ctypes.c_void_p),
    ]


class _OutputInfo(ctypes.Structure):
    _fields_ = [
        ("timestamp", ctypes.c_ulong),
        ("crtc", ctypes.c_ulong),
        ("name", ctypes.c_char_p),
        ("nameLen", ctypes.c_int),
        ("mm_width", ctypes.c_ulong),
        ("mm_height", ctypes.c_ulong),
        ("connection", ctypes.c_ushort),
        ("subpixel_order", ctypes.c_ushort),
        ("ncrtc", ctypes.c_int),
        ("crtcs", _c_ulong_p),
        ("nclone", ctypes.c_int),
        ("clones", _c_ulong_p),
        ("nmode", ctypes.c_int),
        ("npreferred", ctypes.c_int),
        ("modes", _c_ulong_p),
    ]


class _CrtcGamma(ctypes.Structure):
    _fields_ = [
        ("size", ctypes.c_int),
        ("red", _c_ushort_p),
        ("green", _c_ushort_p),
        ("blue", _c_ushort_p),
    ]


class _ErrorEvent(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("display", ctypes.c_void_p),
        ("resourceid", ctypes.c_ulong),
        ("serial", ctypes.c_ulong),
        ("error_code", ctypes.c_ubyte),
        ("request_code", ctypes.c_ubyte),
        ("minor_code", ctypes.c_ubyte),
    ]


_HANDLER_TYPE = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(_ErrorEvent))
_lock = threading.Lock()
_libs: dict[str, Any] = {}
#: Display pointer of each open connection -> its (error code, request, minor) since the
#: last check.
_errors: dict[int, list[tuple[int, int, int]]] = {}
_previous: list[Any] = []  # the handler installed before ours, if any


def _on_error(display: int, event: Any) -> int:
    e = event.contents
    if display in _errors:
        _errors[display].append((int(e.error_code), int(e.request_code), int(e.minor_code)))
        return 0
    if _previous:
        return int(_previous[0](display, event))
    return 0


_handler = _HANDLER_TYPE(_on_error)  # kept alive for as long as the module


def _load(name: str, soname: str) -> Any:
    try:
        return ctypes.CDLL(soname)
    except OSError:
        found = ctypes.util.find_library(name)
        if found is None:
            raise XUnavailable(f"{soname} is missing (Debian: libx11-6, libxrandr2)") from None
        return ctypes.CDLL(found)


def _signatures(x11: Any, xrandr: Any) -> None:
    vp, ul, i = ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int
    x11.XOpenDisplay.restype, x11.XOpenDisplay.argtypes = vp, [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [vp]
    x11.XDefaultScreen.restype, x11.XDefaultScreen.argtypes = i, [vp]
    x11.XRootWindow.restype, x11.XRootWindow.argtypes = ul, [vp, i]
    x11.XSync.argtypes = [vp, i]
    x11.XFree.argtypes = [vp]
    x11.XSetErrorHandler.restype, x11.XSetErrorHandler.argtypes = vp, [_HANDLER_TYPE]
    x11.XInternAtom.restype, x11.XInternAtom.argtypes = ul, [vp, ctypes.c_char_p, i]
    x11.XChangeProperty.argtypes = [vp, ul, ul, ul, i, i, ctypes.c_char_p, i]
    x11.XDeleteProperty.argtypes = [vp, ul, ul]
    x11.XGetWindowProperty.argtypes = [vp, ul, ul, ctypes.c_long, ctypes.c_long, i, ul]
    x11.XGetWindowProperty.argtypes += [_c_ulong_p, ctypes.POINTER(i), _c_ulong_p, _c_ulong_p]
    x11.XGetWindowProperty.argtypes += [ctypes.POINTER(ctypes.POINTER(ctypes.c_ubyte))]
    res_p = ctypes.POINTER(_ScreenResources)
    xrandr.XRRQueryExtension.argtypes = [vp, ctypes.POINTER(i), ctypes.POINTER(i)]
    xrandr.XRRQueryVersion.argtypes = [vp, ctypes.POINTER(i), ctypes.POINTER(i)]
    xrandr.XRRGetScreenResourcesCurrent.restype = res_p
    xrandr.XRRGetScreenResourcesCurrent.argtypes = [vp, ul]
    xrandr.XRRFreeScreenResources.argtypes = [res_p]
    xrandr.XRRGetOutputInfo.restype = ctypes.POINTER(_OutputInfo)
    xrandr.XRRGetOutputInfo.argtypes = [vp, res_p, ul]
    xrandr.XRRFreeOutputInfo.argtypes = [ctypes.POINTER(_OutputInfo)]
    xrandr.XRRGetCrtcGammaSize.restype, xrandr.XRRGetCrtcGammaSize.argtypes = i, [vp, ul]
    xrandr.XRRGetCrtcGamma.restype = ctypes.POINTER(_CrtcGamma)
    xrandr.XRRGetCrtcGamma.argtypes = [vp, ul]
    xrandr.XRRAllocGamma.restype, xrandr.XRRAllocGamma.argtypes = ctypes.POINTER(_CrtcGamma), [i]
    xrandr.XRRSetCrtcGamma.argtypes = [vp, ul, ctypes.POINTER(_CrtcGamma)]
    xrandr.XRRFreeGamma.argtypes = [ctypes.POINTER(_CrtcGamma)]


def _libraries() -> tuple[Any, Any]:
    with _lock:
        if not _libs:
            x11 = _load("X11", "libX11.so.6")
            xrandr = _load("Xrandr", "libXrandr.so.2")
            _signatures(x11, xrandr)
            previous = x11.XSetErrorHandler(_handler)
            if previous:
                _previous.append(_HANDLER_TYPE(previous))
            _libs.update(x11=x11, xrandr=xrandr)
    return _libs["x11"], _libs["xrandr"]


class XDisplay:
    """One connection to an X server, on one of its screens.

    Parameters
    ----------
    name
        The display (``":0"``, ``":0.1"``); ``None`` is ``$DISPLAY``.

    Attributes
    ----------
    name
        The display name asked for (``None``: ``$DISPLAY``).
    screen
        The screen number (from the name, as Xlib reads it).
    root
        The root window of that screen.

    Raises
    ------
    XError
        If the display cannot be opened.
    """

    def __init__(self, name: str | None = None) -> None:
        self._x11, self._xrandr = _libraries()
        self.name = name
        self._dpy = self._x11.XOpenDisplay(None if name is None else name.encode())
        if not self._dpy:
            raise XError(f"cannot open the X display {name or '$DISPLAY'}: is an X server there?")
        _errors[int(self._dpy)] = []
        self.screen = int(self._x11.XDefaultScreen(self._dpy))
        self.root = int(self._x11.XRootWindow(self._dpy, self.screen))

    def __enter__(self) -> XDisplay:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the connection (what was set on the server stays)."""
        if self._dpy:
            self._x11.XSync(self._dpy, 0)
            self._x11.XCloseDisplay(self._dpy)
            _errors.pop(int(self._dpy), None)
            self._dpy = None

    @contextmanager
    def _checked(self, what: str) -> Iterator[None]:
        """Run X requests, synchronise, and raise :class:`XError` for any error they got."""
        if not self._dpy:
            raise XError(f"{what}: the X display connection is closed")
        errors = _errors[int(self._dpy)]
        del errors[:]
        yield
        self._x11.XSync(self._dpy, 0)
        if errors:
            code, request, minor = errors[0]
            del errors[:]
            raise XError(
                f"{what}: the X server refused it (error {code}, request {request}.{minor})"
            )

    # -- RandR ------------------------------------------------------------------------------

    def check_randr(self) -> None:
        """Raise :class:`XUnavailable` unless the server has RandR 1.2 (CRTC gamma)."""
        event, error, major, minor = (ctypes.c_int() for _ in range(4))
        if not self._xrandr.XRRQueryExtension(self._dpy, ctypes.byref(event), ctypes.byref(error)):
            raise XUnavailable(f"the X server {self.name or '$DISPLAY'} has no RandR extension")
        self._xrandr.XRRQueryVersion(self._dpy, ctypes.byref(major), ctypes.byref(minor))
        if (major.value, minor.value) < (1, 2):
            raise XUnavailable(
                f"the X server has RandR {major.value}.{minor.value}: gamma ramps need 1.2"
            )

    def outputs(self) -> list[tuple[str, int]]:
        """Return ``(output name, CRTC)`` of every output that shows something."""
        found: list[tuple[str, int]] = []
        with self._checked("reading the screen's outputs"):
            resources = self._xrandr.XRRGetScreenResourcesCurrent(self._dpy, self.root)
            if not resources:
                raise XError("the X server gave no screen resources (RandR)")
            try:
                res = resources.contents
                for index in range(res.noutput):
                    info = self._xrandr.XRRGetOutputInfo(self._dpy, resources, res.outputs[index])
                    if not info:
                        continue
                    if info.contents.crtc:
                        name = ctypes.string_at(info.contents.name, info.contents.nameLen)
                        found.append((name.decode(errors="replace"), int(info.contents.crtc)))
                    self._xrandr.XRRFreeOutputInfo(info)
            finally:
                self._xrandr.XRRFreeScreenResources(resources)
        return found

    def gamma_size(self, crtc: int) -> int:
        """Return how many entries the CRTC's gamma ramps have."""
        with self._checked("reading the gamma ramp size"):
            size = int(self._xrandr.XRRGetCrtcGammaSize(self._dpy, crtc))
        return size

    def get_gamma(self, crtc: int) -> tuple[list[int], list[int], list[int]]:
        """Return the CRTC's red, green and blue 16-bit gamma ramps."""
        with self._checked("reading the gamma ramps"):
            gamma = self._xrandr.XRRGetCrtcGamma(self._dpy, crtc)
        if not gamma:
            raise XError("the X server gave no gamma ramps for the CRTC")
        try:
            g = gamma.contents
            return (g.red[: g.size], g.green[: g.size], g.blue[: g.size])
        finally:
            self._xrandr.XRRFreeGamma(gamma)

    def set_gamma(self, crtc: int, red: list[int], green: list[int], blue: list[int]) -> None:
        """Set the CRTC's gamma ramps (each as long as :meth:`gamma_size`)."""
        gamma = self._xrandr.XRRAllocGamma(len(red))
        if not gamma:
            raise XError("cannot allocate gamma ramps")
        try:
            g = gamma.contents
            for target, values in ((g.red, red), (g.green, green), (g.blue, blue)):
                for index, value in enumerate(values):
                    target[index] = int(value)
            with self._checked("setting the gamma ramps"):
                self._xrandr.XRRSetCrtcGamma(self._dpy, crtc, gamma)
        finally:
            self._xrandr.XRRFreeGamma(gamma)

    # -- properties of the root window ---------------------------------------------------

    def set_root_property(self, name: str, data: bytes) -> None:
        """Set a CARDINAL, format 8 property of the root window to ``data``."""
        with self._checked(f"setting the {name} property"):
            atom = self._x11.XInternAtom(self._dpy, name.encode(), 0)
            cardinal = self._x11.XInternAtom(self._dpy, b"CARDINAL", 0)
            self._x11.XChangeProperty(self._dpy, self.root, atom, cardinal, 8, 0, data, len(data))

    def get_root_property(self, name: str) -> bytes | None:
        """Return a format 8 property of the root window, or ``None`` if it is not set."""
        actual_type, nitems, after = ctypes.c_ulong(), ctypes.c_ulong(), ctypes.c_ulong()
        actual_format = ctypes.c_int()
        data = ctypes.POINTER(ctypes.c_ubyte)()
        with self._checked(f"reading the {name} property"):
            atom = self._x11.XInternAtom(self._dpy, name.encode(), 1)
            if not atom:
                return None
            self._x11.XGetWindowProperty(
                self._dpy, self.root, atom, 0, 1 << 28, 0, 0, ctypes.byref(actual_type),
                ctypes.byref(actual_format), ctypes.byref(nitems), ctypes.byref(after),
                ctypes.byref(data),
            )  # fmt: skip
        try:
            if not actual_type.value or actual_format.value != 8:
                return None
            return ctypes.string_at(data, nitems.value)
        finally:
            if data:
                self._x11.XFree(data)
