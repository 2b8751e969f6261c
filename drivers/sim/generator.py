"""A simulated pattern generator that sets what the simulated display shows."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from drivers.base import Closing, DriverError
from drivers.sim.display import SimulatedDisplay
from drivers.sim.patch import ShownPatch

__all__ = ["SimulatedPatternGenerator"]


class SimulatedPatternGenerator(Closing):
    """Show patches on a :class:`SimulatedDisplay`; meets :class:`drivers.base.PatternGenerator`.

    Also a :class:`drivers.base.VideoLUTLoader`: :meth:`load_video_lut` loads the display's
    video LUT, and :meth:`close` restores the curves it had before the first load.

    Parameters
    ----------
    display
        The display it drives.

    Attributes
    ----------
    display
        The display driven.
    show_count
        Patches shown so far.
    """

    def __init__(self, display: SimulatedDisplay) -> None:
        self.display = display
        self.show_count = 0
        self._before: ShownPatch | None = None
        self._curves_before: tuple[NDArray[np.float64] | None] | None = None
        self._closed = False

    def __repr__(self) -> str:
        return f"SimulatedPatternGenerator({self.display!r})"

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Show a patch.

        Parameters
        ----------
        RGB
            Normalised code values ``(3,)`` in [0, 1]; sent as
            ``round(RGB * (2**bit_depth - 1))``.
        bit_depth
            Bits per channel of the codes sent.
        window_percent
            Patch area, percent of the screen (100 = full field).
        background
            Normalised code values ``(3,)`` around the patch.

        Raises
        ------
        ValueError
            For non-finite or misshapen values, a bad bit depth or window.
        DriverError
            If the generator was closed.
        """
        if self._closed:
            raise DriverError("simulated pattern generator is closed")
        before = self.display.current_patch
        self.display.show(
            RGB, bit_depth=bit_depth, window_percent=window_percent, background=background
        )
        if self._before is None:
            self._before = before
        self.show_count += 1

    @property
    def video_lut_bits(self) -> int:
        """Get the output depth of the display's video LUT."""
        return self.display.video_lut.bits

    @property
    def video_lut_description(self) -> str:
        """Get ``simulator video LUT (16-bit)``."""
        return f"simulator video LUT ({self.display.video_lut.bits}-bit)"

    def load_video_lut(self, curves: ArrayLike | None) -> None:
        """Load curves ``(N, 3)`` into the display's video LUT; ``None`` is the identity.

        Raises
        ------
        drivers.curves.CurvesError
            For curves that are not (N, 3), on [0, 1] and non-decreasing.
        DriverError
            If the generator was closed.
        """
        if self._closed:
            raise DriverError("simulated pattern generator is closed")
        before = self.display.video_lut.curves
        self.display.load_video_lut(curves)
        if self._curves_before is None:
            self._curves_before = (before,)

    def close(self) -> None:
        """Stop showing patches; restore what the display showed and its curves before."""
        if self._closed:
            return
        self._closed = True
        if self._curves_before is not None:
            self.display.load_video_lut(self._curves_before[0])
        if self._before is not None:
            self.display.show_patch(self._before)
