"""``calib sim``: simulated instruments for tests and demos."""

from __future__ import annotations

import contextlib
import sys

import click

from drivers.sim.serve import GENERATOR_ENDPOINTS, WIRES

__all__ = ["command"]

_FAULT_HELP = (
    "Inject a fault, KIND[=ARG][@TARGET][#N[xCOUNT|+]]: KIND is drop, truncate[=BYTES], "
    "garbage[=HEX], error[=CODE], stall[=SECONDS] or disconnect; TARGET is measure "
    "(default), any or a command (P0, 'RM XYZ', *fetch:XYZ); #N is the first occurrence "
    "hit (default 1), xCOUNT how many, + all. Repeatable."
)


def _parse_patch(ctx: click.Context, param: click.Parameter, value: str) -> tuple[float, ...]:
    try:
        rgb = tuple(float(v) for v in value.split(","))
    except ValueError:
        raise click.BadParameter(f"{value!r} is not R,G,B numbers") from None
    if len(rgb) != 3 or not all(0.0 <= v <= 1.0 for v in rgb):
        raise click.BadParameter(f"{value!r}: give three values in [0, 1], e.g. 1,1,1")
    return rgb


def _parse_resolution(ctx: click.Context, param: click.Parameter, value: str) -> tuple[int, int]:
    width, sep, height = value.lower().partition("x")
    if not (sep and width.isdigit() and height.isdigit() and int(width) > 0 and int(height) > 0):
        raise click.BadParameter(f"{value!r}: give WIDTHxHEIGHT, e.g. 1920x1080")
    return int(width), int(height)


@click.group("sim")
def command() -> None:
    """Simulated instruments behind real pseudo-terminals."""


@command.command("serve")
@click.option("--meter", type=click.Choice(tuple(WIRES)), required=True, help="Protocol to speak.")
@click.option("--display", default="ips", show_default=True, help="Simulated display preset.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the meter noise.")
@click.option(
    "--noise",
    metavar="MODEL|FRACTION[,FLOOR]",
    default="default",
    show_default=True,
    help="The meter's noise, as calib calibrate --sim-noise gives it.",
)
@click.option(
    "--luminance",
    "white_cd_m2",
    metavar="CD_M2",
    type=click.FloatRange(min=0.0, min_open=True),
    default=None,
    help="The display's full-field white, cd/m², as calibrate's --sim-luminance [the preset's].",
)
@click.option(
    "--speed",
    type=click.FloatRange(min=0.0, min_open=True),
    default=1.0,
    show_default=True,
    help="Answer this many times faster than the real instrument.",
)
@click.option(
    "--patch",
    default="1,1,1",
    show_default=True,
    callback=_parse_patch,
    help="Normalised R,G,B shown on the simulated display.",
)
@click.option(
    "--window",
    "window_percent",
    type=click.FloatRange(min=0.0, max=100.0, min_open=True),
    default=100.0,
    show_default=True,
    help="Patch area, percent of the screen.",
)
@click.option(
    "--bit-depth",
    type=click.Choice(["auto", "8", "10"]),
    default="auto",
    show_default=True,
    help="The simulated panel's bit depth, code values rounded to it: auto is 10 with "
    "--generator (a TV fed a 10-bit signal), 8 without.",
)
@click.option("--fault", "faults", multiple=True, metavar="SPEC", help=_FAULT_HELP)
@click.option(
    "--generator",
    type=click.Choice(GENERATOR_ENDPOINTS),
    default=None,
    help="Also act as a network pattern generator that sets the simulated display: resolve "
    "(a Resolve client connecting to --connect) or pgenerator (a PGenerator on --listen).",
)
@click.option(
    "--connect",
    metavar="HOST:PORT",
    default=None,
    help="Calibration software to connect to, with --generator resolve [127.0.0.1:20002].",
)
@click.option(
    "--listen",
    metavar="HOST:PORT",
    default=None,
    help="Address to listen on, with --generator pgenerator [127.0.0.1:85]; port 0 picks one.",
)
@click.option(
    "--pipeline-delay",
    "pipeline_delay_s",
    type=click.FloatRange(min=0.0),
    default=0.0,
    show_default=True,
    help="Delay from a patch change to the panel changing, simulated s.",
)
@click.option(
    "--response-time",
    "response_time_s",
    type=click.FloatRange(min=0.0),
    default=None,
    help="Panel response time constant, simulated s [the preset's].",
)
@click.option(
    "--drop-after",
    type=click.IntRange(min=1),
    default=None,
    help="The generator drops its connection after this many patches, then comes back.",
)
@click.option(
    "--resolution",
    default="1920x1080",
    show_default=True,
    callback=_parse_resolution,
    help="Screen size of the simulated PGenerator, WIDTHxHEIGHT.",
)
@click.option(
    "--discovery",
    metavar="HOST:PORT",
    default=None,
    help="Answer PGenerator UDP discovery on this address (e.g. 127.0.0.1:1977).",
)
def serve(
    meter: str,
    display: str,
    seed: int,
    noise: str,
    white_cd_m2: float | None,
    speed: float,
    patch: tuple[float, ...],
    window_percent: float,
    bit_depth: str,
    faults: tuple[str, ...],
    generator: str | None,
    connect: str | None,
    listen: str | None,
    pipeline_delay_s: float,
    response_time_s: float | None,
    drop_after: int | None,
    resolution: tuple[int, int],
    discovery: str | None,
) -> None:
    """Serve a simulated meter on a pty; print its device path first; stop on Ctrl-C.

    The meter reads the simulated display in the instrument's own wire protocol, with
    the real instrument's timing divided by --speed. With --generator, the second line
    printed is the generator's HOST:PORT, and the display's clock runs --speed times
    faster than the wall clock.
    """
    from calib.errors import CalibError
    from drivers.sim.faults import parse_fault

    try:
        parsed = [parse_fault(spec) for spec in faults]
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--fault") from None

    from drivers.sim.serve import serve as run

    try:
        with _showing_notices():
            status = run(
                meter,
                display=display,
                seed=seed,
                noise=noise,
                white_cd_m2=white_cd_m2,
                speed=speed,
                faults=parsed,
                patch=patch,
                window_percent=window_percent,
                bit_depth=(10 if generator else 8) if bit_depth == "auto" else int(bit_depth),
                generator=generator,
                connect=connect,
                listen=listen,
                pipeline_delay_s=pipeline_delay_s,
                response_time_s=response_time_s,
                drop_after=drop_after,
                resolution=resolution,
                discovery=discovery,
            )
    except ValueError as exc:
        raise CalibError(str(exc)) from exc
    if status:
        raise click.exceptions.Exit(status)


def _showing_notices() -> contextlib.AbstractContextManager[None]:
    """Show the simulated generator's INFO lines (connections, drops) on stderr."""
    import logging

    from calib.progress import notice_handler

    if logging.getLogger().handlers:  # --debug shows everything already
        return contextlib.nullcontext()
    return notice_handler(sys.stderr, prefix="calib sim serve")
