"""``calib measure``: read a chart (or the default plan) into a .ti3, like dispread."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import click

from calib.commands.calibrate import interrupted
from calib.commands.options import (
    click_progress,
    device_options,
    given_options,
    plan_options,
    terminal_prompt,
)


@click.command("measure")
@click.argument(
    "chart", required=False, type=click.Path(dir_okay=False, exists=True, path_type=Path)
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Measurement file to write (default: CHART with .ti3, or measurements.ti3).",
)
@device_options
@plan_options
@click.option("--json", "as_json", is_flag=True, help="Print a summary as one JSON object.")
def command(
    chart: Path | None, output: Path | None, as_json: bool, dry_run: bool, **options: Any
) -> None:
    """Measure the patches of CHART (an ArgyllCMS .ti1) and write an ArgyllCMS .ti3.

    Without CHART, measures the default calibration plan, or with --accuracy or
    --time-budget measures adaptively. The result feeds ``calib profile`` or
    ArgyllCMS ``colprof``.
    """
    from calib.report import adaptive_line
    from calib.specs import specs_from_options

    if output is None:
        output = chart.with_suffix(".ti3") if chart is not None else Path("measurements.ti3")
    if chart is not None and (
        options["accuracy"] is not None or options["time_budget_s"] is not None
    ):
        raise click.UsageError("--accuracy and --time-budget measure adaptively: not with a CHART")
    specs = specs_from_options(
        options, given=given_options(), output=output, chart=chart, command="measure"
    )
    if dry_run:
        from calib.dry_run import dry_run_lines

        click.echo("\n".join(dry_run_lines(specs)))
        return
    from calib.calibrate import measure
    from profiles.argyll import write_ti3

    progress = click_progress(sys.stderr.isatty() and not as_json)
    try:
        result = measure(specs, progress=progress, ask=terminal_prompt())
    except KeyboardInterrupt:
        interrupted(specs.journal)
    from calib.journal import finishing_hint

    with finishing_hint(specs.journal):
        write_ti3(
            output,
            result.plan.RGB,
            result.XYZ_cd_m2,
            sample_ids=result.plan.sample_ids,
            instrument=result.instrument,
            description="tristim measurements",
        )
    summary: dict[str, Any] = {
        "measurements": str(output),
        "journal": str(result.journal),
        "patches": len(result.plan),
        "measured": result.measured,
        "from_journal": result.from_journal,
        "measuring_time_s": round(result.measuring_time_s, 2),
        "meter": result.instrument,
    }
    if result.adaptive is not None:
        summary["adaptive"] = result.adaptive.summary()
    if as_json:
        click.echo(json.dumps(summary))
        return
    click.echo(
        f"Measured {result.measured} of {len(result.plan)} patches in "
        f"{result.measuring_time_s:.1f} s of instrument time with {result.instrument}"
    )
    if result.adaptive is not None:
        fitted = int(result.plan.mask("fit").sum())
        click.echo(adaptive_line(summary["adaptive"], fitted))
    click.echo(f"Measurements   {output}")
