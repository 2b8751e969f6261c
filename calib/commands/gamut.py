"""``calib gamut PROFILE.icc [--vs ...] [--json] [--plot FILE.png] [--view3d FILE]``: the report."""

from __future__ import annotations

import json
from pathlib import Path

import click

from calib.gamut.references import REFERENCE_COLOURSPACES

__all__ = ["command"]

_REFERENCE_HELP = ", ".join(REFERENCE_COLOURSPACES)


@click.command("gamut")
@click.argument("profile_path", metavar="PROFILE.icc", type=click.Path(path_type=Path))
@click.option(
    "--vs",
    "references",
    default="srgb",
    show_default=True,
    help=f"Reference spaces, comma separated ({_REFERENCE_HELP}).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also draw the CIE 1931 xy diagram with both gamuts to FILE.png (needs matplotlib).",
)
@click.option(
    "--view3d",
    "view3d_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also draw the gamut in 3-D, CIELAB, against the first --vs space: FILE.png a "
    "still (matplotlib), FILE.html a self-contained page to turn with the mouse.",
)
@click.option(
    "--view3d-angle",
    "view3d_angle",
    default="-55,25",
    show_default=True,
    metavar="AZIMUTH,ELEVATION",
    help="The angle of the 3-D view, degrees.",
)
def command(
    profile_path: Path,
    references: str,
    as_json: bool,
    plot_path: Path | None,
    view3d_path: Path | None,
    view3d_angle: str,
) -> None:
    """Gamut coverage and volume of PROFILE.icc against reference spaces.

    Coverage is the share of each reference gamut's volume that the display
    covers, and volume the display's volume relative to the reference, both
    in CIELAB D50 through the relative colorimetric intent (as DisplayCAL
    reports them); xy and u'v' give the same for the primaries' triangles.
    """
    from calib.gamut import format_gamut_report, gamut_report, parse_references

    names = parse_references(references)
    if plot_path is not None:
        from calib.gamut.plot import require_matplotlib

        require_matplotlib()
    angle = None
    if view3d_path is not None:
        from calib.gamut.view3d import check_view3d_path, parse_angle

        check_view3d_path(view3d_path)
        angle = parse_angle(view3d_angle)
    report = gamut_report(profile_path, names)
    if view3d_path is not None and angle is not None:
        from calib.gamut.view3d import profile_surface, reference_surface, write_view3d

        write_view3d(view3d_path, profile_surface(profile_path), reference_surface(names[0]), angle)
        report["view3d"] = str(view3d_path)
    if plot_path is not None:
        from calib.gamut.plot import plot_gamut_xy

        plot_gamut_xy(report, plot_path)
        report["plot"] = str(plot_path)
    if as_json:
        click.echo(json.dumps(report, ensure_ascii=False, allow_nan=False))
    else:
        click.echo(format_gamut_report(report))
        if plot_path is not None:
            click.echo(f"Plot           {plot_path}")
        if view3d_path is not None:
            click.echo(f"3-D view       {view3d_path}")
