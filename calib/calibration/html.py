"""``calibrate --html``: the verification report of the run just made.

The held-out verification patches of the profiling plan (measured through the final
curves, never fitted) against what the written profile predicts, with the calibration's
before/after figures and curves: the same report ``calib verify --html`` writes.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from calib.records import CalibrationReport

__all__ = ["write_calibration_html"]


def _flat(figures: dict[str, Any]) -> dict[str, float | str]:
    out: dict[str, float | str] = {}
    for key, value in figures.items():
        if isinstance(value, dict):
            for inner, number in value.items():
                if number is not None:
                    out[f"{key} {inner}"] = number
        elif isinstance(value, list):
            out[key] = ", ".join(f"{v:.4f}" for v in value)
        elif value is not None:
            out[key] = value
    return out


def write_calibration_html(path: Path, report: CalibrationReport) -> Path:
    """Write the HTML report of a ``calibrate`` run to ``path``; return it."""
    from calib.errors import CalibError
    from calib.verification.expected import ProfileColour, expected_patches
    from calib.verification.html import write_html_report
    from calib.verification.report import CalibrationSection, build_report, gamut_section
    from profiles.icc import read_profile

    if report.verification is None or len(report.verification[0]) == 0:
        raise CalibError("--html needs held-out verification patches (--verify N, N > 0)")
    RGB, XYZ, ids = report.verification
    colour = ProfileColour(read_profile(report.profile))
    expected = expected_patches(colour, RGB, "profile")
    section = None
    if report.calibration is not None:
        calibration = report.calibration
        section = CalibrationSection(
            target=calibration.resolved.target.describe(),
            curves=np.asarray(calibration.curves),
            before=_flat(calibration.before),
            after=_flat(calibration.after),
            readings={**calibration.readings, "profile": report.patches.measured or 0},
        )
    built = build_report(
        names=list(ids),
        chart_RGB=RGB,
        expected=expected,
        measured_XYZ_cd_m2=XYZ,
        criteria="displaycal",
        white_XYZ_cd_m2=report.white_black[0],
        black_XYZ_cd_m2=report.white_black[1],
        title=f"tristim calibration: {report.profile.name}",
        device=report.meter or "",
        profile=str(report.profile),
        chart=f"held-out verification ({len(RGB)} patches, not fitted)",
        against="profile",
        calibration=section,
        gamut=gamut_section(colour, "srgb"),
        measurements=str(report.measurements),
    )
    write_html_report(path, built)
    return path
