"""Checks of readings before a fit: what a model cannot be trusted with.

Each problem gets its own warning class (all :class:`FitWarning`), raised with
:func:`warnings.warn` so callers can record, filter or promote them; the
report lists them. Nothing here changes the readings.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import ArrayLike

from calib.errors import FitWarning

__all__ = [
    "ADDITIVITY_TOLERANCE",
    "IllConditionedWarning",
    "MissingPatchWarning",
    "NegativeReadingWarning",
    "NonAdditiveWarning",
    "NonMonotoneWarning",
    "check_readings",
    "is_additive",
    "mixing_errors",
    "worst_mixing_error",
]

#: Relative difference between a mix (white or a secondary) and the sum of its
#: primaries (black removed) above which a display is called non-additive.
ADDITIVITY_TOLERANCE = 0.03

#: Condition number of the primaries' matrix above which they count as nearly
#: collinear (sRGB, Display P3, Adobe RGB and BT.2020 are all below 5).
ILL_CONDITIONED = 50.0


class MissingPatchWarning(FitWarning):
    """A patch every fit relies on (white, black, a primary) was not measured."""


class NegativeReadingWarning(FitWarning):
    """Readings with negative luminance: the meter's noise floor near black."""


class NonMonotoneWarning(FitWarning):
    """A ramp whose luminance falls as the drive rises (noise, clipping, a glitch)."""


class NonAdditiveWarning(FitWarning):
    """White is not the sum of the primaries: matrix models cannot describe the display."""


class IllConditionedWarning(FitWarning):
    """The primaries are nearly collinear: the matrix is close to singular."""


def _find(RGB: np.ndarray, target: ArrayLike) -> np.ndarray:
    return np.all(np.abs(RGB - np.asarray(target, dtype=float)) < 1e-6, axis=1)


#: Each mix of full primaries with the channels it mixes: white, then the secondaries.
_MIXES = {(1, 1, 1): (0, 1, 2), (0, 1, 1): (1, 2), (1, 0, 1): (0, 2), (1, 1, 0): (0, 1)}


def mixing_errors(RGB: ArrayLike, XYZ_cd_m2: ArrayLike) -> dict[tuple[int, int, int], float]:
    """Return, for white and each secondary measured, how far it is from its parts' sum.

    |mix − black − Σ(primary − black)| / |mix − black| in XYZ, keyed by the mix's RGB.
    Empty when black or a full primary was not measured.
    """
    RGB = np.asarray(RGB, dtype=float)
    XYZ = np.asarray(XYZ_cd_m2, dtype=float)
    rows = [_find(RGB, t) for t in ([0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1])]
    if not all(np.any(r) for r in rows):
        return {}
    black, *primaries = (XYZ[r].mean(axis=0) for r in rows)
    errors = {}
    for mix, channels in _MIXES.items():
        found = _find(RGB, mix)
        if np.any(found):
            span = XYZ[found].mean(axis=0) - black
            total = sum(primaries[c] - black for c in channels)
            size = max(float(np.linalg.norm(span)), 1e-12)
            errors[mix] = float(np.linalg.norm(span - total)) / size
    return errors


def _worst_mix(RGB: ArrayLike, XYZ_cd_m2: ArrayLike) -> tuple[tuple[int, int, int], float] | None:
    errors = mixing_errors(RGB, XYZ_cd_m2)
    if not errors:
        return None
    mix = max(errors, key=errors.__getitem__)  # the first of equals: white before the secondaries
    return mix, errors[mix]


def worst_mixing_error(RGB: ArrayLike, XYZ_cd_m2: ArrayLike) -> float | None:
    """Return the largest of :func:`mixing_errors` (white and the secondaries measured), or None.

    None when black or a full primary, or every mix, was not measured. This is the one
    additivity figure: the fit, the checks, ``auto`` and the plans all decide on it
    (through :func:`is_additive`).

    Examples
    --------
    >>> RGB = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [1, 1, 0]]
    >>> XYZ = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0.5, 0.5, 0]]
    >>> worst_mixing_error(RGB, XYZ)  # white adds up, yellow is half its parts
    1.0
    >>> worst_mixing_error(RGB[:4], XYZ[:4]) is None
    True
    """
    worst = _worst_mix(RGB, XYZ_cd_m2)
    return None if worst is None else worst[1]


def is_additive(RGB: ArrayLike, XYZ_cd_m2: ArrayLike, *, unknown: bool = True) -> bool:
    """Return whether white and the secondaries measured are the sums of their primaries.

    Additive when :func:`worst_mixing_error` is at most :data:`ADDITIVITY_TOLERANCE`;
    ``unknown`` when the readings cannot tell (no black, a primary or any mix).
    """
    error = worst_mixing_error(RGB, XYZ_cd_m2)
    return unknown if error is None else error <= ADDITIVITY_TOLERANCE


#: The mixes by name, for messages: white, then the secondaries.
_MIX_NAMES = {
    (1, 1, 1): "white",
    (0, 1, 1): "cyan (green + blue)",
    (1, 0, 1): "magenta (red + blue)",
    (1, 1, 0): "yellow (red + green)",
}


def _non_additive_message(RGB: ArrayLike, XYZ_cd_m2: ArrayLike) -> str | None:
    """Return the warning for readings :func:`is_additive` calls non-additive, or None."""
    worst = _worst_mix(RGB, XYZ_cd_m2)
    if worst is None or is_additive(RGB, XYZ_cd_m2):
        return None
    mix, error = worst
    parts = "the primaries" if mix == (1, 1, 1) else "its primaries"
    return (
        f"{_MIX_NAMES[mix]} differs from the sum of {parts} by {error * 100:.1f} % "
        f"(additive displays: under {ADDITIVITY_TOLERANCE * 100:.0f} %): matrix models "
        "cannot describe this display"
    )


def check_readings(RGB: ArrayLike, XYZ_cd_m2: ArrayLike) -> list[str]:
    """Warn about readings a display model cannot be trusted with; return the messages."""
    RGB = np.asarray(RGB, dtype=float)
    XYZ = np.asarray(XYZ_cd_m2, dtype=float)
    messages: list[tuple[type[FitWarning], str]] = []

    named = {"white": [1, 1, 1], "black": [0, 0, 0]}
    named |= {"red": [1, 0, 0], "green": [0, 1, 0], "blue": [0, 0, 1]}
    missing = [name for name, target in named.items() if not np.any(_find(RGB, target))]
    if missing:
        messages.append(
            (
                MissingPatchWarning,
                f"not measured: {', '.join(missing)}; the fit extrapolates there"
                + (" and uses the brightest patch as white" if "white" in missing else ""),
            )
        )

    negative = int(np.sum(XYZ[:, 1] < 0))
    if negative:
        messages.append(
            (
                NegativeReadingWarning,
                f"{negative} reading(s) have negative luminance (the meter's noise floor); "
                "kept as measured",
            )
        )

    for channel, name in enumerate(("red", "green", "blue")):
        others = [c for c in range(3) if c != channel]
        ramp = np.all(RGB[:, others] <= 1e-6, axis=1) & (RGB[:, channel] > 0)
        if np.sum(ramp) < 3:
            continue
        order = np.argsort(RGB[ramp, channel])
        Y = XYZ[ramp, 1][order]
        tolerance = 0.01 * max(float(np.max(np.abs(Y))), 1e-12)
        drops = np.flatnonzero(np.diff(Y) < -tolerance)
        if drops.size:
            level = float(RGB[ramp, channel][order][drops[0] + 1])
            messages.append(
                (
                    NonMonotoneWarning,
                    f"the {name} ramp gets darker at {level * 100:.1f} % drive "
                    "(noise, clipping or a glitch); the fitted curve stays monotone",
                )
            )

    non_additive = _non_additive_message(RGB, XYZ)
    if non_additive is not None:
        messages.append((NonAdditiveWarning, non_additive))

    primaries = [_find(RGB, t) for t in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]
    if all(np.any(p) for p in primaries):
        M = np.stack([XYZ[p].mean(axis=0) for p in primaries], axis=1)
        condition = float(np.linalg.cond(M)) if np.all(np.isfinite(M)) else np.inf
        if condition > ILL_CONDITIONED:
            messages.append(
                (
                    IllConditionedWarning,
                    f"the primaries are nearly collinear (matrix condition number "
                    f"{condition:.3g}); colours between them are poorly determined",
                )
            )

    for category, message in messages:
        warnings.warn(message, category, stacklevel=2)
    return [message for _, message in messages]
