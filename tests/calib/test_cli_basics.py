"""The command line: fast help, one-line errors, no tracebacks."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.helpers import run_calib


def test_help_lists_every_command_without_importing_numerics():
    code = (
        "import sys\n"
        "from calib.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "heavy = [m for m in ('numpy', 'scipy', 'colour', 'serial') if m in sys.modules]\n"
        "print('HEAVY', heavy)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
    )
    assert "HEAVY []" in result.stdout, result.stdout + result.stderr
    for name in ("calibrate", "profile", "gamut", "info"):
        assert name in result.stdout


@pytest.mark.parametrize("command", ["calibrate", "measure", "profile", "gamut", "latency"])
def test_a_commands_help_imports_no_numerics(command: str) -> None:
    """Its choices come from the registries, which import nothing heavy."""
    code = (
        "import sys\n"
        "from calib.cli import main\n"
        "try:\n"
        f"    main([{command!r}, '--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "print('HEAVY', [m for m in ('numpy', 'scipy', 'colour', 'serial') if m in sys.modules])\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
    )
    assert "HEAVY []" in result.stdout, result.stdout + result.stderr
    assert "--help" in result.stdout


@pytest.mark.parametrize(
    "args",
    [
        ("calibrate", "--no-such-option"),
        ("frobnicate",),
        ("calibrate", "--model", "nonsense"),
        ("gamut", "--vs", "cmyk", "x.icc"),
    ],
)
def test_bad_options_give_a_short_error_and_non_zero_exit(args, tmp_path):
    result = run_calib(*args, cwd=tmp_path)
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    assert result.stderr.strip(), "an error message is expected"


def test_missing_measurement_file_is_one_line(tmp_path):
    result = run_calib("profile", str(tmp_path / "missing.ti3"))
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "missing.ti3" in lines[0]


def test_real_meter_without_port_is_one_line(tmp_path):
    result = run_calib("calibrate", "--meter", "k10", cwd=tmp_path)
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    assert "--port" in result.stderr


def _registry_keys(option: str) -> tuple[str, ...]:
    from calib.gamut.references import REFERENCE_COLOURSPACES
    from calib.model import DISPLAY_MODEL_METHODS
    from drivers.generators.registry import GENERATORS
    from drivers.registry import COLORIMETERS
    from drivers.sim.presets import DISPLAY_PRESETS

    return {
        "meter": ("sim", *COLORIMETERS),
        "pattern": ("auto", *sorted(GENERATORS)),
        "preset": tuple(DISPLAY_PRESETS),
        "model": ("auto", *DISPLAY_MODEL_METHODS),
        "references": tuple(REFERENCE_COLOURSPACES),
    }[option]


@pytest.mark.parametrize("command", ["calibrate", "measure", "latency", "profile"])
def test_the_commands_offer_what_the_registries_hold(command: str) -> None:
    """A driver, generator, preset, model or reference added to its registry is offered."""
    import importlib

    import click

    params = {
        p.name: p for p in importlib.import_module(f"calib.commands.{command}").command.params
    }
    for name, param in params.items():
        if isinstance(param.type, click.Choice) and name in ("meter", "pattern", "preset", "model"):
            assert tuple(param.type.choices) == _registry_keys(name), name
    if "references" in params:
        help_text = params["references"].help or ""
        assert all(ref in help_text for ref in _registry_keys("references"))


def test_importing_calib_changes_no_environment_and_the_cli_sets_one_blas_thread() -> None:
    import os

    code = (
        "import os, calib, calib.calibrate, calib.fit\n"
        "before = os.environ.get('OPENBLAS_NUM_THREADS')\n"
        "from calib.cli import main\n"
        "try:\n"
        "    main(['--version'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "print(before, os.environ.get('OPENBLAS_NUM_THREADS'))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split()[-2:] == ["None", "1"]
