"""Inline SVG charts for the HTML report: plain markup, no script, sized by their viewBox.

Each function returns one ``<svg>`` element as text. Coordinates are in a fixed viewBox
(the CSS makes the element as wide as its box), so the charts scale on any screen.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from html import escape

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "bar_chart",
    "delta_E_colour",
    "line_chart",
    "spectral_locus_xy",
    "xy_diagram",
]

#: The plot area inside the viewBox: left, top, width, height.
_W, _H = 640.0, 300.0
_LEFT, _TOP, _RIGHT, _BOTTOM = 52.0, 16.0, 16.0, 40.0

ToView = Callable[[float, float], tuple[float, float]]
"""From data (x, y) to viewBox coordinates."""

Series = tuple[str, str, ArrayLike, ArrayLike, bool]
"""A line chart series: label, CSS colour, x, y, and whether it is drawn as points."""


def delta_E_colour(value: float) -> str:
    """Return the colour of a ΔE2000: green below 1, amber below 2, orange below 4, red."""
    if not np.isfinite(value):
        return "#999"
    if value < 1.0:
        return "#2e9b4f"
    if value < 2.0:
        return "#d8a800"
    if value < 4.0:
        return "#e06d10"
    return "#c8102e"


def _svg(width: float, height: float, body: list[str], label: str) -> str:
    return (
        f'<svg class="chart" viewBox="0 0 {width:g} {height:g}" role="img" '
        f'aria-label="{escape(label)}">' + "".join(body) + "</svg>"
    )


def _ticks(low: float, high: float, count: int = 5) -> list[float]:
    span = max(high - low, 1e-12)
    raw = span / count
    step = 10 ** np.floor(np.log10(raw))
    for factor in (1, 2, 5, 10):
        if raw <= factor * step:
            step = factor * step
            break
    first = np.ceil(low / step) * step
    return [float(v) for v in np.arange(first, high + step * 1e-6, step)]


def _axes(
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    x_label: str,
    y_label: str,
    size: tuple[float, float] = (_W, _H),
) -> tuple[list[str], ToView]:
    """Return the axes' markup and a function from data (x, y) to viewBox coordinates."""
    (x0, x1), (y0, y1) = x_range, y_range
    full_width, full_height = size
    width, height = full_width - _LEFT - _RIGHT, full_height - _TOP - _BOTTOM

    def at(x: float, y: float) -> tuple[float, float]:
        return (
            _LEFT + (x - x0) / max(x1 - x0, 1e-12) * width,
            _TOP + (1 - (y - y0) / max(y1 - y0, 1e-12)) * height,
        )

    parts = [f'<rect x="{_LEFT}" y="{_TOP}" width="{width}" height="{height}" class="plot"/>']
    for y in _ticks(y0, y1):
        _, py = at(x0, y)
        parts.append(
            f'<line x1="{_LEFT}" y1="{py:.1f}" x2="{_LEFT + width}" y2="{py:.1f}" class="grid"/>'
        )
        parts.append(
            f'<text x="{_LEFT - 6}" y="{py + 4:.1f}" class="tick" text-anchor="end">{y:g}</text>'
        )
    for x in _ticks(x0, x1):
        px, _ = at(x, y0)
        parts.append(
            f'<line x1="{px:.1f}" y1="{_TOP}" x2="{px:.1f}" y2="{_TOP + height}" class="grid"/>'
        )
        parts.append(
            f'<text x="{px:.1f}" y="{_TOP + height + 16}" class="tick" '
            f'text-anchor="middle">{x:g}</text>'
        )
    parts.append(
        f'<text x="{_LEFT + width / 2}" y="{full_height - 4}" class="label" text-anchor="middle">'
        f"{escape(x_label)}</text>"
    )
    parts.append(
        f'<text x="14" y="{_TOP + height / 2}" class="label" text-anchor="middle" '
        f'transform="rotate(-90 14 {_TOP + height / 2})">{escape(y_label)}</text>'
    )
    return parts, at


def bar_chart(
    names: Sequence[str], values: ArrayLike, *, limit: float | None = None, label: str = "ΔE2000"
) -> str:
    """Return a bar per patch, coloured by :func:`delta_E_colour`, with ``limit`` as a line."""
    heights = [float(v) for v in np.nan_to_num(np.asarray(values, dtype=float), nan=0.0)]
    top = max(max(heights, default=1.0), limit or 0.0, 1.0) * 1.1
    parts, at = _axes((0.0, max(len(heights), 1)), (0.0, top), "patch", label)
    width = (_W - _LEFT - _RIGHT) / max(len(heights), 1)
    for i, (name, value) in enumerate(zip(names, heights, strict=True)):
        x, y = at(i, value)
        _, base = at(0.0, 0.0)
        parts.append(
            f'<rect x="{x + 0.1 * width:.2f}" y="{y:.2f}" width="{0.8 * width:.2f}" '
            f'height="{max(base - y, 0.0):.2f}" fill="{delta_E_colour(value)}">'
            f"<title>{escape(name)}: {value:.2f}</title></rect>"
        )
    if limit is not None:
        _, y = at(0.0, limit)
        parts.append(
            f'<line x1="{_LEFT}" y1="{y:.1f}" x2="{_W - _RIGHT}" y2="{y:.1f}" class="limit"/>'
            f'<text x="{_W - _RIGHT - 4}" y="{y - 4:.1f}" class="tick" text-anchor="end">'
            f"limit {limit:g}</text>"
        )
    return _svg(_W, _H, parts, f"{label} per patch")


def _legend(series: Sequence[Series], columns: int = 4) -> list[str]:
    parts = []
    for i, (name, colour, _, _, points) in enumerate(series):
        x = _LEFT + 10 + 130 * (i % columns) + (200 if columns == 1 else 0)
        y = _TOP + 14 + 18 * (i // columns)
        mark = (
            f'<circle cx="{x + 8}" cy="{y - 4}" r="3.5" fill="{colour}"/>'
            if points
            else f'<line x1="{x}" y1="{y - 4}" x2="{x + 16}" y2="{y - 4}" stroke="{colour}" '
            'stroke-width="2.5"/>'
        )
        parts.append(mark + f'<text x="{x + 22}" y="{y}" class="tick">{escape(name)}</text>')
    return parts


def line_chart(
    series: Sequence[Series],
    *,
    x_label: str,
    y_label: str,
    x_range: tuple[float, float] | None = None,
    y_range: tuple[float, float] | None = None,
) -> str:
    """Return lines (or points) of several series on one pair of axes, with a legend."""
    xs = np.concatenate([np.asarray(s[2], dtype=float).ravel() for s in series] or [np.zeros(1)])
    ys = np.concatenate([np.asarray(s[3], dtype=float).ravel() for s in series] or [np.zeros(1)])
    if x_range is None:
        x_range = (float(np.nanmin(xs)), float(np.nanmax(xs)) or 1.0)
    if y_range is None:
        low, high = float(np.nanmin(ys)), float(np.nanmax(ys))
        pad = max(high - low, 1e-3) * 0.1
        y_range = (low - pad, high + pad)
    parts, at = _axes(x_range, y_range, x_label, y_label)
    for _name, colour, x, y, points in series:
        coordinates = [at(a, b) for a, b in zip(np.ravel(x), np.ravel(y), strict=True)]
        if points:
            parts.extend(
                f'<circle cx="{px:.1f}" cy="{py:.1f}" r="3.5" fill="{colour}"/>'
                for px, py in coordinates
            )
        elif coordinates:
            path = " ".join(f"{px:.1f},{py:.1f}" for px, py in coordinates)
            parts.append(
                f'<polyline points="{path}" fill="none" stroke="{colour}" stroke-width="2"/>'
            )
    parts.extend(_legend(series))
    return _svg(_W, _H, parts, f"{y_label} against {x_label}")


def spectral_locus_xy() -> np.ndarray:
    """Return the CIE 1931 2° spectral locus, 380-700 nm every 5 nm, as xy (N, 2)."""
    import colour

    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    wavelengths = np.arange(380, 701, 5)
    return np.asarray(colour.XYZ_to_xy(cmfs[wavelengths]), dtype=float)


def _polygon(points: ArrayLike, at: ToView, css: str) -> str:
    coordinates = " ".join(
        "{:.1f},{:.1f}".format(*at(float(x), float(y))) for x, y in np.asarray(points, dtype=float)
    )
    return f'<polygon points="{coordinates}" class="{css}"/>'


def xy_diagram(
    display_xy: ArrayLike,
    reference_xy: ArrayLike,
    *,
    reference_name: str,
    white_xy: tuple[float, float] | None = None,
) -> str:
    """Return the CIE 1931 xy diagram: spectral locus, reference and display triangles."""
    size = (420.0, 440.0)
    parts, at = _axes((0.0, 0.8), (0.0, 0.9), "x", "y", size)
    parts.append(_polygon(spectral_locus_xy(), at, "locus"))
    parts.append(_polygon(reference_xy, at, "reference"))
    parts.append(_polygon(display_xy, at, "display"))
    if white_xy is not None:
        px, py = at(*white_xy)
        parts.append(f'<circle cx="{px:.1f}" cy="{py:.1f}" r="3" class="white"/>')
    legend: list[Series] = [
        ("display", "#222", [], [], False),
        (reference_name, "#1f6fd1", [], [], False),
    ]
    parts.extend(_legend(legend, columns=1))
    return _svg(*size, parts, f"CIE 1931 xy: the display against {reference_name}")
