"""The gamut report of an RGB display profile against reference colourspaces.

The gamut is taken where the ICC puts it and DisplayCAL reports it: in CIE
L*a*b* of the profile connection space (D50), through the relative
colorimetric intent. For each reference colourspace the report gives

* **coverage**: the percentage of the reference gamut's L*a*b* volume that
  the display's gamut contains, ``vol(display ∩ reference) / vol(reference)``;
* **relative volume**: ``vol(display) / vol(reference)``, in percent;
* **xy and u′v′ coverage**: the percentage of the area of the reference
  primaries' triangle that the display primaries' triangle covers, in CIE
  1931 xy and CIE 1976 u′v′.

Two methods compute the volumes: ``"matrix"``, exact, for matrix/TRC
profiles (:mod:`calib.gamut.volume`), and ``"mesh"``, for any RGB profile,
LUT-based ones in particular (:mod:`calib.gamut.mesh`). The profile is read
through LittleCMS (:mod:`profiles.lcms`), once our own reader and the checks of
:mod:`calib.gamut.limits` have accepted it.

References
----------
ICC.1:2022 (PCS, D50, relative colorimetric intent); CIE 15:2018 (CIELAB,
u′v′); ArgyllCMS ``iccgamut`` / ``viewgam`` and DisplayCAL's gamut figures
(compared in ``docs/gamut.md``).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import D50_XYZ
from calib.errors import CalibError
from calib.gamut.coverage import triangle_coverage
from calib.gamut.limits import (
    GamutLimitError,
    check_colorants,
    check_curves,
    check_Lab_surface,
    check_report_sense,
    read_checked_profile,
)
from calib.gamut.references import (
    cube_corners,
    parse_references,
    reference_gamut_XYZ,
    reference_space,
)
from calib.gamut.volume import RTOL_EXACT, volume_Lab_polytope, volume_Lab_polytopes_intersection

if TYPE_CHECKING:
    from profiles.lcms import Profile

__all__ = ["GAMUT_METHODS", "RTOL_REPORT", "format_gamut_report", "gamut_report"]

#: Volume methods (see the module docstring).
GAMUT_METHODS: tuple[str, ...] = ("matrix", "mesh")

_LUT_TAGS = ("D2B1", "A2B1", "A2B0")  # what LittleCMS uses for relative colorimetric

_PathOrBytes: TypeAlias = str | os.PathLike[str] | bytes


# --------------------------------------------------------------------------- the display


def _name(profile_path_or_bytes: _PathOrBytes) -> str:
    is_bytes = isinstance(profile_path_or_bytes, bytes | bytearray)
    return "<bytes>" if is_bytes else str(profile_path_or_bytes)


def _open(profile_path_or_bytes: _PathOrBytes) -> Profile:
    """Open the profile with LittleCMS once our own reader has accepted it."""
    from profiles.lcms import LittleCMSNotFoundError, open_profile

    name = _name(profile_path_or_bytes)
    icc = read_checked_profile(profile_path_or_bytes, name)
    try:
        profile = open_profile(profile_path_or_bytes)
    except LittleCMSNotFoundError as exc:
        raise CalibError(str(exc)) from exc
    except OSError as exc:
        raise CalibError(f"{name}: cannot read ({exc.strerror or exc})") from exc
    if profile.colour_space != "RGB " or profile.device_class not in ("mntr", "spac"):
        kind = f"colour space {profile.colour_space.strip()!r}, class {profile.device_class!r}"
        profile.close()
        raise CalibError(f"{name}: not an RGB display profile ({kind})")
    if not _uses_lut(profile) and profile.is_matrix_shaper:
        try:
            check_curves(icc, name)
        except CalibError:
            profile.close()
            raise
    return profile


def _uses_lut(profile: Profile) -> bool:
    return any(profile.has_tag(signature) for signature in _LUT_TAGS)


def _monotone_channels(profile: Profile) -> bool:
    """Whether each channel's ramp moves monotonically along its colorant."""
    from profiles.lcms import transform_RGB_to_XYZ

    ramp = np.linspace(0.0, 1.0, 257)
    for channel in range(3):
        RGB = np.zeros((len(ramp), 3))
        RGB[:, channel] = ramp
        XYZ = transform_RGB_to_XYZ(profile, RGB)
        direction = XYZ[-1] - XYZ[0]
        if np.any(np.diff(XYZ @ direction) < -1e-9 * float(direction @ direction)):
            return False
    return True


def _adaptation_to_absolute(profile: Profile) -> NDArray[np.float64]:
    """The matrix from PCS XYZ back to the display's own (absolute) XYZ."""
    from profiles.icc.build import matrix_adaptation_Bradford

    chad = profile.read_chromatic_adaptation()
    if chad is not None:
        return np.asarray(np.linalg.inv(chad), dtype=np.float64)
    white = profile.read_XYZ_tag("wtpt")
    if profile.version < 4 and white is not None and white[1] > 0:
        return matrix_adaptation_Bradford(D50_XYZ, white / white[1])
    return np.eye(3)


@dataclass(frozen=True)
class _Chromaticities:
    """The display's white and primaries, CIE 1931 xy, absolute."""

    white_xy: list[float]
    primaries_xy: NDArray[np.float64]
    #: Where the primaries come from: ``"colorant tags"`` or ``"A2B primaries minus black"``.
    source: str


def _display_chromaticities(profile: Profile) -> _Chromaticities:
    from calib.colorimetry import xy_from_XYZ
    from profiles.lcms import transform_RGB_to_XYZ

    colorants = profile.read_colorants_XYZ()
    source = "colorant tags"
    if colorants is None:
        XYZ = transform_RGB_to_XYZ(profile, np.vstack([np.zeros(3), np.eye(3)]))
        colorants = (XYZ[1:] - XYZ[0]).T
        source = "A2B primaries minus black"
    check_colorants(colorants, profile.name, source)
    to_absolute = _adaptation_to_absolute(profile)
    primaries_XYZ = (to_absolute @ colorants).T
    white_XYZ = to_absolute @ D50_XYZ
    return _Chromaticities(
        white_xy=xy_from_XYZ(white_XYZ).tolist(),
        primaries_xy=xy_from_XYZ(primaries_XYZ),
        source=source,
    )


@dataclass(frozen=True)
class _DisplayGamut:
    """What the report needs of the display: its gamut, by one method, and its primaries."""

    description: str
    method: str
    volume: float
    chromaticities: _Chromaticities
    #: The gamut: its corners in PCS XYZ (matrix method), or its surface as
    #: L*a*b* vertices and triangles, oriented outward (mesh method).
    gamut: NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.intp]]

    def volume_inside(self, reference_XYZ: NDArray[np.float64], rtol: float) -> float:
        """Return the L*a*b* volume of the display's gamut inside a reference polytope."""
        if isinstance(self.gamut, tuple):
            from calib.gamut.mesh import volume_Lab_mesh_in_polytope

            return volume_Lab_mesh_in_polytope(*self.gamut, reference_XYZ, outward=True)
        return volume_Lab_polytopes_intersection(self.gamut, reference_XYZ, rtol)


def _measure_display(
    profile_path_or_bytes: _PathOrBytes,
    method: str | None,
    points_per_edge: int | None,
    rtol: float,
) -> _DisplayGamut:
    """Open the profile, choose the method (None: the exact one when it applies), measure.

    The mesh method's module is imported only when it is used (a matrix profile's
    report does without it).
    """
    from profiles.lcms import transform_RGB_to_Lab, transform_RGB_to_XYZ

    with _open(profile_path_or_bytes) as profile:
        exact_possible = not _uses_lut(profile) and profile.is_matrix_shaper
        if method == "matrix" and not exact_possible:
            raise CalibError(f"{profile.name}: the matrix method needs a matrix/TRC profile")
        if method is None:
            method = "matrix" if exact_possible and _monotone_channels(profile) else "mesh"
        description = profile.description
        chromaticities = _display_chromaticities(profile)
        if method == "matrix":
            display_XYZ = transform_RGB_to_XYZ(profile, cube_corners())
            volume = volume_Lab_polytope(display_XYZ, rtol)
            return _DisplayGamut(description, method, volume, chromaticities, display_XYZ)
        from calib.gamut.mesh import POINTS_PER_EDGE, cube_surface_mesh, volume_Lab_mesh

        RGB, triangles = cube_surface_mesh(points_per_edge or POINTS_PER_EDGE)
        Lab = transform_RGB_to_Lab(profile, RGB)
        check_Lab_surface(Lab, profile.name)
        volume = volume_Lab_mesh(Lab, triangles)
        if volume < 0:  # turned inside out: the coverage wants the triangles outward
            triangles = triangles[:, [0, 2, 1]]
        return _DisplayGamut(description, method, abs(volume), chromaticities, (Lab, triangles))


# --------------------------------------------------------------------------- the report


#: The reference gamuts' CIELAB volumes at :data:`RTOL_EXACT`, as ``volume_Lab_polytope``
#: integrates them (every report needs sRGB's and Rec. 2020's, a few tenths of a second
#: each); ``tests/calib/test_colorimetry_fast.py`` integrates them again and compares.
REFERENCE_VOLUMES_EXACT: dict[str, float] = {
    "srgb": 833136.0472984565,
    "display-p3": 1233280.011023028,
    "adobe-rgb": 1208970.5811854738,
    "rec2020": 1856965.520776622,
    "dci-p3": 1175376.4603580253,
}


#: The report's quadrature tolerance (relative): the volumes it prints are whole cubic units
#: of some 10⁶ and coverage is to 0.01 %; at this tolerance the integrals are off by some
#: 1e-10 relative (against :data:`RTOL_EXACT`), and take a third of the time.
RTOL_REPORT = 1e-7


@functools.cache
def _reference_volume(name: str, rtol: float) -> float:
    """A reference's volume: the stored one (at :data:`RTOL_EXACT`) for ``rtol`` no tighter."""
    if rtol >= RTOL_EXACT and name in REFERENCE_VOLUMES_EXACT:
        return REFERENCE_VOLUMES_EXACT[name]
    return volume_Lab_polytope(reference_gamut_XYZ(name), rtol)


def _reference_row(name: str, display: _DisplayGamut, rtol: float) -> dict[str, Any]:
    """Return one reference's entry of the report."""
    space = reference_space(name)
    reference_volume = _reference_volume(name, rtol)
    inside = display.volume_inside(reference_gamut_XYZ(name), rtol)
    primaries = display.chromaticities.primaries_xy
    reference_primaries = np.asarray(space.primaries, dtype=np.float64)
    return {
        "name": name,
        "title": space.name,
        "coverage_percent": 100.0 * inside / reference_volume,
        "relative_volume_percent": 100.0 * display.volume / reference_volume,
        "xy_coverage_percent": triangle_coverage(primaries, reference_primaries),
        "upvp_coverage_percent": triangle_coverage(
            _xy_to_upvp(primaries), _xy_to_upvp(reference_primaries)
        ),
        "volume_cubic_lab": reference_volume,
        "primaries_xy": reference_primaries.tolist(),
        "white_xy": np.asarray(space.whitepoint, dtype=np.float64).tolist(),
    }


def _xy_to_upvp(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """CIE 1976 u′v′ of CIE 1931 xy (colour-science's ``xy_to_Luv_uv``)."""
    x, y = xy[..., 0], xy[..., 1]
    denominator = -2.0 * x + 12.0 * y + 3.0
    return np.stack([4.0 * x / denominator, 9.0 * y / denominator], axis=-1)


def gamut_report(
    profile_path_or_bytes: _PathOrBytes,
    references: Sequence[str] | str = ("srgb",),
    *,
    method: str | None = None,
    points_per_edge: int | None = None,
    rtol: float = RTOL_REPORT,
) -> dict[str, Any]:
    """Measure a display profile's gamut against reference colourspaces.

    Parameters
    ----------
    profile_path_or_bytes
        An RGB display profile: its path, or its bytes.
    references
        Reference names (see :data:`calib.gamut.REFERENCE_COLOURSPACES`), or one
        comma-separated string.
    method
        ``"matrix"`` (exact; matrix/TRC profiles only), ``"mesh"``, or None to
        choose: matrix when LittleCMS's relative colorimetric transform uses
        the matrix/TRC tags and the channels are monotone, mesh otherwise.
    points_per_edge
        Device-cube sampling of the mesh method (None:
        :data:`calib.gamut.mesh.POINTS_PER_EDGE`).
    rtol
        Relative tolerance of the exact method's quadrature (the reference volumes are the
        stored ones, at :data:`~calib.gamut.volume.RTOL_EXACT`, unless it is tighter).

    Returns
    -------
    dict
        ``{"profile": path or None, "description", "method", "volume_cubic_lab",
        "volume_relative_to_srgb", "white_xy", "primaries_xy": {"red", "green",
        "blue"}, "primaries_upvp", "references": [{"name", "title",
        "coverage_percent", "relative_volume_percent", "xy_coverage_percent",
        "upvp_coverage_percent", "volume_cubic_lab", "primaries_xy",
        "white_xy"}, ...]}``. Volumes are in cubic L*a*b* units (D50 PCS,
        relative colorimetric); percentages in [0, 100] for coverage.

    Raises
    ------
    CalibError
        Unknown reference, unreadable file, not an RGB display profile, ``"matrix"``
        asked for a LUT profile, LittleCMS missing, a gamut no display has or a
        result outside physical sense (:mod:`calib.gamut.limits`).
    profiles.icc.ProfileError
        Our own reader rejects the profile (before LittleCMS reads it).
    profiles.lcms.LittleCMSError
        LittleCMS rejects the profile (a :class:`profiles.errors.FileFormatError`).
    """
    names = parse_references(references)
    if method is not None and method not in GAMUT_METHODS:
        raise CalibError(f"unknown gamut method {method!r}; valid: {', '.join(GAMUT_METHODS)}")
    label = _name(profile_path_or_bytes)
    try:
        display = _measure_display(profile_path_or_bytes, method, points_per_edge, rtol)
        rows = [_reference_row(name, display, rtol) for name in names]
    except GamutLimitError as exc:
        raise CalibError(f"{label}: {exc}") from None
    primaries = display.chromaticities.primaries_xy
    report = {
        "profile": None
        if isinstance(profile_path_or_bytes, bytes | bytearray)
        else str(profile_path_or_bytes),
        "description": display.description,
        "method": display.method,
        "intent": "relative colorimetric",
        "volume_cubic_lab": display.volume,
        "volume_relative_to_srgb": display.volume / _reference_volume("srgb", rtol),
        "white_xy": display.chromaticities.white_xy,
        "primaries_xy": dict(zip(("red", "green", "blue"), primaries.tolist())),
        "primaries_upvp": dict(zip(("red", "green", "blue"), _xy_to_upvp(primaries).tolist())),
        "primaries_source": display.chromaticities.source,
        "references": rows,
    }
    volumes = (_reference_volume("srgb", rtol), _reference_volume("rec2020", rtol))
    check_report_sense(report, label, *volumes)
    return report


def _group_thousands(value: float) -> str:
    return f"{value:,.0f}".replace(",", " ")


def format_gamut_report(report: dict[str, Any]) -> str:
    """Return the human-readable text of a :func:`gamut_report` result.

    Coverage is shown with two decimals (as DisplayCAL does), the other
    percentages with one.
    """
    method = {
        "matrix": "matrix/TRC, exact",
        "mesh": "device-cube surface through LittleCMS",
    }.get(report.get("method", ""), str(report.get("method")))
    title = report.get("description") or report.get("profile") or "profile"
    lines = [
        f"Gamut          {title}",
        f"Method         CIELAB D50, relative colorimetric; {method}",
        f"Volume         {_group_thousands(report['volume_cubic_lab'])} cubic L*a*b* units "
        f"({report['volume_relative_to_srgb']:.2f} × sRGB)",
    ]
    primaries = report.get("primaries_xy", {})
    if primaries:
        text = "  ".join(f"{key} {x:.4f} {y:.4f}" for key, (x, y) in primaries.items())
        x, y = report["white_xy"]
        lines.append(f"Primaries xy   {text}  white {x:.4f} {y:.4f}")
    width = max([len(row["title"]) for row in report["references"]] + [9]) + 2
    lines.append(
        f"{'Reference':<{width}}{'coverage':>10}{'volume':>9}{'xy area':>9}{'u′v′ area':>11}"
    )
    for row in report["references"]:
        lines.append(
            f"{row['title']:<{width}}{row['coverage_percent']:>9.2f}%"
            f"{row['relative_volume_percent']:>8.1f}%"
            f"{row['xy_coverage_percent']:>8.1f}%{row['upvp_coverage_percent']:>10.1f}%"
        )
    return "\n".join(lines)
