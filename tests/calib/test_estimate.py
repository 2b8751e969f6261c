"""The adaptive run's announced measuring time (calib/estimate.py)."""

from __future__ import annotations

import re

import numpy as np

from calib.adaptive import start_set
from calib.estimate import adaptive_estimate
from calib.records import Timing

TIMING = Timing(settle_time_s=0.5, reading_time_s=0.5)


def announced_patches(line: str) -> int:
    return int(re.search(r"verification \((\d+) patches\)", line).group(1))


def test_the_start_set_and_verification_are_counted() -> None:
    line = adaptive_estimate(start_set(0), 8, 60, TIMING)
    assert announced_patches(line) == len(start_set(0)) + 8
    assert f"about {(len(start_set(0)) + 8) * 1.0:.0f} s for the start set" in line


def test_settled_latency_readings_stand_in_for_start_patches_once_each() -> None:
    start = start_set(0)
    white, grey = (1.0, 1.0, 1.0), (0.5, 0.5, 0.5)
    white_in_start = int(np.all(start == 1.0, axis=1).sum())
    grey_in_start = int(np.all(start == 0.5, axis=1).sum())
    assert white_in_start >= 1 and grey_in_start >= 1
    # more settled readings of a patch than the start set holds take only what it holds
    settled = [white] * (white_in_start + 2) + [grey]
    line = adaptive_estimate(start, 8, 60, TIMING, settled=settled)
    assert announced_patches(line) == len(start) - white_in_start - 1 + 8


def test_a_settled_reading_of_another_patch_changes_nothing() -> None:
    line = adaptive_estimate(start_set(0), 8, 60, TIMING, settled=[(0.3, 0.3, 0.3)])
    assert announced_patches(line) == len(start_set(0)) + 8


def test_no_reading_time_no_line() -> None:
    assert adaptive_estimate(start_set(0), 8, 60, Timing()) is None
