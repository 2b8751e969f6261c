"""A small ctypes binding to the system LittleCMS 2 (``liblcms2``).

LittleCMS is used as an *independent reader* of ICC profiles: the gamut report
transforms device values through it, and tests check the profiles tristim
writes against it. Only what those need is bound: opening a profile from bytes
or a path, the built-in Lab (D50) and XYZ profiles, double-precision
transforms with a chosen intent and no black point compensation, a few
queries (``cmsIsMatrixShaper``, ``cmsIsCLUT``, ``cmsIsTag``) and reading the
XYZ-valued and ``chad`` tags.

All functions work on ``(..., 3)`` arrays. The library is loaded on first use,
so importing this module never fails; a missing library raises
:class:`LittleCMSNotFoundError`.

Scales
------
=============  ==================================================================
``RGB``        device values in [0, 1] (LittleCMS ``TYPE_RGB_DBL``)
``Lab``        CIE L*a*b* of the PCS, D50 white: L* in [0, 100]
``XYZ``        PCS XYZ, D50-adapted, white Y = 1 (``TYPE_XYZ_DBL``)
=============  ==================================================================

References
----------
ICC.1:2022 (profile format, PCS and rendering intents); LittleCMS 2 API
reference (``lcms2.h``), https://www.littlecms.com.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import weakref
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from profiles.lcms_binding import (
    CIEXYZ,
    LCMS_USED_AS,
    TYPE_RGB_DBL,
    TYPE_XYZ_DBL,
    LittleCMSError,
    LittleCMSNotFoundError,
    TYPE_Lab_DBL,
    cmsFLAGS_NOCACHE,
    cmsFLAGS_NOOPTIMIZE,
    cmsInfoDescription,
    int_to_signature,
    lcms_version,
    load_library,
    signature_to_int,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "INTENTS",
    "LittleCMSError",
    "LittleCMSNotFoundError",
    "Profile",
    "ProfileSource",
    "lcms_version",
    "open_profile",
    "signature_to_int",
    "transform_Lab_to_RGB",
    "transform_RGB_to_Lab",
    "transform_RGB_to_XYZ",
    "transform_XYZ_to_RGB",
]

#: Rendering intent name -> ICC intent number (ICC.1 7.2.15).
INTENTS: dict[str, int] = {
    "perceptual": 0,
    "relative": 1,
    "saturation": 2,
    "absolute": 3,
}


class Profile:
    """An open LittleCMS profile handle; a context manager.

    Use :func:`open_profile` or :meth:`Profile.lab_d50` / :meth:`Profile.xyz`
    to make one. ``name`` labels the profile in error messages (the path, or
    ``"<bytes>"``).
    """

    def __init__(self, handle: int, name: str) -> None:
        self._handle: int | None = handle
        self.name = name
        # Bind the close function now, so a finalizer never has to load the library.
        self._finalizer = weakref.finalize(self, load_library().lib.cmsCloseProfile, handle)

    @classmethod
    def lab_d50(cls) -> Profile:
        """Return LittleCMS's built-in CIE L*a*b* v4 profile with a D50 white."""
        library = load_library()
        handle = library.lib.cmsCreateLab4ProfileTHR(library.context, None)
        if not handle:
            raise LittleCMSError(f"LittleCMS: cannot create a Lab profile ({library.take_error()})")
        return cls(handle, "<built-in Lab D50>")

    @classmethod
    def xyz(cls) -> Profile:
        """Return LittleCMS's built-in XYZ (D50 PCS) profile."""
        library = load_library()
        handle = library.lib.cmsCreateXYZProfileTHR(library.context)
        if not handle:
            raise LittleCMSError(
                f"LittleCMS: cannot create an XYZ profile ({library.take_error()})"
            )
        return cls(handle, "<built-in XYZ>")

    @property
    def handle(self) -> int:
        """Get the raw ``cmsHPROFILE``; raise if the profile is closed."""
        if self._handle is None:
            raise ValueError(f"{self.name}: profile is closed")
        return self._handle

    def close(self) -> None:
        """Close the handle; further use raises :class:`ValueError`."""
        if self._handle is not None:
            self._finalizer()
            self._handle = None

    def __enter__(self) -> Profile:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._handle is None else "open"
        return f"<Profile {self.name!r} {state}>"

    @property
    def colour_space(self) -> str:
        """Get the data colour space signature, e.g. ``"RGB "``."""
        return int_to_signature(load_library().lib.cmsGetColorSpace(self.handle))

    @property
    def pcs(self) -> str:
        """Get the profile connection space signature, ``"XYZ "`` or ``"Lab "``."""
        return int_to_signature(load_library().lib.cmsGetPCS(self.handle))

    @property
    def device_class(self) -> str:
        """Get the device class signature, e.g. ``"mntr"`` for a display."""
        return int_to_signature(load_library().lib.cmsGetDeviceClass(self.handle))

    @property
    def version(self) -> float:
        """Get the ICC version as a number, e.g. 2.2 or 4.3."""
        return float(load_library().lib.cmsGetProfileVersion(self.handle))

    @property
    def description(self) -> str:
        """Get the ``desc`` text (English), or ``""`` if there is none."""
        lib = load_library().lib
        size = lib.cmsGetProfileInfoASCII(self.handle, cmsInfoDescription, b"en", b"US", None, 0)
        if size == 0:
            return ""
        buffer = ctypes.create_string_buffer(size)
        lib.cmsGetProfileInfoASCII(self.handle, cmsInfoDescription, b"en", b"US", buffer, size)
        return buffer.value.decode("latin-1")

    @property
    def is_matrix_shaper(self) -> bool:
        """Get whether the profile has matrix/TRC (or gray TRC) tags (``cmsIsMatrixShaper``)."""
        return bool(load_library().lib.cmsIsMatrixShaper(self.handle))

    def is_clut(self, intent: str | int = "relative", direction: str = "input") -> bool:
        """Return ``cmsIsCLUT``: whether the LUT tag of ``intent`` exists.

        ``direction`` is ``"input"`` (device to PCS, A2Bx), ``"output"``
        (B2Ax) or ``"proof"``. LittleCMS itself falls back to A2B0 when the
        tag of the intent is missing; :meth:`has_tag` tells those apart.
        """
        if direction not in LCMS_USED_AS:
            raise ValueError(f"direction must be one of {sorted(LCMS_USED_AS)}, got {direction!r}")
        return bool(
            load_library().lib.cmsIsCLUT(
                self.handle, _intent_number(intent), LCMS_USED_AS[direction]
            )
        )

    def has_tag(self, signature: str) -> bool:
        """Return whether the tag ``signature`` (e.g. ``"A2B0"``) is present."""
        return bool(load_library().lib.cmsIsTag(self.handle, signature_to_int(signature)))

    def read_XYZ_tag(self, signature: str) -> NDArray[np.float64] | None:
        """Return an XYZType tag (``wtpt``, ``bkpt``, ``rXYZ``...) as ``(3,)``, or None.

        Values are as stored: colorants and v4 ``wtpt`` in the D50 PCS, v2
        ``wtpt`` the media white; white Y = 1.
        """
        if not self.has_tag(signature):
            return None
        pointer = load_library().lib.cmsReadTag(self.handle, signature_to_int(signature))
        if not pointer:
            raise LittleCMSError(f"{self.name}: cannot read the {signature!r} tag")
        value = ctypes.cast(pointer, ctypes.POINTER(CIEXYZ)).contents
        return np.array([value.X, value.Y, value.Z])

    def read_colorants_XYZ(self) -> NDArray[np.float64] | None:
        """Return ``rXYZ``, ``gXYZ``, ``bXYZ`` as the columns of a 3×3 matrix, or None.

        The matrix maps linear RGB to PCS XYZ (D50, white Y = 1).
        """
        columns = [self.read_XYZ_tag(signature) for signature in ("rXYZ", "gXYZ", "bXYZ")]
        present = [column for column in columns if column is not None]
        if len(present) != len(columns):
            return None
        return np.column_stack(present)

    def read_chromatic_adaptation(self) -> NDArray[np.float64] | None:
        """Return the ``chad`` tag as a 3×3 matrix (source white -> D50), or None."""
        if not self.has_tag("chad"):
            return None
        pointer = load_library().lib.cmsReadTag(self.handle, signature_to_int("chad"))
        if not pointer:
            raise LittleCMSError(f"{self.name}: cannot read the 'chad' tag")
        values = ctypes.cast(pointer, ctypes.POINTER(ctypes.c_double * 9)).contents
        return np.array(values[:], dtype=np.float64).reshape(3, 3)


#: What :func:`open_profile` and the transforms accept as a profile.
ProfileSource = Profile | bytes | str | os.PathLike


def open_profile(source: ProfileSource) -> Profile:
    """Open an ICC profile with LittleCMS.

    Parameters
    ----------
    source
        The profile's bytes, or a path to it. A :class:`Profile` is returned
        unchanged.

    Returns
    -------
    Profile
        The open profile; close it (or use ``with``) when done.

    Raises
    ------
    OSError
        The file cannot be read (the message names it).
    LittleCMSError
        LittleCMS does not accept the data; the message names the file.
    LittleCMSNotFoundError
        The LittleCMS library is not installed.
    """
    if isinstance(source, Profile):
        return source
    if isinstance(source, bytes | bytearray | memoryview):
        data, name = bytes(source), "<bytes>"
    else:
        path = Path(source)
        data, name = path.read_bytes(), str(path)
    library = load_library()
    library.take_error()
    handle = library.lib.cmsOpenProfileFromMemTHR(library.context, data, len(data))
    if not handle:
        reason = library.take_error() or "not an ICC profile"
        raise LittleCMSError(f"{name}: LittleCMS cannot read the profile ({reason})")
    return Profile(handle, name)


def _intent_number(intent: str | int) -> int:
    if isinstance(intent, str):
        key = intent.lower().removesuffix("-colorimetric").removesuffix(" colorimetric")
        if key not in INTENTS:
            raise ValueError(f"unknown intent {intent!r}; valid: {', '.join(INTENTS)}")
        return INTENTS[key]
    if int(intent) not in INTENTS.values():
        raise ValueError(f"unknown intent {intent!r}; valid: 0-3 or {', '.join(INTENTS)}")
    return int(intent)


def _transform(
    source: ProfileSource,
    source_format: int,
    target: ProfileSource,
    target_format: int,
    values: ArrayLike,
    intent: str | int,
) -> NDArray[np.float64]:
    """Transform ``(..., 3)`` doubles from ``source`` to ``target``."""
    intent_number = _intent_number(intent)
    array = np.asarray(values, dtype=np.float64)
    if array.shape[-1:] != (3,):
        raise ValueError(f"expected an array of shape (..., 3), got {array.shape}")
    flat = np.ascontiguousarray(array.reshape(-1, 3))
    out = np.empty_like(flat)
    library = load_library()
    with contextlib.ExitStack() as stack:
        profiles = []
        for item in (source, target):
            profile = open_profile(item)
            if profile is not item:
                stack.callback(profile.close)
            profiles.append(profile)
        library.take_error()
        transform = library.lib.cmsCreateTransformTHR(
            library.context,
            profiles[0].handle,
            source_format,
            profiles[1].handle,
            target_format,
            intent_number,
            cmsFLAGS_NOOPTIMIZE | cmsFLAGS_NOCACHE,
        )
        if not transform:
            reason = library.take_error() or "unsupported combination"
            raise LittleCMSError(
                f"{profiles[0].name} -> {profiles[1].name}: LittleCMS cannot build "
                f"the transform ({reason})"
            )
        stack.callback(library.lib.cmsDeleteTransform, transform)
        # cmsDoTransform takes a 32-bit pixel count; chunk very large inputs.
        step = 1 << 24
        for start in range(0, len(flat), step):
            stop = min(start + step, len(flat))
            library.lib.cmsDoTransform(
                transform, flat[start:stop].ctypes.data, out[start:stop].ctypes.data, stop - start
            )
    return out.reshape(array.shape)


def transform_RGB_to_Lab(
    profile: ProfileSource,
    RGB: ArrayLike,
    intent: str | int = "relative",
) -> NDArray[np.float64]:
    """Transform device RGB to PCS CIE L*a*b* (D50) through ``profile``.

    Parameters
    ----------
    profile
        An RGB profile: a :class:`Profile`, its bytes or its path.
    RGB
        Device values, shape ``(..., 3)``, scale [0, 1].
    intent
        ``"relative"`` (relative colorimetric, the default), ``"absolute"``,
        ``"perceptual"``, ``"saturation"``, or the ICC number 0-3.

    Returns
    -------
    ndarray
        L*a*b* of shape ``(..., 3)``, D50 white, L* in [0, 100]. No black
        point compensation; double precision in and out (the pipeline runs
        unoptimised, in LittleCMS's float arithmetic).

    Notes
    -----
    ============  ====================  ============
    Argument      Domain                Range
    ============  ====================  ============
    ``RGB``       [0, 1]
    return                              L* [0, 100]
    ============  ====================  ============

    Examples
    --------
    >>> transform_RGB_to_Lab("/usr/share/color/argyll/ref/sRGB.icm", [1, 0, 0]).round(2).tolist()
    [54.29, 80.81, 69.9]
    """
    with Profile.lab_d50() as lab:
        return _transform(profile, TYPE_RGB_DBL, lab, TYPE_Lab_DBL, RGB, intent)


def transform_RGB_to_XYZ(
    profile: ProfileSource,
    RGB: ArrayLike,
    intent: str | int = "relative",
) -> NDArray[np.float64]:
    """Transform device RGB to PCS XYZ (D50-adapted) through ``profile``.

    Parameters
    ----------
    profile
        An RGB profile: a :class:`Profile`, its bytes or its path.
    RGB
        Device values, shape ``(..., 3)``, scale [0, 1].
    intent
        As for :func:`transform_RGB_to_Lab`.

    Returns
    -------
    ndarray
        XYZ of shape ``(..., 3)``; with the relative intent the media white
        maps to D50, (0.9642, 1, 0.8249).

    Examples
    --------
    >>> transform_RGB_to_XYZ("/usr/share/color/argyll/ref/sRGB.icm", [1, 1, 1]).round(4).tolist()
    [0.9642, 1.0, 0.8249]
    """
    with Profile.xyz() as xyz:
        return _transform(profile, TYPE_RGB_DBL, xyz, TYPE_XYZ_DBL, RGB, intent)


def transform_Lab_to_RGB(
    profile: ProfileSource,
    Lab: ArrayLike,
    intent: str | int = "relative",
) -> NDArray[np.float64]:
    """Transform PCS L*a*b* (D50) to device RGB through ``profile`` (B2A direction).

    ``Lab`` has L* in [0, 100]; the result is in [0, 1] for in-gamut colours
    (out-of-gamut results may be clipped by the profile's curves).
    """
    with Profile.lab_d50() as lab:
        return _transform(lab, TYPE_Lab_DBL, profile, TYPE_RGB_DBL, Lab, intent)


def transform_XYZ_to_RGB(
    profile: ProfileSource,
    XYZ: ArrayLike,
    intent: str | int = "relative",
) -> NDArray[np.float64]:
    """Transform PCS XYZ (D50, white Y = 1) to device RGB in [0, 1] through ``profile``."""
    with Profile.xyz() as xyz:
        return _transform(xyz, TYPE_XYZ_DBL, profile, TYPE_RGB_DBL, XYZ, intent)
