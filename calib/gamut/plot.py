"""The CIE 1931 xy chromaticity diagram of a gamut report (matplotlib).

matplotlib is a dependency, imported only when a plot is drawn, and through
:class:`matplotlib.figure.Figure` with the Agg canvas, so no pyplot state or global
backend is touched.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError

__all__ = ["plot_gamut_xy", "require_matplotlib"]

_MISSING = (
    "--plot needs matplotlib, which tristim depends on but cannot import here: "
    "pip install matplotlib (or reinstall tristim)"
)
_REFERENCE_STYLES = ("--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 2)))


def require_matplotlib() -> None:
    """Raise :class:`CalibError` with the install hint if matplotlib cannot draw.

    The Agg backend is imported, not only ``matplotlib``: colour-science puts a stand-in
    into ``sys.modules["matplotlib"]`` when matplotlib is missing, which imports fine and
    fails at its first submodule ("'matplotlib' is not a package").
    """
    try:
        import matplotlib.backends.backend_agg  # noqa: F401
    except ImportError:
        raise CalibError(_MISSING) from None


def _spectral_locus_xy() -> NDArray[np.float64]:
    import colour

    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    XYZ = cmfs.values[(cmfs.wavelengths >= 380) & (cmfs.wavelengths <= 700)]
    return np.asarray(colour.XYZ_to_xy(XYZ), dtype=np.float64)


def plot_gamut_xy(report: dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """Draw the display's and the references' primaries triangles on the xy diagram.

    Parameters
    ----------
    report
        A :func:`calib.gamut.gamut_report` result (``primaries_xy``,
        ``white_xy`` and each reference's ``primaries_xy``).
    path
        Where to write the image; the format follows the suffix (PNG
        normally).

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    CalibError
        matplotlib is not installed, or the file cannot be written.
    """
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6.0, 6.5), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot(1, 1, 1)
    locus = _spectral_locus_xy()
    closed = np.vstack([locus, locus[:1]])
    axes.fill(closed[:, 0], closed[:, 1], color="0.95", zorder=0)
    axes.plot(closed[:, 0], closed[:, 1], color="0.3", linewidth=1.0, label="spectral locus")
    for row, style in zip(report["references"], _REFERENCE_STYLES * 2):
        triangle = np.asarray(row["primaries_xy"] + row["primaries_xy"][:1])
        axes.plot(
            triangle[:, 0],
            triangle[:, 1],
            linestyle=style,
            linewidth=1.2,
            color="0.35",
            label=f"{row['title']} ({row['coverage_percent']:.1f} % of its volume covered)",
        )
    display = np.asarray([report["primaries_xy"][key] for key in ("red", "green", "blue")])
    triangle = np.vstack([display, display[:1]])
    title = report.get("description") or report.get("profile") or "display"
    axes.plot(triangle[:, 0], triangle[:, 1], color="tab:red", linewidth=1.8, label=title)
    axes.plot(*report["white_xy"], marker="+", color="tab:red", markersize=10, linestyle="")
    axes.set_xlim(0.0, 0.8)
    axes.set_ylim(0.0, 0.9)
    axes.set_aspect("equal")
    axes.set_xlabel("CIE 1931 x")
    axes.set_ylabel("CIE 1931 y")
    axes.set_title("Gamut, CIE 1931 xy (display primaries, absolute)")
    axes.grid(True, color="0.85", linewidth=0.5)
    axes.legend(loc="upper right", fontsize="x-small", framealpha=0.9)
    target = Path(path)
    try:
        figure.savefig(target)
    except OSError as exc:
        raise CalibError(f"{target}: cannot write the plot ({exc.strerror or exc})") from exc
    except ValueError as exc:  # matplotlib: unknown image format
        raise CalibError(f"{target}: cannot write the plot ({exc})") from exc
    return target
