"""Build display profiles from a display model's numbers: matrix/TRC, or LUT with a fallback."""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from profiles.icc.binary import ProfileError
from profiles.icc.curves import Curve, ParametricCurve, TabulatedCurve
from profiles.icc.lut import LutAToB, LutBToA, lut16_from_lut
from profiles.icc.profile import D50_XYZ, PCS_ILLUMINANT_XYZ, ICCProfile
from profiles.icc.vcgt import VideoCardGamma, as_vcgt, write_vcgt

__all__ = [
    "DEFAULT_COPYRIGHT",
    "build_display_profile",
    "build_lut_display_profile",
    "matrix_adaptation_Bradford",
    "matrix_chad_Bradford",
]

DEFAULT_COPYRIGHT = "No copyright claimed. Created with tristim."

#: The Bradford cone response matrix (ICC.1:2010 Annex E.3, colour-science's ``CAT_BRADFORD``).
_BRADFORD = np.array(
    [[0.8951, 0.2664, -0.1614], [-0.7502, 1.7135, 0.0367], [0.0389, -0.0685, 1.0296]]
)

#: Colorant matrices with a larger condition number are taken as singular.
_MAX_CONDITION = 1e8


def _finite_array(value: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ProfileError(f"{name} must be numbers, got {value!r}") from None
    if array.shape != shape:
        raise ProfileError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ProfileError(f"{name} has non-finite values: {array.tolist()}")
    return array


def matrix_chad_Bradford(white_XYZ: ArrayLike) -> NDArray[np.float64]:
    """Return the Bradford adaptation matrix from a white to the PCS illuminant D50.

    Parameters
    ----------
    white_XYZ
        The adopted white, shape (3,), relative (Y = 1).

    Returns
    -------
    ndarray
        3×3 matrix ``M`` with ``M @ white_XYZ = D50``, for the ``chad`` tag.

    References
    ----------
    ICC.1:2010 Annex E.3 (linearized Bradford), as colour-science's
    ``matrix_chromatic_adaptation_VonKries(..., transform="Bradford")``.
    """
    white = _finite_array(white_XYZ, (3,), "white_XYZ")
    return matrix_adaptation_Bradford(white, D50_XYZ)


def matrix_adaptation_Bradford(source_XYZ: ArrayLike, target_XYZ: ArrayLike) -> NDArray:
    """Return the linearised Bradford matrix ``M`` with ``M @ source_XYZ = target_XYZ``.

    The von Kries scaling in Bradford's cone space, ``B⁻¹ · diag(B·target / B·source) · B``
    (colour-science's ``matrix_chromatic_adaptation_VonKries(..., "Bradford")``, here in
    numpy so that writing a profile imports no colour-science).

    >>> M = matrix_adaptation_Bradford([0.9505, 1.0, 1.089], [0.9642, 1.0, 0.8249])
    >>> (M @ [0.9505, 1.0, 1.089]).round(4).tolist()
    [0.9642, 1.0, 0.8249]
    """
    source = np.asarray(source_XYZ, dtype=np.float64)
    target = np.asarray(target_XYZ, dtype=np.float64)
    scale = (_BRADFORD @ target) / (_BRADFORD @ source)
    return np.asarray(np.linalg.inv(_BRADFORD) @ (scale[:, None] * _BRADFORD), dtype=np.float64)


def build_display_profile(
    *,
    colorants_XYZ: ArrayLike,
    white_XYZ: ArrayLike,
    curves: Sequence[Curve],
    luminance_cd_m2: float,
    description: str,
    copyright: str = DEFAULT_COPYRIGHT,
    version: int = 4,
    created: _dt.datetime | None = None,
    vcgt: ArrayLike | VideoCardGamma | None = None,
) -> ICCProfile:
    """Build an RGB matrix/TRC display profile (class ``mntr``, PCS XYZ).

    Parameters
    ----------
    colorants_XYZ
        3×3, columns = the R, G, B colorants' XYZ relative to the white
        (measured XYZ divided by the white's luminance, so the white has
        Y = 1), not yet adapted to D50.
    white_XYZ
        The display white, shape (3,), relative (Y = 1).
    curves
        The R, G, B tone curves (:class:`ParametricCurve` or
        :class:`TabulatedCurve`), code value [0, 1] → linear [0, 1].
    luminance_cd_m2
        Absolute luminance of the white, cd/m², > 0.
    description
        Profile description (``desc``).
    copyright
        Copyright text (``cprt``); ASCII for a v2 profile.
    version
        4 (written as 4.3) or 2 (written as 2.4).
    created
        Creation time written in the header; default now (UTC). A naive
        value is taken as UTC.
    vcgt
        Calibration curves the profile carries for the video card (``vcgt``):
        shape (N, 3) on [0, 1] at N evenly spaced inputs (N in [2, 65535]; 1024
        is tristim's default, ArgyllCMS's 256), non-decreasing, or a
        :class:`~profiles.icc.vcgt.VideoCardGamma`; None for no ``vcgt``.

    Returns
    -------
    ICCProfile
        Tags ``desc``, ``cprt``, ``wtpt``, ``chad``, ``rXYZ``, ``gXYZ``,
        ``bXYZ``, ``rTRC``, ``gTRC``, ``bTRC``, ``lumi``, and ``vcgt`` when given.

    Raises
    ------
    ProfileError
        On non-finite or wrongly shaped inputs, a white whose Y is not 1, a
        singular colorant matrix, a luminance that is not positive, curves
        that are not three curve objects, an unsupported version, or ``vcgt``
        curves of the wrong shape, outside [0, 1] or falling somewhere.

    Notes
    -----
    ``chad`` is the Bradford matrix from ``white_XYZ`` to D50 (0.9642, 1,
    0.8249); the colorants are written adapted, ``chad @ colorants_XYZ``. In
    v4 ``wtpt`` is the PCS illuminant (ICC.1:2010 9.2.36); in v2 it is the
    display white itself (relative, Y = 1), and ``chad`` is written too.
    ``lumi`` is (0, L, 0) cd/m² (ICC.1:2010 9.2.32: X and Z set to zero). In
    v2, ``para`` curves are written as ``curv`` (see
    :func:`profiles.icc.types.write_curv`).
    """
    colorants, white, luminance = _checked_colorimetry(colorants_XYZ, white_XYZ, luminance_cd_m2)
    curves = _checked_curves(curves)
    _check_text(version, description, copyright)
    tags: dict[str, object] = {"desc": description, "cprt": copyright}
    tags.update(_colorimetry_tags(version, colorants, white, curves, luminance))
    if vcgt is not None:
        tags["vcgt"] = _checked_vcgt(vcgt)
    return _rgb_display_profile(version, created, tags)


def _colorimetry_tags(
    version: int,
    colorants: NDArray[np.float64],
    white: NDArray[np.float64],
    curves: tuple[Curve, ...],
    luminance: float,
) -> dict[str, object]:
    """Return ``wtpt``, ``chad``, the colorants adapted to D50, the TRCs and ``lumi``."""
    chad = matrix_chad_Bradford(white)
    if not np.all(np.isfinite(chad)):
        raise ProfileError(f"no chromatic adaptation from white {white.tolist()} to D50")
    colorants_D50 = chad @ colorants
    return {
        "wtpt": PCS_ILLUMINANT_XYZ.copy() if version == 4 else white.copy(),
        "chad": chad.reshape(-1),
        "rXYZ": colorants_D50[:, 0].copy(),
        "gXYZ": colorants_D50[:, 1].copy(),
        "bXYZ": colorants_D50[:, 2].copy(),
        "rTRC": curves[0],
        "gTRC": curves[1],
        "bTRC": curves[2],
        "lumi": np.array([0.0, luminance, 0.0]),
    }


def _checked_vcgt(vcgt: object) -> VideoCardGamma:
    """Return ``vcgt`` as a value the writer accepts; refuse it now if it would not."""
    value = as_vcgt(vcgt)
    write_vcgt(value)  # refuses falling curves now rather than when the profile is written
    return value


def _checked_colorimetry(
    colorants_XYZ: ArrayLike, white_XYZ: ArrayLike, luminance_cd_m2: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    colorants = _finite_array(colorants_XYZ, (3, 3), "colorants_XYZ")
    white = _finite_array(white_XYZ, (3,), "white_XYZ")
    if abs(white[1] - 1.0) > 1e-6:
        raise ProfileError(f"white_XYZ must be relative (Y = 1), got Y = {white[1]}")
    if np.any(white <= 0):
        raise ProfileError(f"white_XYZ must be positive, got {white.tolist()}")
    condition = np.linalg.cond(colorants)
    if not np.isfinite(condition) or condition > _MAX_CONDITION:
        raise ProfileError(
            f"colorants_XYZ is singular (condition number {condition:.3g}): the R, G, B "
            "colorants are not independent"
        )
    try:
        luminance = float(luminance_cd_m2)
    except (TypeError, ValueError):
        raise ProfileError(f"luminance_cd_m2 must be a number, got {luminance_cd_m2!r}") from None
    if not np.isfinite(luminance) or luminance <= 0:
        raise ProfileError(f"luminance_cd_m2 must be finite and positive, got {luminance}")
    return colorants, white, luminance


def _checked_curves(curves: Sequence[Curve]) -> tuple[Curve, ...]:
    curves = tuple(curves)
    if len(curves) != 3 or not all(isinstance(c, ParametricCurve | TabulatedCurve) for c in curves):
        raise ProfileError(
            "curves must be three ParametricCurve or TabulatedCurve objects (R, G, B), got "
            f"{[type(c).__name__ for c in curves]}"
        )
    return curves


def _check_text(version: int, description: str, copyright: str) -> None:
    if version not in (2, 4):
        raise ProfileError(f"version must be 2 or 4, got {version!r}")
    if not isinstance(description, str) or not isinstance(copyright, str):
        raise ProfileError("description and copyright must be str")
    if version == 2 and not copyright.isascii():
        raise ProfileError(f"a v2 copyright (text type) must be ASCII, got {copyright!r}")


def _rgb_display_profile(
    version: int, created: _dt.datetime | None, tags: dict[str, object]
) -> ICCProfile:
    """Return an RGB display profile (``mntr``, PCS XYZ, v4.3 or v2.4) holding ``tags``."""
    return ICCProfile(
        version=(4, 3, 0) if version == 4 else (2, 4, 0),
        device_class="mntr",
        colour_space="RGB ",
        pcs="XYZ ",
        rendering_intent=0,
        creator="trst",
        created=_utc_seconds(created),
        tags=tags,
    )


def _utc_seconds(created: _dt.datetime | None) -> _dt.datetime:
    """Return ``created`` (default now) in UTC, whole seconds; a naive value is UTC."""
    if created is None:
        created = _dt.datetime.now(_dt.UTC)
    created = created.replace(microsecond=0)
    if created.tzinfo is None:
        created = created.replace(tzinfo=_dt.UTC)
    return created.astimezone(_dt.UTC)


def build_lut_display_profile(
    *,
    a2b: LutAToB,
    b2a: LutBToA,
    colorants_XYZ: ArrayLike,
    white_XYZ: ArrayLike,
    curves: Sequence[Curve],
    luminance_cd_m2: float,
    description: str,
    copyright: str | None = None,
    version: int = 4,
    created: _dt.datetime | None = None,
    vcgt: ArrayLike | VideoCardGamma | None = None,
) -> ICCProfile:
    """Build an RGB LUT display profile (``mntr``, PCS XYZ) with a matrix/TRC fallback.

    Parameters
    ----------
    a2b
        Device RGB [0, 1] → PCS XYZ (normalised, :data:`~profiles.icc.lut.PCS_XYZ_SCALE`; D50,
        relative: the display white at D50, Y = 1); written as ``A2B0`` and
        ``A2B1``.
    b2a
        PCS XYZ (normalised) → device RGB [0, 1]; written as ``B2A0`` and
        ``B2A1``.
    colorants_XYZ, white_XYZ, curves, luminance_cd_m2, description, copyright, version, created
        The matrix/TRC part, as for :func:`build_display_profile`
        (colorants relative to the white and not yet adapted, white Y = 1).
    vcgt
        Calibration curves for the video card, as for :func:`build_display_profile`.

    Returns
    -------
    ICCProfile
        The matrix/TRC tags (``desc``, ``cprt``, ``wtpt``, ``chad``,
        ``rXYZ``…``bTRC``, ``lumi``) and ``A2B0``, ``A2B1``, ``B2A0``,
        ``B2A1``: ``mAB``/``mBA`` in v4, ``mft2`` (same tables) in v2. The
        intent-0 and intent-1 tags are byte-identical and share one element.

    Raises
    ------
    ProfileError
        On malformed inputs (see ``build_display_profile``), or LUTs that are
        not 3-in 3-out.
    """
    for name, lut, kind in (("a2b", a2b, LutAToB), ("b2a", b2a, LutBToA)):
        if not isinstance(lut, kind):
            raise ProfileError(f"{name} must be a {kind.__name__}, got {type(lut).__name__}")
        if (lut.input_channels, lut.output_channels) != (3, 3):
            raise ProfileError(f"{name} must be 3-in 3-out")
    profile = build_display_profile(
        colorants_XYZ=colorants_XYZ,
        white_XYZ=white_XYZ,
        curves=curves,
        luminance_cd_m2=luminance_cd_m2,
        description=description,
        copyright=DEFAULT_COPYRIGHT if copyright is None else copyright,
        version=version,
        created=created,
        vcgt=vcgt,
    )
    forward: object = a2b if version == 4 else lut16_from_lut(a2b)
    inverse: object = b2a if version == 4 else lut16_from_lut(b2a)
    profile.tags.update({"A2B0": forward, "A2B1": forward, "B2A0": inverse, "B2A1": inverse})
    return profile
