"""Calibration curves from a display model: every grey on the target white and tone curve.

:func:`resolve_target` turns a :class:`~calib.calibration.targets.Target` into absolute
numbers for this display (clipping a white outside its gamut toward the native white and
a luminance above its peak to the peak, with a note saying so); :func:`grey_targets`
gives the XYZ each grey input should show; :func:`curves_for` inverts the model there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from calib.calibration.invert import invert_model
from calib.calibration.targets import AUTO_BLACK_HUE, Target, auto_black_hue, tone_Y_cd_m2
from calib.errors import CalibError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from calib.model.base import XYZPredictor

__all__ = [
    "CURVE_ENTRIES",
    "ResolvedTarget",
    "curves_for",
    "grey_targets",
    "levels_kept",
    "resolve_target",
    "white_direction",
]

#: Entries of the calibration curves written (.cal, vcgt) and loaded.
CURVE_ENTRIES = 1024

#: How far above dispcal's least black at the moved hue the black may be raised (the
#: model's reach near black is not exact; on ``ips`` K = 1 needs 0.42 cd/m² where the
#: least is 0.38).
HUED_BLACK_HEADROOM = 2.0


@dataclass(frozen=True)
class ResolvedTarget:
    """A target in this display's numbers: what the calibration aims at, and why."""

    target: Target
    white_xy: tuple[float, float]
    white_cd_m2: float
    black_XYZ_cd_m2: tuple[float, float, float]
    notes: tuple[str, ...] = ()
    native_black: bool = True  # the black is the display's own (the curves send 0 for it)

    @property
    def black_cd_m2(self) -> float:
        """Get the black luminance, cd/m²."""
        return self.black_XYZ_cd_m2[1]

    @property
    def white_XYZ_cd_m2(self) -> NDArray[np.float64]:
        """Get the target white, (3,) cd/m²."""
        return white_direction(self.white_xy) * self.white_cd_m2

    def tone_Y_cd_m2(
        self, v: ArrayLike, native_Y_cd_m2: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Return the target luminance of the greys at inputs ``v``, cd/m²."""
        return tone_Y_cd_m2(
            self.target.tone,
            v,
            white_cd_m2=self.white_cd_m2,
            black_cd_m2=self.black_cd_m2,
            black_output=self.target.black_output,
            native_Y_cd_m2=native_Y_cd_m2,
        )


def white_direction(xy: ArrayLike) -> NDArray[np.float64]:
    """Return the XYZ of chromaticity ``xy`` at Y = 1."""
    x, y = (float(c) for c in np.asarray(xy, dtype=np.float64))
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


#: How closely (a share of the white's luminance) a target counts as reachable.
_REACHED = 1e-4


def _reachable(model: XYZPredictor, XYZ: NDArray[np.float64]) -> NDArray[np.bool_]:
    _, met = invert_model(model, XYZ, tolerance=_REACHED / 100)  # (met: within 100 times it)
    return met


def _max_luminance(model: XYZPredictor, direction: NDArray[np.float64], top_cd_m2: float) -> float:
    """The brightest Y at which ``direction`` (XYZ at Y = 1) is reachable, by three grids.

    Reachability is not monotone from 0 (near black the display's own black leak
    dominates), so each grid keeps its brightest reachable point.
    """
    low, high = 0.0, top_cd_m2
    for _ in range(3):
        grid = np.linspace(low, high, 33)[1:]
        met = _reachable(model, grid[:, None] * direction)
        if not met.any():
            return low
        last = int(np.flatnonzero(met)[-1])
        low = float(grid[last])
        if last == len(grid) - 1:
            return low
        high = float(grid[last + 1])
    return low


def resolve_target(
    model: XYZPredictor, target: Target, *, black_XYZ_cd_m2: ArrayLike | None = None
) -> ResolvedTarget:
    """Return the target in this display's numbers, clipped to what it can show.

    A white outside the display's gamut moves toward the native white until it is
    inside; a luminance above what the display reaches at that white is lowered to it.
    Each clip adds a note (the report prints them). The black is ``black_XYZ_cd_m2``
    (the measured one), or the model's.
    """
    from calib.colorimetry import xy_from_XYZ

    native_white = np.asarray(model.white_XYZ_cd_m2, dtype=np.float64)
    if black_XYZ_cd_m2 is None:
        black_XYZ_cd_m2 = model.XYZ_cd_m2(np.zeros(3))
    black = np.asarray(black_XYZ_cd_m2, dtype=np.float64).reshape(3)
    native_xy = xy_from_XYZ(native_white)
    notes: list[str] = []
    wanted = native_xy if target.white.xy is None else np.asarray(target.white.xy)
    xy = _reachable_xy(model, native_xy, wanted, float(native_white[1]))
    if float(np.hypot(*(xy - wanted))) > 1e-4:
        notes.append(
            f"the white {target.white.label} is outside the display's gamut: "
            f"aiming at x,y {xy[0]:.4f},{xy[1]:.4f}, the nearest it shows toward its own white"
        )
    peak = _max_luminance(model, white_direction(xy), 1.05 * float(native_white[1]))
    luminance = peak if target.luminance_cd_m2 is None else target.luminance_cd_m2
    if luminance > peak * (1 + 1e-6):
        notes.append(
            f"{target.luminance_cd_m2:g} cd/m² is above the display's peak at this white: "
            f"aiming at {peak:.1f} cd/m²"
        )
        luminance = peak
    native_black = True
    share = target.black_hue
    if share == AUTO_BLACK_HUE:
        share = auto_black_hue(float(black[1]))
        notes.append(
            f"black hue auto (dispcal's -k): {share:.2f} for a black of {black[1]:.3g} cd/m²"
        )
    if share > 0.0:
        black, note = _hued_black(model, black, xy, share, luminance)
        native_black = note is None
        notes.append(note or "the black's hue cannot be moved: the display's own black is kept")
    if luminance <= black[1] * 1.5:
        raise CalibError(
            f"the target luminance {luminance:.3g} cd/m² is not above the display's black "
            f"({black[1]:.3g} cd/m²)"
        )
    return ResolvedTarget(
        target,
        (float(xy[0]), float(xy[1])),
        float(luminance),
        _triple(black),
        tuple(notes),
        native_black,
    )


def _hued_black(
    model: XYZPredictor,
    black: NDArray[np.float64],
    white_xy: NDArray[np.float64],
    share: float,
    white_cd_m2: float,
) -> tuple[NDArray[np.float64], str | None]:
    """The darkest black whose chromaticity is ``share`` of the way from the display's
    black's to ``white_xy`` that the model reaches, and a note saying so; the display's
    black and None where none is reached.

    The search goes up to 2 % of the white, and to at most :data:`HUED_BLACK_HEADROOM`
    times the luminance dispcal aims at: the least at that chromaticity whose X, Y and Z
    are each at least the measured black's (what adding light to the black can reach). A
    model that is wrong near black (a WOLED's, whose black it puts 500 times too bright)
    would otherwise raise the black far past that.
    """
    from calib.colorimetry import xy_from_XYZ

    if not black[1] > 0.0:  # a black read as nothing (under the meter's noise) has no hue
        return black, None
    native_xy = xy_from_XYZ(black)
    xy = native_xy + share * (np.asarray(white_xy, dtype=np.float64) - native_xy)
    direction = white_direction(xy)
    needed = float(np.max(black / direction))  # dispcal.c: "as high as necessary"
    top = min(0.02 * white_cd_m2, HUED_BLACK_HEADROOM * needed)
    Y = black[1] * np.geomspace(1.0, max(top / black[1], 1.01), 97)[1:]
    met = _reachable(model, Y[:, None] * direction)
    if not met.any():
        return black, None
    found = direction * float(Y[int(np.argmax(met))])
    return found, (
        f"the black's hue moved {share:g} of the way to the white's: the black is "
        f"{found[1]:.3g} cd/m² (the display's own {black[1]:.3g})"
    )


def _triple(values: NDArray[np.float64]) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))


def _reachable_xy(
    model: XYZPredictor, native_xy: NDArray[np.float64], wanted: NDArray[np.float64], white_Y: float
) -> NDArray[np.float64]:
    """The point nearest ``wanted`` on the line from the native white that the display shows
    at a fifth of its white's luminance (so the white, dimmed, can reach it)."""
    t = np.linspace(0.0, 1.0, 41)
    xy = native_xy + t[:, None] * (wanted - native_xy)
    XYZ = np.stack([white_direction(p) for p in xy]) * (0.2 * white_Y)
    met = _reachable(model, XYZ)
    if met[-1]:
        return np.asarray(wanted, dtype=np.float64)
    bad = int(np.argmin(met))
    return np.asarray(xy[max(bad - 1, 0)], dtype=np.float64)


def grey_targets(
    model: XYZPredictor,
    resolved: ResolvedTarget,
    v: ArrayLike,
    native_Y_cd_m2: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Return the XYZ (N, 3) the grey inputs ``v`` (N,) should show, cd/m².

    T(v) = Y(v)·w + (1 − a(v))·(K − Yk·w): the target luminance on the white's
    chromaticity w, blended toward the display's black K where the white's chromaticity
    cannot be shown that dark; a(v) is the largest share the display reaches, made
    non-decreasing so the blend only ever moves toward the white as the greys brighten.
    """
    v = np.asarray(v, dtype=np.float64)
    w = white_direction(resolved.white_xy)
    K = np.asarray(resolved.black_XYZ_cd_m2)
    Y = resolved.tone_Y_cd_m2(v, native_Y_cd_m2)
    offset = K - K[1] * w
    a = np.ones_like(v)
    low, high = np.zeros_like(v), np.ones_like(v)
    met = _reachable(model, Y[:, None] * w + 0.0 * offset)
    if not met.all():
        for _ in range(10):
            mid = 0.5 * (low + high)
            ok = _reachable(model, Y[:, None] * w + (1.0 - mid)[:, None] * offset)
            low = np.where(ok, mid, low)
            high = np.where(ok, high, mid)
        a = np.where(met, 1.0, low)
    a = np.minimum.accumulate(a[::-1])[::-1]
    a[v <= 0.0] = 0.0
    return Y[:, None] * w + (1.0 - a)[:, None] * offset


def curves_for(
    model: XYZPredictor, XYZ_cd_m2: ArrayLike, *, native_black: bool = True
) -> NDArray[np.float64]:
    """Return curves (N, 3): the code values showing each target XYZ, made non-decreasing.

    With ``native_black`` the first entry (black) is 0: nothing darker exists. Each entry's
    steps start at its own input. Those that do not reach their target from there start
    again from mid grey, as :func:`grey_targets` judged them reachable from, and where
    they reach it from there (as closely as it asked), that is kept. Where the model is
    flat at an input in a channel (below its toe) no step can tell which way that channel
    should go: the simulated ``crosstalk`` display's codes 1-9 were sent as they are, into
    its toe, and showed its black; and an entry near code 10 that the steps did not bring
    to its target ended with one channel far above the others (red at 24.9 of 255, held
    over codes 10-15 as the curves are non-decreasing). Where the target is
    out of reach the first answer stays (on a WOLED, whose model is off near black, it
    was the better one), but for the dark entries the model cannot guide at all, which
    follow the ray of the first one above them it can (:func:`_dark_end_along_the_ray`).
    """
    XYZ = np.asarray(XYZ_cd_m2, dtype=np.float64)
    start = np.repeat(np.linspace(0, 1, len(XYZ))[:, None], 3, 1)
    if not native_black:  # from above the toe: a model can be flat at 0
        start = np.maximum(start, 0.05)
    RGB, met = invert_model(model, XYZ, start_RGB=start)
    missed = np.flatnonzero(~met)
    if len(missed):
        mid = np.full((len(missed), 3), 0.5)
        again, _ = invert_model(model, XYZ[missed], start_RGB=mid)
        miss = np.max(np.abs(XYZ[missed] - model.XYZ_cd_m2(again)), axis=1)
        reached = miss <= _REACHED * float(np.asarray(model.white_XYZ_cd_m2)[1])
        RGB[missed[reached]] = again[reached]
    if native_black:
        RGB[0] = 0.0
    RGB = _dark_end_along_the_ray(model, XYZ, np.clip(RGB, 0.0, 1.0))
    return np.maximum.accumulate(np.clip(RGB, 0.0, 1.0), axis=0)


#: A dark entry the model leaves further than this share of its target's Y from it is
#: one the model cannot guide (on ``woled``, whose model's black is 500 times too bright,
#: 0.2 to 900 times the target; elsewhere at most 0.07).
FAR_FROM_TARGET = 0.1


def _toe_ends(model: XYZPredictor) -> NDArray[np.float64]:
    """Each channel's toe end: the largest code value (up to 0.2) at which the base model
    (the uncorrected one, where ``model`` has a ``base``) shows nothing for that channel
    alone over its black; 0 where it has no toe."""
    base = getattr(model, "base", model)
    grid = np.linspace(0.0, 0.2, 201)
    black = np.asarray(base.XYZ_cd_m2(np.zeros(3)), dtype=np.float64)
    floor = 1e-9 * float(np.asarray(base.white_XYZ_cd_m2)[1])
    ends = np.zeros(3)
    for channel in range(3):
        RGB = np.zeros((len(grid), 3))
        RGB[:, channel] = grid
        shown = np.asarray(base.XYZ_cd_m2(RGB), dtype=np.float64)
        flat = np.max(np.abs(shown - black), axis=1) <= floor
        ends[channel] = grid[-1] if flat.all() else grid[max(int(np.argmin(flat)) - 1, 0)]
    return ends


def _dark_end_along_the_ray(
    model: XYZPredictor, XYZ: NDArray[np.float64], RGB: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Return ``RGB`` with the dark entries the model cannot guide scaled down the ray of
    the first one above them it can.

    In the lowest quarter of the inputs an entry is unguided where the model misses its
    target (brighter than the black) by more than :data:`FAR_FROM_TARGET` of its Y, and
    so are the entries just above the highest of those that send a channel into that
    channel's toe (where the model says the channel shows nothing, so any code value
    there fits) while another is above its own. (A toe alone is no sign: the simulated
    ``crosstalk`` display has a real one, and its dark greys rightly leave blue in it.)
    Below the highest unguided entry the curves keep the channel ratios of the entry
    just above it (the reference) and scale them by the share of its luminance over
    black each target has, to the power 1/γ, γ the exponent the curves themselves have
    between the reference and twice its input.

    On the simulated ``woled`` (a white sub-pixel that follows the least channel; a
    model with a toe in blue up to code 13) the dark greys went out with blue at 0-10 of
    255 under red and green at 16, read noise-free: tone ΔE2000 1.05 at code 20 on
    BT.1886 and 0.69 at 16 on gamma 2.2; along the ray 0.63 and 0.44.
    """
    n = len(XYZ)
    black_Y = float(XYZ[0, 1])
    dark = np.arange(1, max(2, n // 4))
    shown = np.asarray(model.XYZ_cd_m2(RGB[dark]), dtype=np.float64)
    far = np.max(np.abs(shown - XYZ[dark]), axis=1) > FAR_FROM_TARGET * np.maximum(
        XYZ[dark, 1], 1e-12
    )
    far &= XYZ[dark, 1] > black_Y  # (a target darker than the black: no entry shows it)
    if not far.any():
        return RGB
    toe = _toe_ends(model)
    in_toe = np.any(RGB[dark] < toe, axis=1) & np.any(RGB[dark] > 1.2 * toe, axis=1)
    last = int(np.flatnonzero(far)[-1])
    while last + 1 < len(dark) and in_toe[last + 1]:
        last += 1
    ref = int(dark[last]) + 1
    twice = min(2 * ref, n - 1)
    Y_ref, Y_twice = float(XYZ[ref, 1]) - black_Y, float(XYZ[twice, 1]) - black_Y
    code_ref, code_twice = float(RGB[ref].mean()), float(RGB[twice].mean())
    if Y_ref <= 0.0 or Y_twice <= Y_ref or code_ref <= 0.0 or code_twice <= code_ref:
        return RGB
    gamma = float(np.clip(np.log(Y_twice / Y_ref) / np.log(code_twice / code_ref), 1.0, 4.0))
    below = np.arange(1, ref)
    share = np.clip(np.maximum(XYZ[below, 1] - black_Y, 0.0) / Y_ref, 0.0, 1.0)
    out = RGB.copy()
    out[below] = share[:, None] ** (1.0 / gamma) * RGB[ref][None, :]
    return out


def levels_kept(curves: ArrayLike, *, bits: int = 8) -> tuple[int, int, int]:
    """Return how many of the 2**bits input levels stay distinct per channel.

    The curves (N, 3) at evenly spaced inputs, read at each input level and rounded to
    ``bits`` (a video LUT of that output depth).
    """
    curves = np.asarray(curves, dtype=np.float64)
    top = 2**bits - 1
    inputs = np.linspace(0.0, 1.0, top + 1)
    x = np.linspace(0.0, 1.0, len(curves))
    kept = [len(np.unique(np.round(np.interp(inputs, x, curves[:, c]) * top))) for c in range(3)]
    return (kept[0], kept[1], kept[2])
