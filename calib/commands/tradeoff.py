"""``calib tradeoff``: accuracy against measuring time for every model."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import click

from calib.commands.options import SIM_PRESETS


@click.command("tradeoff")
@click.argument(
    "measurements", required=False, type=click.Path(dir_okay=False, exists=True, path_type=Path)
)
@click.option(
    "--display",
    "preset",
    type=click.Choice(SIM_PRESETS),
    default=None,
    help="Simulated display to measure (default ips when no MEASUREMENTS file is given).",
)
@click.option("--models", default=None, help="Models to compare, comma separated (default: all).")
@click.option(
    "--patch-counts",
    default=None,
    help="Space-filling patch counts to try, comma separated (default 8,16,32,64,128,256).",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Write tradeoff.csv, tradeoff.json and tradeoff.png here.",
)
@click.option("--seed", default=0, show_default=True)
@click.option("--json", "as_json", is_flag=True, help="Print the points as one JSON object.")
def command(measurements, preset, models, patch_counts, out_dir, seed, as_json) -> None:
    """Chart accuracy against measuring time and patch count for every model.

    With --display, measures the simulated display at each patch count and
    scores each model against the display's truth; with MEASUREMENTS (.ti3),
    trains on subsets and scores on the patches left out.
    """
    from calib.errors import CalibError
    from calib.model import DISPLAY_MODEL_METHODS
    from calib.tradeoff import tradeoff_display, tradeoff_measurements

    if measurements is not None and preset is not None:
        raise click.UsageError("give either MEASUREMENTS or --display, not both")
    names = None
    if models:
        names = tuple(m.strip() for m in models.split(",") if m.strip())
        unknown = [m for m in names if m not in DISPLAY_MODEL_METHODS]
        if unknown:
            raise CalibError(
                f"unknown model {', '.join(unknown)}: "
                f"choose from {', '.join(DISPLAY_MODEL_METHODS)}"
            )
    counts = None
    if patch_counts:
        try:
            counts = tuple(int(v) for v in patch_counts.split(","))
        except ValueError:
            raise click.BadParameter(
                f"not a list of whole numbers: {patch_counts!r}", param_hint="--patch-counts"
            ) from None
    if measurements is not None:
        from calib.fit import file_scale_readings
        from profiles.argyll import read_ti3

        ti3 = read_ti3(measurements)
        XYZ, white = file_scale_readings(ti3)
        points = tradeoff_measurements(
            ti3.RGB, XYZ, models=names, patch_counts=counts, seed=seed, white_XYZ_cd_m2=white
        )
        source = str(measurements)
    else:
        preset = preset or "ips"
        if counts:
            points = tradeoff_display(preset, models=names, seed=seed, patch_counts=counts)
        else:
            points = tradeoff_display(preset, models=names, seed=seed)
        source = f"simulated display {preset}"
    rows = [p.as_dict() for p in points]
    result = {"source": source, "points": rows}
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        from profiles.atomic import write_atomic

        write_atomic(out_dir / "tradeoff.json", json.dumps(result, indent=1))
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        write_atomic(out_dir / "tradeoff.csv", buffer.getvalue())
        from calib.tradeoff_plot import plot_tradeoff

        plot_tradeoff(points, out_dir / "tradeoff.png", title=f"Speed against accuracy: {source}")
    if as_json:
        click.echo(json.dumps(result))
        return
    click.echo(f"Trade-off on {source}")
    width = max(15, *(len(p.model) + 2 for p in points)) if points else 15
    click.echo(f"{'model':<{width}}{'patches':>8}{'time s':>9}{'ΔE mean':>9}{'ΔE p95':>9}")
    for p in points:
        time_text = f"{p.measuring_time_s:9.1f}" if p.measuring_time_s is not None else f"{'-':>9}"
        flags = ("  pareto" if p.pareto else "") + ("  auto" if p.auto_choice else "")
        click.echo(
            f"{p.model:<{width}}{p.patches:>8}{time_text}"
            f"{p.dE2000_mean:>9.3f}{p.dE2000_p95:>9.3f}{flags}"
        )
    if out_dir is not None:
        click.echo(f"Written        {out_dir}/tradeoff.csv, .json, .png")
