"""Calibration curves in effect while measuring, whatever shows the patches.

:func:`load_curves` puts curves into the generator's own video LUT where it has one (the
simulator's LUT stage, the patch window's X11 gamma ramps, through a ``PatchLayout``), and
otherwise applies them in software (:class:`drivers.generators.calibrated.SoftwareVideoLUT`,
for Resolve, PGenerator and manual). :func:`describe` says which.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from calib.errors import CalibError
from drivers.base import PatternGenerator, VideoLUTLoader

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

__all__ = ["describe", "load_curves", "read_curves"]


def load_curves(
    generator: PatternGenerator, curves: NDArray[np.float64] | None, *, link_bits: int
) -> PatternGenerator:
    """Return a generator that shows patches through ``curves``.

    Call it again on the generator it returned to replace the curves (a refinement pass):
    no wrapper is stacked on another. Closing the returned generator closes ``generator``
    and restores what its video LUT held before.

    Parameters
    ----------
    generator
        What shows the patches.
    curves
        ``(N, 3)`` on [0, 1] at N evenly spaced inputs, non-decreasing; ``None`` is the
        identity.
    link_bits
        Depth of the code values sent when the curves are applied in software (use
        :func:`drivers.generators.calibrated.max_bit_depth`).

    Returns
    -------
    PatternGenerator
        ``generator`` itself when it has a video LUT (or already applies curves in
        software); else a :class:`~drivers.generators.calibrated.SoftwareVideoLUT` around
        it. A ``PatchLayout`` stays outermost, so the background goes through the curves.

    Raises
    ------
    drivers.curves.CurvesError
        For curves that are not (N, 3), finite, on [0, 1] and non-decreasing.

    Examples
    --------
    >>> import numpy as np
    >>> from drivers.sim import make_simulation
    >>> display, _, generator = make_simulation("ips")
    >>> halve_red = np.array([[0.0, 0.0, 0.0], [0.5, 1.0, 1.0]])
    >>> load_curves(generator, halve_red, link_bits=16) is generator
    True
    >>> describe(generator)
    'simulator video LUT (16-bit)'
    """
    from drivers.generators.calibrated import SoftwareVideoLUT
    from drivers.generators.registry import PatchLayout

    if isinstance(generator, PatchLayout):
        generator.generator = load_curves(generator.generator, curves, link_bits=link_bits)
        return generator
    if isinstance(generator, SoftwareVideoLUT | VideoLUTLoader):
        generator.load_video_lut(curves)
        return generator
    wrapped = SoftwareVideoLUT(generator, link_bits=link_bits)
    wrapped.load_video_lut(curves)
    return wrapped


def describe(generator: PatternGenerator) -> str:
    """Say how ``generator`` applies curves.

    ``"simulator video LUT (16-bit)"``, ``"X11 gamma ramps of output X on :0"``,
    ``"software, 10-bit link"``, or ``"none (code values shown as given)"``.
    """
    text = getattr(generator, "video_lut_description", None)
    if isinstance(text, str) and text != "none":
        return text
    return "none (code values shown as given)"


def read_curves(path: str | os.PathLike[str]) -> NDArray[np.float64]:
    """Return the calibration curves of an ICC profile (its ``vcgt``) or a ``.cal``.

    An ICC profile is told by its ``acsp`` signature, anything else is read as an
    ArgyllCMS ``.cal``; ``.cal`` curves are resampled to evenly spaced inputs.

    Returns
    -------
    numpy.ndarray
        ``(N, 3)`` on [0, 1], non-decreasing.

    Raises
    ------
    CalibError
        For a missing file, or a profile without a ``vcgt``.
    profiles.errors.FileFormatError, drivers.curves.CurvesError
        For a malformed file or curves (wrong count, falling, outside [0, 1]); the
        message names the file.
    """
    from drivers.curves import check_curves

    file = Path(path)
    try:
        with file.open("rb") as stream:
            head = stream.read(40)
    except FileNotFoundError:
        raise CalibError(f"{file}: no such file") from None
    except IsADirectoryError:
        raise CalibError(f"{file}: is a directory, not a profile or .cal") from None
    if head[36:40] == b"acsp":
        from profiles.icc.profile import read_profile

        curves = read_profile(file).vcgt
        if curves is None:
            raise CalibError(f"{file}: the profile has no calibration curves (no vcgt tag)")
    else:
        from profiles.argyll import read_cal

        curves = read_cal(file, require_monotone=True).resampled()
    return check_curves(curves, str(file))
