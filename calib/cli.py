"""The ``calib`` command line: a thin click group that loads commands lazily.

Each command lives in ``calib.commands.<name>`` and is imported only when it
runs, so ``calib --help`` does not pay for numpy, scipy or colour.
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings

import click

__all__ = ["COMMANDS", "main"]

#: name -> (module, one-line help). The help is repeated here so that the
#: listing in ``calib --help`` needs no import.
COMMANDS: dict[str, tuple[str, str]] = {
    "calibrate": (
        "calib.commands.calibrate",
        "Measure the display, fit a model, write an ICC profile, report.",
    ),
    "measure": ("calib.commands.measure", "Measure a chart (.ti1) into a .ti3, like dispread."),
    "verify": (
        "calib.commands.verify",
        "Verify a profile: measure a chart, ΔE against the profile or a reference, pass/fail.",
    ),
    "profile": ("calib.commands.profile", "Build an ICC profile from a .ti3 measurement file."),
    "gamut": ("calib.commands.gamut", "Gamut coverage and volume of a profile against references."),
    "lut3d": ("calib.commands.lut3d", "Make a video 3-D LUT (.cube, ...) from a display profile."),
    "tradeoff": (
        "calib.commands.tradeoff",
        "Chart accuracy against measuring time and patch count for every model.",
    ),
    "info": ("calib.commands.info", "Print the tags of an ICC profile in human terms."),
    "lookup": (
        "calib.commands.lookup",
        "What a profile says RGB shows, and which RGB shows a colour.",
    ),
    "devices": ("calib.commands.devices", "List serial ports and probe them for instruments."),
    "read": ("calib.commands.read", "Take spot readings with a colorimeter (XYZ, xyY, CCT)."),
    "sim": ("calib.commands.sim", "Serve a simulated instrument on a pseudo-terminal."),
    "latency": ("calib.commands.latency", "Measure the display's update delay and settle time."),
    "load": ("calib.commands.load", "Load calibration curves into the X11 gamma ramps."),
    "install": ("calib.commands.install", "Install a profile as the X screen's display profile."),
}


class LazyGroup(click.Group):
    """A group whose commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS:
            return None
        module = importlib.import_module(COMMANDS[cmd_name][0])
        return module.command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        rows = [(name, COMMANDS[name][1]) for name in self.list_commands(ctx)]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--debug", is_flag=True, help="Show tracebacks and debug logging.")
@click.version_option(package_name="tristim", prog_name="calib")
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """tristim: display calibration, ICC profiles and gamut reports.

    With no meter named, commands use the built-in simulated display.
    """
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug
    if debug:
        import logging

        logging.basicConfig(level=logging.DEBUG, format="%(name)s: %(message)s")


def _expected_errors() -> tuple[type[BaseException], ...]:
    from calib.errors import CalibError
    from drivers.base import DriverError
    from profiles.errors import FileFormatError

    return (CalibError, DriverError, FileFormatError, OSError)


#: The fits solve many small least-squares problems (tens of parameters): a threaded BLAS
#: spends far more time waking its threads than computing, 20 x more for a matrix-shaper
#: fit on a loaded 2-core machine (2.1 s against 0.1 s). One thread, unless the user chose;
#: set before numpy first loads (the commands import it when they run).
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def main(argv: list[str] | None = None) -> None:
    """Run the CLI; print expected failures as one line, exit non-zero."""
    for variable in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")
    args = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in args
    # colour-science warns on import when matplotlib (our optional `plot` extra)
    # is missing; the CLI says so itself when a plot is asked for.
    warnings.filterwarnings("ignore", message='"Matplotlib" related API features')
    from calib.errors import FitWarning

    warnings.simplefilter("ignore", FitWarning)  # the reports list them
    try:
        cli.main(args=args, prog_name="calib", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("calib: aborted", err=True)
        sys.exit(130)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.UsageError as exc:
        where = f"{exc.ctx.command_path}: " if exc.ctx is not None else ""
        click.echo(f"calib: error: {where}{_one_line(exc.format_message())}", err=True)
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        click.echo(f"calib: error: {_one_line(exc.format_message())}", err=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        click.echo("calib: interrupted", err=True)
        sys.exit(130)
    except Exception as exc:
        if debug:
            raise
        if isinstance(exc, _expected_errors()):
            click.echo(f"calib: error: {_one_line(exc)}", err=True)
            sys.exit(1)
        click.echo(
            f"calib: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(run with --debug for the traceback)",
            err=True,
        )
        sys.exit(70)


def _one_line(exc: BaseException | str) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__
