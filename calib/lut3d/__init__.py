"""Video 3-D LUTs from display profiles (``calib lut3d``).

:func:`~calib.lut3d.build.build_lut3d` turns a :class:`~calib.lut3d.build.LUT3DSpec`
into a table; :mod:`calib.lut3d.spaces` holds the source spaces, :mod:`calib.lut3d.tone`
the tone curves and :mod:`calib.lut3d.gamut_map` the gamut mapping. The file formats are
:mod:`profiles.lut3d`'s.
"""

from __future__ import annotations

from calib.lut3d.build import INTENTS, WHITES, LUT3DBuild, LUT3DSpec, build_lut3d, grid_RGB

__all__ = ["INTENTS", "WHITES", "LUT3DBuild", "LUT3DSpec", "build_lut3d", "grid_RGB"]
