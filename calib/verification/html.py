"""The HTML verification report: one self-contained file, no external resource.

:func:`write_html_report` writes a :class:`~calib.verification.report.VerificationReport`
as one HTML file (written atomically): inline CSS, inline SVG charts
(:mod:`calib.verification.svg`), system fonts only. From the top: the verdict and the
headline figures, the criteria, ΔE per patch with the expected and measured colours side
by side (CIELAB → sRGB for the screen), the grey balance and the tone curve, the
calibration (when there is one), the xy diagram and the gamut in 3-D (when the gamut
section carries the surfaces: a canvas and its inline script, :mod:`calib.gamut.view3d_html`,
the report's only script), and the raw data.
"""

from __future__ import annotations

import os
from html import escape
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.verification import svg
from calib.verification.report import VerificationReport

__all__ = ["Lab_to_sRGB_hex", "render_html", "write_html_report"]

_CSS = """
:root { --ink: #1d232b; --muted: #5b6674; --line: #d9dee5; --card: #f6f8fa; --pass: #2e9b4f;
  --fail: #c8102e; font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--ink); background: #fff; line-height: 1.45; }
main { max-width: 1180px; margin: 0 auto; padding: 20px 24px 48px; }
h1 { font-size: 1.6rem; margin: 0 0 4px; } h2 { font-size: 1.2rem; margin: 32px 0 10px; }
.meta { color: var(--muted); margin: 0; font-size: 0.92rem; }
.verdict { display: inline-block; padding: 6px 18px; border-radius: 6px; color: #fff;
  font-weight: 700; font-size: 1.3rem; letter-spacing: 0.04em; margin: 12px 0; }
.verdict.pass { background: var(--pass); } .verdict.fail { background: var(--fail); }
.verdict.none { background: var(--muted); }
.cards { display: grid; grid-template-columns: repeat(auto-fit, minmax(170px, 1fr)); gap: 12px; }
.card { background: var(--card); border: 1px solid var(--line); border-radius: 8px;
  padding: 10px 14px; }
.card b { display: block; font-size: 1.45rem; }
.card span { color: var(--muted); font-size: 0.85rem; }
.charts { display: grid; grid-template-columns: repeat(auto-fit, minmax(420px, 1fr)); gap: 16px; }
.chart { width: 100%; height: auto; max-height: 420px; display: block; background: #fff; }
figure { margin: 0; border: 1px solid var(--line); border-radius: 8px; padding: 8px; }
figcaption { color: var(--muted); font-size: 0.88rem; padding: 4px 6px 0; }
.scroll { overflow-x: auto; -webkit-overflow-scrolling: touch; }
table { border-collapse: collapse; width: 100%; font-size: 0.9rem; }
th, td { padding: 5px 8px; border-bottom: 1px solid var(--line); text-align: right;
  white-space: nowrap; }
th { background: var(--card); position: sticky; top: 0; }
td.name, th.name { text-align: left; }
.ok { color: var(--pass); font-weight: 700; } .bad { color: var(--fail); font-weight: 700; }
.swatches { display: flex; gap: 2px; width: 88px; height: 30px; border-radius: 4px;
  overflow: hidden; border: 1px solid var(--line); background: #fff; margin-left: auto; }
.swatches i { flex: 1; }
.bar { height: 10px; border-radius: 3px; min-width: 2px; }
.barcell { width: 30%; min-width: 90px; }
.oog { color: var(--fail); font-size: 0.8rem; }
svg .plot { fill: #fcfcfd; stroke: #b8c0ca; } svg .grid { stroke: #e6e9ee; }
svg .tick { font-size: 12px; fill: #5b6674; } svg .label { font-size: 13px; fill: #1d232b; }
svg .limit { stroke: #c8102e; stroke-dasharray: 6 4; stroke-width: 1.5; }
svg .locus { fill: #eef2f7; stroke: #5b6674; stroke-width: 1.5; }
svg .reference { fill: none; stroke: #1f6fd1; stroke-width: 2; stroke-dasharray: 7 4; }
svg .display { fill: rgba(46, 155, 79, 0.12); stroke: #222; stroke-width: 2; }
svg .white { fill: #fff; stroke: #222; stroke-width: 1.5; }
@media (max-width: 640px) {
  main { padding: 12px 12px 32px; } h1 { font-size: 1.3rem; }
  .charts { grid-template-columns: 1fr; } .card b { font-size: 1.2rem; }
  .cards { grid-template-columns: repeat(2, 1fr); }
  th, td { padding: 4px 5px; font-size: 0.82rem; }
  td.name { white-space: normal; } .barcell { display: none; } .swatches { width: 60px; }
}
"""


def Lab_to_sRGB_hex(Lab: ArrayLike) -> list[str]:
    """Return ``#rrggbb`` of CIELAB (D50, relative) for the screen: Bradford to D65, sRGB.

    >>> Lab_to_sRGB_hex([[100.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    ['#ffffff', '#000000']
    """
    import colour

    from calib.colorimetry import D50_XYZ

    Lab = np.asarray(Lab, dtype=float).reshape(-1, 3)
    XYZ = colour.Lab_to_XYZ(Lab, colour.XYZ_to_xy(np.asarray(D50_XYZ)))
    RGB = colour.XYZ_to_RGB(
        XYZ,
        colour.RGB_COLOURSPACES["sRGB"],
        illuminant=colour.XYZ_to_xy(np.asarray(D50_XYZ)),
        chromatic_adaptation_transform="Bradford",
        apply_cctf_encoding=True,
    )
    codes = np.round(np.clip(np.nan_to_num(RGB), 0.0, 1.0) * 255).astype(int)
    return [f"#{r:02x}{g:02x}{b:02x}" for r, g, b in codes]


def _f(value: float | None, digits: int = 2) -> str:
    if value is None or not np.isfinite(value):
        return "–"
    return f"{value:.{digits}f}"


def _summary(report: VerificationReport) -> str:
    f = report.figures
    verdict = {True: ("pass", "PASS"), False: ("fail", "FAIL"), None: ("none", "NO CRITERIA")}
    css, word = verdict[report.passed]
    preset = "" if report.criteria is None else f" ({escape(report.criteria.preset)} criteria)"
    stats = f.delta_E["2000"]
    cards = [
        (_f(stats["mean"]), "mean ΔE2000"),
        (_f(stats["p95"]), "95th percentile ΔE2000"),
        (_f(stats["max"]), "max ΔE2000"),
        (_f(f.white_delta_E2000), "white point ΔE2000"),
        ("–" if f.contrast is None else f"{f.contrast:.0f}:1", "contrast"),
        (f"{f.white_Y_cd_m2:.1f}", "white cd/m²"),
    ]
    if f.grey_balance is not None:
        cards.append((_f(f.grey_balance["mean_dC"]), "grey balance mean ΔC*"))
    if f.gamma is not None:
        cards.append((_f(f.gamma["at_50"]), "gamma at 50 %"))
    if f.out_of_gamut:
        cards.append((str(f.out_of_gamut), "patches out of gamut"))
    body = "".join(f'<div class="card"><b>{v}</b><span>{escape(k)}</span></div>' for v, k in cards)
    notes = "".join(f'<p class="meta">{escape(line)}</p>' for line in report.notes)
    return (
        f"<header><h1>{escape(report.title)}</h1>"
        f'<p class="meta">Profile: {escape(report.profile)}</p>'
        f'<p class="meta">Measured with: {escape(report.device)}</p>'
        f'<p class="meta">Chart: {escape(report.chart)}, against {escape(report.against)}</p>'
        f'<div class="verdict {css}">{word}</div><span class="meta">{preset}</span>'
        f'<div class="cards">{body}</div>{notes}</header>'
    )


def _criteria(report: VerificationReport) -> str:
    if report.criteria is None:
        return ""
    rows = []
    for result in report.criteria.results:
        mark: dict[bool | None, str] = {
            True: '<span class="ok">pass</span>',
            False: '<span class="bad">fail</span>',
        }
        c = result.criterion
        rows.append(
            f'<tr><td class="name">{escape(c.label)}</td><td>{_f(result.value)}</td>'
            f"<td>≤ {c.limit:g}</td><td>{mark.get(result.passed, 'not evaluated')}</td>"
            f'<td class="name">{escape(c.source)}</td></tr>'
        )
    head = (
        '<tr><th class="name">criterion</th><th>measured</th><th>limit</th><th>result</th>'
        '<th class="name">source</th></tr>'
    )
    return (
        f"<section><h2>Criteria: {escape(report.criteria.preset)}</h2>"
        f'<div class="scroll"><table>{head}{"".join(rows)}</table></div></section>'
    )


def _patches(report: VerificationReport) -> str:
    rows = report.patches
    expected = Lab_to_sRGB_hex([r.expected_Lab for r in rows])
    measured = Lab_to_sRGB_hex([r.measured_Lab for r in rows])
    values = [r.delta_E["2000"] for r in rows]
    scale = max(max(values, default=1.0), 1.0)
    formulas = [f for f in report.delta_E_formulas if f != "2000"]
    head = "".join(f"<th>ΔE{escape(f)}</th>" for f in formulas)
    lines = []
    for row, e, m, value in zip(rows, expected, measured, values, strict=True):
        others = "".join(f"<td>{_f(row.delta_E[f])}</td>" for f in formulas)
        flag = ' <span class="oog">out of gamut</span>' if row.out_of_gamut else ""
        lines.append(
            f'<tr><td class="name">{escape(row.name)}{flag}</td>'
            f'<td><div class="swatches" title="expected | measured">'
            f'<i style="background:{e}"></i><i style="background:{m}"></i></div></td>'
            f"<td>{_f(value)}</td>{others}"
            f'<td class="barcell"><div class="bar" style="width:{100 * value / scale:.1f}%;'
            f'background:{svg.delta_E_colour(value)}"></div></td></tr>'
        )
    limit = None
    if report.criteria is not None:
        limits = [
            r.criterion.limit for r in report.criteria.results if r.criterion.figure == "max_dE2000"
        ]
        limit = limits[0] if limits else None
    chart = svg.bar_chart([r.name for r in rows], values, limit=limit)
    return (
        "<section><h2>ΔE2000 per patch</h2>"
        f"<figure>{chart}<figcaption>Green below 1, amber below 2, orange below 4, red above; "
        "the dashed line is the criteria's maximum.</figcaption></figure>"
        '<h2>Expected and measured colours</h2><div class="scroll"><table>'
        '<tr><th class="name">patch</th><th>expected | measured</th><th>ΔE2000</th>'
        f"{head}<th class='barcell'></th></tr>{''.join(lines)}</table></div></section>"
    )


def _greys(report: VerificationReport) -> tuple[NDArray[np.float64], list[int]]:
    levels, indices = [], []
    for i, row in enumerate(report.patches):
        if max(row.chart_RGB) - min(row.chart_RGB) < 1e-6:
            levels.append(row.chart_RGB[0])
            indices.append(i)
    order = np.argsort(levels)
    return np.asarray(levels)[order], [indices[i] for i in order]


def _grey_and_tone(report: VerificationReport) -> str:
    V, indices = _greys(report)
    if len(V) < 2:
        return ""
    rows = [report.patches[i] for i in indices]
    Lab = np.array([r.measured_Lab for r in rows])
    white_Y = report.figures.white_Y_cd_m2
    Y = np.array([r.measured_XYZ_cd_m2[1] for r in rows]) / white_Y
    Y_expected = np.array([r.expected_XYZ[1] for r in rows])
    bright = Y >= 0.01
    balance = svg.line_chart(
        [
            ("a*", "#c8102e", V[bright], Lab[bright, 1], False),
            ("b*", "#1f6fd1", V[bright], Lab[bright, 2], False),
            ("C*", "#222", V[bright], np.hypot(Lab[bright, 1], Lab[bright, 2]), True),
        ],
        x_label="grey level (code value)",
        y_label="a*, b*, C* of the measured grey",
        x_range=(0.0, 1.0),
    )
    tone = svg.line_chart(
        [
            ("expected", "#1f6fd1", V, Y_expected, False),
            ("measured", "#222", V, Y, True),
        ],
        x_label="grey level (code value)",
        y_label="luminance / white",
        x_range=(0.0, 1.0),
        y_range=(0.0, 1.05),
    )
    return (
        '<section><h2>Grey balance and tone curve</h2><div class="charts">'
        f"<figure>{balance}<figcaption>Greys at ≥ 1 % of white, relative to the measured "
        "white: 0 is neutral.</figcaption></figure>"
        f"<figure>{tone}<figcaption>Measured luminance of each grey against the expected "
        "one.</figcaption></figure></div></section>"
    )


def _calibration(report: VerificationReport) -> str:
    section = report.calibration
    if section is None:
        return ""
    parts = [f'<section><h2>Calibration</h2><p class="meta">Target: {escape(section.target)}</p>']
    if section.readings:
        counts = ", ".join(f"{escape(k)} {v}" for k, v in section.readings.items())
        parts.append(f'<p class="meta">Readings: {counts}</p>')
    labels = list(dict.fromkeys([*section.before, *section.after]))
    if labels:
        rows = "".join(
            f'<tr><td class="name">{escape(label)}</td>'
            f"<td>{escape(_cell(section.before.get(label)))}</td>"
            f"<td>{escape(_cell(section.after.get(label)))}</td></tr>"
            for label in labels
        )
        parts.append(
            '<div class="scroll"><table><tr><th class="name"></th><th>before</th>'
            f"<th>after</th></tr>{rows}</table></div>"
        )
    if section.curves is not None:
        curves = np.asarray(section.curves, dtype=float)
        x = np.linspace(0.0, 1.0, len(curves))
        colours = ("#c8102e", "#2e9b4f", "#1f6fd1")
        chart = svg.line_chart(
            [
                (n, c, x, curves[:, i], False)
                for i, (n, c) in enumerate(zip("RGB", colours, strict=True))
            ],
            x_label="input",
            y_label="output",
            x_range=(0.0, 1.0),
            y_range=(0.0, 1.0),
        )
        parts.append(
            f'<div class="charts"><figure>{chart}<figcaption>The calibration curves (video '
            "LUT).</figcaption></figure></div>"
        )
    parts.append("</section>")
    return "".join(parts)


def _cell(value: float | str | None) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return _f(value, 3)
    return str(value)


def _gamut(report: VerificationReport) -> str:
    gamut = report.gamut
    if gamut is None:
        return ""
    diagram = svg.xy_diagram(
        gamut.display_xy,
        gamut.reference_xy,
        reference_name=gamut.reference_name,
        white_xy=gamut.display_white_xy,
    )
    view = ""
    if gamut.surfaces is not None:
        from calib.gamut.view3d_html import view3d_fragment

        display, reference = gamut.surfaces
        view = view3d_fragment(display, reference, element_id="gamut3d")
    return (
        f'<section><h2>Gamut</h2><div class="charts"><figure>{diagram}<figcaption>CIE 1931 '
        f"xy: the display's primaries (solid) against {escape(gamut.reference_name)} (dashed), "
        f"inside the spectral locus.</figcaption></figure>{view}</div></section>"
    )


def _raw(report: VerificationReport) -> str:
    formulas = list(report.delta_E_formulas)
    head = (
        '<tr><th class="name">patch</th><th>chart RGB</th><th>RGB sent</th>'
        "<th>expected XYZ (D50)</th><th>expected L*a*b*</th><th>measured XYZ cd/m²</th>"
        "<th>measured L*a*b*</th>" + "".join(f"<th>ΔE{escape(f)}</th>" for f in formulas) + "</tr>"
    )

    def triple(values: tuple[float, float, float], digits: int) -> str:
        return " ".join(f"{v:.{digits}f}" for v in values)

    rows = "".join(
        f'<tr><td class="name">{escape(r.name)}{" (out of gamut)" if r.out_of_gamut else ""}'
        f"</td><td>{triple(r.chart_RGB, 4)}</td><td>{triple(r.RGB_sent, 4)}</td>"
        f"<td>{triple(r.expected_XYZ, 4)}</td><td>{triple(r.expected_Lab, 2)}</td>"
        f"<td>{triple(r.measured_XYZ_cd_m2, 4)}</td><td>{triple(r.measured_Lab, 2)}</td>"
        + "".join(f"<td>{_f(r.delta_E.get(f))}</td>" for f in formulas)
        + "</tr>"
        for r in report.patches
    )
    where = ""
    if report.measurements:
        where = f'<p class="meta">The readings are also in {escape(report.measurements)}.</p>'
    return (
        f'<section><h2>Raw data</h2>{where}<div class="scroll"><table>{head}{rows}</table>'
        "</div></section>"
    )


def render_html(report: VerificationReport) -> str:
    """Return the report as one self-contained HTML document."""
    sections = (
        _summary(report),
        _criteria(report),
        _patches(report),
        _grey_and_tone(report),
        _calibration(report),
        _gamut(report),
        _raw(report),
    )
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(report.title)}</title><style>{_CSS}</style></head>"
        f"<body><main>{''.join(sections)}</main></body></html>\n"
    )


def write_html_report(path: str | os.PathLike[str], report: VerificationReport) -> Path:
    """Write ``report`` to ``path`` as one self-contained HTML file, atomically."""
    from profiles.atomic import write_atomic

    return write_atomic(path, render_html(report))
