"""Colorimeter registry: an explicit dict of names to drivers, and one opener.

The driver modules (and pyserial) are imported only when a meter is opened or probed, so
naming them (``calib calibrate --help``) costs nothing.
"""

from __future__ import annotations

import inspect
from typing import TYPE_CHECKING, Any

from drivers.base import Colorimeter, resolve_entry
from drivers.colorimeters.errors import OptionError

if TYPE_CHECKING:
    from drivers.transport import SerialPortLike

__all__ = [
    "COLORIMETERS",
    "UnknownMeter",
    "colorimeter_class",
    "driver_options",
    "open_colorimeter",
]

#: Meter name (as on the command line) -> ``"module:class"`` of its driver.
COLORIMETERS: dict[str, str] = {
    "k10": "drivers.colorimeters.klein:K10",
    "cr": "drivers.colorimeters.cr:CR",
    "specbos": "drivers.colorimeters.jeti:Specbos",
}


class UnknownMeter(OptionError):
    """The meter name is not in :data:`COLORIMETERS`."""


def colorimeter_class(name: str) -> type:
    """Return the driver class of the meter ``name`` (importing its module).

    Raises
    ------
    UnknownMeter
        For a name not in :data:`COLORIMETERS`, listing the valid ones.
    """
    cls: type = resolve_entry(COLORIMETERS, name, what="meter", error=UnknownMeter)
    return cls


def driver_options(name: str) -> tuple[str, ...]:
    """Return the keyword options the driver ``name`` accepts (besides ``timeout_s``)."""
    cls = colorimeter_class(name)
    parameters = inspect.signature(cls).parameters.values()
    return tuple(
        p.name
        for p in parameters
        if p.kind is inspect.Parameter.KEYWORD_ONLY and p.name not in ("timeout_s", "clock")
    )


def open_colorimeter(
    name: str,
    port: str | SerialPortLike,
    *,
    timeout_s: float | None = None,
    **options: Any,
) -> Colorimeter:
    """Open the colorimeter ``name`` on ``port`` and run its session start.

    Parameters
    ----------
    name
        A key of :data:`COLORIMETERS` (``"k10"``, ``"cr"``, ``"specbos"``).
    port
        Device path, pyserial URL (``socket://``, ``rfc2217://``, ``loop://``, ``spy://``)
        or an open port object.
    timeout_s
        Reply timeout for every command, s; ``None`` uses each instrument's defaults.
    **options
        Driver options (see :func:`driver_options`); ``clock`` is accepted too.

    Returns
    -------
    Colorimeter
        The open driver, a context manager.

    Raises
    ------
    drivers.base.DriverError
        For an unknown name or option (listing the valid ones), a port that cannot be
        opened, or an instrument that does not answer.
    """
    cls = colorimeter_class(name)
    valid = driver_options(name)
    unknown = sorted(set(options) - set(valid) - {"clock"})
    if unknown:
        raise OptionError(
            f"unknown option{'s' if len(unknown) > 1 else ''} {', '.join(unknown)} for {name}: "
            f"valid options are {', '.join(valid)}"
        )
    if timeout_s is not None and not timeout_s > 0:
        raise OptionError(f"timeout_s must be > 0, got {timeout_s!r}")
    return cls(port, timeout_s=timeout_s, **options)
