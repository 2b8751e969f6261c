"""``calib latency``: measure the display chain's update delay, response and settle time."""

from __future__ import annotations

import json
from typing import Any

import click

from calib.commands.options import device_options, terminal_prompt


@click.command("latency")
@device_options(run_options=False)
@click.option(
    "--cycles",
    type=click.IntRange(min=1),
    default=2,
    show_default=True,
    help="Dark → bright → dark switches to measure.",
)
@click.option(
    "--dark",
    type=click.FloatRange(min=0.0, max=1.0),
    default=0.5,
    show_default=True,
    help="Grey level of the dark patch (not black: meters average long at low light).",
)
@click.option(
    "--bright",
    type=click.FloatRange(min=0.0, max=1.0),
    default=1.0,
    show_default=True,
    help="Grey level of the bright patch.",
)
@click.option(
    "--tolerance",
    type=click.FloatRange(min=0.0, max=0.5, min_open=True, max_open=True),
    default=0.01,
    show_default=True,
    help="Settled means within this fraction of the step from the final level.",
)
@click.option(
    "--max-wait",
    "max_wait_s",
    type=click.FloatRange(min=0.0, min_open=True),
    default=30.0,
    show_default=True,
    help="Longest wait for the readings to settle after a switch, s.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the result as one JSON object.")
def command(
    cycles: int,
    dark: float,
    bright: float,
    tolerance: float,
    max_wait_s: float,
    as_json: bool,
    **options: Any,
) -> None:
    """Switch between a dark and a bright patch and read the meter until it is stable.

    Prints the update delay (patch shown until the light changes), the rise and fall
    times and the settle time that calibrate waits after each patch (and measures the
    same way when no --settle is given).
    """
    from calib.devices import open_devices, resolved_pattern
    from calib.errors import CalibError
    from calib.records import Timing
    from calib.specs import DeviceSpec
    from calib.timing.latency import format_latency, measure_latency

    spec = DeviceSpec(**options)
    if resolved_pattern(spec) == "manual":
        raise CalibError(
            "calib latency needs a pattern generator it drives (sim, window, resolve or "
            "pgenerator), not --pattern manual"
        )
    devices, _ = open_devices(spec, ask=terminal_prompt(), timing=Timing())
    try:
        result = measure_latency(
            devices.generator,
            devices.meter,
            devices.clock,
            dark=dark,
            bright=bright,
            cycles=cycles,
            tolerance=tolerance,
            max_wait_s=max_wait_s,
            bit_depth=spec.bit_depth,
            progress=None if as_json else lambda text: click.echo(text, err=True),
        )
    finally:
        devices.close()
    if as_json:
        report = result.as_dict()
        report["meter"] = devices.meter.identity
        click.echo(json.dumps(report))
    else:
        click.echo(format_latency(result))
