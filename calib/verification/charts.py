"""Verification charts: named patch sets of normalised RGB, or any ``.ti1``.

Every chart is a :class:`Chart`: RGB (N, 3) on [0, 1] and one name per patch. What the
RGB means depends on the run: with ``--against profile`` it is the display's own RGB, with
a reference space (``--against srgb`` …) it is RGB of that space (content to be shown
colour-managed). The compositions (see ``docs/verification.md``):

=================  ===========================================================================
``greys``          21 greys, 0 to 100 % in 5 % steps (black and white included)
``ramps``          red, green, blue, cyan, magenta, yellow at 10 … 100 % (60), white, black
``colorchecker``   the 24 ColorChecker colours (colour-science's "After November 2014" xyY,
                   D50, Bradford to D65, sRGB encoded, clipped), then white and black
``extended``       51: 15 greys (0, 5, 10, 15, 20, 25, 30 … 90 %, 95, 100 %), the 24
                   ColorChecker colours, primaries and secondaries at 100 % and 50 % (12)
``iso14861``       318: a 6-level cube (216, levels 0, 20 … 100 %), the 24 ColorChecker
                   colours, primary and secondary ramps at 1/9 … 8/9 (48) and 30 greys at
                   1/31 … 30/31 (no patch twice)
``random:N``       white, black and N − 2 uniform random RGB triples (seeded)
=================  ===========================================================================
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError

__all__ = ["CHART_NAMES", "Chart", "chart_named", "load_chart"]

#: The chart names ``--chart`` takes (besides ``random:N`` and a ``.ti1`` file).
CHART_NAMES = ("greys", "ramps", "colorchecker", "extended", "iso14861")

#: Most patches a ``random:N`` chart may ask for.
MAX_RANDOM_PATCHES = 100_000

#: The six hues of the primary and secondary ramps, with their names.
_HUES = (
    ("red", (1.0, 0.0, 0.0)),
    ("green", (0.0, 1.0, 0.0)),
    ("blue", (0.0, 0.0, 1.0)),
    ("cyan", (0.0, 1.0, 1.0)),
    ("magenta", (1.0, 0.0, 1.0)),
    ("yellow", (1.0, 1.0, 0.0)),
)


@dataclass(frozen=True, eq=False)
class Chart:
    """A verification chart: patch names and normalised RGB.

    Attributes
    ----------
    name
        What the chart is called (``extended``, a file name, ``random:50``).
    patch_names
        One name per patch.
    RGB
        Shape (N, 3), on [0, 1].
    """

    name: str
    patch_names: tuple[str, ...]
    RGB: NDArray[np.float64]

    def __post_init__(self) -> None:
        RGB = np.asarray(self.RGB, dtype=np.float64).reshape(-1, 3)
        if len(RGB) != len(self.patch_names):
            raise ValueError(f"{len(self.patch_names)} names for {len(RGB)} patches")
        if not np.all(np.isfinite(RGB)) or np.any((RGB < 0) | (RGB > 1)):
            raise CalibError(f"chart {self.name}: RGB must be finite and within [0, 1]")
        RGB.setflags(write=False)
        object.__setattr__(self, "RGB", RGB)

    def __len__(self) -> int:
        return len(self.patch_names)

    def plus(self, other: Chart, name: str | None = None) -> Chart:
        """Return this chart followed by ``other``."""
        return Chart(
            name or self.name,
            self.patch_names + other.patch_names,
            np.concatenate([self.RGB, other.RGB]),
        )


def _percent(value: float) -> str:
    return f"{100 * value:.4g} %"


def _greys(levels: NDArray[np.float64] | list[float]) -> Chart:
    levels = np.asarray(levels, dtype=float)
    names = tuple(f"grey {_percent(v)}" for v in levels)
    return Chart("greys", names, np.repeat(levels[:, None], 3, axis=1))


def _ramps(levels: NDArray[np.float64] | list[float]) -> Chart:
    names, rows = [], []
    for hue, direction in _HUES:
        for level in levels:
            names.append(f"{hue} {_percent(level)}")
            rows.append(np.asarray(direction) * level)
    return Chart("ramps", tuple(names), np.array(rows))


def _white_black() -> Chart:
    return Chart("white and black", ("white", "black"), np.array([[1.0] * 3, [0.0] * 3]))


@functools.lru_cache(maxsize=1)
def _colorchecker() -> Chart:
    """The 24 ColorChecker colours as sRGB: colour-science's xyY (D50), Bradford to D65."""
    import colour

    data = colour.CCS_COLOURCHECKERS["ColorChecker24 - After November 2014"]
    names = tuple(data.data)
    XYZ = colour.xyY_to_XYZ(np.array(list(data.data.values())))
    RGB = colour.XYZ_to_RGB(
        XYZ,
        colour.RGB_COLOURSPACES["sRGB"],
        illuminant=data.illuminant,
        chromatic_adaptation_transform="Bradford",
        apply_cctf_encoding=True,
    )
    return Chart("colorchecker", names, np.clip(RGB, 0.0, 1.0))


def _cube(levels: int) -> Chart:
    values = np.linspace(0.0, 1.0, levels)
    grid = np.stack(np.meshgrid(values, values, values, indexing="ij"), axis=-1).reshape(-1, 3)
    names = tuple("cube " + " ".join(f"{100 * v:.0f}" for v in rgb) for rgb in grid)
    return Chart("cube", names, grid)


def _named(name: str) -> Chart:
    if name == "greys":
        return _greys(np.linspace(0.0, 1.0, 21))
    if name == "ramps":
        return _ramps(np.linspace(0.1, 1.0, 10)).plus(_white_black())
    if name == "colorchecker":
        return _colorchecker().plus(_white_black())
    if name == "extended":
        levels = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0]
        return _greys(levels).plus(_colorchecker()).plus(_ramps([1.0, 0.5]))
    if name == "iso14861":
        return (
            _cube(6)
            .plus(_colorchecker())
            .plus(_ramps(np.arange(1, 9) / 9.0))
            .plus(_greys(np.arange(1, 31) / 31.0))
        )
    raise CalibError(
        f"unknown chart {name!r}: choose one of {', '.join(CHART_NAMES)}, random:N or a .ti1 file"
    )


def _random(text: str, seed: int) -> Chart:
    count_text = text.partition(":")[2]
    try:
        count = int(count_text)
    except ValueError:
        count = -1
    if not 2 <= count <= MAX_RANDOM_PATCHES:
        raise CalibError(
            f"chart {text!r}: random:N takes a whole number N of patches, 2 to "
            f"{MAX_RANDOM_PATCHES} (white and black are two of them)"
        )
    RGB = np.random.default_rng(seed).random((count - 2, 3))
    names = tuple(f"random {i + 1}" for i in range(count - 2))
    return _white_black().plus(Chart(text, names, RGB), name=text)


def chart_named(name: str, *, seed: int = 0) -> Chart:
    """Return a built-in chart by name (``random:N`` seeded with ``seed``).

    Examples
    --------
    >>> [len(chart_named(n)) for n in ("greys", "ramps", "colorchecker", "extended")]
    [21, 62, 26, 51]
    >>> len(chart_named("iso14861")), len(chart_named("random:10"))
    (318, 10)
    """
    chart = _random(name, seed) if name.startswith("random:") else _named(name)
    return Chart(name, chart.patch_names, chart.RGB)


def load_chart(text: str | Path, *, seed: int = 0) -> Chart:
    """Return the chart ``--chart`` names: a built-in name, ``random:N`` or a ``.ti1`` path.

    Raises
    ------
    CalibError
        An unknown name, or a ``.ti1`` that cannot be read (the message names the file).
    """
    text = str(text)
    if not text.lower().endswith(".ti1"):
        return chart_named(text, seed=seed)
    from profiles.argyll import read_ti1
    from profiles.errors import FileFormatError

    path = Path(text)
    try:
        ti1 = read_ti1(path)
    except FileNotFoundError:
        raise CalibError(f"{path}: no such chart file") from None
    except (FileFormatError, ValueError) as exc:
        message = str(exc)
        raise CalibError(message if str(path) in message else f"{path}: {message}") from None
    if len(ti1.RGB) == 0:
        raise CalibError(f"{path}: the chart has no patches")
    return Chart(path.name, tuple(ti1.sample_ids), ti1.RGB)
