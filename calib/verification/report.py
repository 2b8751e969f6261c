"""The verification report: a frozen record of a verification, built from readings.

:func:`build_report` turns readings of a chart (the RGB sent, the XYZ measured) into a
:class:`VerificationReport`: the expected colours, ΔE per patch, the figures and the
criteria. ``calib verify`` builds it after measuring; ``calib calibrate --html`` can build
it from the held-out verification patches of a calibration run (with a
:class:`CalibrationSection`). :func:`format_text` is the text form, ``to_json()`` the
``--json`` form, and :func:`calib.verification.html.write_html_report` the HTML one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import CalibError
from calib.verification.criteria import Judgement, judge
from calib.verification.expected import ExpectedPatches, ProfileColour
from calib.verification.figures import (
    Figures,
    PCS_to_Lab,
    compute_figures,
    delta_E,
    measured_to_PCS,
)

__all__ = [
    "CalibrationSection",
    "GamutSection",
    "PatchRow",
    "VerificationReport",
    "build_report",
    "format_text",
    "gamut_section",
]

Triple = tuple[float, float, float]


def _triple(values: ArrayLike) -> Triple:
    a, b, c = (float(v) for v in np.asarray(values, dtype=float).ravel()[:3])
    return (a, b, c)


@dataclass(frozen=True)
class PatchRow:
    """One patch of the chart: what was sent, expected and measured, and its ΔE.

    ``chart_RGB`` is the chart's value (reference-space RGB with ``--against`` a space),
    ``RGB_sent`` what the display was shown (before its calibration curves), both on
    [0, 1]. ``expected_XYZ`` is PCS XYZ (D50, white Y = 1) and ``expected_Lab`` its
    CIELAB; ``measured_XYZ_cd_m2`` the reading, ``measured_Lab`` its relative CIELAB (D50,
    measured white L* = 100). ``delta_E`` maps each formula (``"2000"``, ``"94"``,
    ``"76"``) to the patch's ΔE.
    """

    name: str
    chart_RGB: Triple
    RGB_sent: Triple
    expected_XYZ: Triple
    expected_Lab: Triple
    measured_XYZ_cd_m2: Triple
    measured_Lab: Triple
    delta_E: dict[str, float]
    out_of_gamut: bool = False

    def to_json(self) -> dict[str, Any]:
        """Return the row as plain JSON values."""
        values = {name: getattr(self, name) for name in self.__dataclass_fields__}
        return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


@dataclass(frozen=True, eq=False)
class CalibrationSection:
    """What a calibration did, for the report's calibration section.

    Attributes
    ----------
    target
        The target in words (``"D65, gamma 2.2 (advertised), native luminance"``).
    curves
        The calibration curves, (N, 3) on [0, 1] (None: no curves).
    before, after
        Figures before and after calibration, label -> value (``"white ΔE2000"``,
        ``"gamma at 50 %"`` …); numbers or text.
    readings
        Readings per phase (``{"calibration": 40, "profile": 60, "verification": 32}``).
    """

    target: str
    curves: NDArray[np.float64] | None = None
    before: dict[str, float | str] = field(default_factory=dict)
    after: dict[str, float | str] = field(default_factory=dict)
    readings: dict[str, int] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """Return the section as plain JSON values (curves as rows)."""
        return {
            "target": self.target,
            "curves": None if self.curves is None else np.asarray(self.curves).tolist(),
            "before": dict(self.before),
            "after": dict(self.after),
            "readings": dict(self.readings),
        }


@dataclass(frozen=True)
class GamutSection:
    """CIE 1931 xy of the display's primaries and white, and of a reference space's."""

    display_xy: tuple[tuple[float, float], ...]
    reference_name: str
    reference_xy: tuple[tuple[float, float], ...]
    display_white_xy: tuple[float, float] | None = None
    #: The display's and the reference's gamut surfaces in CIELAB, for the HTML report's
    #: 3-D view (:mod:`calib.gamut.view3d`); not part of the JSON.
    surfaces: Any = field(default=None, compare=False, repr=False)

    def to_json(self) -> dict[str, Any]:
        """Return the section as plain JSON values."""
        return {
            "display_xy": [list(p) for p in self.display_xy],
            "reference": self.reference_name,
            "reference_xy": [list(p) for p in self.reference_xy],
            "display_white_xy": None
            if self.display_white_xy is None
            else list(self.display_white_xy),
        }


@dataclass(frozen=True)
class VerificationReport:
    """A verification: what was measured against what, the figures and the verdict.

    Attributes
    ----------
    title
        The report's heading.
    device
        The meter and display in words (the meter's identity, the generator).
    profile
        The profile's file name and description.
    chart
        The chart's name and size.
    against
        ``profile`` or the reference space (``srgb`` …).
    patches
        One :class:`PatchRow` per patch, in chart order.
    figures
        :class:`calib.verification.figures.Figures`.
    criteria
        The preset's :class:`calib.verification.criteria.Judgement`, or None.
    delta_E_formulas
        The formulas shown (``"2000"`` first).
    calibration, gamut
        Optional sections.
    measurements
        Where the readings are (the ``.ti3``), or None.
    notes
        Lines shown under the summary (curves applied, patches out of gamut …).
    """

    title: str
    device: str
    profile: str
    chart: str
    against: str
    patches: tuple[PatchRow, ...]
    figures: Figures
    criteria: Judgement | None = None
    delta_E_formulas: tuple[str, ...] = ("2000",)
    calibration: CalibrationSection | None = None
    gamut: GamutSection | None = None
    measurements: str | None = None
    notes: tuple[str, ...] = ()

    @property
    def passed(self) -> bool | None:
        """Get the criteria's verdict (None without criteria)."""
        return None if self.criteria is None else self.criteria.passed

    def to_json(self) -> dict[str, Any]:
        """Return the report as one JSON object (what ``calib verify --json`` prints)."""
        return {
            "title": self.title,
            "device": self.device,
            "profile": self.profile,
            "chart": self.chart,
            "against": self.against,
            "passed": self.passed,
            "criteria": None if self.criteria is None else self.criteria.to_json(),
            "figures": self.figures.to_json(),
            "delta_E_formulas": list(self.delta_E_formulas),
            "patches": [row.to_json() for row in self.patches],
            "calibration": None if self.calibration is None else self.calibration.to_json(),
            "gamut": None if self.gamut is None else self.gamut.to_json(),
            "measurements": self.measurements,
            "notes": list(self.notes),
        }


def _where(RGB: NDArray[np.float64], level: float) -> NDArray[np.bool_]:
    return np.all(np.abs(RGB - level) < 1e-6, axis=1)


def _white_and_black(
    RGB_sent: NDArray[np.float64],
    XYZ: NDArray[np.float64],
    white: ArrayLike | None,
    black: ArrayLike | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    if white is None:
        if not np.any(_where(RGB_sent, 1.0)):
            raise CalibError("the readings have no white patch (RGB 1, 1, 1) to compare against")
        white = XYZ[_where(RGB_sent, 1.0)].mean(axis=0)
    if black is None:
        black = (
            XYZ[_where(RGB_sent, 0.0)].mean(axis=0)
            if np.any(_where(RGB_sent, 0.0))
            else np.zeros(3)
        )
    return np.asarray(white, dtype=float), np.asarray(black, dtype=float)


def build_report(
    *,
    names: tuple[str, ...] | list[str],
    chart_RGB: ArrayLike,
    expected: ExpectedPatches,
    measured_XYZ_cd_m2: ArrayLike,
    formulas: tuple[str, ...] = ("2000",),
    criteria: str | None = "displaycal",
    white_XYZ_cd_m2: ArrayLike | None = None,
    black_XYZ_cd_m2: ArrayLike | None = None,
    **labels: Any,
) -> VerificationReport:
    """Build the report of readings of a chart.

    Parameters
    ----------
    names, chart_RGB
        The patches' names and chart values.
    expected
        :func:`calib.verification.expected.expected_patches` of the chart.
    measured_XYZ_cd_m2
        (N, 3) readings of ``expected.RGB_sent``.
    formulas
        ΔE formulas to show (``"2000"`` always computed; ``"76"`` too for the criteria).
    criteria
        A preset of :data:`calib.verification.criteria.CRITERIA_PRESETS`, or None.
    white_XYZ_cd_m2, black_XYZ_cd_m2
        The display's white and black, when the chart has no patch sent at RGB 1 or 0.
    **labels
        ``title``, ``device``, ``profile``, ``chart``, ``against`` and the optional
        fields of :class:`VerificationReport` (``calibration``, ``gamut``, ``notes`` …).
    """
    chart_RGB = np.asarray(chart_RGB, dtype=float).reshape(-1, 3)
    XYZ = np.asarray(measured_XYZ_cd_m2, dtype=float).reshape(-1, 3)
    white, black = _white_and_black(expected.RGB_sent, XYZ, white_XYZ_cd_m2, black_XYZ_cd_m2)
    measured_Lab = PCS_to_Lab(measured_to_PCS(XYZ, white))
    expected_Lab = PCS_to_Lab(expected.expected_XYZ)
    computed = tuple(dict.fromkeys(("2000", *formulas, "76")))
    dE = {f: delta_E(expected_Lab, measured_Lab, f) for f in computed}
    figures = compute_figures(
        chart_RGB=chart_RGB,
        measured_XYZ_cd_m2=XYZ,
        delta_E_by_formula=dE,
        measured_Lab=measured_Lab,
        white_XYZ_cd_m2=white,
        black_XYZ_cd_m2=black,
        expected_white_XYZ=expected.expected_white_XYZ,
        out_of_gamut=expected.out_of_gamut,
    )
    rows = tuple(
        PatchRow(
            name=str(names[i]),
            chart_RGB=_triple(chart_RGB[i]),
            RGB_sent=_triple(expected.RGB_sent[i]),
            expected_XYZ=_triple(expected.expected_XYZ[i]),
            expected_Lab=_triple(expected_Lab[i]),
            measured_XYZ_cd_m2=_triple(XYZ[i]),
            measured_Lab=_triple(measured_Lab[i]),
            delta_E={f: float(dE[f][i]) for f in computed},
            out_of_gamut=bool(expected.out_of_gamut[i]),
        )
        for i in range(len(XYZ))
    )
    labels.setdefault("title", "Verification")
    labels.setdefault("device", "")
    labels.setdefault("profile", "")
    labels.setdefault("chart", f"{len(rows)} patches")
    labels.setdefault("against", "profile")
    return VerificationReport(
        patches=rows,
        figures=figures,
        criteria=None if criteria is None else judge(figures, criteria),
        delta_E_formulas=tuple(dict.fromkeys(("2000", *formulas))),
        **labels,
    )


def gamut_section(colour: ProfileColour, against: str) -> GamutSection:
    """Return the xy of the profile's primaries and white against a reference space's.

    With ``against="profile"`` the reference is sRGB.
    """
    from calib.colorimetry import xy_from_XYZ
    from calib.gamut.references import reference_colourspace

    name = "srgb" if against in ("profile", "rec709") else against
    space = reference_colourspace(name)
    unadapt = np.eye(3) if colour.profile.chad is None else np.linalg.inv(colour.profile.chad)
    primaries = colour.RGB_to_PCS(np.eye(3)) @ unadapt.T
    white = colour.RGB_to_PCS(np.ones(3)) @ unadapt.T
    display = tuple((float(x), float(y)) for x, y in xy_from_XYZ(primaries))
    reference = tuple((float(x), float(y)) for x, y in np.asarray(space.primaries))
    white_xy = xy_from_XYZ(white)
    from calib.gamut.view3d import display_surface, reference_surface

    title = colour.profile.description or colour.name
    surfaces = (display_surface(colour.RGB_to_PCS, title), reference_surface(name))
    return GamutSection(
        display, space.name, reference, (float(white_xy[0]), float(white_xy[1])), surfaces
    )


def _fmt(value: float | None, digits: int = 2) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def format_text(report: VerificationReport) -> str:
    """Return the report as the text ``calib verify`` prints."""
    f = report.figures
    verdict = {True: "PASS", False: "FAIL", None: "no criteria"}[report.passed]
    lines = [
        f"{report.title}: {verdict}",
        f"Profile        {report.profile}",
        f"Measured with  {report.device}",
        f"Chart          {report.chart}, against {report.against}",
    ]
    for formula in report.delta_E_formulas:
        stats = f.delta_E[formula]
        lines.append(
            f"ΔE{formula:<5}       mean {_fmt(stats['mean'])}  p95 {_fmt(stats['p95'])}  "
            f"max {_fmt(stats['max'])}  ({stats['count']} patches)"
        )
    lines.append(
        f"White          xy {f.white_xy[0]:.4f}, {f.white_xy[1]:.4f}, {f.white_Y_cd_m2:.1f} cd/m², "
        f"ΔE2000 {_fmt(f.white_delta_E2000)} to the expected white"
    )
    lines.append(
        f"Black          {f.black_Y_cd_m2:.4f} cd/m², contrast "
        + ("n/a" if f.contrast is None else f"{f.contrast:.0f}:1")
    )
    if f.grey_balance is not None:
        grey = f.grey_balance
        lines.append(
            f"Grey balance   mean ΔC* {_fmt(grey['mean_dC'])}, max {_fmt(grey['max_dC'])}, "
            f"a*/b* range {_fmt(grey['ab_range'])} ({grey['count']:.0f} greys ≥ 1 % of white)"
        )
    if f.gamma is not None:
        g = f.gamma
        lines.append(
            f"Gamma          min {_fmt(g['min'])}, mean {_fmt(g['mean'])}, max {_fmt(g['max'])}; "
            f"at 10/50/90 %: {_fmt(g['at_10'])} / {_fmt(g['at_50'])} / {_fmt(g['at_90'])}"
        )
    if f.out_of_gamut:
        lines.append(
            f"Out of gamut   {f.out_of_gamut} patches (sent clipped to the display's gamut)"
        )
    if report.criteria is not None:
        lines.append(f"Criteria       {report.criteria.preset}")
        for result in report.criteria.results:
            mark = {True: "pass", False: "FAIL", None: "n/a "}[result.passed]
            c = result.criterion
            lines.append(f"  {mark}  {c.label:<28} {_fmt(result.value):>6} ≤ {c.limit:g}")
    lines.extend(report.notes)
    if report.measurements:
        lines.append(f"Measurements   {report.measurements}")
    return "\n".join(lines)
