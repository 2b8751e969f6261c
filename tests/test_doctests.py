"""Every docstring example runs: each module of calib/, drivers/, profiles/ with a ``>>>``.

The list is found, not kept by hand, so a new example is run as soon as it is written.
Examples run with NumPy's default print options: colour-science switches them to the
NumPy 1.13 style when it is imported, which would make the output depend on test order.
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("calib", "drivers", "profiles")


def modules_with_examples() -> list[str]:
    """Return the dotted names of the modules whose source has a ``>>>`` prompt."""
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if ">>>" not in path.read_text(encoding="utf-8"):
                continue
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            names.append(".".join(parts))
    return names


def test_examples_are_found() -> None:
    assert {"drivers.base", "profiles.icc.clut"} <= set(modules_with_examples())


@pytest.mark.parametrize("module", modules_with_examples())
def test_docstring_examples(module: str) -> None:
    imported = importlib.import_module(module)
    with np.printoptions(legacy=False):
        result = doctest.testmod(imported, optionflags=doctest.ELLIPSIS, verbose=False)
    assert result.attempted > 0, f"{module} has '>>>' that doctest does not find (not a docstring?)"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {module} failed"
