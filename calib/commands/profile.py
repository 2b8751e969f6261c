"""``calib profile IN.ti3 -o OUT.icc``: an ICC profile from a measurement file."""

from __future__ import annotations

import json
from pathlib import Path

import click

from calib.commands.options import (
    icc_version_option,
    json_option,
    model_option,
    references_from,
    vs_option,
)


@click.command("profile")
@click.argument("measurements", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Profile to write (default: the measurement file's name with .icc).",
)
@model_option
@icc_version_option
@json_option
@vs_option
@click.option("--description", default=None, help="Profile description (default: the file name).")
@click.option("--seed", default=0, show_default=True, help="Seed of the cross-validation split.")
@click.option(
    "--all-candidates",
    is_flag=True,
    help="With --model auto, cross-validate every candidate; by default one whose self-fit "
    "is already measurably worse than the best held-out figure is ruled out first.",
)
def command(
    measurements: Path,
    output: Path | None,
    model: str,
    icc_version: str,
    as_json: bool,
    references: str,
    description: str | None,
    seed: int,
    all_candidates: bool,
) -> None:
    """Build an ICC display profile from MEASUREMENTS (.ti3, ours or ArgyllCMS's).

    Prints the fitted model, its held-out ΔE2000 (k-fold cross-validation)
    and the gamut report.
    """
    from calib.profiling import profile_file
    from calib.report import format_calibration_report
    from calib.specs import FitSpec

    fit = FitSpec(
        model=model,
        icc_version=int(icc_version),
        description=description,
        references=references_from(references),
        seed=seed,
    )
    report = profile_file(
        measurements, output or measurements.with_suffix(".icc"), fit, screen=not all_candidates
    )
    if as_json:
        click.echo(json.dumps(report.to_json()))
    else:
        click.echo(format_calibration_report(report))
