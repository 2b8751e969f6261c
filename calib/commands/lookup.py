"""``calib lookup PROFILE.icc --rgb R,G,B | --xyz X,Y,Z | --xyY x,y,Y | --lab L,a,b``.

What a display shows for device RGB, and the RGB that shows a colour (flagged when the
display cannot), from its profile, as ArgyllCMS ``xicclu`` answers them. See
``docs/lookup.md``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import click

__all__ = ["command"]

_SPACES = ("XYZ", "xyY", "Lab", "LCh")
#: Text digits per space: enough that the printed numbers invert to within a 16-bit code.
_DIGITS = {"XYZ": ".8g", "xyY": ".8g", "Lab": ".5f", "LCh": ".5f"}


@click.command("lookup")
@click.argument("profile_path", metavar="PROFILE.icc", type=click.Path(path_type=Path))
@click.option("--rgb", multiple=True, metavar="R,G,B", help="Device RGB (on --scale); - : stdin.")
@click.option(
    "--xyz", multiple=True, metavar="X,Y,Z", help="A colour, PCS XYZ (white Y = 100); - : stdin."
)
@click.option("--xyY", "xyY", multiple=True, metavar="x,y,Y", help="A colour as xyY; - : stdin.")
@click.option("--lab", multiple=True, metavar="L,a,b", help="A colour, CIELAB D50; - : stdin.")
@click.option(
    "--scale",
    type=click.Choice(["255", "1"]),
    default="255",
    show_default=True,
    help="The scale of RGB in and out.",
)
@click.option(
    "--to",
    "space",
    type=click.Choice(_SPACES),
    default="XYZ",
    show_default=True,
    help="How colours are printed (text; --json gives all).",
)
@click.option(
    "--absolute/--relative",
    default=False,
    show_default=True,
    help="--xyz and --xyY as the display's own colour in cd/m² (needs a lumi tag), "
    "not the PCS's relative one.",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
def command(
    profile_path: Path,
    rgb: tuple[str, ...],
    xyz: tuple[str, ...],
    xyY: tuple[str, ...],
    lab: tuple[str, ...],
    scale: str,
    space: str,
    absolute: bool,
    as_json: bool,
) -> None:
    """What PROFILE.icc says the display shows for RGB, and which RGB shows a colour.

    Forward (--rgb): the colour relative (ICC PCS, D50, white Y = 100, as xicclu -ir -pX
    prints it) and absolute (the display's own XYZ in cd/m²: the PCS colour back through
    the profile's chad, as xicclu -ia, times its lumi). Inverse (--xyz, --xyY, --lab):
    the RGB, flagged out of gamut when the display cannot show the colour, with the
    colour the clipped RGB shows and its ΔE2000. Values also come from stdin, one a
    line: with no value option as RGB, or for an option given as -.
    """
    import numpy as np

    from calib.errors import CalibError
    from calib.lookup import parse_requests, read_lookup, request_to_PCS, rounded

    scale_value = float(scale)
    given = {"rgb": rgb, "xyz": xyz, "xyY": xyY, "lab": lab}
    reads_stdin = not any(given.values()) or any(
        text.strip() == "-" for texts in given.values() for text in texts
    )
    lines = sys.stdin.read().splitlines() if reads_stdin else None
    requests = parse_requests(given, lines, scale_value)
    lookup = read_lookup(str(profile_path))
    if absolute and lookup.luminance_cd_m2 is None:
        raise CalibError(f"{profile_path}: --absolute needs the profile's lumi tag (cd/m²)")
    if absolute and any(r.kind == "lab" for r in requests):
        raise CalibError("--lab is CIELAB D50 of the PCS, relative: not with --absolute")
    colours = [r for r in requests if r.kind != "rgb"]
    to_absolute = lookup.to_absolute if absolute else None
    XYZ = [request_to_PCS(r.kind, r.values, to_absolute, lookup.luminance_cd_m2) for r in colours]
    # all at once: the LUT inverse solves every colour in one pass
    forward = iter(lookup.forward([r.values / scale_value for r in requests if r.kind == "rgb"]))
    inverse = iter(lookup.inverse(np.reshape(XYZ, (-1, 3))))
    results = []
    for request in requests:
        row = next(forward) if request.kind == "rgb" else next(inverse)
        row["RGB_scaled"] = rounded([v * scale_value for v in row["RGB"]])
        results.append({"input": _input(request), **row})
    if as_json:
        summary = {
            "profile": str(profile_path),
            "luminance_cd_m2": lookup.luminance_cd_m2,
            "scale": int(scale_value),
            "inputs": "absolute" if absolute else "relative",
            "results": results,
        }
        click.echo(json.dumps(summary, ensure_ascii=False, allow_nan=False))
        return
    for result in results:
        click.echo(_line(result, space, scale_value))


def _input(request: Any) -> dict[str, Any]:
    return {"kind": request.kind, "values": request.values.tolist(), "where": request.where}


def _numbers(values: list[float], digits: str) -> str:
    return " ".join(format(v, digits) for v in values)


def _colour(relative: dict[str, list[float]], space: str) -> str:
    return f"{space} {_numbers(relative[space], _DIGITS[space])}"


def _absolute(absolute: dict[str, list[float]] | None) -> str:
    if absolute is None:
        return ""
    return f" | {_numbers(absolute['XYZ_cd_m2'], '.4f')} cd/m²"


def _line(result: dict[str, Any], space: str, scale: float) -> str:
    given = result["input"]
    label = {"rgb": "RGB", "xyz": "XYZ", "xyY": "xyY", "lab": "Lab"}[given["kind"]]
    head = f"{label} {','.join(format(v, 'g') for v in given['values'])} ->"
    RGB = _numbers(result["RGB_scaled"], ".4f" if scale > 1 else ".7f")
    if given["kind"] == "rgb":
        return f"{head} {_colour(result['relative'], space)}{_absolute(result['absolute'])}"
    if result["in_gamut"]:
        return f"{head} RGB {RGB} (in gamut){_same_colour(result)}"
    shown = result["shown"]
    return (
        f"{head} RGB {RGB} OUT OF GAMUT: shows {_colour(shown['relative'], space)}"
        f"{_absolute(shown['absolute'])}, ΔE2000 {result['delta_E2000']:.2f}"
        f"{_same_colour(result)}"
    )


def _same_colour(result: dict[str, Any]) -> str:
    """Say which codes show the same colour, where the inverse is not unique."""
    same = result.get("same_colour_codes")
    if not same:
        return ""
    runs = ", ".join(f"{name} {low}–{high}" for name, (low, high) in same.items())
    return f"; NOT UNIQUE: 16-bit codes {runs} show this colour too"
