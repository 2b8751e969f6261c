"""Gamut volume and coverage of an RGB display profile against reference colourspaces.

In CIE L*a*b* of the ICC PCS (D50), relative colorimetric, as DisplayCAL reports it.
One module per job:

* :mod:`calib.gamut.references`: the reference colourspaces, their PCS matrices and
  :func:`parse_references`;
* :mod:`calib.gamut.volume`: the exact L*a*b* volume of polytopes (the ``"matrix"`` method);
* :mod:`calib.gamut.mesh`: the volume of a closed mesh, alone or inside a polytope
  (the ``"mesh"`` method);
* :mod:`calib.gamut.coverage`: xy and u′v′ triangle coverage;
* :mod:`calib.gamut.report`: :func:`gamut_report` and :func:`format_gamut_report`;
* :mod:`calib.gamut.limits`: what the report accepts (our own ICC reader first, sensible
  colorants and curves, results within physical sense) and the work budgets;
* :mod:`calib.gamut.plot`: the CIE 1931 xy diagram (matplotlib, optional).

The names below are imported on first use, so naming the references (the command line's
help and ``--vs`` check) imports no numpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from calib.gamut.references import (
    REFERENCE_COLOURSPACES,
    matrix_reference_RGB_to_PCS,
    parse_references,
    reference_gamut_XYZ,
)
from drivers.base import resolve

if TYPE_CHECKING:
    from calib.gamut.coverage import polygon_intersection_area, triangle_coverage
    from calib.gamut.mesh import cube_surface_mesh, volume_Lab_mesh, volume_Lab_mesh_in_polytope
    from calib.gamut.report import GAMUT_METHODS, RTOL_REPORT, format_gamut_report, gamut_report
    from calib.gamut.volume import (
        RTOL_EXACT,
        volume_Lab_polytope,
        volume_Lab_polytopes_intersection,
    )

__all__ = [
    "GAMUT_METHODS",
    "REFERENCE_COLOURSPACES",
    "RTOL_EXACT",
    "RTOL_REPORT",
    "cube_surface_mesh",
    "format_gamut_report",
    "gamut_report",
    "matrix_reference_RGB_to_PCS",
    "parse_references",
    "polygon_intersection_area",
    "reference_gamut_XYZ",
    "triangle_coverage",
    "volume_Lab_mesh",
    "volume_Lab_mesh_in_polytope",
    "volume_Lab_polytope",
    "volume_Lab_polytopes_intersection",
]

#: Names imported on first use, as ``"module:attr"`` (see :func:`drivers.base.resolve`).
_LAZY = {
    "GAMUT_METHODS": "calib.gamut.report:GAMUT_METHODS",
    "RTOL_EXACT": "calib.gamut.volume:RTOL_EXACT",
    "RTOL_REPORT": "calib.gamut.report:RTOL_REPORT",
    "cube_surface_mesh": "calib.gamut.mesh:cube_surface_mesh",
    "format_gamut_report": "calib.gamut.report:format_gamut_report",
    "gamut_report": "calib.gamut.report:gamut_report",
    "polygon_intersection_area": "calib.gamut.coverage:polygon_intersection_area",
    "triangle_coverage": "calib.gamut.coverage:triangle_coverage",
    "volume_Lab_mesh": "calib.gamut.mesh:volume_Lab_mesh",
    "volume_Lab_mesh_in_polytope": "calib.gamut.mesh:volume_Lab_mesh_in_polytope",
    "volume_Lab_polytope": "calib.gamut.volume:volume_Lab_polytope",
    "volume_Lab_polytopes_intersection": "calib.gamut.volume:volume_Lab_polytopes_intersection",
}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return resolve(_LAZY[name])


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
