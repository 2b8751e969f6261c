"""``calib load PROFILE.icc|FILE.cal``: set calibration curves into the X11 gamma ramps.

As ``dispwin`` does: the profile's ``vcgt`` (or the ``.cal``'s curves) go into the RandR
gamma ramps of the screen's outputs and stay there; ``--reset`` loads linear ramps;
``--show`` prints what is loaded and, given a file too, whether it matches.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

__all__ = ["command", "describe_ramps", "MATCH_TOLERANCE"]

#: Loaded ramps match curves when every entry is within this many 16-bit steps.
MATCH_TOLERANCE = 2


@click.command("load")
@click.argument(
    "source", metavar="PROFILE.icc|FILE.cal", required=False, type=click.Path(path_type=Path)
)
@click.option("--screen", default=None, help="X display and screen, e.g. :0 (default: $DISPLAY).")
@click.option("--output", default=None, help="RandR output, e.g. HDMI-1 (default: all).")
@click.option("--reset", is_flag=True, help="Load linear ramps (no calibration).")
@click.option("--show", is_flag=True, help="Print the ramps loaded now (and whether they match).")
@click.option("--json", "as_json", is_flag=True, help="With --show: one JSON object.")
def command(
    source: Path | None,
    screen: str | None,
    output: str | None,
    reset: bool,
    show: bool,
    as_json: bool,
) -> None:
    """Set the calibration curves of PROFILE.icc (vcgt) or FILE.cal into the gamma ramps.

    The ramps stay loaded after the command ends. X11 only for now.
    """
    from calib.video_lut import read_curves
    from drivers.screen.randr import read_ramps, write_ramps

    if reset and source is not None:
        raise click.UsageError("--reset loads linear ramps: give no file with it")
    if not (reset or show or source is not None):
        raise click.UsageError("give PROFILE.icc or FILE.cal, --reset or --show")
    if as_json and not show:
        raise click.UsageError("--json goes with --show")
    curves = None if source is None else read_curves(source)
    if show:
        report = describe_ramps(read_ramps(display_name=screen, output=output), curves)
        if source is not None:
            report["compared_with"] = str(source)
        if as_json:
            click.echo(json.dumps(report, indent=2))
        else:
            click.echo(_format(report))
        return
    written = write_ramps(curves, display_name=screen, output=output)
    where = screen or "$DISPLAY"
    for name, ramp in written.items():
        what = "linear ramps" if curves is None else f"the curves of {source}"
        click.echo(f"loaded {what} into output {name} on {where} ({len(ramp)} entries)")


def describe_ramps(
    ramps: dict[str, NDArray[np.uint16]], curves: NDArray[np.float64] | None = None
) -> dict[str, Any]:
    """Return what ``--show`` prints: per output its entries, ranges, identity, match.

    Parameters
    ----------
    ramps
        ``{output: (size, 3) uint16}`` as read.
    curves
        Curves to compare with (resampled to each ramp's size); ``None``: no comparison.
    """
    import numpy as np

    from drivers.curves import curves_to_ramp, identity_curves

    outputs: dict[str, Any] = {}
    for name, ramp in ramps.items():
        values = np.asarray(ramp, dtype=np.int64)
        linear = curves_to_ramp(identity_curves(2), len(values)).astype(np.int64)
        item: dict[str, Any] = {
            "entries": len(values),
            "min": {c: int(values[:, i].min()) for i, c in enumerate("RGB")},
            "max": {c: int(values[:, i].max()) for i, c in enumerate("RGB")},
            "identity": bool(np.abs(values - linear).max() <= MATCH_TOLERANCE),
        }
        if curves is not None:
            difference = np.abs(values - curves_to_ramp(curves, len(values)).astype(np.int64))
            entry, channel = np.unravel_index(int(np.argmax(difference)), difference.shape)
            item["largest_difference"] = int(difference.max())
            item["largest_difference_at"] = {"entry": int(entry), "channel": "RGB"[channel]}
            item["matches"] = bool(difference.max() <= MATCH_TOLERANCE)
        outputs[name] = item
    return {"outputs": outputs}


def _format(report: dict[str, Any]) -> str:
    lines = []
    for name, item in report["outputs"].items():
        ranges = ", ".join(
            f"{c} {item['min'][c] / 65535:.4f}..{item['max'][c] / 65535:.4f}" for c in "RGB"
        )
        state = "linear (no calibration)" if item["identity"] else "not linear (calibrated)"
        lines.append(f"output {name}: {item['entries']} entries, {ranges}; {state}")
        if "matches" in item:
            at = item["largest_difference_at"]
            verdict = "matches" if item["matches"] else "does NOT match"
            lines.append(
                f"  {verdict} {report['compared_with']} (largest difference "
                f"{item['largest_difference']}/65535, {at['channel']} entry {at['entry']}; "
                f"tolerance {MATCH_TOLERANCE}/65535)"
            )
    return "\n".join(lines)
