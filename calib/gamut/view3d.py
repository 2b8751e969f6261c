"""The gamut in 3-D, CIELAB D50: the reference as a translucent solid, the display as a wireframe.

Both are the RGB cube's surface, as the gamut report's mesh method samples it
(:func:`calib.gamut.mesh.cube_surface_mesh`), here each of the six faces an ``n × n`` grid:
the display's through its profile (LittleCMS, relative colorimetric, as the report; or
any RGB → PCS XYZ function, as the verification report has it), the reference's through
its matrix (:func:`calib.gamut.references.matrix_reference_RGB_to_PCS`, linear RGB: the
transfer function moves points along the surface, not the surface).

:func:`write_view3d` draws them: ``.png`` a still from a chosen angle (matplotlib, Agg, no
pyplot state), ``.html`` one self-contained page to turn with the mouse
(:mod:`calib.gamut.view3d_html`).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast
from calib.errors import CalibError

__all__ = [
    "DEFAULT_ANGLE",
    "VIEW3D_FORMATS",
    "VIEW_POINTS_PER_EDGE",
    "LabSurface",
    "check_view3d_path",
    "cube_face_grids",
    "display_surface",
    "parse_angle",
    "profile_surface",
    "reference_surface",
    "write_view3d",
]

#: Grid points along each cube edge: 6 × 13² points, 864 quads a surface (the report's
#: volumes use 129; a picture needs far fewer, and the page stays small).
VIEW_POINTS_PER_EDGE = 13
#: (azimuth, elevation) in degrees the view starts from.
DEFAULT_ANGLE = (-55.0, 25.0)
#: What ``--view3d`` writes, by suffix.
VIEW3D_FORMATS = (".png", ".html")


@dataclass(frozen=True, eq=False)
class LabSurface:
    """A gamut's surface in CIELAB D50: ``Lab`` (6, n, n, 3), the cube's faces as grids."""

    title: str
    Lab: NDArray[np.float64]


def cube_face_grids(points_per_edge: int = VIEW_POINTS_PER_EDGE) -> NDArray[np.float64]:
    """Return the RGB cube's six faces as grids, ``(6, n, n, 3)`` on [0, 1].

    >>> grids = cube_face_grids(3)
    >>> grids.shape, float(grids[1, :, :, 0].min())
    ((6, 3, 3, 3), 1.0)
    """
    n = int(points_per_edge)
    if n < 2:
        raise ValueError(f"points_per_edge must be at least 2, got {points_per_edge}")
    u, v = np.meshgrid(np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, n), indexing="ij")
    faces = []
    for axis in range(3):
        for side in (0.0, 1.0):
            face = np.empty((n, n, 3))
            face[..., axis] = side
            face[..., (axis + 1) % 3] = u
            face[..., (axis + 2) % 3] = v
            faces.append(face)
    return np.stack(faces)


def _PCS_Lab(XYZ: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(XYZ_to_Lab_fast(XYZ, np.asarray(D50_XYZ)), dtype=np.float64)


def display_surface(
    RGB_to_PCS: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    title: str,
    points_per_edge: int = VIEW_POINTS_PER_EDGE,
) -> LabSurface:
    """Return a display's surface from its RGB (..., 3) → PCS XYZ (D50, Y = 1) transform."""
    grids = cube_face_grids(points_per_edge)
    XYZ = np.asarray(RGB_to_PCS(grids.reshape(-1, 3)), dtype=np.float64)
    return LabSurface(title, _PCS_Lab(XYZ).reshape(grids.shape))


def reference_surface(name: str, points_per_edge: int = VIEW_POINTS_PER_EDGE) -> LabSurface:
    """Return a reference space's surface (``srgb``, ``display-p3`` …) in PCS CIELAB."""
    from calib.gamut.references import matrix_reference_RGB_to_PCS, reference_colourspace

    matrix = matrix_reference_RGB_to_PCS(name)
    return display_surface(lambda RGB: RGB @ matrix.T, reference_colourspace(name).name,
                           points_per_edge)  # fmt: skip


def profile_surface(
    profile_path: str | os.PathLike[str], points_per_edge: int = VIEW_POINTS_PER_EDGE
) -> LabSurface:
    """Return a display profile's surface as the gamut report reads it (LittleCMS)."""
    from calib.gamut.report import _open
    from profiles.lcms import transform_RGB_to_Lab

    with _open(profile_path) as profile:
        grids = cube_face_grids(points_per_edge)
        Lab = np.asarray(transform_RGB_to_Lab(profile, grids.reshape(-1, 3)), dtype=np.float64)
        title = profile.description or Path(profile_path).name
    return LabSurface(title, Lab.reshape(grids.shape))


def parse_angle(text: str) -> tuple[float, float]:
    """Return (azimuth, elevation) in degrees from ``"AZ,EL"``, or raise.

    >>> parse_angle("-55, 25")
    (-55.0, 25.0)
    """
    try:
        azimuth, elevation = (float(item) for item in text.split(","))
    except ValueError:
        raise CalibError(f"--view3d-angle {text!r}: not AZIMUTH,ELEVATION in degrees") from None
    if not (np.isfinite(azimuth) and -90.0 <= elevation <= 90.0):
        raise CalibError(f"--view3d-angle {text!r}: elevation must lie in [-90, 90]")
    return azimuth, elevation


def check_view3d_path(path: str | os.PathLike[str]) -> Path:
    """Return ``path`` if its suffix is one :func:`write_view3d` writes, else raise."""
    target = Path(path)
    if target.suffix.lower() not in VIEW3D_FORMATS:
        raise CalibError(
            f"{target}: --view3d writes {' or '.join(VIEW3D_FORMATS)}, not {target.suffix!r}"
        )
    return target


def write_view3d(
    path: str | os.PathLike[str],
    display: LabSurface,
    reference: LabSurface,
    angle: tuple[float, float] = DEFAULT_ANGLE,
) -> Path:
    """Draw ``display`` (wireframe) against ``reference`` (solid) to ``path`` (.png or .html).

    Raises
    ------
    CalibError
        An unknown suffix, or the file cannot be written.
    """
    target = check_view3d_path(path)
    try:
        if target.suffix.lower() == ".html":
            from calib.gamut.view3d_html import render_view3d_page
            from profiles.atomic import write_atomic

            return write_atomic(target, render_view3d_page(display, reference, angle))
        return _write_png(target, display, reference, angle)
    except OSError as exc:
        raise CalibError(f"{target}: cannot write the 3-D view ({exc.strerror or exc})") from exc


def _grid_lines(Lab: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the wireframe's segments (S, 2, 3): each face grid's lines, both ways."""
    along_i = np.stack([Lab[:, :-1, :, :], Lab[:, 1:, :, :]], axis=-2).reshape(-1, 2, 3)
    along_j = np.stack([Lab[:, :, :-1, :], Lab[:, :, 1:, :]], axis=-2).reshape(-1, 2, 3)
    return np.concatenate([along_i, along_j])


def _quads(Lab: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the solid's quads (Q, 4, 3)."""
    corners = [Lab[:, :-1, :-1], Lab[:, 1:, :-1], Lab[:, 1:, 1:], Lab[:, :-1, 1:]]
    return np.stack(corners, axis=-2).reshape(-1, 4, 3)


def _write_png(
    target: Path, display: LabSurface, reference: LabSurface, angle: tuple[float, float]
) -> Path:
    from calib.gamut.plot import require_matplotlib
    from calib.verification.html import Lab_to_sRGB_hex

    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import (  # type: ignore[import-untyped]
        Line3DCollection,
        Poly3DCollection,
    )

    figure = Figure(figsize=(7.0, 6.5), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot(1, 1, 1, projection="3d")
    # plotted as (a*, b*, L*): L* up
    quads = _quads(reference.Lab)[..., [1, 2, 0]]
    colours = Lab_to_sRGB_hex(quads.mean(axis=1)[:, [2, 0, 1]])
    axes.add_collection3d(Poly3DCollection(quads, facecolors=colours, edgecolors="none", alpha=0.3))
    lines = _grid_lines(display.Lab)[..., [1, 2, 0]]
    axes.add_collection3d(Line3DCollection(lines, colors="#222222", linewidths=0.6))
    extent = max(100.0, float(np.abs(np.concatenate([quads, lines], axis=None)).max()))
    axes.set_xlim(-extent, extent)
    axes.set_ylim(-extent, extent)
    axes.set_zlim(0.0, 100.0)
    axes.set_box_aspect((1.0, 1.0, 100.0 / (2 * extent)))
    axes.set_xlabel("a*")
    axes.set_ylabel("b*")
    axes.set_zlabel("L*")
    axes.view_init(elev=angle[1], azim=angle[0])
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    axes.legend(
        handles=[
            Patch(facecolor="#8fb3d9", alpha=0.5, label=f"{reference.title} (solid)"),
            Line2D([], [], color="#222222", linewidth=1.0, label=f"{display.title} (wireframe)"),
        ],
        loc="upper left",
        fontsize="small",
    )
    axes.set_title("Gamut in CIELAB D50 (relative colorimetric)")
    import io

    from profiles.atomic import write_atomic

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return write_atomic(target, buffer.getvalue())
