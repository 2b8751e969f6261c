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

from calib.commands.options import click_progress, device_options, given_options, terminal_prompt

#: ``--against`` and ``--criteria`` choices (kept here, without numpy, for ``--help``).
AGAINST = ("profile", "srgb", "rec709", "display-p3", "adobe-rgb")
CRITERIA = ("displaycal", "displaycal-recommended", "iso14861")
#: The options that say what a ``--lut3d`` was built for (those of ``calib lut3d``).
LUT3D_OPTIONS = ("source", "tone", "white", "intent", "input_range", "lut3d_in")


def _lut3d_options(function: Any) -> Any:
    """``--lut3d FILE`` and what the LUT was built for (as ``calib lut3d`` was told)."""
    options = [
        click.option(
            "--lut3d",
            "lut3d",
            type=click.Path(dir_okay=False, path_type=Path),
            default=None,
            help="Show each patch through this 3-D LUT (.cube …); the chart is --source "
            "content and each patch is compared with the colour the LUT was built for.",
        ),
        click.option(
            "--lut3d-in",
            "lut3d_in",
            type=click.Choice(["software", "display"]),
            default="software",
            show_default=True,
            help="software: the generator applies the LUT (at its link's depth); display: "
            "the built-in simulated display's LUT box does (--meter sim only).",
        ),
        click.option(
            "--source",
            default="rec709",
            show_default=True,
            help="With --lut3d: the LUT's source space (rec709, srgb, display-p3, dci-p3, "
            "rec2020 or an RGB FILE.icc).",
        ),
        click.option("--tone", default=None, help="With --lut3d: its source tone [bt1886]."),
        click.option(
            "--white",
            type=click.Choice(["native", "source"]),
            default="native",
            help="With --lut3d: its --white [native].",
        ),
        click.option(
            "--intent",
            type=click.Choice(["relative", "absolute"]),
            default="relative",
            help="With --lut3d: its --intent [relative].",
        ),
        click.option(
            "--input-range",
            type=click.Choice(["full", "video"]),
            default="full",
            help="With --lut3d: its --input-range [full].",
        ),
    ]
    for option in reversed(options):
        function = option(function)
    return function


def _lut3d_spec(lut3d: Path | None, options: dict[str, Any]) -> Any:
    """Return the ``--lut3d`` spec (None without one); refuse options given without it."""
    from calib.errors import CalibError
    from calib.verification.lut3d import LUT3DVerify

    given = given_options()
    values = {name: options.pop(name) for name in LUT3D_OPTIONS}
    if lut3d is None:
        stray = [name for name in LUT3D_OPTIONS if name in given]
        if stray:
            flag = "--" + stray[0].replace("_", "-")
            raise CalibError(f"{flag} is for --lut3d FILE (the patches shown through a 3-D LUT)")
        return None
    if "against" in given:
        raise CalibError(
            "--against and --lut3d: the LUT's patches are compared with its --source "
            "colours; give --source (with --lut3d) or --against (without), not both"
        )
    where = values.pop("lut3d_in")
    return LUT3DVerify(lut3d, where=where, **values)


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
@_lut3d_options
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
    lut3d: Path | None,
    **options: Any,
) -> None:
    """Verify PROFILE.icc: measure a chart the profile was not fitted to and compare.

    The profile's calibration curves (vcgt) are applied while measuring. Each patch is
    compared with what the profile predicts (--against profile) or with the colour of
    reference-space content (--against srgb …); the figures are judged by --criteria.
    With --lut3d OUT.cube the chart is --source content shown through the 3-D LUT and
    compared with the colours the LUT was built to give (the vcgt is then not loaded).
    """
    from calib.specs import specs_from_options
    from calib.verification.figures import parse_delta_E
    from calib.verification.report import format_text
    from calib.verification.run import VerifySpec, verify_profile

    formulas = parse_delta_E(delta_e)
    through = _lut3d_spec(lut3d, options)
    device_spec = specs_from_options(options).devices
    spec = VerifySpec(
        profile=profile,
        chart=chart,
        against=against,
        criteria=criteria,
        formulas=formulas,
        output=output,
        seed=device_spec.seed,
        lut3d=through,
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
