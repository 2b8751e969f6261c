"""``calib read``: spot readings from a colorimeter (like ArgyllCMS ``spotread``)."""

from __future__ import annotations

import contextlib
import json
import math
from typing import Any

import click

from drivers.registry import COLORIMETERS

__all__ = ["command", "reading_record", "xy_to_CCT_Robertson1968"]


# Robertson (1968) isotemperature lines: reciprocal megakelvin, CIE 1960 u, v, slope t
# (Wyszecki & Stiles, Color Science, 2nd ed., table 1(3.11)).
_ROBERTSON = (
    (0.0, 0.18006, 0.26352, -0.24341),
    (10.0, 0.18066, 0.26589, -0.25479),
    (20.0, 0.18133, 0.26846, -0.26876),
    (30.0, 0.18208, 0.27119, -0.28539),
    (40.0, 0.18293, 0.27407, -0.30470),
    (50.0, 0.18388, 0.27709, -0.32675),
    (60.0, 0.18494, 0.28021, -0.35156),
    (70.0, 0.18611, 0.28342, -0.37915),
    (80.0, 0.18740, 0.28668, -0.40955),
    (90.0, 0.18880, 0.28997, -0.44278),
    (100.0, 0.19032, 0.29326, -0.47888),
    (125.0, 0.19462, 0.30141, -0.58204),
    (150.0, 0.19962, 0.30921, -0.70471),
    (175.0, 0.20525, 0.31647, -0.84901),
    (200.0, 0.21142, 0.32312, -1.0182),
    (225.0, 0.21807, 0.32909, -1.2168),
    (250.0, 0.22511, 0.33439, -1.4512),
    (275.0, 0.23247, 0.33904, -1.7298),
    (300.0, 0.24010, 0.34308, -2.0637),
    (325.0, 0.24792, 0.34655, -2.4681),
    (350.0, 0.25591, 0.34951, -2.9641),
    (375.0, 0.26400, 0.35200, -3.5814),
    (400.0, 0.27218, 0.35407, -4.3633),
    (425.0, 0.28039, 0.35577, -5.3762),
    (450.0, 0.28863, 0.35714, -6.7262),
    (475.0, 0.29685, 0.35823, -8.5955),
    (500.0, 0.30505, 0.35907, -11.324),
    (525.0, 0.31320, 0.35968, -15.628),
    (550.0, 0.32129, 0.36011, -23.325),
    (575.0, 0.32931, 0.36038, -40.770),
    (600.0, 0.33724, 0.36051, -116.45),
)


def xy_to_CCT_Robertson1968(x: float, y: float) -> float | None:
    """Return the correlated colour temperature of chromaticity ``(x, y)``, K.

    Robertson's (1968) interpolation between isotemperature lines in CIE 1960 UCS,
    pure Python so that ``calib read`` need not import colour.

    Parameters
    ----------
    x, y
        CIE 1931 chromaticity coordinates.

    Returns
    -------
    float or None
        CCT in kelvin (1667 K and up), or ``None`` outside the table's range.

    Examples
    --------
    >>> round(xy_to_CCT_Robertson1968(0.3127, 0.3290))
    6504
    """
    denominator = -2.0 * x + 12.0 * y + 3.0
    if not (math.isfinite(x) and math.isfinite(y)) or denominator == 0.0:
        return None
    u = 4.0 * x / denominator
    v = 6.0 * y / denominator
    previous: tuple[float, float] | None = None
    for mired, u_i, v_i, t_i in _ROBERTSON:
        distance = ((v - v_i) - t_i * (u - u_i)) / math.sqrt(1.0 + t_i * t_i)
        if previous is not None and (distance <= 0.0) != (previous[1] <= 0.0):
            mired_0, distance_0 = previous
            fraction = distance_0 / (distance_0 - distance)
            value = mired_0 + (mired - mired_0) * fraction
            return 1.0e6 / value if value > 0 else None
        if distance == 0.0:
            return 1.0e6 / mired if mired > 0 else None
        previous = (mired, distance)
    return None


def reading_record(reading: Any, index: int) -> dict[str, Any]:
    """Return the JSON record of one reading: X, Y, Z (cd/m²), x, y, cct_K, and more.

    Values that cannot be computed (chromaticity of black) are ``None``.
    """
    X, Y, Z = (float(v) for v in reading.XYZ_cd_m2)
    total = X + Y + Z
    x = X / total if total > 0 else None
    y = Y / total if total > 0 else None
    cct = xy_to_CCT_Robertson1968(x, y) if x is not None and y is not None else None
    return {
        "reading": index,
        "X": X,
        "Y": Y,
        "Z": Z,
        "x": x,
        "y": y,
        "cct_K": cct,
        "luminance_cd_m2": Y,
        "timestamp_s": float(reading.timestamp_s),
        "integration_time_s": float(reading.integration_time_s),
        "instrument": reading.instrument,
        "warnings": list(reading.warnings),
    }


def _human(record: dict[str, Any]) -> str:
    def number(value: float | None, spec: str) -> str:
        return "-" if value is None else format(value, spec)

    line = (
        f"Result is XYZ: {number(record['X'], '.6g')} {number(record['Y'], '.6g')} "
        f"{number(record['Z'], '.6g')} cd/m², xyY: {number(record['x'], '.4f')} "
        f"{number(record['y'], '.4f')} {number(record['Y'], '.6g')}, "
        f"CCT: {number(record['cct_K'], '.0f')} K, "
        f"luminance: {number(record['luminance_cd_m2'], '.6g')} cd/m²"
    )
    if record["warnings"]:
        line += f" ({'; '.join(record['warnings'])})"
    return line


def _parse_option(text: str) -> tuple[str, Any]:
    key, sep, raw = text.partition("=")
    if not sep or not key:
        raise click.BadParameter(f"{text!r} is not KEY=VALUE", param_hint="--option")
    value: Any = raw
    lowered = raw.lower()
    if lowered in ("true", "yes", "on"):
        value = True
    elif lowered in ("false", "no", "off"):
        value = False
    else:
        for kind in (int, float):
            try:
                value = kind(raw)
                break
            except ValueError:
                continue
    return key.strip().replace("-", "_"), value


@click.command("read")
@click.option(
    "--meter", type=click.Choice(tuple(COLORIMETERS)), required=True, help="Instrument kind."
)
@click.option("--port", required=True, help="Device path or pyserial URL of the instrument.")
@click.option(
    "--count", type=click.IntRange(min=1), default=1, show_default=True, help="Readings to take."
)
@click.option("--json", "as_json", is_flag=True, help="One JSON object per reading, per line.")
@click.option(
    "--timeout",
    "timeout_s",
    type=click.FloatRange(min=0.0, min_open=True),
    default=None,
    help="Reply timeout for every command, s (default: the instrument's own).",
)
@click.option(
    "--option",
    "-o",
    "options",
    multiple=True,
    metavar="KEY=VALUE",
    help="Driver option, e.g. -o averaging=false (k10), -o range_id=auto (cr). Repeatable.",
)
def command(
    meter: str,
    port: str,
    count: int,
    as_json: bool,
    timeout_s: float | None,
    options: tuple[str, ...],
) -> None:
    """Take spot readings and print XYZ, xyY, CCT and luminance."""
    from drivers.registry import open_colorimeter

    driver_options = dict(_parse_option(text) for text in options)
    opened = open_colorimeter(meter, port, timeout_s=timeout_s, **driver_options)
    with contextlib.closing(opened) as colorimeter:
        if not as_json:
            click.echo(f"{colorimeter.identity} on {port}")
        for index in range(1, count + 1):
            record = reading_record(colorimeter.measure(), index)
            if as_json:
                click.echo(json.dumps(record, allow_nan=False))
            else:
                click.echo(_human(record))
