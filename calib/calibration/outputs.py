"""What a calibration writes: the curves as the profile's ``vcgt`` and as ``PROFILE.cal``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from calib.calibration.curves import white_direction

if TYPE_CHECKING:
    from calib.calibration.run import CalibrationResult
    from profiles.icc.profile import ICCProfile

__all__ = ["cal_keywords", "with_calibration"]

#: ``TARGET_GAMMA`` for the named tone curves, as ``dispcal`` writes them.
_GAMMA_NAMES = {"srgb": "sRGB", "lstar": "L_STAR", "bt1886": "2.4"}


def cal_keywords(calibration: CalibrationResult) -> dict[str, str]:
    """Return the ``.cal`` target keywords (``dispcal``'s) for this calibration."""
    from profiles.argyll.cal import cal_target_keywords

    resolved = calibration.resolved
    tone = resolved.target.tone
    gamma: float | str | None = _GAMMA_NAMES.get(tone.kind)
    if tone.kind in ("gamma", "advertised"):
        gamma = tone.value
    keywords = cal_target_keywords(
        white_XYZ=white_direction(resolved.white_xy) * 100.0,
        gamma=gamma,
        black_output_offset=resolved.target.black_output,
        tv_output_encoding=False,
    )
    keywords["TRISTIM_TARGET"] = resolved.target.describe()
    keywords["TARGET_LUMINANCE_CDM2"] = f"{resolved.white_cd_m2:.3f}"
    return keywords


def with_calibration(profile: ICCProfile, calibration: CalibrationResult, output: Path) -> Path:
    """Put the curves into ``profile`` as ``vcgt``; write them beside ``output`` as ``.cal``.

    Returns the ``.cal`` path.
    """
    from profiles.argyll.cal import write_cal
    from profiles.icc.vcgt import VideoCardGamma

    curves = np.asarray(calibration.curves, dtype=np.float64)
    profile.tags["vcgt"] = VideoCardGamma(curves)
    cal = output.with_suffix(".cal")
    write_cal(cal, curves, extra_keywords=cal_keywords(calibration))
    return cal
