"""A 3-D LUT applied in software, for showing patches as a LUT box would show them.

:class:`SoftwareLUT3D` wraps a pattern generator: each patch's nominal code values are
quantised to the depth asked (as a frame buffer holds them), looked up in the
:class:`profiles.lut3d.LUT3D` (tetrahedral, in float, as DaVinci Resolve and most LUT
boxes interpolate), clipped to [0, 1] and sent quantised to the link's depth (10-bit for
Resolve and PGenerator, :func:`drivers.generators.calibrated.max_bit_depth`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from drivers.base import Closing, PatternGenerator
from drivers.generators.calibrated import _check_bits, max_bit_depth
from drivers.generators.registry import GeneratorOptionError
from profiles.lut3d import LUT3D

__all__ = ["SoftwareLUT3D", "lut3d_code_values"]


def lut3d_code_values(
    lut: LUT3D, RGB: Sequence[float], bit_depth: int, link_bits: int
) -> tuple[float, float, float]:
    """Return what is sent for nominal ``RGB``: quantised, through ``lut``, at ``link_bits``.

    >>> from profiles.lut3d import identity_table
    >>> sent = lut3d_code_values(LUT3D(identity_table(2) * 0.5), (0.5, 1.0, 0.0), 8, 10)
    >>> [round(v * 1023, 6) for v in sent]  # 128/255 halved is 256.75 of 1023
    [257.0, 512.0, 0.0]
    """
    values = np.asarray([float(v) for v in RGB], dtype=np.float64)
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise GeneratorOptionError(f"RGB must be 3 finite values, got {tuple(RGB)!r}")
    _check_bits(bit_depth, "bit depth")
    _check_bits(link_bits, "link bit depth")
    top = float(2**bit_depth - 1)
    nominal = np.round(np.clip(values, 0.0, 1.0) * top) / top
    looked_up = np.clip(lut.apply(nominal, method="tetrahedral"), 0.0, 1.0)
    link_top = float(2**link_bits - 1)
    sent = np.round(looked_up * link_top) / link_top
    return (float(sent[0]), float(sent[1]), float(sent[2]))


class SoftwareLUT3D(Closing):
    """Show every patch (and its background) through a 3-D LUT.

    Meets :class:`drivers.base.PatternGenerator`.

    Parameters
    ----------
    generator
        The generator to show through (closed by :meth:`close`).
    lut
        The 3-D LUT (its domain's scale is the code values' 0..1).
    link_bits
        Depth of the code values sent, 1..16; ``None`` is :func:`max_bit_depth` of
        ``generator``.

    Examples
    --------
    >>> from drivers.sim import make_simulation
    >>> from profiles.lut3d import identity_table
    >>> display, _, inner = make_simulation("ips", bit_depth=10)
    >>> generator = SoftwareLUT3D(inner, LUT3D(identity_table(5) * 0.5), link_bits=10)
    >>> generator.show((1.0, 1.0, 1.0))
    >>> [round(v * 1023) for v in display.current_patch.RGB]
    [512, 512, 512]
    """

    def __init__(
        self, generator: PatternGenerator, lut: LUT3D, *, link_bits: int | None = None
    ) -> None:
        bits = max_bit_depth(generator) if link_bits is None else link_bits
        _check_bits(bits, "link bit depth")
        self.link_bits = int(bits)
        self.generator = generator
        self.lut = lut

    def __repr__(self) -> str:
        return f"SoftwareLUT3D({self.generator!r}, {self.lut.size}³, link_bits={self.link_bits})"

    @property
    def identity(self) -> str:
        """Get the wrapped generator's identity, with how the LUT is applied."""
        inner = getattr(self.generator, "identity", None) or repr(self.generator)
        return f"{inner}, {self.lut.size}³ 3-D LUT in software ({self.link_bits}-bit link)"

    def code_values(self, RGB: Sequence[float], bit_depth: int = 8) -> tuple[float, ...]:
        """Return the normalised values sent for nominal ``RGB`` at ``bit_depth``."""
        return lut3d_code_values(self.lut, RGB, bit_depth, self.link_bits)

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Show ``RGB`` through the LUT (see the class description)."""
        self.generator.show(
            self.code_values(RGB, bit_depth),
            bit_depth=self.link_bits,
            window_percent=window_percent,
            background=self.code_values(background, bit_depth),
        )

    def close(self) -> None:
        """Close the wrapped generator."""
        self.generator.close()

    def __getattr__(self, name: str) -> Any:
        # What the wrapped generator offers besides the contract (shown counts, address).
        if name.startswith("_") or name in ("generator", "lut"):
            raise AttributeError(name)
        return getattr(self.generator, name)
