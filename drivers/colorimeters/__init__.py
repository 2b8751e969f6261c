"""Serial colorimeter drivers: one folder per vendor, each with a codec and a driver.

The driver classes are imported on first use (``drivers.colorimeters.K10``), so importing a
submodule such as :mod:`drivers.colorimeters.errors` imports neither the drivers nor pyserial.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from drivers.base import resolve

if TYPE_CHECKING:
    from drivers.colorimeters.cr import CR
    from drivers.colorimeters.jeti import Specbos
    from drivers.colorimeters.klein import K10

__all__ = ["CR", "K10", "Specbos"]

_LAZY = {
    "CR": "drivers.colorimeters.cr:CR",
    "K10": "drivers.colorimeters.klein:K10",
    "Specbos": "drivers.colorimeters.jeti:Specbos",
}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return resolve(_LAZY[name])
