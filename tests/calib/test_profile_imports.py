"""``calib profile`` imports none of the measuring (devices, journal, simulator), and the
choice lists of ``--pattern`` and ``--display`` still come from their registries."""

from __future__ import annotations

from pathlib import Path

from calib.commands import options
from drivers.sim.presets import DISPLAY_PRESETS
from tests.helpers import modules_imported_by, run_calib_in_process

#: What ``calib calibrate`` needs and ``calib profile`` does not.
MEASURING = ("calib.devices", "calib.calibrate", "calib.journal", "calib.sequence", "drivers.sim")


def test_calib_profile_imports_nothing_of_the_measuring(tmp_path: Path) -> None:
    made = run_calib_in_process(
        "calibrate", "--no-calibration", "--settle", "0.05", "-o", "p.icc", cwd=tmp_path
    )
    assert made.returncode == 0, made.stderr
    modules = modules_imported_by(
        [["profile", "p.ti3", "--model", "matrix-gog", "-o", "q.icc"]], tmp_path
    )
    assert {"calib.profiling", "calib.fit", "calib.commands.options"} <= modules
    assert not [m for m in modules if m.startswith(MEASURING)]
    assert (tmp_path / "q.icc").stat().st_size > 0


def test_the_lazy_choice_lists_are_the_registries() -> None:
    from calib.devices import PATTERN_NAMES

    assert options.SIM_PRESETS == tuple(DISPLAY_PRESETS)
    assert options.PATTERN_NAMES == PATTERN_NAMES
    assert {"auto", "sim"} <= set(options.PATTERN_NAMES)
    try:
        options.NO_SUCH_NAME  # noqa: B018
    except AttributeError as exc:
        assert "NO_SUCH_NAME" in str(exc)
    else:
        raise AssertionError("an unknown name must raise AttributeError")
