"""Calibration curves applied in software, for generators with no video LUT of their own.

A Resolve client, a PGenerator or a person showing patches by hand show the code values
sent as they are. :class:`SoftwareVideoLUT` sends the curves applied to the nominal values
instead, at the link's bit depth (10-bit where the generator takes it,
:func:`max_bit_depth`), as the video LUT of a graphics card would feed the panel.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from drivers.base import PatternGenerator
from drivers.curves import apply_curves, check_curves
from drivers.generators.registry import GeneratorOptionError

__all__ = ["SoftwareVideoLUT", "max_bit_depth"]

#: ``module.Class`` of a generator -> the deepest code values it takes exactly, bits.
_LINK_BITS: dict[str, int] = {
    # The Resolve XML carries its bits; DisplayCAL's "CM" variant and dogegen use 10.
    "drivers.generators.resolve.generator.ResolvePatternGenerator": 10,
    # RGB=RECTANGLE10bit.
    "drivers.generators.pgenerator.client.PGeneratorPatternGenerator": 10,
    # A person keys code values into a player or hardware generator: 8-bit.
    "drivers.generators.manual.ManualPatternGenerator": 8,
    "drivers.sim.generator.SimulatedPatternGenerator": 16,
}


def max_bit_depth(generator: PatternGenerator) -> int:
    """Return the deepest code values ``generator`` shows exactly, bits.

    10 for Resolve and PGenerator (a Resolve generator told ``bits`` sends those), the
    screen's depth for the patch window, 16 for the simulator, 8 for a person and for
    generators this does not know. Wrappers (``PatchLayout``, :class:`SoftwareVideoLUT`)
    answer for what they wrap.
    """
    inner = getattr(generator, "generator", None)
    if inner is not None and type(generator).__name__ in ("PatchLayout", "SoftwareVideoLUT"):
        return max_bit_depth(inner)
    bits = getattr(generator, "bits", None)  # a Resolve generator with fixed bits
    if isinstance(bits, int) and not isinstance(bits, bool):
        return bits
    bits = getattr(generator, "bits_per_channel", None)  # the patch window
    if isinstance(bits, int) and not isinstance(bits, bool):
        return bits
    for cls in type(generator).__mro__:
        found = _LINK_BITS.get(f"{cls.__module__}.{cls.__qualname__}")
        if found is not None:
            return found
    return 8


def _check_bits(bits: object, what: str) -> None:
    if isinstance(bits, bool) or not isinstance(bits, int) or not 1 <= bits <= 16:
        raise GeneratorOptionError(f"{what} must be an integer in 1..16, got {bits!r}")


class SoftwareVideoLUT:
    """Apply calibration curves to every patch before a generator shows it.

    Meets :class:`drivers.base.PatternGenerator` and :class:`drivers.base.VideoLUTLoader`.
    With curves loaded, :meth:`show` quantises the nominal code values to the bit depth
    asked (as a frame buffer holds them), applies the curves (linear interpolation, in
    float) to the patch and to the background, and sends the result at ``link_bits``.
    With none (the start, or after ``load_video_lut(None)``) it forwards unchanged.

    Parameters
    ----------
    generator
        The generator to show through (closed by :meth:`close`).
    link_bits
        Depth of the code values sent with curves loaded, 1..16; ``None`` is
        :func:`max_bit_depth` of ``generator``.

    Attributes
    ----------
    generator
        The generator wrapped.
    link_bits
        Depth of the code values sent with curves loaded.
    curves
        The curves loaded, ``(N, 3)``, or ``None``.

    Examples
    --------
    >>> from drivers.sim import make_simulation
    >>> display, _, inner = make_simulation("ips", bit_depth=10)
    >>> generator = SoftwareVideoLUT(inner, link_bits=10)
    >>> generator.load_video_lut(np.array([[0.0, 0.0, 0.0], [0.5, 1.0, 1.0]]))
    >>> generator.show((1.0, 1.0, 1.0))
    >>> [round(v * 1023) for v in display.current_patch.RGB]
    [512, 1023, 1023]
    """

    def __init__(self, generator: PatternGenerator, *, link_bits: int | None = None) -> None:
        bits = max_bit_depth(generator) if link_bits is None else link_bits
        _check_bits(bits, "link bit depth")
        self.generator = generator
        self.link_bits = int(bits)
        self.curves: NDArray[np.float64] | None = None

    def __repr__(self) -> str:
        return f"SoftwareVideoLUT({self.generator!r}, link_bits={self.link_bits})"

    def __enter__(self) -> SoftwareVideoLUT:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def identity(self) -> str:
        """Get the wrapped generator's identity, with how the curves are applied."""
        inner = getattr(self.generator, "identity", None) or repr(self.generator)
        return f"{inner}, curves in software ({self.link_bits}-bit link)"

    @property
    def video_lut_description(self) -> str:
        """Get how the curves are applied: ``software, 10-bit link``."""
        return f"software, {self.link_bits}-bit link"

    def load_video_lut(self, curves: ArrayLike | None) -> None:
        """Apply ``curves`` ``(N, 3)`` to the patches from now on; ``None``: none.

        Raises
        ------
        drivers.curves.CurvesError
            For curves that are not (N, 3), on [0, 1] and non-decreasing.
        """
        self.curves = None if curves is None else check_curves(curves)

    def code_values(self, RGB: Sequence[float], bit_depth: int = 8) -> tuple[float, ...]:
        """Return the normalised values sent for nominal ``RGB`` at ``bit_depth``.

        The nominal values are quantised to ``bit_depth``, then through the curves
        (unquantised: the generator rounds them to ``link_bits``).
        """
        values = np.asarray([float(v) for v in RGB], dtype=np.float64)
        if values.shape != (3,) or not np.all(np.isfinite(values)):
            raise GeneratorOptionError(f"RGB must be 3 finite values, got {tuple(RGB)!r}")
        if self.curves is None:
            return tuple(float(v) for v in values)
        _check_bits(bit_depth, "bit depth")
        top = float(2**bit_depth - 1)
        nominal = np.round(np.clip(values, 0.0, 1.0) * top) / top
        return tuple(float(v) for v in apply_curves(self.curves, nominal))

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Show ``RGB`` through the curves (see the class description)."""
        if self.curves is None:
            self.generator.show(
                RGB, bit_depth=bit_depth, window_percent=window_percent, background=background
            )
            return
        self.generator.show(
            self.code_values(RGB, bit_depth),
            bit_depth=self.link_bits,
            window_percent=window_percent,
            background=self.code_values(background, bit_depth),
        )

    def close(self) -> None:
        """Forget the curves and close the wrapped generator."""
        self.curves = None
        self.generator.close()

    def __getattr__(self, name: str) -> Any:
        # What the wrapped generator offers besides the contract (shown counts, address).
        if name.startswith("_") or name == "generator":
            raise AttributeError(name)
        return getattr(self.generator, name)
