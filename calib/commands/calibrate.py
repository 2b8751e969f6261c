"""``calib calibrate``: measure, fit, write the profile, report.

With no meter named, it measures the built-in simulated display. Every
reading goes to a journal (.ti3) as it arrives; ``--resume JOURNAL`` continues
an interrupted run without measuring again what the journal holds.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, NoReturn

import click

from calib.commands.options import (
    calibration_options,
    click_progress,
    device_options,
    given_options,
    icc_version_option,
    json_option,
    model_option,
    plan_options,
    references_from,
    terminal_prompt,
    vs_option,
)
from calib.specs import JournalSpec


def interrupted(journal: JournalSpec) -> NoReturn:
    """Say where the readings are and how to resume; exit 130 (Ctrl-C)."""
    click.echo(
        f"\ncalib: interrupted; the readings so far are in {journal.path}. "
        f"Resume with: {journal.resume_hint()}",
        err=True,
    )
    sys.exit(130)


@click.command("calibrate")
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=Path("display.icc"),
    show_default=True,
    help="ICC profile to write; the measurements go beside it as .ti3.",
)
@device_options
@model_option
@icc_version_option
@json_option
@vs_option
@plan_options
@calibration_options
@click.option("--description", default=None, help="Profile description.")
@click.option(
    "--html",
    "html",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write the verification report of this run (one self-contained page).",
)
def command(as_json: bool, dry_run: bool, html: Path | None, **options: Any) -> None:
    """Measure the display, fit a model, write an ICC profile and print the report.

    By default a fixed plan (white, black, ramps, space filling, then verification
    patches); with --accuracy or --time-budget, adaptively: a small start set, then
    patches where the fit needs them until the target is met.
    """
    from calib.specs import specs_from_options

    options["references"] = references_from(options["references"])
    options["icc_version"] = int(options["icc_version"])
    specs = specs_from_options(options, given=given_options())
    if dry_run:
        from calib.dry_run import dry_run_lines

        click.echo("\n".join(dry_run_lines(specs)))
        return
    from calib.calibrate import run_calibration

    progress = click_progress(sys.stderr.isatty() and not as_json)
    try:
        report = run_calibration(specs, progress=progress, ask=terminal_prompt())
    except KeyboardInterrupt:
        interrupted(specs.journal)
    if html is not None:
        from calib.calibration.html import write_calibration_html

        write_calibration_html(html, report)
    if as_json:
        click.echo(json.dumps(report.to_json()))
    else:
        from calib.report import format_calibration_report

        click.echo(format_calibration_report(report))
