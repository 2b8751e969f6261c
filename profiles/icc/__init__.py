"""ICC profiles: read and write display profiles (ICC.1 v4 and v2).

Layers, lowest first: :mod:`~profiles.icc.binary` (big-endian primitives),
:mod:`~profiles.icc.curves` (``para``/``curv`` curves shared with the model),
:mod:`~profiles.icc.clut` and :mod:`~profiles.icc.lut` (the LUT tag values),
:mod:`~profiles.icc.types` with :mod:`~profiles.icc.text_types` (a reader and a
writer per tag type), :mod:`~profiles.icc.tags` (tag signature → permitted types
by version), :mod:`~profiles.icc.header` and :mod:`~profiles.icc.profile` (header,
tag table, profile ID, files) and :mod:`~profiles.icc.build` (a matrix/TRC or LUT
display profile from numbers); :mod:`~profiles.icc.vcgt` holds the ``vcgt`` tag's
calibration curves, beside the types, the only layer that assembles profiles: the layers
below never import it.
"""

from __future__ import annotations

from profiles.icc.binary import ProfileError
from profiles.icc.build import (
    build_display_profile,
    build_lut_display_profile,
    matrix_chad_Bradford,
)
from profiles.icc.curves import Curve, ParametricCurve, TabulatedCurve, effective_gamma
from profiles.icc.profile import (
    D50_XYZ,
    PCS_ILLUMINANT_XYZ,
    ICCProfile,
    TagEntry,
    compute_profile_id,
    read_profile,
    write_profile,
)
from profiles.icc.vcgt import VideoCardGamma, check_monotone

__all__ = [
    "D50_XYZ",
    "PCS_ILLUMINANT_XYZ",
    "Curve",
    "ICCProfile",
    "ParametricCurve",
    "ProfileError",
    "TabulatedCurve",
    "TagEntry",
    "VideoCardGamma",
    "build_display_profile",
    "build_lut_display_profile",
    "check_monotone",
    "compute_profile_id",
    "effective_gamma",
    "matrix_chad_Bradford",
    "read_profile",
    "write_profile",
]
