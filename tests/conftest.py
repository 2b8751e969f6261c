"""Shared fixtures. ``--port``/``--meter`` enable the hardware tests."""

from __future__ import annotations

import os
import sys

# As calib.cli.main does: one BLAS thread, set before numpy first loads.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
NUMPY_LOADED_EARLY = "numpy" in sys.modules

import numpy as np  # noqa: E402
import pytest  # noqa: E402


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--port", default=None, help="serial port of a real instrument")
    parser.addoption("--meter", default=None, help="instrument kind on --port (k10, cr, specbos)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--port"):
        return
    skip = pytest.mark.skip(reason="hardware test: give --port (and --meter) to run it")
    for item in items:
        if "hardware" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
