"""Chart of accuracy against measuring time (or patch count), one line per model."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

from calib.tradeoff import TradeoffPoint, cost_of

__all__ = ["plot_tradeoff"]


def plot_tradeoff(
    points: Sequence[TradeoffPoint], path: str | os.PathLike[str], *, title: str
) -> Path:
    """Draw mean ΔE2000 against cost; mark the Pareto front and auto's picks."""
    from calib.gamut.plot import require_matplotlib

    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    use_time = all(p.measuring_time_s is not None for p in points)
    cost = cost_of(points)
    figure = Figure(figsize=(7.0, 4.5), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()

    for model in dict.fromkeys(p.model for p in points):
        own = sorted((p for p in points if p.model == model), key=cost)
        axes.plot([cost(p) for p in own], [p.dE2000_mean for p in own], marker="o", label=model)
    front = sorted((p for p in points if p.pareto), key=cost)
    axes.plot(
        [cost(p) for p in front],
        [p.dE2000_mean for p in front],
        color="black",
        linestyle=":",
        label="Pareto front",
    )
    picks = [p for p in points if p.auto_choice]
    axes.scatter(
        [cost(p) for p in picks],
        [p.dE2000_mean for p in picks],
        marker="*",
        s=160,
        color="gold",
        edgecolor="black",
        zorder=5,
        label="auto's choice",
    )
    from matplotlib.ticker import FuncFormatter, ScalarFormatter

    axes.set_xscale("log")
    axes.set_yscale("log")
    for axis in (axes.xaxis, axes.yaxis):
        axis.set_major_formatter(ScalarFormatter())
        axis.set_minor_formatter(FuncFormatter(_minor_label))
    axes.set_xlabel("measuring time, s (simulated instrument)" if use_time else "patches")
    axes.set_ylabel("mean ΔE2000 (against truth)" if use_time else "mean ΔE2000 (held out)")
    axes.set_title(title)
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize="small")
    path = Path(path)
    figure.savefig(path)
    return path


def _minor_label(value: float, _position: object = None) -> str:
    """Label the 2, 3 and 5 between decades only: every minor tick crowds ("90100")."""
    if not value > 0:
        return ""
    mantissa = value / 10 ** math.floor(math.log10(value))
    return f"{value:g}" if any(abs(mantissa - m) < 1e-6 for m in (2, 3, 5)) else ""
