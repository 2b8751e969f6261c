"""What each verification patch should look like, and the RGB that is sent for it.

Everything is in the ICC PCS, relative colorimetric: XYZ adapted to D50 with the display
white at (0.9642, 1, 0.8249), as ICC relative colorimetric transforms give it.

* ``against="profile"``: the chart RGB is sent as it is; the expected colour is the
  profile's prediction of it (:meth:`ProfileColour.RGB_to_PCS`).
* ``against`` a reference space (``srgb``, ``rec709``, ``display-p3``, ``adobe-rgb``): the
  chart RGB is content in that space; the expected colour is its XYZ (the space's
  decoding, its primaries at its white, Bradford to D50: the reference white lands on the
  display white, as relative colorimetric does), and the RGB sent is that colour through
  the profile's inverse (:meth:`ProfileColour.PCS_to_RGB`), clipped to [0, 1] and flagged
  out of gamut where the display cannot show it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from itertools import islice

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast
from calib.errors import CalibError
from calib.verification.lut_forward import Forward, TetrahedralA2B, forward_of, is_piecewise
from calib.verification.lut_inverse import CHUNK, solve
from profiles.icc.curves import Curve
from profiles.icc.profile import ICCProfile

__all__ = [
    "AGAINST_NAMES",
    "OUT_OF_GAMUT_DE",
    "ExpectedPatches",
    "ProfileColour",
    "expected_patches",
    "reference_RGB_to_PCS",
    "reference_white_XYZ",
]

#: What ``--against`` takes: the profile itself, or a reference space.
AGAINST_NAMES = ("profile", "srgb", "rec709", "display-p3", "adobe-rgb")

#: A LUT profile's inverse counts a colour out of gamut when the nearest colour it finds
#: inside the RGB cube is this far from it (CIE 1976 ΔE*ab).
OUT_OF_GAMUT_DE = 0.5

#: A matrix/TRC inverse counts a colour out of gamut when a linear channel lies this far
#: outside [0, 1] (the s15Fixed16 colorants move the white by about 1e-5).
_LINEAR_TOLERANCE = 1e-4

#: Sent values this close to 0 or 1 are sent as 0 or 1 (a 16-bit step is 1.5e-5).
_SNAP = 2e-5

#: A linear value this close to a flat run of a tone curve is on it (float noise).
_RUN_NOISE = 1e-12

#: Halvings of the bracket a parametric tone curve's inverse is refined by.
_BISECTIONS = 30

#: ... where interpolating its samples misses the curve by more than this in x (a
#: hundredth of a 16-bit code), judged by the samples' slope.
_CURVE_MISS = 1.5e-7


#: A ``B2A0`` start for this many patches or more is worth tabulating the tag's pieces
#: (:class:`~calib.verification.lut_forward.TetrahedralA2B`: 0.1 s for 33³ nodes, then
#: five times faster than the tag's own evaluation).
_PIECES_FROM = 20000


def _decoded(name: str, RGB: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return linear RGB of a reference space's code values (its display decoding)."""
    if name in ("srgb", "display-p3"):
        return np.where(RGB <= 0.04045, RGB / 12.92, ((RGB + 0.055) / 1.055) ** 2.4)
    if name == "adobe-rgb":
        return RGB ** (563.0 / 256.0)
    if name == "rec709":
        return RGB**2.4  # ITU-R BT.1886 with a zero black: L = V^2.4
    raise CalibError(f"unknown --against {name!r}: choose one of {', '.join(AGAINST_NAMES)}")


def reference_RGB_to_PCS(name: str, RGB: ArrayLike) -> NDArray[np.float64]:
    """Return the PCS XYZ (D50, white Y = 1) of RGB in a reference space.

    ``rec709`` is decoded with ITU-R BT.1886 (a 2.4 power, zero black), the others
    with their own transfer functions (sRGB and Display P3 the sRGB curve, Adobe RGB
    563/256).

    Examples
    --------
    >>> reference_RGB_to_PCS("srgb", [1.0, 1.0, 1.0]).round(4).tolist()
    [0.9642, 1.0, 0.8249]
    """
    from calib.gamut.references import matrix_reference_RGB_to_PCS

    RGB = np.clip(np.asarray(RGB, dtype=np.float64), 0.0, 1.0)
    space = "srgb" if name == "rec709" else name
    return _decoded(name, RGB) @ matrix_reference_RGB_to_PCS(space).T


def reference_white_XYZ(name: str) -> NDArray[np.float64]:
    """Return a reference space's white, XYZ with Y = 1 (D65 for all four)."""
    import colour

    from calib.gamut.references import reference_colourspace

    space = reference_colourspace("srgb" if name == "rec709" else name)
    return np.asarray(colour.xy_to_XYZ(space.whitepoint), dtype=np.float64)


def _Lab(XYZ: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(XYZ_to_Lab_fast(XYZ, np.asarray(D50_XYZ)), dtype=np.float64)


def _curve_inverse(curve: Curve) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """Return the inverse of a non-decreasing tone curve, by a dense table."""
    x = np.concatenate([np.geomspace(1e-7, 1e-2, 2000), np.linspace(1e-2, 1.0, 20000)])
    nodes = len(getattr(curve, "values", ()))
    # a table's own nodes too: between them it is linear, so the inverse is exact there
    x = np.union1d(np.concatenate([[0.0], x]), np.linspace(0.0, 1.0, max(nodes, 2)))
    y = np.maximum.accumulate(curve.evaluate(x))
    # each run of one value (a flat stretch: one point where the curve rises) is its first
    # and last point: a run's own value (to float noise) gives its first point, a value
    # between two runs lies between the one's last point and the other's first
    # (interpolating between first points only put values just above a run inside it,
    # up to 100 codes off)
    first = np.concatenate(([True], np.diff(y) > 0))
    last = np.concatenate((np.diff(y) > 0, [True]))
    y_run, x_first, x_last = y[first], x[first], x[last]

    def inverse(values: NDArray[np.float64]) -> NDArray[np.float64]:
        values = np.clip(values, y_run[0], y_run[-1])
        run = np.clip(np.searchsorted(y_run, values, side="right") - 1, 0, len(y_run) - 2)
        low, high = y_run[run], y_run[run + 1]
        below, above = x_last[run], x_first[run + 1]
        between = below + (values - low) / (high - low) * (above - below)
        if not nodes:  # a function, not a table: where interpolating misses, bisect
            slope = (high - low) / np.maximum(above - below, 1e-300)
            missed = np.abs(curve.evaluate(between) - values) > _CURVE_MISS * slope
            between[missed] = _bisect(curve, values[missed], below[missed], above[missed])
        return np.where(
            values - low <= _RUN_NOISE,
            x_first[run],
            np.where(high - values <= _RUN_NOISE, x_first[run + 1], between),
        )

    return inverse


def _bisect(
    curve: Curve,
    values: NDArray[np.float64],
    below: NDArray[np.float64],
    above: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Return x in [below, above] where the rising curve reaches ``values``, by bisection.

    Between the dense samples a curve that rises as a power from a threshold (a GOG curve
    just above its black) is far from linear: interpolating the samples put codes just
    above it up to 1.8 codes off. :data:`_BISECTIONS` halvings of the 3-code bracket
    leave 3e-9 codes.
    """
    for _ in range(_BISECTIONS):
        middle = 0.5 * (below + above)
        short = curve.evaluate(middle) < values
        below = np.where(short, middle, below)
        above = np.where(short, above, middle)
    return 0.5 * (below + above)


def _chunked(lut: TetrahedralA2B, values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return ``lut``'s outputs (N, 3) of its inputs (N, 3), a cache-sized chunk at a time."""
    out = np.empty_like(values)
    for start in range(0, len(values), CHUNK):
        rows = slice(start, start + CHUNK)
        out[rows] = lut.evaluate(np.ascontiguousarray(values[rows].T)).T
    return out


class ProfileColour:
    """A display profile's forward (RGB → PCS XYZ) and inverse transforms, relative.

    Matrix/TRC profiles are evaluated from their colorants and curves, and inverted
    exactly. LUT profiles (``A2B0`` with PCS XYZ) are evaluated from the tag as a CMM does
    and inverted numerically, all patches at once: damped Gauss-Newton in CIELAB from the
    profile's ``B2A0`` (or its matrix/TRC part), kept inside the RGB cube
    (:mod:`calib.verification.lut_inverse`; an ``mft2`` ``A2B0`` with its exact Jacobian,
    :mod:`calib.verification.lut_forward`).
    """

    def __init__(self, profile: ICCProfile, name: str = "profile") -> None:
        self.profile = profile
        self.name = name
        a2b = profile.tags.get("A2B0")
        self._a2b = a2b if hasattr(a2b, "evaluate") and profile.pcs == "XYZ " else None
        if self._a2b is None and not profile.is_matrix_trc:
            raise CalibError(
                f"{name}: neither a matrix/TRC profile nor an RGB → XYZ LUT profile; "
                "calib verify cannot predict its colours"
            )
        self._matrix = profile.colorants_D50 if profile.is_matrix_trc else None
        self._forward: Forward | None = None
        self._b2a: TetrahedralA2B | None = None  # the B2A0 in pieces, once needed

    @property
    def is_lut(self) -> bool:
        """Get whether the profile's colours come from its ``A2B0`` LUT."""
        return self._a2b is not None

    def RGB_to_PCS(self, RGB: ArrayLike) -> NDArray[np.float64]:
        """Return the PCS XYZ (D50, white Y = 1) the profile predicts for RGB (..., 3)."""
        RGB = np.clip(np.asarray(RGB, dtype=np.float64), 0.0, 1.0)
        if self._a2b is not None:
            from profiles.icc.lut import PCS_encoded_to_XYZ

            return PCS_encoded_to_XYZ(self._a2b.evaluate(RGB))
        return self.profile.RGB_to_XYZ(RGB)

    def white_XYZ(self) -> NDArray[np.float64]:
        """Return the display white the profile describes, XYZ with Y = 1 (not adapted)."""
        chad = self.profile.chad
        if chad is not None:
            white = np.linalg.solve(chad, np.asarray(D50_XYZ))
        elif self.profile.white_XYZ is not None:
            white = self.profile.white_XYZ
        else:
            white = np.asarray(D50_XYZ)
        return np.asarray(white / white[1], dtype=np.float64)

    def PCS_to_RGB(
        self, XYZ: ArrayLike, tries: int | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Return the RGB (N, 3) that shows PCS XYZ (N, 3), clipped, and which are out of gamut.

        ``tries`` limits how many starting points a LUT profile's numerical inverse tries
        (``B2A0`` first; all by default): a colour known to lie outside the gamut gains
        little from the others. Matrix/TRC profiles are inverted exactly.
        """
        XYZ = np.asarray(XYZ, dtype=np.float64).reshape(-1, 3)
        if self._a2b is None and self._matrix is not None:
            linear = XYZ @ np.linalg.inv(self._matrix).T
            outside = np.any(
                (linear < -_LINEAR_TOLERANCE) | (linear > 1 + _LINEAR_TOLERANCE), axis=1
            )
            linear = np.clip(linear, 0.0, 1.0)
            curves = self.profile.curves
            RGB = np.stack([_curve_inverse(curves[i])(linear[:, i]) for i in range(3)], axis=1)
            return RGB, outside
        target = _Lab(XYZ)
        RGB = np.full_like(XYZ, 0.5)
        residual = np.full(len(XYZ), np.inf)
        for starting in islice(
            self._starts(XYZ), tries
        ):  # the next start only for patches still off
            off = np.flatnonzero(residual > OUT_OF_GAMUT_DE)
            if not len(off):
                break
            found, found_Lab = self._solve(XYZ[off], starting(off))
            error = np.linalg.norm(found_Lab - target[off], axis=1)
            better = error < residual[off]
            RGB[off[better]] = found[better]
            residual[off[better]] = error[better]
        return RGB, residual > OUT_OF_GAMUT_DE

    def _starts(
        self, XYZ: NDArray[np.float64]
    ) -> Iterator[Callable[[NDArray[np.intp]], NDArray[np.float64]]]:
        """Yield the starting points of the numerical inverse, each for the rows asked.

        ``B2A0``, the matrix/TRC part, mid-grey: each only worked out for the patches
        the ones before left off.
        """
        b2a = self.profile.tags.get("B2A0")
        if hasattr(b2a, "evaluate"):
            from profiles.icc.lut import XYZ_to_PCS_encoded

            def b2a_start(rows: NDArray[np.intp]) -> NDArray[np.float64]:
                encoded = XYZ_to_PCS_encoded(XYZ[rows])
                if self._b2a is None and len(rows) >= _PIECES_FROM and is_piecewise(b2a):
                    self._b2a = TetrahedralA2B(b2a)
                if self._b2a is None:
                    return np.clip(np.asarray(b2a.evaluate(encoded), dtype=np.float64), 0.0, 1.0)
                return np.clip(_chunked(self._b2a, encoded), 0.0, 1.0)

            yield b2a_start
        if self._matrix is not None:
            inverse = np.linalg.inv(self._matrix)
            curves = [_curve_inverse(curve) for curve in self.profile.curves]

            def matrix_start(rows: NDArray[np.intp]) -> NDArray[np.float64]:
                linear = np.clip(XYZ[rows] @ inverse.T, 0.0, 1.0)
                return np.stack([curves[i](linear[:, i]) for i in range(3)], axis=1)

            yield matrix_start
        yield lambda rows: np.full((len(rows), 3), 0.5)

    def _solve(
        self, XYZ: NDArray[np.float64], RGB: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return the RGB nearest (ΔE*ab) to XYZ from the starts RGB, and its CIELAB."""
        if self._forward is None:
            self._forward = forward_of(self._a2b)
        return solve(self._forward, XYZ, RGB)


@dataclass(frozen=True, eq=False)
class ExpectedPatches:
    """The RGB to send for each chart patch and the colour expected from it.

    Attributes
    ----------
    RGB_sent
        (N, 3) on [0, 1]: what the display is shown (before its calibration curves).
    expected_XYZ
        (N, 3) PCS XYZ (D50, white Y = 1).
    out_of_gamut
        (N,) bool: the display cannot show the expected colour (reference spaces only).
    expected_white_XYZ
        The white the display should have, Y = 1, not adapted: the profile's (``profile``)
        or the reference space's.
    """

    RGB_sent: NDArray[np.float64]
    expected_XYZ: NDArray[np.float64]
    out_of_gamut: NDArray[np.bool_]
    expected_white_XYZ: NDArray[np.float64]


def expected_patches(colour: ProfileColour, chart_RGB: ArrayLike, against: str) -> ExpectedPatches:
    """Return what to send for each chart patch and what to expect, ``against`` as named."""
    chart_RGB = np.asarray(chart_RGB, dtype=np.float64).reshape(-1, 3)
    if against == "profile":
        return ExpectedPatches(
            chart_RGB.copy(),
            colour.RGB_to_PCS(chart_RGB),
            np.zeros(len(chart_RGB), dtype=bool),
            colour.white_XYZ(),
        )
    if against not in AGAINST_NAMES:
        raise CalibError(f"unknown --against {against!r}: choose one of {', '.join(AGAINST_NAMES)}")
    expected = reference_RGB_to_PCS(against, chart_RGB)
    RGB, outside = colour.PCS_to_RGB(expected)
    RGB = np.clip(np.round(RGB, 7), 0.0, 1.0)
    # the reference white and black are the display's (relative colorimetric): the
    # s15Fixed16 colorants leave them a few 1e-6 off 1 and 0
    RGB = np.where(RGB > 1 - _SNAP, 1.0, np.where(RGB < _SNAP, 0.0, RGB))
    return ExpectedPatches(RGB, expected, outside, reference_white_XYZ(against))
