"""``calib lut3d PROFILE.icc -o OUT.cube [...]``: a video 3-D LUT from a display profile."""

from __future__ import annotations

import json
from pathlib import Path

import click

__all__ = ["command"]


@click.command("lut3d")
@click.argument("profile_path", metavar="PROFILE.icc", type=click.Path(path_type=Path))
@click.option(
    "-o",
    "--output",
    "output_path",
    required=True,
    type=click.Path(dir_okay=False, path_type=Path),
    help="The LUT file to write (its format from the extension unless --format).",
)
@click.option(
    "--source",
    default="rec709",
    show_default=True,
    help="Source space: rec709, srgb, display-p3, dci-p3, rec2020, or an RGB FILE.icc.",
)
@click.option(
    "--tone",
    default=None,
    help="Source tone: bt1886 (default), bt1886:G, gamma:G, srgb, pq, pq:clip, pq:rolloff, "
    "native (a FILE.icc source uses its own curves).",
)
@click.option(
    "--white",
    type=click.Choice(["native", "source"]),
    default="native",
    show_default=True,
    help="native: the source white on the display's; source: the source white's "
    "chromaticity, scaled under the display's white.",
)
@click.option(
    "--intent",
    type=click.Choice(["relative", "absolute"]),
    default="relative",
    show_default=True,
    help="absolute: the source colours as they are (source white, not scaled; clipped).",
)
@click.option(
    "--gamut",
    type=click.Choice(["clip", "compress"]),
    default="clip",
    show_default=True,
    help="Out-of-gamut colours: clip toward the neutral axis, or compress above a knee "
    "(both at constant Oklab lightness and hue).",
)
@click.option("--size", type=int, default=33, show_default=True, help="Grid points a side.")
@click.option(
    "--format", "format_name", default=None, help="LUT file format (default: from -o's extension)."
)
@click.option(
    "--input-range",
    type=click.Choice(["full", "video"]),
    default="full",
    show_default=True,
    help="Source code values: full (0-255) or video (16-235) levels.",
)
@click.option(
    "--output-range",
    type=click.Choice(["full", "video"]),
    default=None,
    help="Display code values written (default: as --input-range).",
)
@click.option(
    "--apply-vcgt/--no-apply-vcgt",
    default=None,
    help="Fold the profile's vcgt calibration curves into the LUT (default: when the "
    "profile has a vcgt that is not the identity).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON summary instead of text.")
def command(
    profile_path: Path,
    output_path: Path,
    source: str,
    tone: str | None,
    white: str,
    intent: str,
    gamut: str,
    size: int,
    format_name: str | None,
    input_range: str,
    output_range: str | None,
    apply_vcgt: bool | None,
    as_json: bool,
) -> None:
    """Write the 3-D LUT that shows SOURCE video on the display PROFILE.icc describes.

    Each grid point's source code value is decoded by the tone curve (BT.1886
    with the display's black from the profile by default), taken to the
    display's PCS through the source primaries and white, gamut mapped, and
    turned into display RGB by the profile's inverse; the LUT also carries
    the profile's calibration (vcgt) unless --no-apply-vcgt. See docs/lut3d.md.
    """
    from calib.errors import CalibError
    from calib.lut3d import LUT3DSpec, build_lut3d
    from profiles.lut3d import LUT3D, format_for, write_lut3d

    entry = format_for(output_path, format_name)  # an unknown format is refused before the work
    if entry.sizes is not None and size not in entry.sizes:
        sizes = ", ".join(str(n) for n in entry.sizes)
        raise CalibError(f"--size {size}: {entry.name} holds grid sizes {sizes} only")
    spec = LUT3DSpec(
        profile_path,
        source=source,
        tone=tone,
        white=white,
        intent=intent,
        gamut=gamut,
        size=size,
        input_range=input_range,
        output_range=output_range,
        apply_vcgt=apply_vcgt,
    )
    built = build_lut3d(spec)
    summary = built.summary
    title = f"{summary['source']} {summary['tone']} on {profile_path.name}"
    comments = (
        "made by tristim calib lut3d",
        f"white {white}, intent {intent}, gamut {gamut}, vcgt "
        + ("applied" if summary["vcgt_applied"] else "not applied"),
    )
    write_lut3d(output_path, LUT3D(built.table, title=title, comments=comments), format_name)
    summary = {**summary, "output": str(output_path)}
    if as_json:
        click.echo(json.dumps(summary, ensure_ascii=False, allow_nan=False))
        return
    click.echo(f"LUT            {output_path} ({size}³ = {summary['entries']} entries)")
    click.echo(f"Source         {summary['source']}, tone {summary['tone']}")
    click.echo(f"White/intent   {white} / {intent} (white scale {summary['white_scale']:.4f})")
    click.echo(
        f"Gamut          {gamut}: {100 * summary['out_of_gamut_share']:.2f} % of the grid "
        "outside the display"
    )
    click.echo(f"vcgt           {'applied' if summary['vcgt_applied'] else 'not applied'}")
    click.echo(f"Time           {summary['time_s']:.2f} s")
