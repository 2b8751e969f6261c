"""A simulated display: code values to absolute XYZ, with a settle transient after each change."""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

import colour
import numpy as np
from numpy.typing import ArrayLike

from drivers.base import Clock
from drivers.clock import SimulatedClock
from drivers.sim.lut_box import DEFAULT_LUT_BOX_BITS, LUTBoxStage
from drivers.sim.patch import (
    CodeValueClippedWarning,
    ShownPatch,
    as_code_values,
    as_triple,
    check_bit_depth,
    check_window_percent,
    quantise_code_values,
)
from drivers.sim.presets import DISPLAY_PRESETS, DisplayPreset
from drivers.sim.video_lut import VideoLUTStage
from profiles.lut3d import LUT3D

__all__ = [
    "CodeValueClippedWarning",
    "ShownPatch",
    "SimulatedDisplay",
    "as_code_values",
    "quantise_code_values",
]

_MAX_HISTORY = 4096  # remembered panel changes


def _resolve_preset(preset: str | DisplayPreset) -> DisplayPreset:
    if isinstance(preset, DisplayPreset):
        return preset
    try:
        return DISPLAY_PRESETS[preset]
    except KeyError:
        raise ValueError(
            f"unknown display preset {preset!r}; valid: {', '.join(sorted(DISPLAY_PRESETS))}"
        ) from None


def _xyY_to_XYZ(xy: Sequence[float], Y: float) -> np.ndarray:
    return colour.xyY_to_XYZ(np.array([xy[0], xy[1], 1.0])) * Y


@dataclass(frozen=True)
class _Segment:
    """The panel relaxing from ``XYZ_start_cd_m2`` at ``start_s`` toward ``target_XYZ_cd_m2``."""

    start_s: float
    XYZ_start_cd_m2: np.ndarray
    target_XYZ_cd_m2: np.ndarray
    time_constant_s: float

    def at(self, time_s: float) -> np.ndarray:
        if self.time_constant_s <= 0.0:
            return self.target_XYZ_cd_m2.copy()
        decay = math.exp(-(time_s - self.start_s) / self.time_constant_s)
        return self.target_XYZ_cd_m2 + (self.XYZ_start_cd_m2 - self.target_XYZ_cd_m2) * decay

    def integral(self, begin_s: float, end_s: float) -> np.ndarray:
        """Integral over [begin_s, end_s] (both ≥ start_s), cd/m² · s."""
        result = self.target_XYZ_cd_m2 * (end_s - begin_s)
        if self.time_constant_s > 0.0:
            tau = self.time_constant_s
            weight = tau * (
                math.exp(-(begin_s - self.start_s) / tau) - math.exp(-(end_s - self.start_s) / tau)
            )
            result = result + (self.XYZ_start_cd_m2 - self.target_XYZ_cd_m2) * weight
        return result


class SimulatedDisplay:
    """A display with known physics, turning normalised code values into absolute XYZ.

    Parameters
    ----------
    preset
        A key of :data:`drivers.sim.presets.DISPLAY_PRESETS` or a :class:`DisplayPreset`.
    bit_depth
        Bits per channel of the panel; input code values are rounded to this depth first.
    video_lut_bits
        Output depth of the video LUT (:meth:`load_video_lut`), 1..16.
    lut_box_bits
        Output depth of the LUT box (:meth:`load_lut3d`), 1..16.
    clock
        Time source for the settle transient; defaults to a new :class:`SimulatedClock`.
    pipeline_delay_s
        Time from :meth:`show` until the panel starts changing, s.
    response_time_s
        Exponential response time constant for both rise and fall, s; ``None`` uses the
        preset's ``rise_time_constant_s`` and ``fall_time_constant_s``.
    initial_RGB
        Normalised code values shown before the first :meth:`show` (full field).

    Attributes
    ----------
    name
        The preset name.
    preset
        The :class:`DisplayPreset` in use.
    bit_depth
        Panel bit depth.
    video_lut
        The :class:`~drivers.sim.video_lut.VideoLUTStage` (its ``curves`` and ``bits``).
    lut_box
        The :class:`~drivers.sim.lut_box.LUTBoxStage` (its ``lut`` and ``bits``).
    clock
        The clock.
    pipeline_delay_s
        Pipeline delay, s.
    rise_time_constant_s, fall_time_constant_s
        Response time constants in use, s.

    Notes
    -----
    Per colour, in this order: quantisation to ``bit_depth``; with a 3-D LUT loaded
    (:meth:`load_lut3d`), the LUT box: tetrahedral lookup, output quantised to
    ``lut_box_bits``; with curves loaded
    (:meth:`load_video_lut`), the video LUT as a GPU gamma table feeds a panel: the curves
    linearly interpolated at that quantised code value, the result quantised to
    ``video_lut_bits``, and that reaches the panel (no further rounding to ``bit_depth``);
    the toe
    V' = max(V − toe, 0) / (1 − toe); the per-channel tone curve to a linear drive d in
    [0, 1] (gain-offset-gamma, or the ITU-R BT.1886 Annex 1 shape normalised per channel);
    channel interaction d'_i = d_i (1 − Σ_j K_ij d_j); with a white sub-pixel, w = min(d')
    drives the white sub-pixel and d' − w the R, G, B ones; the primaries matrix (cd/m²);
    the ABL scale 1 − r · clip((load − knee) / (1 − knee), 0, 1) with load the mean linear
    drive weighted by window area (background included); plus the constant black leak.

    After :meth:`show` the panel keeps emitting the old light for ``pipeline_delay_s``, then
    relaxes exponentially toward the new steady state with the rise time constant when the
    luminance goes up and the fall one when it goes down.

    The truth (:meth:`XYZ_cd_m2`, :meth:`linear_drive`) goes through the loaded LUT box
    and curves unless asked not to (``through_video_lut=False``: the native display).
    """

    def __init__(
        self,
        preset: str | DisplayPreset = "ips",
        *,
        bit_depth: int = 8,
        video_lut_bits: int = 16,
        lut_box_bits: int = DEFAULT_LUT_BOX_BITS,
        clock: Clock | None = None,
        pipeline_delay_s: float = 0.0,
        response_time_s: float | None = None,
        initial_RGB: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        self.preset = _resolve_preset(preset)
        self.name = self.preset.name
        check_bit_depth(bit_depth)
        self.bit_depth = int(bit_depth)
        self.video_lut = VideoLUTStage(video_lut_bits)
        self.lut_box = LUTBoxStage(lut_box_bits)
        self.clock: Clock = clock if clock is not None else SimulatedClock()
        if not (math.isfinite(pipeline_delay_s) and pipeline_delay_s >= 0.0):
            raise ValueError(f"pipeline_delay_s must be finite and >= 0, got {pipeline_delay_s}")
        self.pipeline_delay_s = float(pipeline_delay_s)
        if response_time_s is None:
            self.rise_time_constant_s = self.preset.rise_time_constant_s
            self.fall_time_constant_s = self.preset.fall_time_constant_s
        else:
            if not (math.isfinite(response_time_s) and response_time_s >= 0.0):
                raise ValueError(f"response_time_s must be finite and >= 0, got {response_time_s}")
            self.rise_time_constant_s = self.fall_time_constant_s = float(response_time_s)

        p = self.preset
        NPM = colour.normalised_primary_matrix(np.asarray(p.primaries_xy), np.asarray(p.white_xy))
        self._primaries_cd_m2 = NPM * (p.white_luminance_cd_m2 * p.rgb_white_fraction)
        self._white_subpixel_XYZ_cd_m2 = _xyY_to_XYZ(p.white_xy, p.white_luminance_cd_m2)
        self._black_leak_XYZ_cd_m2 = _xyY_to_XYZ(p.black_xy, p.black_luminance_cd_m2)
        self._crosstalk = np.asarray(p.crosstalk, dtype=np.float64)
        self._gamma = np.asarray(p.gamma, dtype=np.float64)
        self._offset = np.asarray(p.offset, dtype=np.float64)
        if p.tone_curve == "bt1886":
            root_white = p.white_luminance_cd_m2 ** (1.0 / self._gamma)
            root_black = p.bt1886_black_cd_m2 ** (1.0 / self._gamma)
            self._bt1886_b = root_black / (root_white - root_black)

        shown = ShownPatch(RGB=as_triple(as_code_values(initial_RGB, "initial_RGB")))
        self._shown = shown
        steady = self._steady_XYZ_cd_m2(shown)
        start_s = self.clock.monotonic()
        self._segments: list[_Segment] = [_Segment(start_s, steady, steady, 0.0)]
        self._segment_starts_s: list[float] = [start_s]
        self.change_time_s: float | None = None

    def __repr__(self) -> str:
        return (
            f"SimulatedDisplay({self.name!r}, bit_depth={self.bit_depth}, "
            f"pipeline_delay_s={self.pipeline_delay_s}, "
            f"rise/fall={self.rise_time_constant_s}/{self.fall_time_constant_s} s)"
        )

    # -- steady-state physics ------------------------------------------------------------

    def load_video_lut(self, curves: ArrayLike | None) -> None:
        """Load curves ``(N, 3)`` into the video LUT (``None``: none); the panel follows.

        What is shown changes at once, as a GPU gamma table change does (after the
        pipeline delay, with the panel's response).

        Raises
        ------
        drivers.curves.CurvesError
            For curves that are not (N, 3), on [0, 1] and non-decreasing.
        """
        self.video_lut.load(curves)
        self.show_patch(self._shown)

    def load_lut3d(self, lut: LUT3D | None) -> None:
        """Load a 3-D LUT into the LUT box (``None``: bypass); the panel follows at once."""
        self.lut_box.load(lut)
        self.show_patch(self._shown)

    def _panel_codes(
        self, RGB: ArrayLike, name: str = "RGB", through_video_lut: bool = True
    ) -> np.ndarray:
        V = quantise_code_values(as_code_values(RGB, name), self.bit_depth)
        return self.video_lut.apply(self.lut_box.apply(V)) if through_video_lut else V

    def linear_drive(self, RGB: ArrayLike, *, through_video_lut: bool = True) -> np.ndarray:
        """Return the effective linear channel drives for normalised code values.

        Parameters
        ----------
        RGB
            Normalised code values ``(..., 3)`` in [0, 1] (clipped), quantised to
            :attr:`bit_depth` here, then through the video LUT.
        through_video_lut
            ``False`` leaves the loaded curves out (the native display).

        Returns
        -------
        numpy.ndarray
            Linear drives ``(..., 3)`` in [0, 1] after toe, tone curve and crosstalk.
        """
        return self._drive(self._panel_codes(RGB, through_video_lut=through_video_lut))

    def _drive(self, V: np.ndarray) -> np.ndarray:
        p = self.preset
        if p.toe_code > 0.0:
            V = np.maximum(V - p.toe_code, 0.0) / (1.0 - p.toe_code)
        if p.tone_curve == "bt1886":
            b = self._bt1886_b
            d = ((V + b) / (1.0 + b)) ** self._gamma
        else:
            gain = 1.0 - self._offset
            d = np.maximum(gain * V + self._offset, 0.0) ** self._gamma
        if np.any(self._crosstalk):
            d = np.maximum(d * (1.0 - np.einsum("ij,...j->...i", self._crosstalk, d)), 0.0)
        return d

    def _abl_scale(self, load: np.ndarray) -> np.ndarray:
        p = self.preset
        if p.abl_full_load_reduction <= 0.0 or p.abl_knee_load >= 1.0:
            return np.ones_like(load)
        excess = np.clip((load - p.abl_knee_load) / (1.0 - p.abl_knee_load), 0.0, 1.0)
        return 1.0 - p.abl_full_load_reduction * excess

    def XYZ_cd_m2(
        self,
        RGB: ArrayLike,
        *,
        window_percent: float = 100.0,
        background: ArrayLike = (0.0, 0.0, 0.0),
        through_video_lut: bool = True,
    ) -> np.ndarray:
        """Return the noise-free steady-state absolute XYZ of a patch (the truth).

        Parameters
        ----------
        RGB
            Normalised code values ``(..., 3)`` in [0, 1]; values outside are clipped (with a
            :class:`CodeValueClippedWarning`); quantised to :attr:`bit_depth`, then through
            the loaded video LUT (see the class Notes).
        window_percent
            Patch area, percent of the screen; only matters with ABL.
        background
            Normalised code values ``(..., 3)`` around the patch (broadcasts with ``RGB``);
            only matters with ABL.
        through_video_lut
            ``False`` leaves the loaded curves out (the native display).

        Returns
        -------
        numpy.ndarray
            Absolute XYZ ``(..., 3)``, cd/m² (Y is the luminance), black leak included.

        Raises
        ------
        ValueError
            For non-finite values, a last axis not of length 3, or a bad ``window_percent``.

        Examples
        --------
        >>> display = SimulatedDisplay("woled")
        >>> display.XYZ_cd_m2([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]])[:, 1].round(4).tolist()
        [200.0005, 0.0005]
        >>> round(float(display.XYZ_cd_m2([1.0, 1.0, 1.0], window_percent=10.0)[1]), 1)
        250.0
        """
        area_fraction = check_window_percent(window_percent) / 100.0
        d = self._drive(self._panel_codes(RGB, through_video_lut=through_video_lut))
        d_background = self._drive(self._panel_codes(background, "background", through_video_lut))
        if self.preset.white_subpixel:
            w = d.min(axis=-1, keepdims=True)
            XYZ = (d - w) @ self._primaries_cd_m2.T + w * self._white_subpixel_XYZ_cd_m2
        else:
            XYZ = d @ self._primaries_cd_m2.T
        load = area_fraction * d.mean(axis=-1) + (1.0 - area_fraction) * d_background.mean(axis=-1)
        XYZ = XYZ * self._abl_scale(np.asarray(load))[..., np.newaxis]
        return XYZ + self._black_leak_XYZ_cd_m2

    def _steady_XYZ_cd_m2(self, shown: ShownPatch) -> np.ndarray:
        return self.XYZ_cd_m2(
            shown.RGB, window_percent=shown.window_percent, background=shown.background
        )

    # -- what the pattern generator does ---------------------------------------------------

    def show(
        self,
        RGB: ArrayLike,
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: ArrayLike = (0.0, 0.0, 0.0),
    ) -> None:
        """Show a patch, as a pattern generator would, and record the change time.

        Parameters
        ----------
        RGB
            Normalised code values ``(3,)`` in [0, 1] (clipped with a warning outside);
            sent as ``round(RGB * (2**bit_depth - 1))``, then quantised to the panel depth.
        bit_depth
            Bit depth of the generator's codes.
        window_percent
            Patch area, percent of the screen (100 = full field).
        background
            Normalised code values ``(3,)`` around the patch.

        Raises
        ------
        ValueError
            For non-finite or misshapen values, a bad bit depth or window.
        """
        check_bit_depth(bit_depth)
        window_percent = check_window_percent(window_percent)
        sent = quantise_code_values(as_code_values(RGB), bit_depth)
        sent_background = quantise_code_values(as_code_values(background, "background"), bit_depth)
        if sent.shape != (3,) or sent_background.shape != (3,):
            raise ValueError("show() takes one patch: RGB and background of shape (3,)")
        shown = ShownPatch(
            RGB=as_triple(sent),
            bit_depth=int(bit_depth),
            window_percent=window_percent,
            background=as_triple(sent_background),
        )
        self.show_patch(shown)

    def show_patch(self, shown: ShownPatch) -> None:
        """Show a :class:`ShownPatch` as is (used to restore an earlier state).

        Parameters
        ----------
        shown
            The patch, its values already in [0, 1].
        """
        now_s = self.clock.monotonic()
        target = self._steady_XYZ_cd_m2(shown)
        # Changes take effect in order, so the new segment starts from the last one.
        start_s = max(now_s + self.pipeline_delay_s, self._segment_starts_s[-1])
        XYZ_start = self._segments[-1].at(start_s)
        tau = self._time_constant_s(XYZ_start, target)
        self._segments.append(_Segment(start_s, XYZ_start, target, tau))
        self._segment_starts_s.append(start_s)
        if len(self._segments) > _MAX_HISTORY:
            del self._segments[: -_MAX_HISTORY // 2]
            del self._segment_starts_s[: -_MAX_HISTORY // 2]
        self._shown = shown
        self.change_time_s = now_s

    @property
    def current_RGB(self) -> np.ndarray:
        """Get the normalised code values last shown, ``(3,)`` in [0, 1]."""
        return np.array(self._shown.RGB)

    @property
    def current_patch(self) -> ShownPatch:
        """Get everything last shown (RGB, bit depth, window, background)."""
        return self._shown

    # -- the transient ---------------------------------------------------------------------

    def _time_constant_s(self, XYZ_start: np.ndarray, XYZ_target: np.ndarray) -> float:
        if XYZ_target[1] >= XYZ_start[1]:
            return self.rise_time_constant_s
        return self.fall_time_constant_s

    def _check_time(self, time_s: float) -> float:
        time_s = float(time_s)
        if not math.isfinite(time_s):
            raise ValueError(f"time must be finite, got {time_s}")
        if time_s < self._segment_starts_s[0]:
            raise ValueError(
                f"time {time_s} s is before the remembered history "
                f"(from {self._segment_starts_s[0]} s)"
            )
        return time_s

    def _segment_index(self, time_s: float) -> int:
        return bisect.bisect_right(self._segment_starts_s, time_s) - 1

    def emitted_XYZ_cd_m2(self, time_s: float | None = None) -> np.ndarray:
        """Return what the panel emits at a time: the old patch fading into the new one.

        Parameters
        ----------
        time_s
            Clock time, s; ``None`` is now. Times before construction (or before the last
            few thousand changes) are not remembered.

        Returns
        -------
        numpy.ndarray
            Absolute XYZ ``(3,)``, cd/m².

        Raises
        ------
        ValueError
            If ``time_s`` is not finite or too far in the past.
        """
        time_s = self._check_time(self.clock.monotonic() if time_s is None else time_s)
        return self._segments[self._segment_index(time_s)].at(time_s)

    def mean_emitted_XYZ_cd_m2(self, start_s: float, end_s: float) -> np.ndarray:
        """Return the exact time average of the emitted XYZ over ``[start_s, end_s]``.

        Parameters
        ----------
        start_s, end_s
            Clock times, s, with ``end_s >= start_s``.

        Returns
        -------
        numpy.ndarray
            Mean absolute XYZ ``(3,)``, cd/m² (the emission at ``start_s`` if they are equal).
        """
        start_s = self._check_time(start_s)
        end_s = float(end_s)
        if not (math.isfinite(end_s) and end_s >= start_s):
            raise ValueError(f"end_s must be finite and >= start_s, got {end_s}")
        first = self._segment_index(start_s)
        if end_s == start_s:
            return self._segments[first].at(start_s)
        last = self._segment_index(end_s)
        total = np.zeros(3)
        for index in range(first, last + 1):
            segment = self._segments[index]
            begin = max(start_s, segment.start_s)
            end = end_s if index == last else min(end_s, self._segment_starts_s[index + 1])
            if end > begin:
                total = total + segment.integral(begin, end)
        return total / (end_s - start_s)

    def settle_time_s(self, tolerance_fraction: float = 0.001) -> float:
        """Return the time after :meth:`show` until any change is within a fraction of its end.

        Parameters
        ----------
        tolerance_fraction
            Remaining fraction of the step, in (0, 1).

        Returns
        -------
        float
            ``pipeline_delay_s + max(rise, fall) * ln(1 / tolerance_fraction)``, s.
        """
        if not 0.0 < tolerance_fraction < 1.0:
            raise ValueError(f"tolerance_fraction must be in (0, 1), got {tolerance_fraction}")
        tau = max(self.rise_time_constant_s, self.fall_time_constant_s)
        return self.pipeline_delay_s + tau * math.log(1.0 / tolerance_fraction)
