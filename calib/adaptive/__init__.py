"""Adaptive measurement: as many patches as the display needs (``--accuracy``, ``--time-budget``).

``spec`` (what a run aims for, its start set and result), ``algorithm`` (the rounds),
``choose`` (where new patches go), ``check`` (re-reading suspect readings) and ``recorder``
(journal, resume and re-reads on real devices).
"""

from calib.adaptive.algorithm import LUT_MIN_PATCHES, MATRIX_MODELS, measure_adaptively
from calib.adaptive.check import ReadingCheck
from calib.adaptive.recorder import SUSPECT_SUFFIX, AdaptiveRecorder, replay_adaptive, run_adaptive
from calib.adaptive.spec import (
    AdaptiveResult,
    AdaptiveSpec,
    AdaptiveStep,
    MeasureFunction,
    start_set,
)

__all__ = [
    "LUT_MIN_PATCHES",
    "MATRIX_MODELS",
    "SUSPECT_SUFFIX",
    "AdaptiveRecorder",
    "AdaptiveResult",
    "AdaptiveSpec",
    "AdaptiveStep",
    "MeasureFunction",
    "ReadingCheck",
    "measure_adaptively",
    "replay_adaptive",
    "run_adaptive",
    "start_set",
]
