"""``calib verify``: measure a chart through the profile's calibration and judge the display.

With no meter named, it measures the built-in simulated display. The readings go to a
``.ti3`` as they arrive (``-o``); the report is printed as text, or as one JSON object
with ``--json``, and written as a self-contained HTML file with ``--html``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import click

from calib.commands.options import click_progress, device_options, terminal_prompt

#: ``--against`` and ``--criteria`` choices (kept here, without numpy, for ``--help``).
AGAINST = ("profile", "srgb", "rec709", "display-p3", "adobe-rgb")
CRITERIA = ("displaycal", "displaycal-recommended", "iso14861")


@click.command("verify")
@click.argument("profile", type=click.Path(dir_okay=False, path_type=Path))
@device_options(run_options=False)
@click.option(
    "--settle",
    "settle_time_s",
    default=None,
    type=click.FloatRange(min=0.0),
    help="Wait S after every patch change [default: measure the display's response first].",
)
@click.option(
    "--chart",
    default="extended",
    show_default=True,
    help="greys, ramps, colorchecker, extended (51), iso14861 (318), random:N or FILE.ti1.",
)
@click.option(
    "--against",
    type=click.Choice(AGAINST),
    default="profile",
    show_default=True,
    help="profile: the profile's own prediction of each patch; a reference space: the chart "
    "is content in that space, shown through the profile's inverse (as a colour-managed "
    "application shows it).",
)
@click.option(
    "--criteria",
    type=click.Choice(CRITERIA),
    default="displaycal",
    show_default=True,
    help="Pass/fail thresholds: DisplayCAL nominal or recommended, or ISO 14861:2015.",
)
@click.option(
    "--delta-e",
    "delta_e",
    default="2000",
    show_default=True,
    metavar="2000,94,76",
    help="ΔE formulas to report (ΔE2000 always).",
)
@click.option(
    "--html",
    "html_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write the report as one self-contained HTML file.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Readings to write, journalled as they arrive (default: PROFILE.verify.ti3).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the report as one JSON object.")
def command(
    profile: Path,
    chart: str,
    against: str,
    criteria: str,
    delta_e: str,
    html_path: Path | None,
    output: Path | None,
    as_json: bool,
    **options: Any,
) -> None:
    """Verify PROFILE.icc: measure a chart the profile was not fitted to and compare.

    The profile's calibration curves (vcgt) are applied while measuring. Each patch is
    compared with what the profile predicts (--against profile) or with the colour of
    reference-space content (--against srgb …); the figures are judged by --criteria.
    """
    from calib.specs import specs_from_options
    from calib.verification.figures import parse_delta_E
    from calib.verification.report import format_text
    from calib.verification.run import VerifySpec, verify_profile

    formulas = parse_delta_E(delta_e)
    device_spec = specs_from_options(options).devices
    spec = VerifySpec(
        profile=profile,
        chart=chart,
        against=against,
        criteria=criteria,
        formulas=formulas,
        output=output,
        seed=device_spec.seed,
    )
    progress = click_progress(sys.stderr.isatty() and not as_json)
    try:
        report = verify_profile(spec, device_spec, progress=progress, ask=terminal_prompt())
    except KeyboardInterrupt:
        click.echo(
            f"\ncalib: interrupted; the readings so far are in {spec.journal_path}", err=True
        )
        sys.exit(130)
    if html_path is not None:
        from calib.verification.html import write_html_report

        write_html_report(html_path, report)
    if as_json:
        summary = report.to_json()
        summary["html"] = None if html_path is None else str(html_path)
        click.echo(json.dumps(summary))
    else:
        click.echo(format_text(report))
        if html_path is not None:
            click.echo(f"HTML report    {html_path}")
