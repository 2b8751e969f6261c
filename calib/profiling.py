"""``calib profile``: a measurement file to an ICC profile, its report and gamut.

Apart from :mod:`calib.calibrate` (which re-exports :func:`profile_file` and writes its
own runs' profiles with :func:`written_profile`), so that ``calib profile`` imports none
of the measuring: the devices, the journal, the sequencing, the simulator.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from calib.errors import CalibError
from calib.records import CalibrationReport, FitResult, PatchCounts
from calib.specs import FitSpec, readable

__all__ = ["profile_file", "written_profile"]


def profile_file(
    measurements: Path, output: Path, fit: FitSpec, *, screen: bool = True
) -> CalibrationReport:
    """Profile a measurement file (``.ti3``, ours or ArgyllCMS's): ``calib profile``.

    The readings are relative to the brightest white patch, as ArgyllCMS normalises, so
    that ``profcheck`` and our figures agree; the held-out figures are k-fold
    cross-validated. With ``screen`` (the default), ``auto`` cross-validates only the
    candidates whose self-fit is not already measurably worse than the best held-out
    figure (:func:`~calib.verify.select_model`).
    """
    from calib.fit import calibration_vcgt, file_scale_readings, fit_readings
    from profiles.argyll import read_ti3

    ti3 = read_ti3(measurements)
    XYZ, white = file_scale_readings(ti3)
    try:
        result = fit_readings(
            ti3.RGB,
            XYZ,
            vcgt=calibration_vcgt(ti3.calibration),
            model=fit.model,
            seed=fit.seed,
            white_XYZ_cd_m2=white,
            description=fit.description or readable(output.stem),
            icc_version=fit.icc_version,
            screen=screen,
        )
    except CalibError as exc:
        raise CalibError(f"{measurements}: {exc}") from None
    warnings: tuple[str, ...] = ()
    if "LUMINANCE_XYZ_CDM2" not in ti3.keywords:
        warnings = (
            f"{measurements}: no LUMINANCE_XYZ_CDM2, so luminances are relative (white = 100)",
        )
    counts = PatchCounts(fit=len(ti3.RGB), verify=0)
    return written_profile(
        result, fit, output, measurements=measurements, patches=counts, warnings=warnings
    )


def written_profile(
    result: FitResult, fit: FitSpec, output: Path, **report: Any
) -> CalibrationReport:
    """Write the fitted profile to ``output``; return the report with its gamut."""
    from calib.gamut import gamut_report
    from profiles.icc import write_profile

    if result.profile is None:
        raise ValueError("the fit was not asked for a profile (no description)")
    calibration = report.get("calibration")
    if calibration is not None:
        from calib.calibration.outputs import with_calibration

        report["cal_file"] = with_calibration(result.profile, calibration, output)
    write_profile(result.profile, output)
    gamut = gamut_report(output, references=fit.references)
    return CalibrationReport(fit=result.report, profile=output, gamut=gamut, **report)
