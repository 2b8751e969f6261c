"""The HTML verification report in a real browser: headless Chromium, no network.

The report is built from literal readings (no measuring): sRGB content on a display whose
readings are the expected colours with small errors, a calibration section and a gamut.
Chromium loads it with every host name unresolvable; its console and its network log
must stay empty of the page's messages and requests, and screenshots at desktop and phone
widths must show a picture, not a blank page. A control page with a console error and an
image from the web shows that both checks see what they look for.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from calib.colorimetry import D50_XYZ
from calib.verification.charts import chart_named
from calib.verification.expected import ExpectedPatches, reference_RGB_to_PCS
from calib.verification.html import render_html, write_html_report
from calib.verification.report import CalibrationSection, GamutSection, build_report

CHROMIUM = "/usr/bin/chromium"


def _report():
    chart = chart_named("extended")
    expected_XYZ = reference_RGB_to_PCS("srgb", chart.RGB)
    error = np.random.default_rng(3).normal(0.0, 0.004, expected_XYZ.shape)
    white_cd_m2 = 150.0
    measured = (expected_XYZ + error * expected_XYZ[:, 1:2]) * white_cd_m2
    measured[14] = np.asarray(D50_XYZ) * white_cd_m2  # the white patch reads D50 exactly
    outside = np.zeros(len(chart), dtype=bool)
    outside[[40, 42]] = True
    expected = ExpectedPatches(chart.RGB.copy(), expected_XYZ, outside, np.asarray(D50_XYZ))
    x = np.linspace(0.0, 1.0, 1024)
    calibration = CalibrationSection(
        target="D65, gamma 2.2 (advertised), native luminance",
        curves=np.stack([x**1.04, x, x**0.96], axis=1),
        before={"white ΔE2000": 4.6, "gamma at 50 %": 2.31},
        after={"white ΔE2000": 0.21, "gamma at 50 %": 2.2},
        readings={"calibration": 48, "profile": 60, "verification": 51},
    )
    gamut = GamutSection(
        display_xy=((0.678, 0.321), (0.267, 0.686), (0.151, 0.058)),
        reference_name="sRGB <script>",  # escaped, never markup
        reference_xy=((0.64, 0.33), (0.30, 0.60), (0.15, 0.06)),
        display_white_xy=(0.3127, 0.329),
    )
    return build_report(
        names=chart.patch_names,
        chart_RGB=chart.RGB,
        expected=expected,
        measured_XYZ_cd_m2=measured,
        formulas=("2000", "76"),
        title="Verification of test.icc",
        device="simulated colorimeter",
        profile="test.icc",
        chart="extended (51 patches)",
        against="srgb",
        calibration=calibration,
        gamut=gamut,
        notes=("Calibration    curves loaded",),
    )


def test_html_is_self_contained():
    text = render_html(_report())
    assert "<script" not in text.lower()
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", text, re.IGNORECASE)
    assert "http://" not in text and "https://" not in text
    assert "url(" not in text and "@import" not in text and "<link" not in text
    assert "sRGB &lt;script&gt;" in text
    for heading in ("Criteria", "ΔE2000 per patch", "Grey balance", "Calibration", "Gamut"):
        assert heading in text
    assert text.count("<svg") == 5  # ΔE bars, grey balance, tone curve, curves, xy diagram
    assert text.count('class="swatches"') == 51


def _chromium(page: Path, shot: Path, width: int, profile_dir: Path) -> tuple[str, list[str]]:
    """Load ``page`` headless with no host resolvable; return stderr and the page's requests."""
    net_log = profile_dir / "net.json"
    result = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--disable-gpu",
            "--no-sandbox",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-quic",
            "--hide-scrollbars",
            f"--user-data-dir={profile_dir}",
            "--host-resolver-rules=MAP * ~NOTFOUND",
            "--virtual-time-budget=2000",
            "--enable-logging=stderr",
            "--v=0",
            f"--log-net-log={net_log}",
            f"--screenshot={shot}",
            f"--window-size={width},2200",
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    events = json.loads(net_log.read_text()).get("events", [])
    # The page's own requests carry its file:// isolation key (the browser's background
    # requests to its vendor's services, which these flags do not all stop, do not).
    requested = sorted(
        {
            e["params"]["url"]
            for e in events
            if "url" in e.get("params", {})
            and "file://" in str(e["params"].get("network_isolation_key", ""))
            and not e["params"]["url"].startswith("file:")
        }
    )
    return result.stderr, requested


def _console(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


@pytest.fixture(scope="module")
def browser() -> str:
    if shutil.which(CHROMIUM) is None:
        pytest.fail("chromium is not installed (apt-get install chromium; .ci/run installs it)")
    return CHROMIUM


def test_the_checks_see_console_errors_and_requests(browser, tmp_path):
    page = tmp_path / "control.html"
    page.write_text(
        '<!DOCTYPE html><p>control</p><img src="http://example.com/a.png">'
        '<script>console.error("control error")</script>'
    )
    stderr, requested = _chromium(page, tmp_path / "c.png", 400, tmp_path / "profile")
    assert any("control error" in line for line in _console(stderr))
    assert requested == ["http://example.com/a.png"]


def _distinct_colours(shot: Path) -> tuple[int, float]:
    from PIL import Image

    with Image.open(shot) as image:
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
    distinct = len(np.unique(pixels[::7], axis=0))
    white_share = float(np.mean(np.all(pixels > 250, axis=1)))
    return distinct, white_share


@pytest.mark.parametrize("width", [1280, 390])
def test_chromium_renders_the_report_offline(browser, tmp_path, width):
    page = write_html_report(tmp_path / "report.html", _report())
    shot = tmp_path / f"report-{width}.png"
    stderr, requested = _chromium(page, shot, width, tmp_path / "profile")
    assert _console(stderr) == []
    assert requested == []
    distinct, white_share = _distinct_colours(shot)
    assert distinct > 200  # swatches, charts, text: a picture, not a blank page
    assert white_share < 0.97
