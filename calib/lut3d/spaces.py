"""Source spaces of a video 3-D LUT: their primaries, white and code-value ranges.

A source is a named RGB space (``rec709``, ``srgb``, ``display-p3``, ``dci-p3``,
``rec2020``: colour-science's ``RGB_COLOURSPACES`` primaries and white, as the table of
:data:`calib.gamut.references.REFERENCE_SPACES` holds them; no colour-science import) or an RGB ICC
profile (``FILE.icc``), whose own forward transform, tone curves included, defines its
colours. The PCS is the ICC one: XYZ adapted to D50, the display white at Y = 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import CalibError
from profiles.icc.profile import ICCProfile

__all__ = [
    "RANGE_NAMES",
    "SOURCE_SPACES",
    "SourceSpace",
    "from_range",
    "parse_source",
    "read_RGB_profile",
    "to_range",
]

#: ``--source`` name -> colour-science ``RGB_COLOURSPACES`` key (tested equal to it).
SOURCE_SPACES: dict[str, str] = {
    "rec709": "ITU-R BT.709",
    "srgb": "sRGB",
    "display-p3": "Display P3",
    "dci-p3": "DCI-P3",
    "rec2020": "ITU-R BT.2020",
}

#: ``--input-range`` / ``--output-range`` names: full (0..1) or video (16..235 of 255).
RANGE_NAMES = ("full", "video")

#: Video-range black and white, normalised 8-bit code values (16 and 235 of 255).
_VIDEO_BLACK = 16.0 / 255.0
_VIDEO_WHITE = 235.0 / 255.0


@dataclass(frozen=True, eq=False)
class SourceSpace:
    """An RGB source space.

    Attributes
    ----------
    name
        The ``--source`` text (a space name or the profile's path).
    RGB_to_XYZ
        3×3 matrix from linear RGB to XYZ at the space's own white (white Y = 1);
        None for a profile source that has no matrix (its ``colour`` says it all).
    white_XYZ
        The space's white, XYZ with Y = 1, not adapted.
    colour
        For a profile source, its :class:`~calib.verification.expected.ProfileColour`
        (its forward transform with its own tone curves); None for a named space.
    """

    name: str
    RGB_to_XYZ: NDArray[np.float64] | None
    white_XYZ: NDArray[np.float64]
    colour: object | None = None

    @property
    def is_profile(self) -> bool:
        """Get whether the source is an ICC profile (its tone is its own)."""
        return self.colour is not None


#: ``--source`` name -> :data:`~calib.gamut.references.REFERENCE_SPACES` key (BT.709
#: has sRGB's primaries and white).
_REFERENCE_KEY = {"rec709": "srgb"}


def _xy_to_XYZ(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return XYZ with Y = 1 of chromaticities xy (..., 2)."""
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([x / y, np.ones_like(x), (1.0 - x - y) / y], axis=-1)


def _named(name: str) -> SourceSpace:
    from calib.gamut.references import REFERENCE_SPACES

    space = REFERENCE_SPACES[_REFERENCE_KEY.get(name, name)]
    primaries = _xy_to_XYZ(np.asarray(space.primaries, dtype=np.float64)).T
    white = _xy_to_XYZ(np.asarray(space.whitepoint, dtype=np.float64))
    # the normalised primary matrix: the primaries (Y = 1) scaled to sum to the white
    matrix = primaries * np.linalg.solve(primaries, white)
    return SourceSpace(name, np.asarray(matrix, dtype=np.float64), white)


def read_RGB_profile(path: Path, what: str, missing: str = "") -> ICCProfile:
    """Read an RGB profile; a missing file or another colour space is a one-line error."""
    from profiles.icc import read_profile

    if not path.exists():
        raise CalibError(f"{what}: no such profile{missing}")
    profile = read_profile(path)
    if profile.colour_space != "RGB ":
        space = profile.colour_space.strip() or "?"
        raise CalibError(f"{what}: colour space {space!r}, not RGB")
    return profile


def _profile_source(path: Path) -> SourceSpace:
    from calib.verification.expected import ProfileColour

    profile = read_RGB_profile(path, f"--source {path}", f" (and not one of {_names()})")
    colour = ProfileColour(profile, name=f"--source {path}")
    white = colour.white_XYZ()
    matrix = None
    if profile.is_matrix_trc:
        # the colorants are adapted to D50; back to the source's own white
        adaptation = _adaptation(np.asarray(_D50()), white)
        matrix = adaptation @ profile.colorants_D50
    return SourceSpace(str(path), matrix, white, colour)


def _names() -> str:
    return ", ".join(SOURCE_SPACES)


def _D50() -> NDArray[np.float64]:
    from calib.colorimetry import D50_XYZ

    return np.asarray(D50_XYZ, dtype=np.float64)


def _adaptation(from_XYZ: ArrayLike, to_XYZ: ArrayLike) -> NDArray[np.float64]:
    """Return the Bradford 3×3 adaptation from one white to another."""
    from profiles.icc.build import matrix_adaptation_Bradford

    return np.asarray(matrix_adaptation_Bradford(from_XYZ, to_XYZ), dtype=np.float64)


def parse_source(text: str) -> SourceSpace:
    """Return the source space ``--source`` names: a space name or an RGB ICC profile.

    Examples
    --------
    >>> parse_source("rec709").white_XYZ.round(3).tolist()
    [0.95, 1.0, 1.089]
    >>> parse_source("prophoto")
    Traceback (most recent call last):
    calib.errors.CalibError: --source prophoto: no such profile (and not one of rec709, \
srgb, display-p3, dci-p3, rec2020)
    """
    word = text.strip().lower()
    if word in SOURCE_SPACES:
        return _named(word)
    return _profile_source(Path(text))


def adaptation_to_PCS(white_XYZ: ArrayLike) -> NDArray[np.float64]:
    """Return the Bradford adaptation from a white (Y = 1) to the PCS white D50."""
    return _adaptation(white_XYZ, _D50())


def _check_range(name: str, option: str) -> None:
    if name not in RANGE_NAMES:
        raise CalibError(f"{option} {name}: give full or video")


def from_range(RGB: NDArray[np.float64], name: str) -> NDArray[np.float64]:
    """Return full-range code values (0..1) of values in ``name`` range, clipped.

    >>> from_range(np.array([16 / 255, 235 / 255]), "video").round(6).tolist()
    [0.0, 1.0]
    """
    _check_range(name, "--input-range")
    if name == "full":
        return np.clip(RGB, 0.0, 1.0)
    return np.clip((RGB - _VIDEO_BLACK) / (_VIDEO_WHITE - _VIDEO_BLACK), 0.0, 1.0)


def to_range(RGB: NDArray[np.float64], name: str) -> NDArray[np.float64]:
    """Return full-range code values (0..1) encoded in ``name`` range.

    >>> to_range(np.array([0.0, 1.0]), "video").round(6).tolist()
    [0.062745, 0.921569]
    """
    _check_range(name, "--output-range")
    if name == "full":
        return RGB
    return _VIDEO_BLACK + (_VIDEO_WHITE - _VIDEO_BLACK) * RGB
