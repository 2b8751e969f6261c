"""The simulated display's LUT box: a 3-D LUT between the input code values and the video LUT.

As a LUT box in the video path: the quantised input code value is looked up in the
:class:`profiles.lut3d.LUT3D` (tetrahedral, in float), clipped to [0, 1] and quantised to
the box's output depth (12-bit by default, as LUT boxes feed a 12-bit link), then goes on
to the video LUT and the panel.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from drivers.sim.patch import check_bit_depth, quantise_code_values
from profiles.lut3d import LUT3D

__all__ = ["DEFAULT_LUT_BOX_BITS", "LUTBoxStage"]

#: Output depth of the simulated LUT box, bits.
DEFAULT_LUT_BOX_BITS = 12


class LUTBoxStage:
    """A 3-D LUT applied to quantised code values, output quantised to ``bits``.

    Parameters
    ----------
    bits
        Output depth of the box, 1..16.

    Attributes
    ----------
    bits
        Output depth.
    lut
        The :class:`LUT3D` loaded, or ``None`` (code values pass untouched).

    Examples
    --------
    >>> from profiles.lut3d import identity_table
    >>> stage = LUTBoxStage(bits=8)
    >>> stage.load(LUT3D(identity_table(3) * 0.5))
    >>> (stage.apply([[1.0, 0.5, 0.0]]) * 255).round(3).tolist()
    [[128.0, 64.0, 0.0]]
    """

    def __init__(self, bits: int = DEFAULT_LUT_BOX_BITS) -> None:
        check_bit_depth(bits)
        self.bits = int(bits)
        self.lut: LUT3D | None = None

    def __repr__(self) -> str:
        state = "bypass" if self.lut is None else f"{self.lut.size}³"
        return f"LUTBoxStage({state}, {self.bits}-bit)"

    def load(self, lut: LUT3D | None) -> None:
        """Load ``lut`` (``None``: bypass); anything but a :class:`LUT3D` is a ``TypeError``."""
        if lut is not None and not isinstance(lut, LUT3D):
            raise TypeError(f"a LUT box takes a LUT3D or None, not {type(lut).__name__}")
        self.lut = lut

    def apply(self, V: ArrayLike) -> NDArray[np.float64]:
        """Return what leaves the box for quantised normalised code values ``(..., 3)``."""
        values = np.asarray(V, dtype=np.float64)
        if self.lut is None:
            return values
        looked_up = np.clip(self.lut.apply(values, method="tetrahedral"), 0.0, 1.0)
        return quantise_code_values(looked_up, self.bits)
