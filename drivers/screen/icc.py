"""The ``_ICC_PROFILE`` property of an X screen: the display profile X applications read.

As the "ICC Profiles in X Specification" (0.4) has it: the profile's bytes, type CARDINAL,
format 8, on the root window; ``_ICC_PROFILE`` for screen 0, ``_ICC_PROFILE_n`` for
screen n (Xinerama and RandR desktops that span monitors as one screen use the first).
"""

from __future__ import annotations

from drivers.screen.randr import check_supported
from drivers.screen.xlib import XDisplay

__all__ = ["get_icc_profile", "property_name", "set_icc_profile"]


def property_name(screen: int) -> str:
    """Return the property that holds screen ``screen``'s profile.

    Examples
    --------
    >>> property_name(0), property_name(1)
    ('_ICC_PROFILE', '_ICC_PROFILE_1')
    """
    return "_ICC_PROFILE" if screen == 0 else f"_ICC_PROFILE_{screen}"


def set_icc_profile(data: bytes, *, display_name: str | None = None) -> str:
    """Set the screen's profile property to ``data``; return the property's name.

    Parameters
    ----------
    data
        The ICC profile, as in its file.
    display_name
        X display and screen (``":0"``, ``":0.1"``); ``None`` is ``$DISPLAY``.

    Raises
    ------
    NotSupportedHere
        Off X11.
    ScreenError
        If the display cannot be opened or refuses the property.
    """
    check_supported(display_name)
    with XDisplay(display_name) as x:
        name = property_name(x.screen)
        x.set_root_property(name, bytes(data))
    return name


def get_icc_profile(*, display_name: str | None = None) -> bytes | None:
    """Return the screen's profile property, or ``None`` if it is not set."""
    check_supported(display_name)
    with XDisplay(display_name) as x:
        return x.get_root_property(property_name(x.screen))
