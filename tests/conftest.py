"""Shared fixtures. ``--port``/``--meter`` enable the hardware tests.

The suite runs on pytest-xdist workers (``-n auto --dist loadgroup`` in pyproject.toml). Two
things here keep that fast and correct: the slowest test files are collected first, so that
no long test starts last while the other worker idles (``--no-loadscope-reorder`` keeps this
order), and every test that uses a module-scoped (or wider) fixture of ours is put in one
xdist group per file, so that such a fixture (a fresh venv, the fuzz corpus run, referee
profiles) is built once, not once per worker.
"""

from __future__ import annotations

import os
import sys

# As calib.cli.main does: one BLAS thread, set before numpy first loads.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
NUMPY_LOADED_EARLY = "numpy" in sys.modules

import numpy as np  # noqa: E402
import pytest  # noqa: E402

#: Test files whose tests take longest (whole calibrations, a fresh venv, referee tools),
#: scheduled before all others: first those whose tests share a module fixture (one worker
#: runs each such group: a fresh venv, ArgyllCMS's gamuts, the fuzz corpus, colprof), then
#: the rest by their total time, as ``--durations=0`` under xdist measured them. A file not
#: named here keeps its collection order after these.
SLOW_FIRST = (
    "tests/test_plain_install.py",
    "tests/calib/test_gamut_argyll.py",
    "tests/fuzz/test_fuzz.py",
    "tests/calib/test_profile_referees.py",
    "tests/calib/test_resume.py",
    "tests/calib/test_calibrate.py",
    "tests/calib/test_generators_e2e.py",
    "tests/calib/test_adaptive.py",
    "tests/calib/test_model_stability.py",
    "tests/calib/test_calibration.py",
    "tests/calib/test_gamut.py",
    "tests/calib/test_lut_model.py",
    "tests/calib/test_gamut_hostile.py",
    "tests/calib/test_gamut_cli.py",
    "tests/drivers/test_window.py",
    "tests/calib/test_tradeoff.py",
    "tests/calib/test_cli_bad_input.py",
    "tests/calib/test_calibrate_real_drivers.py",
    "tests/drivers/test_k10_pty.py",
    "tests/calib/test_cli_sim.py",
    "tests/drivers/test_specbos_pty.py",
    "tests/drivers/test_cr_pty.py",
)


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--port", default=None, help="serial port of a real instrument")
    parser.addoption("--meter", default=None, help="instrument kind on --port (k10, cr, specbos)")


def _file(item: pytest.Item) -> str:
    return item.nodeid.split("::", 1)[0]


def _shares_a_wide_fixture(item: pytest.Item) -> bool:
    """Whether the test uses a fixture of the suite's own wider than one test."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return False
    return any(
        definition.baseid and definition.scope != "function"  # baseid "": a plugin's fixture
        for definitions in info.name2fixturedefs.values()
        for definition in definitions
    )


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    rank = {path: index for index, path in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(_file(item), len(SLOW_FIRST)))  # stable
    for item in items:
        if _shares_a_wide_fixture(item):
            item.add_marker(pytest.mark.xdist_group(_file(item)))
    if config.getoption("--port"):
        return
    skip = pytest.mark.skip(reason="hardware test: give --port (and --meter) to run it")
    for item in items:
        if "hardware" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
