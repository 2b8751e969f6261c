"""What the gamut report accepts: a readable profile, a sensible gamut, bounded work.

The report refuses, in one line naming the file, what would otherwise crash the
hull, take gigabytes or print numbers without physical sense:

* a profile our own ICC reader (:func:`profiles.icc.read_profile`) rejects, before
  LittleCMS sees it (LittleCMS is more lenient: it reads a ``para`` curve's
  parameters past the end of its tag, for one);
* colorants no display has (:func:`check_colorants`): negative luminance, a
  component beyond :data:`COLORANT_WHITE_MULTIPLE` times the PCS white's, or three
  colorants that span no volume (zero, equal or coplanar: an ill-conditioned matrix);
* tone curves that do not rise (:func:`check_curves`): constant, falling, or flat
  over most of their input (a gamma in the hundreds);
* a LUT surface outside the range any display's L*a*b* can take
  (:func:`check_Lab_surface`);
* a result outside physical sense (:func:`check_report_sense`): coverage above
  100 %, a volume of nothing or of several BT.2020s.

With the content checked, the work is bounded too; :class:`GamutLimitError` is
what the volume integrals raise if a budget is exceeded all the same.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from calib.colorimetry import D50_XYZ
from calib.errors import CalibError

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from profiles.icc import ICCProfile

__all__ = [
    "COLORANT_CONDITION_MAX",
    "COLORANT_WHITE_MULTIPLE",
    "COVERAGE_TOLERANCE_PP",
    "LAB_SURFACE_RANGE",
    "VOLUME_MAX_VS_BT2020",
    "VOLUME_MIN_VS_SRGB",
    "GamutLimitError",
    "check_colorants",
    "check_curves",
    "check_Lab_surface",
    "check_report_sense",
    "read_checked_profile",
]

#: A colorant's X, Y or Z may be at most this many times the PCS white's (D50).
COLORANT_WHITE_MULTIPLE = 3.0
#: The least luminance Y a colorant may have: zero, less the s15Fixed16 rounding.
COLORANT_Y_MIN = -2.0 / 65536.0
#: The largest condition number of the colorant matrix (real displays: 2 to 5).
COLORANT_CONDITION_MAX = 1000.0
#: Samples of a tone curve for its checks.
CURVE_SAMPLES = 4097
#: A curve whose output moves by less than this (of the full scale) is constant.
CURVE_SPAN_MIN = 1e-3
#: A curve within this share of its span of its start or end value is flat there.
CURVE_FLAT_TOLERANCE = 1e-6
#: A curve flat over more than this share of its input is degenerate (gamma ≳ 130).
CURVE_FLAT_SHARE_MAX = 0.9
#: (low, high) of L*, a* and b* a display's device cube may reach, relative colorimetric.
LAB_SURFACE_RANGE = ((-1.0, 150.0), (-600.0, 600.0), (-600.0, 600.0))
#: How far above 100 % a coverage may be (quadrature and sampling error), percentage points.
COVERAGE_TOLERANCE_PP = 0.5
#: The largest display volume, in BT.2020 volumes (ProPhoto RGB is about 1.55).
VOLUME_MAX_VS_BT2020 = 3.0
#: The smallest display volume, in sRGB volumes.
VOLUME_MIN_VS_SRGB = 1e-3

_CHANNELS = ("red", "green", "blue")
_AXES = ("X", "Y", "Z")


class GamutLimitError(CalibError):
    """A gamut computation exceeded its work budget; the report adds the file's name."""


def read_checked_profile(
    source: str | os.PathLike[str] | bytes | bytearray, name: str
) -> ICCProfile:
    """Read a profile with our own reader, as ``calib info`` does, before LittleCMS opens it.

    Raises
    ------
    profiles.icc.ProfileError
        The reader rejects the profile (the message names it).
    CalibError
        The file cannot be read.
    """
    from profiles.icc import read_profile

    try:
        return read_profile(source, name=name)
    except OSError as exc:
        raise CalibError(f"{name}: cannot read ({exc.strerror or exc})") from exc


def check_colorants(colorants_XYZ: NDArray[np.float64], name: str, source: str) -> None:
    """Refuse colorants no display has.

    Parameters
    ----------
    colorants_XYZ
        3×3, columns the red, green and blue colorants in PCS XYZ (D50, white Y = 1).
    name
        The profile, for the message.
    source
        Where the colorants come from (``"colorant tags"``...), for the message.

    Raises
    ------
    CalibError
        A colorant is not finite, has a negative Y or a component beyond
        :data:`COLORANT_WHITE_MULTIPLE` times the white's, or the matrix is singular or
        its condition number exceeds :data:`COLORANT_CONDITION_MAX`.
    """
    matrix = np.asarray(colorants_XYZ, dtype=np.float64)
    for channel, XYZ in zip(_CHANNELS, matrix.T):
        text = f"{name}: the {channel} colorant XYZ {_numbers(XYZ)} from the {source}"
        if not np.all(np.isfinite(XYZ)):
            raise CalibError(f"{text} is not finite")
        if XYZ[1] < COLORANT_Y_MIN:
            raise CalibError(f"{text} has a negative luminance Y; no display emits that")
        limit = COLORANT_WHITE_MULTIPLE * D50_XYZ
        beyond = [axis for axis, v, top in zip(_AXES, XYZ, limit) if abs(v) > top]
        if beyond:
            raise CalibError(
                f"{text} has {', '.join(beyond)} beyond {COLORANT_WHITE_MULTIPLE:g} times "
                f"the white's; no display has such a colorant"
            )
    condition = float(np.linalg.cond(matrix))
    if not np.isfinite(condition) or condition > COLORANT_CONDITION_MAX:
        raise CalibError(
            f"{name}: the red, green and blue colorants from the {source} span no gamut: they are "
            f"zero, equal or in one plane (colorant matrix condition number "
            f"{_condition_text(condition)}, at most {COLORANT_CONDITION_MAX:g})"
        )


def check_curves(profile: ICCProfile, name: str) -> None:
    """Refuse tone curves that do not rise: constant, falling, or flat over most of the input.

    A curve that rises but not monotonically is accepted (the report measures its
    gamut by the mesh method).

    Raises
    ------
    CalibError
        A TRC tag is missing or not a curve, or a curve is degenerate.
    """
    from profiles.icc import ProfileError

    try:
        curves = profile.curves
    except ProfileError as exc:
        raise CalibError(f"{name}: {exc}") from None
    x = np.linspace(0.0, 1.0, CURVE_SAMPLES)
    for signature, curve in zip(("rTRC", "gTRC", "bTRC"), curves):
        y = np.asarray(curve.evaluate(x), dtype=np.float64)
        problem = _curve_problem(y)
        if problem:
            raise CalibError(f"{name}: {signature} {problem}")


def _curve_problem(y: NDArray[np.float64]) -> str | None:
    """Say what is wrong with a sampled curve, or None."""
    if not np.all(np.isfinite(y)):
        return "is not finite"
    span = float(y.max() - y.min())
    if span < CURVE_SPAN_MIN:
        return f"is constant ({float(y[0]):.4g} at every input): a display's tone curve rises"
    if y[-1] - y[0] < CURVE_SPAN_MIN:
        return (
            f"does not rise ({float(y[0]):.4g} at 0, {float(y[-1]):.4g} at 1): a display's "
            f"tone curve rises"
        )
    tolerance = CURVE_FLAT_TOLERANCE * span
    flat = (np.abs(y - y[0]) <= tolerance) | (np.abs(y - y[-1]) <= tolerance)
    share = float(np.mean(flat))
    if share > CURVE_FLAT_SHARE_MAX:
        return (
            f"is flat over {100.0 * share:.1f} % of its input (at most "
            f"{100.0 * CURVE_FLAT_SHARE_MAX:g} %): a step, not a tone curve (a gamma near 0 "
            f"or in the hundreds)"
        )
    return None


def check_Lab_surface(Lab: NDArray[np.float64], name: str) -> None:
    """Refuse a device-cube surface (mesh method) outside :data:`LAB_SURFACE_RANGE`.

    Raises
    ------
    CalibError
        A vertex is not finite or is outside the range.
    """
    if not np.all(np.isfinite(Lab)):
        raise CalibError(f"{name}: LittleCMS gives non-finite L*a*b* on the cube")
    for axis, label, (low, high) in zip(range(3), ("L*", "a*", "b*"), LAB_SURFACE_RANGE):
        values = Lab[:, axis]
        if values.min() < low or values.max() > high:
            raise CalibError(
                f"{name}: the device cube reaches {label} {values.min():.4g} to "
                f"{values.max():.4g}, outside any display's {low:g} to {high:g} "
                f"(relative colorimetric)"
            )


def check_report_sense(
    report: dict[str, Any], name: str, volume_srgb: float, volume_bt2020: float
) -> None:
    """Refuse a report whose numbers make no physical sense.

    Parameters
    ----------
    report
        A :func:`calib.gamut.gamut_report` result.
    name
        The profile, for the message.
    volume_srgb, volume_bt2020
        The reference volumes, cubic L*a*b* units.

    Raises
    ------
    CalibError
        A number is not finite, a coverage is above 100 % (plus
        :data:`COVERAGE_TOLERANCE_PP`), or the volume is below
        :data:`VOLUME_MIN_VS_SRGB` sRGB or above :data:`VOLUME_MAX_VS_BT2020` BT.2020.
    """
    volume = float(report["volume_cubic_lab"])
    numbers = [volume, *np.ravel(list(report["primaries_xy"].values()))]
    for row in report["references"]:
        numbers += [row["coverage_percent"], row["xy_coverage_percent"]]
        numbers += [row["upvp_coverage_percent"], row["relative_volume_percent"]]
    if not np.all(np.isfinite(np.asarray(numbers, dtype=np.float64))):
        raise CalibError(f"{name}: the gamut has non-finite numbers (primaries or volumes)")
    if volume < VOLUME_MIN_VS_SRGB * volume_srgb:
        raise CalibError(
            f"{name}: the gamut has no volume ({volume:.3g} cubic L*a*b* units, under "
            f"{VOLUME_MIN_VS_SRGB:g} × sRGB)"
        )
    if volume > VOLUME_MAX_VS_BT2020 * volume_bt2020:
        raise CalibError(
            f"{name}: the gamut's volume is {volume / volume_bt2020:.3g} × BT.2020, beyond "
            f"any display (at most {VOLUME_MAX_VS_BT2020:g} × BT.2020)"
        )
    for row in report["references"]:
        for key, label in (
            ("coverage_percent", "coverage"),
            ("xy_coverage_percent", "xy coverage"),
            ("upvp_coverage_percent", "u′v′ coverage"),
        ):
            if row[key] > 100.0 + COVERAGE_TOLERANCE_PP:
                raise CalibError(
                    f"{name}: {label} of {row['title']} is {row[key]:.4g} %, beyond 100 %"
                )


def _numbers(*values: Any) -> str:
    flat = np.ravel(np.asarray(values, dtype=np.float64))
    return "(" + ", ".join(f"{v:.6g}" for v in flat) + ")"


def _condition_text(condition: float) -> str:
    return "infinite" if not np.isfinite(condition) else f"{condition:.3g}"
