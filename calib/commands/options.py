"""Options shared by several commands; every choice list comes from its registry's keys.

``--meter`` from :data:`drivers.registry.COLORIMETERS`, ``--pattern`` from
:data:`drivers.generators.registry.GENERATORS`, ``--display`` from
:data:`drivers.sim.presets.DISPLAY_PRESETS`, ``--model`` from
:data:`calib.model.DISPLAY_MODEL_METHODS` and ``--vs`` from
:data:`calib.gamut.references.REFERENCE_COLOURSPACES`. None of these imports numpy, so a
command's ``--help`` stays quick; the pattern generators' and the presets' names are looked
up only by the commands that take ``--pattern`` and ``--display`` (``calib profile`` imports
neither :mod:`calib.devices` nor the simulator).
"""

from __future__ import annotations

import contextlib
import functools
import logging
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import click

from calib.gamut.references import REFERENCE_COLOURSPACES, parse_references
from calib.model import MODEL_CHOICES
from drivers.registry import COLORIMETERS

__all__ = [
    "METER_NAMES",
    "MODEL_NAMES",
    "REFERENCE_NAMES",
    "click_progress",
    "device_options",
    "given_options",
    "icc_version_option",
    "json_option",
    "model_option",
    "plan_options",
    "references_from",
    "showing_notices",
    "terminal_prompt",
    "vs_option",
]

F = TypeVar("F", bound=Callable[..., Any])
#: What click's option decorators take and give.
Command = Callable[..., Any]
Decorator = Callable[[Command], Command]

#: ``sim`` (the built-in simulator) and the serial colorimeter drivers.
METER_NAMES = ("sim", *COLORIMETERS)
MODEL_NAMES = MODEL_CHOICES
REFERENCE_NAMES = tuple(REFERENCE_COLOURSPACES)


def _pattern_names() -> tuple[str, ...]:
    from calib.devices import PATTERN_NAMES

    return PATTERN_NAMES


def _sim_presets() -> tuple[str, ...]:
    from drivers.sim.presets import DISPLAY_PRESETS

    return tuple(DISPLAY_PRESETS)


def _stop_kinds() -> tuple[str, ...]:
    from drivers.sim.unplug import STOP_KINDS

    return tuple(STOP_KINDS)


def __getattr__(name: str) -> tuple[str, ...]:
    """``PATTERN_NAMES`` and ``SIM_PRESETS`` (not in ``__all__``), imported on first use."""
    if name == "PATTERN_NAMES":
        return _pattern_names()
    if name == "SIM_PRESETS":
        return _sim_presets()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _apply(function: F, decorators: list[Decorator]) -> F:
    decorated: Command = function
    for decorator in reversed(decorators):
        decorated = decorator(decorated)
    return decorated  # type: ignore[return-value]  # click keeps the signature it adds to


def model_option(function: F) -> F:
    return click.option(
        "--model",
        "model",
        default="auto",
        show_default=True,
        type=click.Choice(MODEL_NAMES),
        help="Display model; auto picks the simplest that cross-validates as well as the best.",
    )(function)


def icc_version_option(function: F) -> F:
    return click.option(
        "--icc-version",
        type=click.Choice(["2", "4"]),
        default="2",
        show_default=True,
        help="ICC profile version to write: 2 is what ArgyllCMS, DisplayCAL and browsers "
        "read everywhere (as dispcal and DisplayCAL write display profiles); 4 on request.",
    )(function)


def json_option(function: F) -> F:
    return click.option(
        "--json", "as_json", is_flag=True, help="Print the report as one JSON object."
    )(function)


def vs_option(function: F) -> F:
    return click.option(
        "--vs",
        "references",
        default="srgb",
        show_default=True,
        help="Reference spaces for the gamut report, comma separated "
        f"({', '.join(REFERENCE_NAMES)}).",
    )(function)


def references_from(text: str) -> tuple[str, ...]:
    """Return the ``--vs`` names, or raise the usage error that names the bad one."""
    from calib.errors import CalibError

    try:
        return parse_references(text)
    except CalibError as exc:
        raise click.BadParameter(str(exc), param_hint="--vs") from None


def _device_decorators() -> list[Decorator]:
    return [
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
            type=click.Choice(_pattern_names()),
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
            type=click.Choice(_sim_presets()),
            default="ips",
            show_default=True,
            help="Simulated display preset (with --meter sim).",
        ),
        click.option("--seed", default=0, show_default=True, help="Seed of simulator and patches."),
        click.option(
            "--sim-noise",
            metavar="MODEL|FRACTION[,FLOOR]",
            default="default",
            show_default=True,
            callback=_sim_noise,
            help="Simulated meter's noise (with --meter sim): default (0.2 % Gaussian per "
            "component + 0.003 cd/m² floor), argyll-fake (dispcal -dfake's uniform ±0.02 X, "
            "±0.01 Y, ±0.04 Z cd/m² at 120.4 cd/m², scaled to the display's white), none, or "
            "a Gaussian FRACTION with an optional FLOOR in cd/m².",
        ),
        click.option(
            "--sim-luminance",
            "sim_luminance_cd_m2",
            metavar="CD_M2",
            type=click.FloatRange(min=0.0, min_open=True),
            default=None,
            help="Simulated display's full-field white, cd/m² (with --meter sim): its light "
            "output scaled, black included, as a backlight setting [the preset's].",
        ),
        click.option(
            "--bit-depth",
            type=click.Choice(["8", "10"]),
            default="8",
            show_default=True,
            callback=lambda ctx, param, value: int(value),
        ),
    ]


def _sim_noise(ctx: click.Context, param: click.Parameter, value: str) -> str:
    from drivers.sim.presets import parse_meter_noise

    try:
        parse_meter_noise(value)
    except ValueError as exc:
        raise click.BadParameter(str(exc), ctx=ctx, param=param) from None
    return value


def _black_hue(ctx: click.Context, param: click.Parameter, value: str) -> float:
    from calib.calibration.targets import parse_black_hue
    from calib.errors import CalibError

    try:
        return parse_black_hue(value)
    except CalibError as exc:
        raise click.BadParameter(str(exc), ctx=ctx, param=param) from None


def _run_decorators() -> list[Decorator]:
    return [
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
            type=click.Choice(_stop_kinds()),
            default="unplug",
            hidden=True,
        ),
    ]


def device_options(function: Command | None = None, *, run_options: bool = True) -> Any:
    """--meter, --port, --pattern and the generators' options, --display, --seed,
    --bit-depth; with ``run_options`` also --settle, --journal, --resume.

    Use as ``@device_options`` or ``@device_options(run_options=False)``. The command
    also shows the notices of the generators, the latency measurement and the run (their
    INFO log lines) on stderr.
    """
    if function is None:
        return functools.partial(device_options, run_options=run_options)
    decorators = _device_decorators()
    if run_options:
        decorators += _run_decorators()
    return _apply(showing_notices(function), decorators)


def showing_notices(command: F) -> F:
    """Show the INFO notices of ``calib`` and ``drivers`` on stderr while ``command`` runs
    (waiting for a client, the settle time measured, a dropped connection, a plan grown)."""
    from calib.progress import notice_handler

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if logging.getLogger().handlers:  # --debug: everything is shown already
            return command(*args, **kwargs)
        with notice_handler(sys.stderr):
            return command(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def plan_options(function: F) -> F:
    """--patches, --ramp-steps, --grey-steps, --verify, --accuracy, --time-budget, --dry-run."""
    return _apply(
        function,
        [
            click.option(
                "--patches",
                type=click.IntRange(min=0),
                default=None,
                help="Fixed plan: space-filling patches to fit [32]. Adaptive: the most "
                "fitting patches to measure [300].",
            ),
            click.option(
                "--ramp-steps", default=6, show_default=True, help="Steps of each primary ramp."
            ),
            click.option(
                "--grey-steps", default=9, show_default=True, help="Steps of the grey ramp."
            ),
            click.option(
                "--verify",
                type=click.IntRange(min=0),
                default=None,
                help="Verification patches, held out and never fitted [32; adaptive 8].",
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
        ],
    )


def given_options() -> frozenset[str]:
    """Return the names of the running command's options given on its command line."""
    context = click.get_current_context()
    return frozenset(
        name
        for name in context.params
        if context.get_parameter_source(name) is click.core.ParameterSource.COMMANDLINE
    )


def terminal_prompt() -> Callable[[str], None] | None:
    """Return a callback that asks at the terminal, or None without one."""
    if not sys.stdin.isatty():
        return None

    def ask(text: str) -> None:
        click.prompt(text, default="", show_default=False, prompt_suffix=" ", err=True)

    return ask


@contextlib.contextmanager
def _bar(total: int) -> Iterator[Callable[[int], None]]:
    with click.progressbar(length=total, label="Measuring", show_eta=True) as bar:
        yield bar.update


def click_progress(enabled: bool) -> Callable[[int], contextlib.AbstractContextManager[Any]] | None:
    """Return the progress bar a run shows on stderr, or None when it shows none."""
    return _bar if enabled else None


def calibration_options(function: F) -> F:
    """The calibration target and stopping rule: --white, --tone, --luminance and the rest."""
    return _apply(
        function,
        [
            click.option(
                "--white",
                default="D65",
                show_default=True,
                metavar="native|D65|D50|CCTK|CCTK:planckian|x,y",
                help="Target white: native, a named white, a CCT on the daylight locus "
                "(6500K, as dispcal -t) or the Planckian one (6500K:planckian), or x,y.",
            ),
            click.option(
                "--luminance",
                default="native",
                show_default=True,
                metavar="native|CD_M2",
                help="Target white luminance, cd/m² (native: the most the display shows at "
                "the target white).",
            ),
            click.option(
                "--tone",
                default="gamma-advertised:2.2",
                show_default=True,
                metavar="native|gamma:G|gamma-advertised:G|srgb|bt1886|lstar",
                help="Target tone curve (docs/calibration.md has each formula).",
            ),
            click.option(
                "--black-output",
                type=float,
                default=1.0,
                show_default=True,
                metavar="F",
                help="Share of the black offset taken on the output side, 0..1 (dispcal -f).",
            ),
            click.option(
                "--black-hue",
                default="auto",
                show_default=True,
                metavar="K|auto",
                callback=_black_hue,
                help="Move the black's hue K of the way to the white's, 0..1, raising the black "
                "as far as that needs (dispcal -k). auto picks K from the measured black as "
                "dispcal's default does (1 at 0.02 cd/m² or less, 0 from 0.3); 0 keeps the "
                "native black and all of its contrast (DisplayCAL's default, dispcal -k0).",
            ),
            click.option(
                "--calibration-accuracy",
                type=float,
                default=0.5,
                show_default=True,
                metavar="DE",
                help="Refine the curves until the greys' mean ΔE2000 to their targets is this.",
            ),
            click.option(
                "--calibration-budget",
                type=click.IntRange(min=0),
                default=31,
                show_default=True,
                metavar="N",
                help="Readings the refinement passes may take (17 the first, 14 each later "
                "one; at least one pass).",
            ),
            click.option(
                "--calibration/--no-calibration",
                default=True,
                show_default=True,
                help="Calibrate to the target first (the default), or profile the display as is.",
            ),
        ],
    )
