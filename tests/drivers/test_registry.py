"""The registries: lazy ``"module:attr"`` names that import nothing heavy and resolve to drivers."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from drivers.base import Colorimeter, DriverError, PatternGenerator, resolve
from drivers.generators.registry import GENERATORS, generator_class
from drivers.registry import COLORIMETERS, UnknownMeter, colorimeter_class, driver_options

ROOT = Path(__file__).resolve().parents[2]

#: Everything ``import drivers.registry, drivers.generators.registry`` and the preset names load.
CHEAP_MODULES = {
    "drivers",
    "drivers.base",
    "drivers.clock",
    "drivers.colorimeters",
    "drivers.colorimeters.errors",
    "drivers.generators",
    "drivers.generators.registry",
    "drivers.registry",
    "drivers.sim",
    "drivers.sim.presets",
}

_PROBE = """
import sys
import drivers.registry, drivers.generators.registry
from drivers.sim import DISPLAY_PRESETS
from drivers.sim.presets import DISPLAY_PRESETS as same
assert DISPLAY_PRESETS is same and DISPLAY_PRESETS
heavy = sorted({name.partition(".")[0] for name in sys.modules} & {"numpy", "serial", "colour",
    "scipy", "tkinter"})
drivers_loaded = sorted(n for n in sys.modules if n.partition(".")[0] == "drivers")
print(",".join(heavy) + "|" + ",".join(drivers_loaded))
"""


def test_naming_the_drivers_imports_none_of_them() -> None:
    result = subprocess.run(
        [sys.executable, "-c", _PROBE], cwd=ROOT, capture_output=True, text=True, check=True
    )
    heavy, _, loaded = result.stdout.strip().partition("|")
    assert heavy == "", f"naming the drivers imports {heavy}"
    assert set(loaded.split(",")) == CHEAP_MODULES


def _members(protocol: type) -> set[str]:
    return {name for name in vars(protocol) if not name.startswith("_")}


@pytest.mark.parametrize("name", sorted(COLORIMETERS))
def test_every_meter_resolves_to_a_colorimeter(name: str) -> None:
    cls = colorimeter_class(name)
    assert cls is resolve(COLORIMETERS[name])
    assert all(hasattr(cls, member) for member in _members(Colorimeter) | {"probe"})
    assert isinstance(driver_options(name), tuple)


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_every_generator_resolves_to_a_pattern_generator(name: str) -> None:
    cls = generator_class(name)
    assert cls is resolve(GENERATORS[name])
    assert all(hasattr(cls, member) for member in _members(PatternGenerator))


def test_unknown_meter_lists_the_names() -> None:
    with pytest.raises(UnknownMeter, match="choose one of cr, k10, specbos"):
        colorimeter_class("i1pro")
    assert issubclass(UnknownMeter, DriverError)


def test_resolve_wants_module_and_attribute() -> None:
    for bad in ("drivers.base", ":Reading", "drivers.base:"):
        with pytest.raises(ValueError, match="module:attr"):
            resolve(bad)
