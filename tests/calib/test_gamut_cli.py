"""``calib gamut``: JSON shape, text, --plot, and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import run_calib_in_process

pytestmark = pytest.mark.lcms

REF = Path("/usr/share/color/argyll/ref")


def _run_child(*args: str) -> subprocess.CompletedProcess[str]:
    """``python -m calib gamut ARGS``: the command as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "calib", "gamut", *args],
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    """``calib gamut ARGS`` in this process (test_json_shape runs the child)."""
    return run_calib_in_process("gamut", *args)


def _profile(name: str) -> str:
    path = REF / name
    if not path.exists():
        pytest.fail(f"{path} is missing (apt-get install argyll)")
    return str(path)


def test_json_shape():
    result = _run_child(
        _profile("DisplayP3.icm"), "--vs", "srgb,display-p3,adobe-rgb,rec2020", "--json"
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["profile"] == _profile("DisplayP3.icm")
    assert [row["name"] for row in report["references"]] == [
        "srgb",
        "display-p3",
        "adobe-rgb",
        "rec2020",
    ]
    for row in report["references"]:
        for key in (
            "coverage_percent",
            "relative_volume_percent",
            "xy_coverage_percent",
            "upvp_coverage_percent",
        ):
            assert isinstance(row[key], float)
            assert 0.0 <= row[key] <= 100.0 or key == "relative_volume_percent"
    assert report["references"][0]["coverage_percent"] == pytest.approx(100.0, abs=0.01)
    assert report["references"][1]["coverage_percent"] == pytest.approx(100.0, abs=0.01)
    assert isinstance(report["volume_cubic_lab"], float)
    assert set(report["primaries_xy"]) == {"red", "green", "blue"}


def test_text_report_defaults_to_srgb():
    result = _run(_profile("sRGB.icm"))
    assert result.returncode == 0, result.stderr
    assert "sRGB" in result.stdout and "100.00%" in result.stdout
    assert "Display P3" not in result.stdout


def test_dci_p3_is_accepted():
    result = _run(_profile("SMPTE431_P3.icm"), "--vs", "dci-p3", "--json")
    assert result.returncode == 0, result.stderr
    (row,) = json.loads(result.stdout)["references"]
    assert row["name"] == "dci-p3"
    assert row["coverage_percent"] == pytest.approx(100.0, abs=0.01)


def test_plot_writes_a_png(tmp_path):
    pytest.importorskip("matplotlib")
    target = tmp_path / "gamut.png"
    result = _run(_profile("DisplayP3.icm"), "--vs", "srgb,rec2020", "--plot", str(target))
    assert result.returncode == 0, result.stderr
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(target) in result.stdout


def test_plot_without_matplotlib_is_one_line(monkeypatch, tmp_path):
    from calib.errors import CalibError
    from calib.gamut.plot import plot_gamut_xy

    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    with pytest.raises(CalibError) as caught:
        plot_gamut_xy({"references": []}, tmp_path / "x.png")
    assert str(caught.value).startswith("--plot needs matplotlib")


def test_plot_with_colour_sciences_matplotlib_stand_in_is_one_line(monkeypatch, tmp_path):
    """colour-science puts a MagicMock where a missing matplotlib would be."""
    from unittest import mock

    from calib.errors import CalibError
    from calib.gamut.plot import plot_gamut_xy

    for name in [n for n in sys.modules if n == "matplotlib" or n.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", mock.MagicMock())
    with pytest.raises(CalibError, match="--plot needs matplotlib"):
        plot_gamut_xy({"references": []}, tmp_path / "x.png")


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["{tmp}/missing.icc"], "missing.icc"),
        (["{tmp}/junk.icc"], "junk.icc"),
        ([str(REF / "lab2lab.icm")], "not an RGB display profile"),
        ([str(REF / "sRGB.icm"), "--vs", "srgb,prophoto"], "prophoto"),
    ],
)
def test_bad_input_is_a_one_line_error(tmp_path, args, expected):
    (tmp_path / "junk.icc").write_bytes(b"\x00junk" * 100)
    result = _run(*[arg.format(tmp=tmp_path) for arg in args])
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert expected in lines[0]
    assert result.stdout == ""


def test_command_module_imports_lightly():
    code = (
        "import sys, calib.commands.gamut as g; "
        "assert g.command.name == 'gamut'; "
        "heavy = {'numpy', 'scipy', 'colour', 'matplotlib'} & set(sys.modules); "
        "assert not heavy, heavy"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr


def test_plot_to_a_bad_path_is_a_one_line_error(tmp_path):
    pytest.importorskip("matplotlib")
    result = _run(_profile("sRGB.icm"), "--plot", str(tmp_path / "no" / "such" / "dir.png"))
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert "dir.png" in result.stderr
