"""The simulated display's video LUT: per-channel curves between the code values and the panel.

As a GPU gamma table feeds a panel: the quantised input code value indexes the curves
(linearly interpolated between entries), and the result is quantised to the LUT's output
depth before the panel's physics.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from drivers.curves import apply_curves, check_curves
from drivers.sim.patch import check_bit_depth, quantise_code_values

__all__ = ["VideoLUTStage"]


class VideoLUTStage:
    """Curves applied to quantised code values, output quantised to ``bits``.

    Parameters
    ----------
    bits
        Output depth of the LUT, 1..16 (16 as a GPU gamma ramp).

    Attributes
    ----------
    bits
        Output depth.
    curves
        The curves loaded, ``(N, 3)``, or ``None`` (identity: code values pass untouched).

    Examples
    --------
    >>> stage = VideoLUTStage(bits=8)
    >>> stage.load([[0.0, 0.0, 0.0], [0.5, 1.0, 1.0]])
    >>> (stage.apply([[1.0, 1.0, 1.0]]) * 255).round(3).tolist()
    [[128.0, 255.0, 255.0]]
    """

    def __init__(self, bits: int = 16) -> None:
        check_bit_depth(bits)
        self.bits = int(bits)
        self.curves: NDArray[np.float64] | None = None

    def __repr__(self) -> str:
        state = "identity" if self.curves is None else f"{len(self.curves)} entries"
        return f"VideoLUTStage({state}, {self.bits}-bit)"

    def load(self, curves: ArrayLike | None) -> None:
        """Load curves ``(N, 3)`` (checked, copied); ``None`` goes back to the identity.

        Raises
        ------
        drivers.curves.CurvesError
            For curves that are not (N, 3), on [0, 1] and non-decreasing.
        """
        self.curves = None if curves is None else check_curves(curves, "video LUT curves")

    def apply(self, V: ArrayLike) -> NDArray[np.float64]:
        """Return what reaches the panel for quantised normalised code values ``(..., 3)``."""
        values = np.asarray(V, dtype=np.float64)
        if self.curves is None:
            return values
        return quantise_code_values(apply_curves(self.curves, values), self.bits)
