"""The screen of ``select_model(screen=True)``: candidates ruled out before all their folds.

A candidate whose self-fit errors, or held-out errors on the folds done so far, are
already measurably worse than the best candidate's held-out errors on the same patches
could not be chosen (:func:`calib.verify.select_model`), so its remaining folds are not
fitted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "SCREEN_FLOOR_DE",
    "SCREEN_MIN_PATCHES",
    "SCREEN_STANDARD_ERRORS",
    "RuledOut",
    "measurably_worse",
]

#: ``select_model(screen=True)`` rules a candidate out without cross-validating it when
#: its self-fit errors (on the patches cross-validation scores) already exceed the best
#: held-out errors so far by more than this many standard errors of the paired per-patch
#: difference, and between its folds when its held-out errors on the folds done so far
#: exceed the best's on the same patches by as much ...
SCREEN_STANDARD_ERRORS = 3.0
#: ... and by more than this much ΔE2000. Its held-out errors on every patch would be
#: larger (held-out means exceed self-fit means on the 34 charts of
#: ``bench/unseen_displays.py`` and ``bench/profile_time.py`` but for 0.017 at most), so
#: it could not be chosen. On the 18 of those charts with 50 or more scored patches, 76
#: of 144 candidates are ruled out by their self-fit and 6 more after 1-3 of their 5
#: folds (18 fold fits not made); with the folds of seeds 0 to 6 every choice,
#: reason and held-out error of the 34 charts is the same as without the screen.
SCREEN_FLOOR_DE = 0.02
#: ... on at least this many patches: fewer cannot tell a standard error. With the first
#: fold's 3 or 8 patches of ``woled2``'s 24- and 50-patch charts (seeds 2 and 1) the
#: folds of ``lut-para`` stopped at +0.27 ± 0.008 and +0.13 ± 0.033, where on every
#: patch it was the choice (the best, and not measurably worse). So a chart with fewer
#: scored patches is not screened at all, and a candidate's folds stop no sooner than
#: when this many of its patches are held out.
SCREEN_MIN_PATCHES = 50


@dataclass(frozen=True)
class RuledOut:
    """A candidate ruled out before all its folds: by its self-fit, or after some folds."""

    #: Its mean ΔE2000 on ``patches`` patches: its self-fit errors (``folds`` 0) or its
    #: held-out errors on the ``folds`` folds it was cross-validated on.
    mean: float
    #: The mean and standard error of those errors less ``against``'s held-out errors,
    #: patch by patch, ΔE2000.
    excess: float
    standard_error: float
    #: The candidate with the lowest held-out mean when it was ruled out.
    against: str
    folds: int = 0
    patches: int = 0

    def to_json(self) -> dict[str, float | int | str]:
        """Return the figures rounded as the report rounds them, and ``against``."""
        return {
            "mean": round(self.mean, 4),
            "excess": round(self.excess, 4),
            "standard_error": round(self.standard_error, 4),
            "against": self.against,
            "folds": self.folds,
            "patches": self.patches,
        }


def measurably_worse(
    own: NDArray[np.float64], best: NDArray[np.float64], best_name: str, folds: int
) -> RuledOut | None:
    """Return a :class:`RuledOut` if ``own`` errors are measurably worse than ``best``'s.

    Patch by patch on the same patches: the mean excess above both
    :data:`SCREEN_STANDARD_ERRORS` standard errors and :data:`SCREEN_FLOOR_DE`, on at least
    :data:`SCREEN_MIN_PATCHES` patches. ``folds`` says what ``own`` is: 0 the self-fit
    errors, k the held-out errors of k folds.
    """
    excess = own - best
    finite = np.isfinite(excess)
    if np.sum(finite) < SCREEN_MIN_PATCHES:
        return None
    excess = excess[finite]
    mean = float(excess.mean())
    se = float(excess.std(ddof=1) / np.sqrt(len(excess)))
    if mean <= max(SCREEN_STANDARD_ERRORS * se, SCREEN_FLOOR_DE):
        return None
    return RuledOut(float(np.mean(own[finite])), mean, se, best_name, folds, int(finite.sum()))
