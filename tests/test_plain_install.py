"""README line 1, exactly: a plain install (no extras) calibrates, charts and plots.

The other tests run in the test venv, which has the test extra; this one makes a fresh venv
and runs the README's first quick-start line in it (the project folder for ``.``), then the
commands that draw charts, so that a feature working only with an extra shows up as broken.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def readme_line_1() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"## Quick start.*?```sh\n(.*?)```", text, re.S)
    assert block
    return block.group(1).splitlines()[0]


@pytest.fixture(scope="module")
def plain(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder where README line 1 has run: ``.venv`` installed from the project."""
    folder = tmp_path_factory.mktemp("plain")
    line = readme_line_1().replace("pip install -q .", f"pip install -q {ROOT}")
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    result = subprocess.run(
        ["bash", "-c", line], cwd=folder, capture_output=True, text=True, timeout=900,
        stdin=subprocess.DEVNULL, env=env,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    assert "Profile        display.icc" in result.stdout
    return folder


def calib(folder: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(folder / ".venv" / "bin" / "calib"), *args], cwd=folder, capture_output=True,
        text=True, timeout=600, stdin=subprocess.DEVNULL,
    )  # fmt: skip


def test_readme_line_1_calibrates_into_a_profile_littlecms_reads(plain: Path) -> None:
    from profiles.icc import read_profile

    profile = read_profile(plain / "display.icc")
    assert profile.version[0] == 2 and profile.is_matrix_trc


def test_the_plain_install_draws_the_gamut_plot_and_the_tradeoff_charts(plain: Path) -> None:
    gamut = calib(plain, "gamut", "display.icc", "--plot", "gamut.png")
    assert gamut.returncode == 0, gamut.stderr
    assert (plain / "gamut.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    tradeoff = calib(plain, "tradeoff", "--display", "ips", "--patch-counts", "8,16", "--out", "t")
    assert tradeoff.returncode == 0, tradeoff.stderr
    charts = sorted((plain / "t").glob("*.png"))
    assert charts and all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in charts)
    assert "Traceback" not in gamut.stderr + tradeoff.stderr
