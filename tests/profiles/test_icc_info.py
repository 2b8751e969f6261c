"""``calib info``: a written profile, ArgyllCMS's sRGB, and a file that is no profile."""

from __future__ import annotations

import datetime as dt
import json
import re
from pathlib import Path

import numpy as np
import pytest

from profiles.icc import ParametricCurve, TabulatedCurve, build_display_profile, write_profile
from tests.helpers import run_calib

SRGB_ICM = Path("/usr/share/color/argyll/ref/sRGB.icm")


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> Path:
    colorants = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    )
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colorants.sum(axis=1),
        curves=[
            ParametricCurve(0, (2.2,)),
            ParametricCurve(3, (2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045)),
            TabulatedCurve.from_curve(ParametricCurve(0, (2.21,)), 4096),
        ],
        luminance_cd_m2=123.4,
        description="Info test display",
        created=dt.datetime(2024, 1, 2, 3, 4, 5, tzinfo=dt.UTC),
        vcgt=0.02 + 0.96 * np.linspace(0, 1, 256)[:, None] ** np.array([1.0, 0.95, 1.05]),
    )
    profile.tags["priv"] = b"priv" + bytes(4) + bytes(10)
    return write_profile(profile, tmp_path_factory.mktemp("info") / "display.icc")


def test_info_on_a_written_profile(written):
    result = run_calib("info", str(written))
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "Info test display" in out
    assert "4.3.0" in out
    assert "mntr (display)" in out
    assert "123.40 cd/m²" in out
    assert "(verifies)" in out
    assert "R TRC                   gamma 2.2 (para type 0)" in out
    assert "G TRC                   para type 3" in out
    assert "B TRC                   tabulated, 4096 entries, effective gamma ≈ 2.21" in out
    # The D65 white, un-adapted through chad⁻¹, and the sRGB red primary's xy.
    assert "Display white (chad⁻¹)  XYZ 0.9505 1.0000 1.0890   xy 0.3127 0.3290" in out
    assert "R colorant (chad⁻¹)     XYZ 0.4124 0.2126 0.0193   xy 0.6401 0.3300" in out
    vcgt = "table, 256 entries (16-bit): R 0.0200-0.9800, G 0.0200-0.9800, B 0.0200-0.9800"
    assert f"Calibration (vcgt)      {vcgt}\n" in out
    assert f"'vcgt' 'vcgt'     1554 bytes  {vcgt}\n" in out
    assert "'priv' 'priv'       18 bytes  kept raw" in out


def test_info_json(written):
    result = run_calib("info", "--json", str(written))
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info["description"] == "Info test display"
    assert info["profile_id"]["verifies"] is True
    assert info["luminance_cd_m2"] == pytest.approx(123.4, abs=1e-4)
    assert info["trc"]["R"]["function_type"] == 0
    assert info["trc"]["B"]["entries"] == 4096
    assert info["colorants"]["G"]["xy"] == pytest.approx([0.30, 0.60], abs=1e-4)
    assert info["unknown_tags"] == [{"signature": "priv", "type": "priv", "size": 18}]
    vcgt = info["vcgt"]
    assert (vcgt["entries"], vcgt["entry_bits"], vcgt["formula"]) == (256, 16, None)
    assert vcgt["min"] == pytest.approx([0.02] * 3, abs=0.5 / 65535)
    assert vcgt["max"] == pytest.approx([0.98] * 3, abs=0.5 / 65535)
    assert (vcgt["identity"], vcgt["monotone"]) == (False, True)
    assert info["problems"] == []


@pytest.mark.argyll
def test_info_on_argyll_srgb():
    if not SRGB_ICM.exists():
        pytest.fail(f"{SRGB_ICM} is missing (apt-get install argyll-ref)")
    result = run_calib("info", str(SRGB_ICM))
    assert result.returncode == 0, result.stderr
    assert "sRGB IEC61966-2.1" in result.stdout
    assert "2.2.0" in result.stdout
    assert "tabulated, 1024 entries" in result.stdout
    assert "'arts' 'sf32'" in result.stdout  # an ArgyllCMS private tag, kept raw
    assert "vcgt" not in result.stdout  # ArgyllCMS's sRGB carries no calibration


@pytest.mark.parametrize(
    "content",
    [b"", b"hello, not a profile\n" * 10, bytes(128) + b"\xff" * 8],
    ids=["empty", "text", "zero header"],
)
def test_info_on_a_non_profile(tmp_path, content):
    path = tmp_path / "not-a-profile.icc"
    path.write_bytes(content)
    result = run_calib("info", str(path))
    assert result.returncode != 0
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("calib: error: ")
    assert str(path) in lines[0]
    assert "Traceback" not in result.stderr


def test_info_on_a_missing_file(tmp_path):
    result = run_calib("info", str(tmp_path / "missing.icc"))
    assert result.returncode != 0
    assert len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr


def test_info_on_a_zero_trc_says_there_is_no_gamma(tmp_path: Path) -> None:
    colorants = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    )
    zero = TabulatedCurve(np.zeros(16))
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colorants.sum(axis=1),
        curves=[zero, zero, zero],
        luminance_cd_m2=100.0,
        description="zero TRC",
    )
    path = write_profile(profile, tmp_path / "zero.icc")
    result = run_calib("info", str(path))
    assert result.returncode == 0, result.stderr
    assert not re.search(r"\bnan\b", result.stdout)
    assert "no effective gamma (the curve is 0 or 1 at 50 % input" in result.stdout
