"""Pattern generator registry: an explicit dict of names, one opener, and the error tree.

Every generator meets :class:`drivers.base.PatternGenerator`. The modules are imported only
when a generator is opened, so naming them (``calib calibrate --help``) costs nothing and a
missing Tk breaks only ``window``.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from drivers.base import (
    DriverError,
    InstrumentTimeout,
    PatternGenerator,
    VideoLUTLoader,
    resolve_entry,
)

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

__all__ = [
    "GENERATORS",
    "GeneratorDisconnected",
    "GeneratorError",
    "GeneratorOptionError",
    "GeneratorTimeout",
    "PatchLayout",
    "UnknownGenerator",
    "format_address",
    "generator_class",
    "generator_options",
    "open_generator",
    "parse_address",
]

#: Generator name (as on the command line) -> ``"module:class"`` of its driver.
GENERATORS: dict[str, str] = {
    "manual": "drivers.generators.manual:ManualPatternGenerator",
    "pgenerator": "drivers.generators.pgenerator.client:PGeneratorPatternGenerator",
    "resolve": "drivers.generators.resolve.generator:ResolvePatternGenerator",
    "sim": "drivers.sim.generator:SimulatedPatternGenerator",
    "window": "drivers.generators.window:WindowPatternGenerator",
}


class GeneratorError(DriverError):
    """A pattern generator failed; the message says what to do about it."""


class GeneratorOptionError(GeneratorError):
    """A bad generator name, option or address."""


class UnknownGenerator(GeneratorOptionError):
    """The generator name is not in :data:`GENERATORS`."""


class GeneratorTimeout(GeneratorError, InstrumentTimeout):
    """The generator (or its client) did not connect or answer in time."""


class GeneratorDisconnected(GeneratorError):
    """The connection to the generator was lost and did not come back."""


def generator_class(name: str) -> type:
    """Return the driver class of the generator ``name`` (importing its module).

    Raises
    ------
    UnknownGenerator
        For a name not in :data:`GENERATORS`, listing the valid ones.
    """
    cls: type = resolve_entry(GENERATORS, name, what="pattern generator", error=UnknownGenerator)
    return cls


def generator_options(name: str) -> tuple[str, ...]:
    """Return the parameters the generator ``name`` accepts, positional ones first."""
    parameters = inspect.signature(generator_class(name)).parameters.values()
    return tuple(
        p.name
        for p in parameters
        if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    )


def open_generator(name: str, **options: Any) -> PatternGenerator:
    """Open the pattern generator ``name``.

    Parameters
    ----------
    name
        A key of :data:`GENERATORS`: ``"resolve"`` (this machine is the server a Resolve
        client connects to), ``"pgenerator"`` (a PGenerator on the network), ``"window"``
        (a local Tk window), ``"sim"`` (a simulated display), ``"manual"`` (ask a person).
    **options
        The driver's parameters (see :func:`generator_options`), e.g. ``listen="0.0.0.0:20002"``
        for ``resolve``, ``host="192.168.1.20"`` for ``pgenerator``, ``fullscreen=False`` for
        ``window``, ``display=`` for ``sim``, ``ask=`` for ``manual``.

    Returns
    -------
    PatternGenerator
        The open generator (a context manager for the network and window ones).

    Raises
    ------
    GeneratorError
        For an unknown name or option (listing the valid ones), or a generator that cannot
        be opened (no client, connection refused, no display).
    """
    valid = generator_options(name)
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise GeneratorOptionError(
            f"unknown option{'s' if len(unknown) > 1 else ''} {', '.join(unknown)} for the "
            f"{name} generator: valid options are {', '.join(valid)}"
        )
    return generator_class(name)(**options)


def parse_address(
    address: str | tuple[str, int], *, default_port: int, default_host: str = "127.0.0.1"
) -> tuple[str, int]:
    """Return ``(host, port)`` from ``HOST:PORT``, ``HOST``, ``:PORT`` or ``[IPv6]:PORT``.

    Raises
    ------
    GeneratorOptionError
        For a port that is not an integer in 0..65535 or an empty host.

    Examples
    --------
    >>> parse_address("0.0.0.0:20002", default_port=20002)
    ('0.0.0.0', 20002)
    >>> parse_address("pgen.local", default_port=85)
    ('pgen.local', 85)
    >>> parse_address("[::1]:85", default_port=85)
    ('::1', 85)
    """
    if isinstance(address, tuple):
        host, port = address
        return _checked(str(host), port, str(address))
    text = str(address).strip()
    if text.startswith("["):
        host, sep, rest = text[1:].partition("]")
        if not sep or (rest and not rest.startswith(":")):
            raise GeneratorOptionError(f"bad address {text!r}: write [IPv6]:PORT")
        port_text = rest[1:]
    elif text.count(":") == 1:
        host, _, port_text = text.partition(":")
    elif ":" in text:  # a bare IPv6 address
        host, port_text = text, ""
    else:
        host, port_text = text, ""
    host = host or default_host
    if not port_text:
        return _checked(host, default_port, text)
    try:
        port = int(port_text)
    except ValueError:
        raise GeneratorOptionError(
            f"bad address {text!r}: the port must be a number (HOST:PORT)"
        ) from None
    return _checked(host, port, text)


def _checked(host: str, port: Any, text: str) -> tuple[str, int]:
    if not host:
        raise GeneratorOptionError(f"bad address {text!r}: no host")
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise GeneratorOptionError(f"bad address {text!r}: the port must be in 0..65535")
    return host, port


def format_address(address: tuple[str, int]) -> str:
    """Return ``HOST:PORT`` (``[HOST]:PORT`` for IPv6)."""
    host, port = address[0], address[1]
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


class PatchLayout:
    """Show every patch of a run with one layout: patch size and background level.

    Wraps any :class:`drivers.base.PatternGenerator`; ``show`` forwards the code values and
    bit depth and replaces the window size and background with these. ``load_video_lut``
    forwards to a generator with a video LUT (:class:`drivers.base.VideoLUTLoader`).

    Parameters
    ----------
    generator
        The generator to forward to (closed by :meth:`close`).
    window_percent
        Patch area, percent of the screen, in (0, 100].
    background
        Normalised code values ``(3,)`` in [0, 1] of the area around the patch.
    """

    def __init__(
        self,
        generator: PatternGenerator,
        *,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        window_percent = float(window_percent)
        if not (math.isfinite(window_percent) and 0.0 < window_percent <= 100.0):
            raise GeneratorOptionError(f"patch size must be in (0, 100] %, got {window_percent}")
        levels = tuple(float(v) for v in background)
        if len(levels) != 3 or not all(0.0 <= v <= 1.0 for v in levels):
            raise GeneratorOptionError(f"background must be 3 levels in [0, 1], got {background}")
        self.generator = generator
        self.window_percent = window_percent
        self.background = levels

    def __repr__(self) -> str:
        return (
            f"PatchLayout({self.generator!r}, window_percent={self.window_percent:g}, "
            f"background={self.background})"
        )

    def __enter__(self) -> PatchLayout:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Show ``RGB`` with this layout's window size and background."""
        self.generator.show(
            RGB,
            bit_depth=bit_depth,
            window_percent=self.window_percent,
            background=self.background,
        )

    def load_video_lut(self, curves: NDArray[np.float64] | None) -> None:
        """Load curves into the wrapped generator's video LUT.

        Raises
        ------
        GeneratorError
            If the wrapped generator has none (``calib.video_lut.load_curves`` then puts a
            :class:`drivers.generators.calibrated.SoftwareVideoLUT` under this layout).
        """
        if not isinstance(self.generator, VideoLUTLoader):
            raise GeneratorError(
                f"{self.generator!r} has no video LUT: apply the curves in software "
                "(drivers.generators.calibrated.SoftwareVideoLUT)"
            )
        self.generator.load_video_lut(curves)

    @property
    def video_lut_description(self) -> str:
        """Get how the wrapped generator applies curves (``none`` if it cannot)."""
        return str(getattr(self.generator, "video_lut_description", "none"))

    def close(self) -> None:
        """Close the wrapped generator."""
        self.generator.close()
