"""Build a video 3-D LUT from a display profile: source code values to display RGB.

Per grid point, all points at once: the source code value (full or video range) →
linear light by the tone curve (with the display's black from the profile) → the
source's XYZ (its primaries and white) → the display's PCS (relative: the source white
on the display white; ``--white source`` or absolute: the source white's own
chromaticity, scaled under the display's white or not) → gamut mapping in Oklab
(:mod:`calib.lut3d.gamut_map`) → display RGB by the profile's inverse
(:class:`~calib.verification.expected.ProfileColour`) → optionally through the profile's
``vcgt`` → the LUT entry (full or video range).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError
from calib.lut3d.gamut_map import (
    GAMUT_METHODS,
    Inside,
    PCS_to_Oklab,
    linear_range_boundary,
    map_gamut,
    surface_table_boundary,
)
from calib.lut3d.spaces import (
    SourceSpace,
    adaptation_to_PCS,
    from_range,
    parse_source,
    read_RGB_profile,
    to_range,
)
from calib.lut3d.tone import DisplayTone, Tone, decode, parse_lut_tone
from calib.verification.expected import ProfileColour

__all__ = [
    "INTENTS",
    "WHITES",
    "LUT3DBuild",
    "LUT3DSpec",
    "SourceMapping",
    "build_lut3d",
    "grid_RGB",
    "source_mapping",
]

INTENTS = ("relative", "absolute")
WHITES = ("native", "source")

#: A colorant matrix this ill-conditioned cannot be inverted to display RGB.
_MAX_CONDITION = 1e8

#: Grey steps of the display's own tone response (``--tone native``).
_GREY_STEPS = 1024


@dataclass(frozen=True)
class LUT3DSpec:
    """What ``calib lut3d`` is asked for (see the command's options).

    ``tone`` None is ``bt1886`` for a named source and the file's own curves for a
    profile source; ``output_range`` None is the input range; ``apply_vcgt`` None applies
    the profile's ``vcgt`` when it has one that is not the identity.
    """

    profile_path: Path
    source: str = "rec709"
    tone: str | None = None
    white: str = "native"
    intent: str = "relative"
    gamut: str = "clip"
    size: int = 33
    input_range: str = "full"
    output_range: str | None = None
    apply_vcgt: bool | None = None


@dataclass(frozen=True, eq=False)
class LUT3DBuild:
    """A built LUT: its table and what the command reports of it."""

    table: NDArray[np.float64]
    out_of_gamut: NDArray[np.bool_]
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def out_of_gamut_share(self) -> float:
        """Get the share of grid points whose colour the display cannot show."""
        return float(np.mean(self.out_of_gamut))


def grid_RGB(size: int) -> NDArray[np.float64]:
    """Return the LUT grid's input RGB, (size³, 3), red slowest (``table[r, g, b]``)."""
    axis = np.linspace(0.0, 1.0, size)
    R, G, B = np.meshgrid(axis, axis, axis, indexing="ij")
    return np.stack([R, G, B], axis=-1).reshape(-1, 3)


def _check_spec(spec: LUT3DSpec) -> None:
    from profiles.lut3d import LUT3DError
    from profiles.lut3d.lut import check_size

    try:
        check_size(spec.size)
    except LUT3DError as exc:
        raise CalibError(f"--size {spec.size}: {exc.reason}") from None
    for value, allowed, option in (
        (spec.white, WHITES, "--white"),
        (spec.intent, INTENTS, "--intent"),
        (spec.gamut, GAMUT_METHODS, "--gamut"),
    ):
        if value not in allowed:
            raise CalibError(f"{option} {value}: choose one of {', '.join(allowed)}")


def _display_colour(path: Path) -> ProfileColour:
    profile = read_RGB_profile(path, str(path))
    colour = ProfileColour(profile, name=str(path))
    if not colour.is_lut and np.linalg.cond(profile.colorants_D50) > _MAX_CONDITION:
        raise CalibError(
            f"{path}: the colorant matrix is singular and there is no A2B0 LUT: the profile "
            "cannot be inverted to display RGB"
        )
    return colour


def _linear_ends(colour: ProfileColour) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    curves = colour.profile.curves
    low = np.array([float(np.asarray(c.evaluate(np.array([0.0])))[0]) for c in curves])
    high = np.array([float(np.asarray(c.evaluate(np.array([1.0])))[0]) for c in curves])
    return low, high


def profile_boundary(colour: ProfileColour) -> Inside:
    """Return the gamut predicate of a profile on its PCS: exact for matrix/TRC, else a table."""
    if colour.is_lut:
        return surface_table_boundary(colour.RGB_to_PCS)
    low, high = _linear_ends(colour)
    return linear_range_boundary(np.linalg.inv(colour.profile.colorants_D50), low, high)


def _chad(colour: ProfileColour) -> NDArray[np.float64]:
    """Return the adaptation from the profile's own white (Y = 1) to the PCS D50."""
    chad = colour.profile.chad
    if chad is not None:
        return np.asarray(chad, dtype=np.float64)
    return adaptation_to_PCS(colour.white_XYZ())


def _display_tone(colour: ProfileColour) -> DisplayTone:
    black_Y = float(colour.RGB_to_PCS(np.zeros(3))[1])
    grey = np.linspace(0.0, 1.0, _GREY_STEPS)
    grey_Y = np.maximum.accumulate(colour.RGB_to_PCS(np.repeat(grey[:, None], 3, axis=1))[:, 1])

    def native(V: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.interp(V, grey, grey_Y)

    return DisplayTone(min(max(black_Y, 0.0), 0.5), colour.profile.luminance_cd_m2, native)


@dataclass(frozen=True, eq=False)
class _Source:
    """The source side: code values to source XYZ, its gamut there, its white."""

    to_XYZ: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    inside: Inside
    white_XYZ: NDArray[np.float64]
    to_PCS_relative: NDArray[np.float64]
    label: str


def _source_side(space: SourceSpace, tone: Tone | None, display: DisplayTone) -> _Source:
    """Source code values → source XYZ (white Y = 1, not adapted), for a space or a profile."""
    if space.colour is not None:
        colour = space.colour
        assert isinstance(colour, ProfileColour)
        chad = _chad(colour)  # the profile's PCS is its XYZ adapted by chad
        pcs_inside = profile_boundary(colour)
        inverse = np.linalg.inv(chad)

        def to_XYZ(V: NDArray[np.float64]) -> NDArray[np.float64]:
            return colour.RGB_to_PCS(V) @ inverse.T

        return _Source(
            to_XYZ,
            lambda XYZ: pcs_inside(XYZ @ chad.T),
            to_XYZ(np.ones(3)),  # the white its RGB (1, 1, 1) has, not the nominal one
            chad,
            "its own (profile)",
        )
    assert tone is not None and space.RGB_to_XYZ is not None
    matrix = space.RGB_to_XYZ
    ends = decode(tone, np.array([0.0, 1.0]), display)
    return _Source(
        lambda V: decode(tone, V, display) @ matrix.T,
        linear_range_boundary(np.linalg.inv(matrix), ends[:1].repeat(3), ends[1:].repeat(3)),
        space.white_XYZ,
        adaptation_to_PCS(space.white_XYZ),
        tone.label,
    )


def _white_scale(white_PCS: NDArray[np.float64], inside: Inside) -> float:
    """Return the largest k ≤ 1 with k·white inside the display gamut (bisection)."""
    low, high = 0.0, 1.0
    if inside(white_PCS[None, :])[0]:
        return 1.0
    for _ in range(40):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if inside(middle * white_PCS[None, :])[0] else (low, middle)
    return low


def _white_correction(
    white_PCS: NDArray[np.float64], display: ProfileColour
) -> NDArray[np.float64]:
    """Return the 3×3 that puts ``white_PCS`` (D50) on the white the profile gives RGB 1.

    The s15Fixed16 colorants miss D50 by ~1e-4: corrected per channel in the display's
    linear RGB for a matrix/TRC profile (its gamut's faces stay where they are), in XYZ
    for a LUT profile; the source white then lands on RGB (1, 1, 1).
    """
    white = display.RGB_to_PCS(np.ones(3))
    if display.is_lut:
        return np.diag(white / white_PCS)
    matrix = display.profile.colorants_D50
    scale = np.linalg.solve(matrix, white) / np.linalg.solve(matrix, white_PCS)
    return np.asarray(matrix @ np.diag(scale) @ np.linalg.inv(matrix), dtype=np.float64)


def _source_to_display(
    spec: LUT3DSpec, source: _Source, display: ProfileColour, display_inside: Inside
) -> tuple[NDArray[np.float64], float]:
    """Return the matrix from source XYZ to the display PCS, and the white's scale."""
    if spec.white == "native" and spec.intent == "relative":
        correction = _white_correction(source.to_PCS_relative @ source.white_XYZ, display)
        return correction @ source.to_PCS_relative, 1.0
    # the source white's own chromaticity: through the display's adaptation, absolute
    matrix = _chad(display)
    if spec.intent == "absolute":
        return matrix, 1.0
    scale = _white_scale(matrix @ source.white_XYZ, display_inside)
    return scale * matrix, scale


def _resolve_tone(spec: LUT3DSpec, space: SourceSpace) -> Tone | None:
    if space.is_profile:
        if spec.tone is not None:
            raise CalibError(
                f"--tone {spec.tone}: a profile source ({space.name}) decodes with its own "
                "curves; leave --tone out"
            )
        return None
    return parse_lut_tone(spec.tone or "bt1886")


def _vcgt(spec: LUT3DSpec, display: ProfileColour) -> NDArray[np.float64] | None:
    from drivers.curves import is_identity

    curves = display.profile.vcgt
    if spec.apply_vcgt is False:
        return None
    if curves is None:
        if spec.apply_vcgt:
            raise CalibError(f"--apply-vcgt: {spec.profile_path} has no vcgt tag to apply")
        return None
    if spec.apply_vcgt is None and is_identity(curves):
        return None
    return np.asarray(curves, dtype=np.float64)


class _NearestClip:
    """The display's own clip of colours (its inverse into the RGB cube), remembered.

    The numerical inverse of a LUT profile is the costly step: the RGB found for the
    colours that keep this clip are not searched for a second time.
    """

    def __init__(self, display: ProfileColour) -> None:
        self.display = display
        self.RGB = np.zeros((0, 3))
        self.XYZ = np.zeros((0, 3))

    def __call__(self, XYZ: NDArray[np.float64]) -> NDArray[np.float64]:
        self.RGB = np.clip(self.display.PCS_to_RGB(XYZ, tries=1)[0], 0.0, 1.0)
        self.XYZ = self.display.RGB_to_PCS(self.RGB)
        return self.XYZ


def _display_RGB(
    display: ProfileColour,
    XYZ: NDArray[np.float64],
    nearest: _NearestClip,
    outside: NDArray[np.bool_],
) -> NDArray[np.float64]:
    """Return the display RGB of mapped PCS colours, reusing the clip's own RGB.

    The colours mapped from outside the gamut lie on its boundary: one start of the
    numerical inverse (``B2A0``) serves them.
    """
    RGB = np.empty_like(XYZ)
    known = np.zeros(len(XYZ), dtype=bool)
    if len(nearest.XYZ) == outside.sum():  # the clip's rows are the outside colours, in order
        clipped = np.flatnonzero(outside)
        kept = np.all(XYZ[clipped] == nearest.XYZ, axis=1)
        known[clipped[kept]] = True
        RGB[clipped[kept]] = nearest.RGB[kept]
    elif len(nearest.XYZ):
        lookup = {row.tobytes(): i for i, row in enumerate(nearest.XYZ)}
        index = np.array([lookup.get(row.tobytes(), -1) for row in XYZ])
        known = index >= 0
        RGB[known] = nearest.RGB[index[known]]
    for rows, tries in ((~known & ~outside, None), (~known & outside, 1)):
        if rows.any():
            RGB[rows] = np.clip(display.PCS_to_RGB(XYZ[rows], tries=tries)[0], 0.0, 1.0)
    return RGB


@dataclass(frozen=True, eq=False)
class SourceMapping:
    """What a LUT is built to reproduce: source code values to the display's PCS.

    :meth:`code_to_PCS` is the colour each source code value should have on the display
    (PCS XYZ, D50, display white Y = 1), before gamut mapping; ``display_inside`` says
    whether the display can show it. ``calib verify --lut3d`` expects these colours.
    """

    display: ProfileColour
    space: SourceSpace
    source: _Source
    facts: DisplayTone
    display_inside: Inside
    to_display: NDArray[np.float64]
    white_scale: float
    input_range: str

    def code_to_PCS(self, code: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return the display PCS XYZ (N, 3) source code values (N, 3) should show."""
        return self.source.to_XYZ(from_range(code, self.input_range)) @ self.to_display.T

    @property
    def tone_label(self) -> str:
        """Get the tone in words (``BT.1886``, ``its own (profile)`` …)."""
        return self.source.label


def source_mapping(spec: LUT3DSpec) -> SourceMapping:
    """Return the source → display PCS mapping of ``spec``; :class:`CalibError` for bad input."""
    _check_spec(spec)
    display = _display_colour(Path(spec.profile_path))
    space = parse_source(spec.source)
    tone = _resolve_tone(spec, space)
    facts = _display_tone(display)
    display_inside = profile_boundary(display)
    source = _source_side(space, tone, facts)
    to_display, white_scale = _source_to_display(spec, source, display, display_inside)
    return SourceMapping(
        display, space, source, facts, display_inside, to_display, white_scale, spec.input_range
    )


def build_lut3d(spec: LUT3DSpec, clock: Callable[[], float] = time.perf_counter) -> LUT3DBuild:
    """Return the LUT ``spec`` asks for; raise :class:`CalibError` for bad input."""
    started = clock()
    mapping = source_mapping(spec)
    display, space, source, facts = mapping.display, mapping.space, mapping.source, mapping.facts
    display_inside, to_display = mapping.display_inside, mapping.to_display
    white_scale = mapping.white_scale
    vcgt = _vcgt(spec, display)

    code = grid_RGB(spec.size)
    XYZ = mapping.code_to_PCS(code)
    inverse = np.linalg.inv(to_display)
    ends = PCS_to_Oklab(display.RGB_to_PCS(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])))
    nearest = _NearestClip(display)
    mapped, outside = map_gamut(
        XYZ,
        display_inside,
        spec.gamut,
        source_inside=lambda pcs: source.inside(pcs @ inverse.T),
        neutral_L=(float(ends[0, 0]), float(ends[1, 0])),
        nearest=nearest,
    )
    RGB = _display_RGB(display, mapped, nearest, outside)
    if vcgt is not None:
        from drivers.curves import apply_curves

        RGB = apply_curves(vcgt, RGB)
    RGB = to_range(RGB, spec.output_range or spec.input_range)
    table = RGB.reshape(spec.size, spec.size, spec.size, 3)
    summary = {
        "profile": str(spec.profile_path),
        "source": space.name,
        "tone": source.label,
        "white": spec.white,
        "intent": spec.intent,
        "gamut": spec.gamut,
        "white_scale": white_scale,
        "input_range": spec.input_range,
        "output_range": spec.output_range or spec.input_range,
        "vcgt_applied": vcgt is not None,
        "display_black_Y": facts.black_Y,
        "display_white_cd_m2": facts.white_cd_m2,
        "inverse": "numerical (A2B0)" if display.is_lut else "matrix/TRC",
        "size": spec.size,
        "entries": int(len(code)),
        "out_of_gamut_share": float(np.mean(outside)),
        "time_s": clock() - started,
    }
    return LUT3DBuild(table, outside.reshape(spec.size, spec.size, spec.size), summary)
