"""``calib calibrate``: measure, fit, write the profile, report.

With no meter named, it measures the built-in simulated display. Every
reading goes to a journal (.ti3) as it arrives; ``--resume JOURNAL`` continues
an interrupted run without measuring again what the journal holds.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from calib.commands.options import (
    icc_version_option,
    json_option,
    model_option,
    parse_references,
    vs_option,
)

SIM_PRESETS = ("ips", "wide", "woled", "crosstalk")
#: "sim" plus the keys of drivers.registry.COLORIMETERS (a test keeps them equal).
METER_NAMES = ("sim", "k10", "cr", "specbos")
#: "auto" plus the keys of drivers.generators.registry.GENERATORS (a test keeps them equal).
PATTERN_NAMES = ("auto", "manual", "pgenerator", "resolve", "sim", "window")


def device_options(function=None, *, run_options: bool = True):
    """--meter, --port, --pattern and the generators' options, --display, --seed,
    --bit-depth; with ``run_options`` also --settle, --journal, --resume.

    Use as ``@device_options`` or ``@device_options(run_options=False)``. The command
    also shows the generators' and the latency measurement's progress (their INFO log
    lines) on stderr.
    """
    if function is None:
        return lambda f: device_options(f, run_options=run_options)
    decorators = [
        click.option(
            "--meter",
            type=click.Choice(METER_NAMES),
            default="sim",
            show_default=True,
            help="Meter: sim (the built-in simulator) or a serial colorimeter driver.",
        ),
        click.option("--port", default=None, help="Serial port (or pyserial URL) of the meter."),
        click.option(
            "--pattern",
            type=click.Choice(PATTERN_NAMES),
            default="auto",
            show_default=True,
            help="Pattern generator: sim (with --meter sim); with a real meter window (a "
            "window on this machine's screen), resolve (a Resolve-protocol generator such as "
            "PGenerator, dogegen or Resolve connects to --listen), pgenerator (connect to a "
            "PGenerator at --connect) or manual (you show each patch). auto: sim, resolve "
            "with --listen, pgenerator with --connect, else manual.",
        ),
        click.option(
            "--listen",
            metavar="HOST:PORT",
            default=None,
            help="Where --pattern resolve listens for the generator [127.0.0.1:20002]; "
            "0.0.0.0:20002 accepts generators on other machines.",
        ),
        click.option(
            "--connect",
            metavar="HOST[:PORT]",
            default=None,
            help="The PGenerator for --pattern pgenerator [port 85]; without it, UDP "
            "discovery looks for one on the network.",
        ),
        click.option(
            "--generator-timeout",
            "generator_timeout_s",
            type=click.FloatRange(min=0.0, min_open=True),
            default=30.0,
            show_default=True,
            help="How long to wait for the Resolve client to connect, or a PGenerator reply, s.",
        ),
        click.option(
            "--patch-size",
            "window_percent",
            type=click.FloatRange(min=0.0, max=100.0, min_open=True),
            default=100.0,
            show_default=True,
            help="Patch area, percent of the screen (100 = full field, e.g. 10 for OLED).",
        ),
        click.option(
            "--background",
            type=click.FloatRange(min=0.0, max=1.0),
            default=0.0,
            show_default=True,
            help="Grey level around a patch smaller than the screen, 0..1.",
        ),
        click.option(
            "--windowed",
            is_flag=True,
            help="--pattern window: a normal window instead of full screen.",
        ),
        click.option(
            "--window-screen",
            metavar="DISPLAY",
            default=None,
            help="--pattern window: X display and screen to show on, e.g. :0.1 [$DISPLAY].",
        ),
        click.option(
            "--window-geometry",
            metavar="WxH+X+Y",
            default=None,
            help="--pattern window: the area to cover (one monitor of several, e.g. "
            "1920x1080+1920+0), or with --windowed the window's size and place.",
        ),
        click.option(
            "--display",
            "preset",
            type=click.Choice(SIM_PRESETS),
            default="ips",
            show_default=True,
            help="Simulated display preset (with --meter sim).",
        ),
        click.option("--seed", default=0, show_default=True, help="Seed of simulator and patches."),
        click.option("--bit-depth", type=click.Choice(["8", "10"]), default="8", show_default=True),
    ]
    if run_options:
        decorators += [
            click.option(
                "--settle",
                "settle_time_s",
                default=None,
                type=click.FloatRange(min=0.0),
                help="Wait S after every patch change before reading [default: measure the "
                "display's response at the start, as calib latency does, then size each wait "
                "by its jump and order the patches so that big jumps are rare; 0.2 with "
                "--pattern manual].",
            ),
            click.option(
                "--journal",
                type=click.Path(dir_okay=False, path_type=Path),
                default=None,
                help="Journal of readings (default: OUTPUT with .journal.ti3).",
            ),
            click.option(
                "--resume",
                type=click.Path(dir_okay=False, exists=True, path_type=Path),
                default=None,
                help="Continue the interrupted run recorded in this journal.",
            ),
            click.option("--sim-stop-after", type=int, default=None, hidden=True),
            click.option(
                "--sim-stop-kind",
                type=click.Choice(["interrupt", "unplug"]),
                default="unplug",
                hidden=True,
            ),
        ]

    def _showing_progress(command):
        """Show the INFO lines of the generators, the latency measurement and the session
        (waiting for a client, the settle time measured, a dropped connection) on stderr."""
        import functools
        import logging

        @functools.wraps(command)
        def wrapper(*args, **kwargs):
            if logging.getLogger().handlers:  # --debug: everything is shown already
                return command(*args, **kwargs)
            handler = logging.StreamHandler(sys.stderr)
            handler.setFormatter(logging.Formatter("calib: %(message)s"))
            saved = []
            for name in (
                "drivers.generators",
                "calib.timing.latency",
                "calib.session",
                "calib.adaptive",
                "calib.adaptive_run",
            ):
                logger = logging.getLogger(name)
                saved.append((logger, logger.level))
                logger.setLevel(logging.INFO)
                logger.addHandler(handler)
            try:
                return command(*args, **kwargs)
            finally:
                for logger, level in saved:
                    logger.removeHandler(handler)
                    logger.setLevel(level)

        return wrapper

    function = _showing_progress(function)
    for decorator in reversed(decorators):
        function = decorator(function)
    return function


def plan_options(function):
    """--patches, --ramp-steps, --grey-steps, --verify, --accuracy, --time-budget, --dry-run."""
    decorators = [
        click.option(
            "--patches",
            type=click.IntRange(min=0),
            default=None,
            help="Fixed plan: space-filling patches to fit [32]. Adaptive: the most fitting "
            "patches to measure [300].",
        ),
        click.option(
            "--ramp-steps", default=6, show_default=True, help="Steps of each primary ramp."
        ),
        click.option("--grey-steps", default=9, show_default=True, help="Steps of the grey ramp."),
        click.option(
            "--verify",
            type=click.IntRange(min=0),
            default=None,
            help="Verification patches, held out and never fitted [32; adaptive 16].",
        ),
        click.option(
            "--accuracy",
            type=click.FloatRange(min=0.0, min_open=True),
            default=None,
            metavar="DE",
            help="Measure adaptively until the chosen model cross-validates at this mean "
            "ΔE2000 (or --patches / --time-budget runs out, or more patches stop helping).",
        ),
        click.option(
            "--time-budget",
            "time_budget_s",
            type=click.FloatRange(min=0.0, min_open=True),
            default=None,
            metavar="S",
            help="Measure adaptively for at most S seconds of fitting patches (the "
            "verification patches come after).",
        ),
        click.option(
            "--dry-run",
            is_flag=True,
            help="Print the plan and the estimated measuring time, and measure nothing.",
        ),
    ]
    for decorator in reversed(decorators):
        function = decorator(function)
    return function


def adaptive_line(summary: dict, fitted: int) -> str:
    """Return the one line that says how an adaptive run ended."""
    reread = summary["rereads"]
    rounds = len(summary["rounds"])
    return (
        f"Adaptive       {fitted} patches fitted, {rounds} round{'s' * (rounds != 1)}; "
        f"{summary['stopped_because']}; {reread} reading{'s' * (reread != 1)} re-read"
    )


def terminal_prompt():
    """Return a callback that asks at the terminal, or None without one."""
    if not sys.stdin.isatty():
        return None

    def ask(text: str) -> None:
        click.prompt(text, default="", show_default=False, prompt_suffix=" ", err=True)

    return ask


def interrupted(settings) -> None:
    from calib.session import journal_path_for

    journal = journal_path_for(settings)
    verb = settings.command
    click.echo(
        f"\ncalib: interrupted; the readings so far are in {journal}. "
        f"Resume with: calib {verb} --resume {journal} -o {settings.output}",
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
@click.option("--description", default=None, help="Profile description.")
def command(**options) -> None:
    """Measure the display, fit a model, write an ICC profile and print the report.

    By default a fixed plan (white, black, ramps, space filling, then verification
    patches); with --accuracy or --time-budget, adaptively: a small start set, then
    patches where the fit needs them until the target is met.
    """
    from calib.session import CalibrateSettings, run_calibration

    options["references"] = parse_references(options["references"])
    options["icc_version"] = int(options["icc_version"])
    options["bit_depth"] = int(options["bit_depth"])
    settings = CalibrateSettings.from_options(options)
    if options["dry_run"]:
        from calib.dry_run import print_dry_run

        print_dry_run(settings)
        return
    show_progress = sys.stderr.isatty() and not settings.as_json
    try:
        report = run_calibration(settings, show_progress=show_progress, ask=terminal_prompt())
    except KeyboardInterrupt:
        interrupted(settings)
    if settings.as_json:
        click.echo(json.dumps(report))
    else:
        from calib.gamut import format_gamut_report
        from calib.report import format_display_report

        click.echo(format_display_report(report))
        click.echo(format_gamut_report(report["gamut"]))
        if "adaptive" in report:
            click.echo(adaptive_line(report["adaptive"], report["patches"]["fit"]))
        click.echo(
            f"Measured       {report['patches']['measured']} patches in "
            f"{report['measuring_time_s']:.1f} s of instrument time"
        )
        click.echo(f"Measurements   {report['measurements']}")
        click.echo(f"Profile        {report['profile']}")
