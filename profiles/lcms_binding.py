"""The ctypes declarations of the system LittleCMS 2 (``liblcms2``) :mod:`profiles.lcms` uses.

The library is loaded once, on first use (:func:`load_library`), with a private context
whose error handler keeps the last message; the functions bound get their argument and
result types; the pixel formats and flags come from ``lcms2.h``.

References
----------
LittleCMS 2 API reference (``lcms2.h``), https://www.littlecms.com.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
from typing import Any

from profiles.errors import FileFormatError

__all__ = [
    "CIEXYZ",
    "LCMS_USED_AS",
    "TYPE_Lab_DBL",
    "TYPE_RGB_DBL",
    "TYPE_XYZ_DBL",
    "Library",
    "LittleCMSError",
    "LittleCMSNotFoundError",
    "cmsFLAGS_NOCACHE",
    "cmsFLAGS_NOOPTIMIZE",
    "cmsInfoDescription",
    "int_to_signature",
    "lcms_version",
    "load_library",
    "signature_to_int",
]

_MISSING_MESSAGE = "LittleCMS (liblcms2) not found: apt-get install liblcms2-2"

# Pixel formats, from the macros in lcms2.h:
# FLOAT_SH(1) | COLORSPACE_SH(PT_x) | CHANNELS_SH(3) | BYTES_SH(0).
_PT_XYZ, _PT_Lab, _PT_RGB = 9, 10, 4


def _double_format(colour_type: int) -> int:
    return (1 << 22) | (colour_type << 16) | (3 << 3)


TYPE_RGB_DBL = _double_format(_PT_RGB)
TYPE_Lab_DBL = _double_format(_PT_Lab)
TYPE_XYZ_DBL = _double_format(_PT_XYZ)

cmsFLAGS_NOOPTIMIZE = 0x0100
cmsFLAGS_NOCACHE = 0x0040
LCMS_USED_AS = {"input": 0, "output": 1, "proof": 2}
cmsInfoDescription = 0


class LittleCMSNotFoundError(RuntimeError, OSError):
    """The LittleCMS 2 shared library could not be loaded."""


class LittleCMSError(FileFormatError):
    """LittleCMS refused a profile or a transform; the message names the file."""


def signature_to_int(signature: str) -> int:
    """Return the big-endian integer of a four-character ICC signature.

    Examples
    --------
    >>> hex(signature_to_int("wtpt"))
    '0x77747074'
    """
    raw = signature.encode("ascii")
    if len(raw) != 4:
        raise ValueError(f"an ICC signature has 4 characters, got {signature!r}")
    return int.from_bytes(raw, "big")


def int_to_signature(value: int) -> str:
    return value.to_bytes(4, "big").decode("latin-1")


class CIEXYZ(ctypes.Structure):
    _fields_ = [("X", ctypes.c_double), ("Y", ctypes.c_double), ("Z", ctypes.c_double)]


_ERROR_HANDLER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_uint32, ctypes.c_char_p)


class Library:
    """The loaded library, its private context and the last error it logged."""

    def __init__(self, lib: ctypes.CDLL) -> None:
        self.lib = lib
        self.last_error = ""
        self._declare()
        # A private context keeps our error handler away from other users of
        # LittleCMS in the same process.
        self.context = lib.cmsCreateContext(None, None)
        if not self.context:
            raise LittleCMSNotFoundError("LittleCMS (liblcms2): cmsCreateContext failed")
        self._handler = _ERROR_HANDLER(self._log_error)
        lib.cmsSetLogErrorHandlerTHR(self.context, self._handler)

    def _log_error(self, context: Any, code: int, text: bytes | None) -> None:
        self.last_error = (text or b"").decode("utf-8", "replace")

    def take_error(self) -> str:
        text, self.last_error = self.last_error, ""
        return text

    def _declare(self) -> None:
        lib = self.lib
        vp, u32, i32, dbl = ctypes.c_void_p, ctypes.c_uint32, ctypes.c_int, ctypes.c_double
        signatures: dict[str, tuple[Any, list[Any]]] = {
            "cmsCreateContext": (vp, [vp, vp]),
            "cmsSetLogErrorHandlerTHR": (None, [vp, _ERROR_HANDLER]),
            "cmsOpenProfileFromMemTHR": (vp, [vp, ctypes.c_char_p, u32]),
            "cmsCloseProfile": (i32, [vp]),
            "cmsCreateLab4ProfileTHR": (vp, [vp, vp]),
            "cmsCreateXYZProfileTHR": (vp, [vp]),
            "cmsCreateTransformTHR": (vp, [vp, vp, u32, vp, u32, u32, u32]),
            "cmsDoTransform": (None, [vp, vp, vp, u32]),
            "cmsDeleteTransform": (None, [vp]),
            "cmsIsMatrixShaper": (i32, [vp]),
            "cmsIsCLUT": (i32, [vp, u32, u32]),
            "cmsIsTag": (i32, [vp, u32]),
            "cmsReadTag": (vp, [vp, u32]),
            "cmsGetColorSpace": (u32, [vp]),
            "cmsGetPCS": (u32, [vp]),
            "cmsGetDeviceClass": (u32, [vp]),
            "cmsGetProfileVersion": (dbl, [vp]),
            "cmsGetProfileInfoASCII": (
                u32,
                [vp, i32, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, u32],
            ),
            "cmsGetEncodedCMMversion": (i32, []),
        }
        for name, (restype, argtypes) in signatures.items():
            function = getattr(lib, name)
            function.restype = restype
            function.argtypes = argtypes


@functools.cache
def load_library() -> Library:
    """Load LittleCMS once; raise :class:`LittleCMSNotFoundError` if absent."""
    names = [ctypes.util.find_library("lcms2"), "liblcms2.so.2"]
    for name in names:
        if not name:
            continue
        try:
            return Library(ctypes.CDLL(name))
        except (OSError, AttributeError):
            continue
    raise LittleCMSNotFoundError(_MISSING_MESSAGE)


def lcms_version() -> int:
    """Return the LittleCMS version as an integer (2.14 -> 2140)."""
    return int(load_library().lib.cmsGetEncodedCMMversion())
