"""The calibration part of the ``calibrate`` report: the target, before and after, readings."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from calib.calibration.run import CalibrationResult

__all__ = ["calibration_lines"]


def _value(value: Any, spec: str = "") -> str:
    return "-" if value is None else format(value, spec)


def _row(name: str, before: str, after: str) -> str:
    return f"  {name:<22} {before:>16} {after:>16}"


def _figure_rows(before: dict[str, Any], after: dict[str, Any]) -> list[str]:
    def xy(f: dict[str, Any]) -> str:
        return f"{f['white_xy'][0]:.4f},{f['white_xy'][1]:.4f}"

    rows = [
        _row("", "before", "after"),
        _row("white x,y", xy(before), xy(after)),
        _row("white CCT", f"{before['white_CCT_K']:.0f} K", f"{after['white_CCT_K']:.0f} K"),
        _row(
            "white ΔE2000 to target",
            _value(before["white_delta_E2000"], ".2f"),
            _value(after["white_delta_E2000"], ".2f"),
        ),
        _row("white", f"{before['white_cd_m2']:.1f} cd/m²", f"{after['white_cd_m2']:.1f} cd/m²"),
        _row("black", f"{before['black_cd_m2']:.3f} cd/m²", f"{after['black_cd_m2']:.3f} cd/m²"),
        _row(
            "contrast",
            f"{_value(before['contrast'], '.0f')}:1",
            f"{_value(after['contrast'], '.0f')}:1",
        ),
    ]
    for level in ("10%", "50%", "90%"):
        rows.append(
            _row(
                f"gamma at {level}",
                _value(before["gamma"][level], ".2f"),
                _value(after["gamma"][level], ".2f"),
            )
        )
    for name, key in (("grey balance ΔC*", "grey_balance_dC"), ("tone ΔE2000", "tone_delta_E2000")):
        b, a = before.get(key, {}), after.get(key, {})
        rows.append(
            _row(
                f"{name} mean/max",
                f"{_value(b.get('mean'), '.2f')}/{_value(b.get('max'), '.2f')}",
                f"{_value(a.get('mean'), '.2f')}/{_value(a.get('max'), '.2f')}",
            )
        )
    return rows


def calibration_lines(calibration: CalibrationResult, profile_readings: int | None) -> list[str]:
    """Return the report's calibration section (as ``dispcal -R`` then ``-r`` print)."""
    resolved = calibration.resolved
    refinement = calibration.refinement
    readings = calibration.readings
    lines = [
        f"Calibration    target {resolved.target.describe()}",
        f"               aimed at x,y {resolved.white_xy[0]:.4f},{resolved.white_xy[1]:.4f}, "
        f"{resolved.white_cd_m2:.1f} cd/m²; curves applied by {calibration.applied}",
    ]
    lines += [f"               note: {note}" for note in resolved.notes]
    lines += _figure_rows(calibration.before, calibration.after)
    met = "met" if refinement.met else "not met"
    passes = len(refinement.passes)
    lines.append(
        f"  refinement: {passes} pass{'es' * (passes != 1)}, grey mean ΔE2000 "
        f"{float(refinement.passes[-1].delta_E.mean()):.2f} "
        f"(target {refinement.accuracy_dE:g}: {met})"
        if passes
        else "  refinement: no pass (budget 0): the curves are the model's"
    )
    kept = calibration.levels_kept
    lines.append(f"  8-bit levels kept: R {kept[0]}, G {kept[1]}, B {kept[2]} of 256")
    total = readings["characterisation"] + readings["refinement"]
    profile = "" if profile_readings is None else f"; profile {profile_readings}"
    latency = f"latency {readings['latency']}, " if readings.get("latency") else ""
    lines.append(
        f"  readings: {latency}characterisation {readings['characterisation']}, refinement "
        f"{readings['refinement']} (calibration {total}){profile}"
    )
    return lines
