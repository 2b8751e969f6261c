"""The display report: what was fitted, how well (held out), and the gamut.

Builds the :class:`calib.records.FitReport` of a fitted model and formats the records for
people; no device I/O and no printing here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from calib.colorimetry import CCT_K, xy_from_XYZ
from calib.records import CalibrationReport, FitReport

if TYPE_CHECKING:
    from calib.model.base import DisplayModel
    from calib.verify import ModelChoice

__all__ = [
    "adaptive_line",
    "display_report",
    "format_calibration_report",
    "format_display_report",
]


def _round(value: float, digits: int = 4) -> float:
    return float(round(float(value), digits))


def _rounded(stats: dict[str, Any]) -> dict[str, Any]:
    return {k: (_round(v) if isinstance(v, float) else v) for k, v in stats.items()}


def display_report(
    model: DisplayModel,
    *,
    requested_model: str,
    heldout: dict[str, Any],
    fit: dict[str, Any],
    choice: ModelChoice | None = None,
    warnings: tuple[str, ...] = (),
) -> FitReport:
    """Return the report of a fitted display model.

    ``heldout`` and ``fit`` are ΔE2000 statistics (mean, p95, max, count) with
    a ``method`` entry saying where the held-out patches came from; ``warnings`` follow
    the model's own notes.
    """
    white = model.white_XYZ_cd_m2
    black = model.black_XYZ_cd_m2
    primaries = {
        name: [_round(v) for v in xy_from_XYZ(model.matrix_cd_m2[:, i])]
        for i, name in enumerate(("red", "green", "blue"))
    }
    grey_Y = model.XYZ_cd_m2(np.full(3, 0.5))[1]
    relative_mid = (grey_Y - black[1]) / (white[1] - black[1])
    effective_gamma = np.log(relative_mid) / np.log(0.5) if relative_mid > 0 else float("nan")
    model_choice = None
    if choice is not None:
        model_choice = {
            "reason": choice.reason,
            "candidates_cv_dE2000": {
                name: _rounded(stats) for name, stats in choice.candidates.items()
            },
        }
        if choice.ruled_out:
            model_choice["candidates_ruled_out"] = {
                name: out.to_json() for name, out in choice.ruled_out.items()
            }
    return FitReport(
        model=model.method,
        model_requested=requested_model,
        primaries_xy=primaries,
        white={
            "xy": [_round(v) for v in xy_from_XYZ(white)],
            "CCT_K": _round(CCT_K(white), 1),
            "luminance_cd_m2": _round(white[1], 3),
        },
        black_cd_m2=_round(black[1], 5),
        contrast=_round(white[1] / black[1], 1) if black[1] > 0 else None,
        effective_gamma=_round(effective_gamma, 3),
        curves=model.describe_curves(),
        heldout_dE2000=_rounded(heldout),
        fit_dE2000=_rounded(fit),
        model_choice=model_choice,
        warnings=tuple(model.notes) + tuple(warnings),
    )


def format_display_report(report: FitReport, warnings: tuple[str, ...] | None = None) -> str:
    """Format a :class:`FitReport` for a terminal (with ``warnings``: those instead)."""
    return "\n".join(
        _display_lines(report.to_json(), report.warnings if warnings is None else warnings)
    )


def _display_lines(report: dict[str, Any], warnings: tuple[str, ...]) -> list[str]:
    lines = []
    lines.append(f"Model          {report['model']} (requested: {report['model_requested']})")
    if "model_choice" in report:
        lines.append(f"  chosen for    {report['model_choice']['reason']}")
        candidates = report["model_choice"]["candidates_cv_dE2000"]
        ruled_out = report["model_choice"].get("candidates_ruled_out", {})
        width = max(13, *(len(name) for name in (*candidates, *ruled_out)))
        for name, stats in candidates.items():
            lines.append(
                f"  {name:<{width}} cross-validated ΔE2000 mean {stats['mean']:.3f}  "
                f"p95 {stats['p95']:.3f}  max {stats['max']:.3f}"
            )
        for name, out in ruled_out.items():
            what = (
                "ruled out, not cross-validated: self-fit ΔE2000 mean"
                if out["folds"] == 0
                else f"ruled out after {out['folds']} fold{'s' * (out['folds'] > 1)}: held-out "
                "ΔE2000 mean"
            )
            lines.append(
                f"  {name:<{width}} {what} {out['mean']:.3f} on {out['patches']} patches, "
                f"{out['excess']:+.3f} ± {out['standard_error']:.3f} per patch over "
                f"{out['against']}'s held-out"
            )
    for name, xy in report["primaries_xy"].items():
        lines.append(f"{name.capitalize():<15}x {xy[0]:.4f}  y {xy[1]:.4f}")
    white = report["white"]
    lines.append(
        f"White          x {white['xy'][0]:.4f}  y {white['xy'][1]:.4f}  "
        f"{white['CCT_K']:.0f} K  {white['luminance_cd_m2']:.2f} cd/m²"
    )
    contrast = report["contrast"]
    contrast_text = f"{contrast:.0f}:1" if contrast else "infinite"
    lines.append(f"Black          {report['black_cd_m2']:.4f} cd/m²   contrast {contrast_text}")
    lines.append(f"Gamma          {report['effective_gamma']:.3f} (effective, at 50 % grey)")
    for name, text in zip(("R", "G", "B"), report["curves"], strict=True):
        lines.append(f"  curve {name}      {text}")
    held = report["heldout_dE2000"]
    lines.append(
        f"ΔE2000 held out mean {held['mean']:.3f}  p95 {held['p95']:.3f}  max {held['max']:.3f}"
        f"  ({held['count']} patches, {held.get('method', 'held out')})"
    )
    fit = report["fit_dE2000"]
    lines.append(
        f"ΔE2000 self-fit mean {fit['mean']:.3f}  p95 {fit['p95']:.3f}  max {fit['max']:.3f}"
        f"  ({fit['count']} fitted patches; optimistic)"
    )
    for warning in warnings:
        lines.append(f"Warning        {warning}")
    return lines


def adaptive_line(summary: dict[str, Any], fitted: int) -> str:
    """Return the one line that says how an adaptive run ended."""
    reread = summary["rereads"]
    rounds = len(summary["rounds"])
    return (
        f"Adaptive       {fitted} patches fitted, {rounds} round{'s' * (rounds != 1)}; "
        f"{summary['stopped_because']}; {reread} reading{'s' * (reread != 1)} re-read"
    )


def format_calibration_report(report: CalibrationReport) -> str:
    """Format the whole report of ``calib calibrate`` (live) or ``calib profile`` (a file)."""
    from calib.gamut import format_gamut_report

    lines = [format_display_report(report.fit, report.all_warnings)]
    lines.append(format_gamut_report(report.gamut))
    if report.measuring_time_s is None:  # from a file
        lines.append(f"Profile        {report.profile}")
        return "\n".join(lines)
    if report.adaptive is not None:
        lines.append(adaptive_line(report.adaptive, report.patches.fit))
    lines.append(
        f"Measured       {report.patches.measured} patches in "
        f"{report.measuring_time_s:.1f} s of instrument time"
    )
    if report.calibration is not None:
        from calib.calibration.report import calibration_lines

        lines += calibration_lines(report.calibration, report.patches.measured)
        lines.append(f"Calibration    {report.cal_file} (and the profile's vcgt)")
    lines.append(f"Measurements   {report.measurements}")
    lines.append(f"Profile        {report.profile}")
    return "\n".join(lines)
