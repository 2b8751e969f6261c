"""The reference colourspaces a gamut is compared with, in the ICC PCS.

The reference gamuts are built from the spaces' primaries and whites, as
colour-science's ``RGB_COLOURSPACES`` has them (:data:`REFERENCE_SPACES`, tested
equal to it): each space's RGB-to-XYZ matrix at its native white, adapted to the
ICC D50 PCS white (0.9642, 1, 0.8249) with Bradford, as an ICC profile of that
space would store it.

Naming and parsing the references imports no numpy (the command line builds
its help text and checks ``--vs`` with them); numpy is imported when a matrix
is first asked for, and colour-science only for :func:`reference_colourspace`.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from typing import TYPE_CHECKING, NamedTuple

from calib.errors import CalibError

if TYPE_CHECKING:
    import numpy as np
    from colour.models import RGB_Colourspace
    from numpy.typing import NDArray

__all__ = [
    "REFERENCE_COLOURSPACES",
    "REFERENCE_SPACES",
    "ReferenceSpace",
    "cube_corners",
    "matrix_reference_RGB_to_PCS",
    "parse_references",
    "reference_colourspace",
    "reference_gamut_XYZ",
    "reference_space",
]

#: Reference name (as the command line takes it) -> colour-science ``RGB_COLOURSPACES`` key.
REFERENCE_COLOURSPACES: dict[str, str] = {
    "srgb": "sRGB",
    "display-p3": "Display P3",
    "adobe-rgb": "Adobe RGB (1998)",
    "rec2020": "ITU-R BT.2020",
    "dci-p3": "DCI-P3",
}


class ReferenceSpace(NamedTuple):
    """A reference space's title, primaries and white, CIE 1931 xy."""

    name: str
    primaries: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    whitepoint: tuple[float, float]


_D65_xy = (0.3127, 0.3290)

#: Reference name -> its colour-science title, red/green/blue primaries and white, xy.
REFERENCE_SPACES: dict[str, ReferenceSpace] = {
    "srgb": ReferenceSpace("sRGB", ((0.64, 0.33), (0.30, 0.60), (0.15, 0.06)), _D65_xy),
    "display-p3": ReferenceSpace(
        "Display P3", ((0.680, 0.320), (0.265, 0.690), (0.150, 0.060)), _D65_xy
    ),
    "adobe-rgb": ReferenceSpace(
        "Adobe RGB (1998)", ((0.64, 0.33), (0.21, 0.71), (0.15, 0.06)), _D65_xy
    ),
    "rec2020": ReferenceSpace(
        "ITU-R BT.2020", ((0.708, 0.292), (0.170, 0.797), (0.131, 0.046)), _D65_xy
    ),
    "dci-p3": ReferenceSpace(
        "DCI-P3", ((0.680, 0.320), (0.265, 0.690), (0.150, 0.060)), (0.314, 0.351)
    ),
}


def parse_references(references: str | Iterable[str]) -> tuple[str, ...]:
    """Return reference names as a tuple, validated against :data:`REFERENCE_COLOURSPACES`.

    Parameters
    ----------
    references
        A comma-separated string (``--vs`` text) or an iterable of names; case
        and surrounding spaces are ignored, and so are empty items.

    Returns
    -------
    tuple of str
        The names, lower case, each once, in the order first given.

    Raises
    ------
    CalibError
        A name is unknown, or no name is given; the one-line message names the
        unknown ones and the valid ones.

    Examples
    --------
    >>> parse_references(" Rec2020, srgb,SRGB")
    ('rec2020', 'srgb')
    >>> parse_references("srgb,prophoto")
    Traceback (most recent call last):
    ...
    calib.errors.CalibError: unknown reference space prophoto; valid: srgb, display-p3, \
adobe-rgb, rec2020, dci-p3
    """
    items = references.split(",") if isinstance(references, str) else list(references)
    names = tuple(str(item).strip().lower() for item in items if str(item).strip())
    unknown = [name for name in names if name not in REFERENCE_COLOURSPACES]
    if unknown or not names:
        shown = ", ".join(unknown) if unknown else repr(references)
        raise CalibError(
            f"unknown reference space {shown}; valid: {', '.join(REFERENCE_COLOURSPACES)}"
        )
    return tuple(dict.fromkeys(names))


def reference_colourspace(name: str) -> RGB_Colourspace:
    """Return the colour-science colourspace of a reference name."""
    import colour

    return colour.RGB_COLOURSPACES[REFERENCE_COLOURSPACES[parse_references([name])[0]]]


def reference_space(name: str) -> ReferenceSpace:
    """Return a reference's title, primaries and white (no colour-science import)."""
    return REFERENCE_SPACES[parse_references([name])[0]]


@functools.cache
def _matrix_reference(name: str) -> NDArray[np.float64]:
    import numpy as np

    from calib.colorimetry import D50_XYZ
    from profiles.icc.build import matrix_adaptation_Bradford

    space = reference_space(name)
    # the normalised primary matrix: the primaries' XYZ (Y = 1) scaled to sum to the white
    xy = np.array([*space.primaries, space.whitepoint], dtype=np.float64)
    XYZ = np.column_stack([xy[:, 0] / xy[:, 1], np.ones(4), (1 - xy.sum(axis=1)) / xy[:, 1]])
    primaries_XYZ, white_XYZ = XYZ[:3].T, XYZ[3]
    RGB_to_XYZ = primaries_XYZ * np.linalg.solve(primaries_XYZ, white_XYZ)
    adaptation = matrix_adaptation_Bradford(white_XYZ, D50_XYZ)
    matrix = np.asarray(adaptation @ RGB_to_XYZ, dtype=np.float64)
    matrix.setflags(write=False)
    return matrix


def matrix_reference_RGB_to_PCS(name: str) -> NDArray[np.float64]:
    """Return the 3×3 matrix from a reference space's linear RGB to PCS XYZ (D50).

    The space's normalised primary matrix at its native white, followed by
    the Bradford adaptation to the ICC D50 white, so that RGB (1, 1, 1) maps
    to (0.9642, 1, 0.8249).

    Examples
    --------
    >>> matrix_reference_RGB_to_PCS("srgb").sum(axis=1).round(4).tolist()
    [0.9642, 1.0, 0.8249]
    """
    return _matrix_reference(parse_references([name])[0]).copy()


def cube_corners() -> NDArray[np.float64]:
    """Return the 8 corners of the RGB cube [0, 1]³, ``(8, 3)``, black first."""
    import numpy as np

    return np.array(list(np.ndindex(2, 2, 2)), dtype=np.float64)


def reference_gamut_XYZ(name: str) -> NDArray[np.float64]:
    """Return the 8 corners, PCS XYZ (D50, Y = 1), of a reference space's gamut."""
    return cube_corners() @ matrix_reference_RGB_to_PCS(name).T
