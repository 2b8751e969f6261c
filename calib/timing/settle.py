"""How long to wait after each patch change: a settle model fitted to the measured response.

A display settles after a patch change roughly as an exponential: nothing for the update
delay *d*, then the light relaxes toward its new level with a time constant *τ* (one for
getting brighter, one for getting darker). What is left of a jump ΔY after waiting *t* is
ΔY·exp(−(t − d)/τ), so the wait that leaves at most ``tolerance`` of the new level Y is

    t = d + τ · ln(ΔY / (tolerance · Y))

(zero extra wait when the jump is already that small). A jump from white to black needs
several times the wait of a step between two greys; ordering the patches so that big jumps
are rare (:func:`calib.timing.order.order_for_settling`) then saves most of the waiting.

:func:`fit_response` finds *d* and *τ* from the readings that
:func:`calib.timing.latency.measure_latency` takes while the light changes. A meter reading
is the mean over its own integration, so a reading of 0.2 s resolves a time constant of 20
ms only loosely; the fit keeps every (d, τ) the readings allow (χ² within 9 of its minimum,
about three standard deviations) and takes the largest of each, so the waits are upper
bounds, as the measured settle time is.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "LUMA_WEIGHTS",
    "LuminanceGuess",
    "SettleModel",
    "StepReadings",
    "fit_response",
    "linearised",
    "mean_step_response",
]

#: Rec. 709 luma weights on linearised code values: a display-independent luminance guess.
LUMA_WEIGHTS = np.array([0.2126, 0.7152, 0.0722])


def linearised(RGB: ArrayLike) -> NDArray[np.float64]:
    """Return code values as a typical display's linear drive, RGB^2.2 (clipped to [0, 1])."""
    return np.clip(np.asarray(RGB, dtype=np.float64), 0.0, 1.0) ** 2.2


def mean_step_response(
    start_s: ArrayLike, end_s: ArrayLike, delay_s: ArrayLike, tau_s: float
) -> NDArray[np.float64]:
    """Return the mean over each ``[start, end]`` of the unit exponential step response.

    The response is 0 before ``delay_s`` and 1 − exp(−(t − delay_s)/tau_s) after it (a step
    at ``delay_s`` when ``tau_s`` is 0). ``delay_s`` broadcasts against the spans (a column
    of delays gives one row per delay).

    Examples
    --------
    >>> mean_step_response([0.0, 1.0], [1.0, 2.0], 0.5, 0.0).tolist()
    [0.5, 1.0]
    """
    start_s = np.asarray(start_s, dtype=np.float64)
    end_s = np.asarray(end_s, dtype=np.float64)
    delay_s = np.asarray(delay_s, dtype=np.float64)
    start = np.maximum(start_s, delay_s)
    end = np.maximum(end_s, delay_s)
    span = np.maximum(end_s - start_s, 1e-12)
    if tau_s <= 0.0:
        return (end - start) / span
    integral = (end - start) - tau_s * (
        np.exp(-(start - delay_s) / tau_s) - np.exp(-(end - delay_s) / tau_s)
    )
    return integral / span


@dataclass(frozen=True)
class StepReadings:
    """The readings of one switch, as :func:`fit_response` takes them.

    Attributes
    ----------
    start_s, end_s
        Each reading's span, s after the patch was shown.
    Y_cd_m2
        Each reading's luminance, cd/m².
    from_Y_cd_m2, to_Y_cd_m2
        The stable levels before and after, cd/m².
    """

    start_s: NDArray[np.float64]
    end_s: NDArray[np.float64]
    Y_cd_m2: NDArray[np.float64]
    from_Y_cd_m2: float
    to_Y_cd_m2: float


def fit_response(
    steps: Sequence[StepReadings],
    sigma_cd_m2: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    *,
    max_tau_s: float,
    max_delay_s: float,
) -> tuple[float, float]:
    """Return the largest update delay and time constant the readings allow, s.

    Parameters
    ----------
    steps
        Switches in one direction (all rises, or all falls).
    sigma_cd_m2
        Reading noise at a luminance (vectorised), cd/m².
    max_tau_s, max_delay_s
        Search bounds (the measured settle time bounds both).

    Returns
    -------
    tuple of float
        ``(delay_s, tau_s)``: the largest of each over the fits whose χ² is within 9 of the
        best (the noise scaled up when the best fit is worse than the noise explains).
    """
    start = np.concatenate([s.start_s for s in steps])
    end = np.concatenate([s.end_s for s in steps])
    Y = np.concatenate([s.Y_cd_m2 for s in steps])
    old = np.concatenate([np.full(len(s.Y_cd_m2), s.from_Y_cd_m2) for s in steps])
    new = np.concatenate([np.full(len(s.Y_cd_m2), s.to_Y_cd_m2) for s in steps])
    sigma = np.maximum(sigma_cd_m2(Y), 1e-9)
    max_tau_s = max(float(max_tau_s), 1e-4)
    max_delay_s = max(float(max_delay_s), 0.0)
    taus = np.concatenate([[0.0], np.geomspace(1e-4, max_tau_s, 120)])

    def chi2_of(tau: float, delays: NDArray[np.float64]) -> NDArray[np.float64]:
        model = old + (new - old) * mean_step_response(start, end, delays[:, None], tau)
        return np.sum(((model - Y) / sigma) ** 2, axis=1)

    # A coarse grid of delays for each time constant, then a fine one around its best: the
    # readings allow a narrow valley of (delay, τ) (a later change with a faster response
    # reads alike), narrower than a long delay's coarse step (1/240 of it), which would
    # otherwise set the bounds.
    coarse = np.linspace(0.0, max_delay_s, 241)
    step_s = float(coarse[1] - coarse[0]) if max_delay_s > 0 else 0.0
    offsets = np.linspace(-step_s, step_s, 81)
    tau_of, delay_of, chi2_at = [], [], []
    for tau in taus:
        chi2 = chi2_of(tau, coarse)
        fine = np.clip(coarse[int(np.argmin(chi2))] + offsets, 0.0, max_delay_s)
        delays = np.concatenate([coarse, fine])
        chi2_at.append(np.concatenate([chi2, chi2_of(tau, fine)]))
        delay_of.append(delays)
        tau_of.append(np.full(len(delays), tau))
    chi2_all = np.concatenate(chi2_at)
    allowed = chi2_all <= _allowed_chi2(chi2_all, len(Y))
    return float(np.concatenate(delay_of)[allowed].max()), float(
        np.concatenate(tau_of)[allowed].max()
    )


def _allowed_chi2(chi2: NDArray[np.float64], readings: int) -> float:
    """The largest χ² allowed: 9 over the best (scaled up when the best fit is worse than
    the noise explains)."""
    best = float(chi2.min())
    scale = max(best / max(readings - 2, 1), 1.0)
    return best + 9.0 * scale


@dataclass(frozen=True)
class SettleModel:
    """The wait after a patch change, from the size of the jump.

    Attributes
    ----------
    update_delay_s
        Show to the light starting to change, s.
    rise_time_constant_s, fall_time_constant_s
        Exponential time constants getting brighter / darker, s.
    tolerance
        Settled means within this fraction of the new level.
    margin_s
        Added to every wait (a display's delay may vary by a frame), s.
    unknown_contrast
        Jump assumed when the levels are not known yet (white to 1/1000 of it).
    """

    update_delay_s: float
    rise_time_constant_s: float
    fall_time_constant_s: float
    tolerance: float = 0.002
    margin_s: float = 0.02
    unknown_contrast: float = 1000.0

    def wait_s(self, from_Y_cd_m2: float | None, to_Y_cd_m2: float | None) -> float:
        """Return the wait for a change between two luminances, s.

        ``None`` for either level (not known yet) waits as for the worst jump: from
        ``unknown_contrast`` times the new level down to it, with the slower constant.
        """
        if from_Y_cd_m2 is None or to_Y_cd_m2 is None:
            tau = max(self.rise_time_constant_s, self.fall_time_constant_s)
            ratio = self.unknown_contrast / self.tolerance
        else:
            rising = to_Y_cd_m2 >= from_Y_cd_m2
            tau = self.rise_time_constant_s if rising else self.fall_time_constant_s
            level = max(abs(to_Y_cd_m2), 1e-6)
            ratio = abs(to_Y_cd_m2 - from_Y_cd_m2) / (self.tolerance * level)
        return self.update_delay_s + tau * math.log(max(ratio, 1.0)) + self.margin_s

    def wait_for_step_s(self, step: tuple[float, float, bool] | None) -> float:
        """Return the wait for a ``(jump, level, rising)`` step (:meth:`LuminanceGuess.step`),
        or the worst wait for ``None``, s."""
        if step is None:
            return self.worst_wait_s
        jump, level, rising = step
        tau = self.rise_time_constant_s if rising else self.fall_time_constant_s
        ratio = abs(jump) / (self.tolerance * max(level, 1e-9))
        return self.update_delay_s + tau * math.log(max(ratio, 1.0)) + self.margin_s

    def planned_waits_s(
        self, RGB: NDArray[np.float64], black_to_white: float = 1e-3
    ) -> NDArray[np.float64]:
        """Return the waits before each patch of ``RGB`` (in measuring order), s.

        The levels are guessed as :class:`LuminanceGuess` guesses them, for a display with
        the given black-to-white ratio; the first patch waits the worst jump.
        """
        guess = LuminanceGuess()
        guess.note(np.ones(3), 1.0)
        guess.note(np.zeros(3), black_to_white)
        waits, previous = [], None
        for rgb in np.asarray(RGB, dtype=np.float64):
            waits.append(self.wait_for_step_s(guess.step(previous, rgb)))
            previous = rgb
        return np.array(waits)

    @property
    def worst_wait_s(self) -> float:
        """Get the wait when nothing is known about the levels, s."""
        return self.wait_s(None, None)

    def as_dict(self) -> dict[str, float]:
        """Return the model as a JSON-ready dict (the journal keeps it for a resume)."""
        return {k: round(v, 6) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, values: dict[str, float]) -> SettleModel:
        """Return the model :meth:`as_dict` wrote."""
        return cls(**{k: float(v) for k, v in values.items()})


class LuminanceGuess:
    """Guess the jump between two patches before the new one is read.

    A change moves each sub-pixel's light separately, so the jump is the luminance-weighted
    sum of the channels' changes, Σ w_c·|Δd_c| with d = RGB^2.2 and w the Rec. 709 weights
    (a red-to-green change of equal luminance is still a big jump), relative to the new
    patch's level b + (1 − b)·Σ w_c·d_c, with b the black-to-white ratio read so far. The
    guess is crude, so the jump is taken ``factor`` times larger, plus ``floor`` of the
    level.
    """

    def __init__(self, factor: float = 1.5, floor: float = 0.01) -> None:
        self.factor = float(factor)
        self.floor = float(floor)
        self.white_Y_cd_m2: float | None = None
        self.black_Y_cd_m2: float | None = None

    def note(self, RGB: NDArray[np.float64], Y_cd_m2: float) -> None:
        """Learn from a reading (white and black patches only)."""
        values = np.asarray(RGB, dtype=np.float64)
        if np.all(values >= 1.0 - 1e-9):
            self.white_Y_cd_m2 = max(Y_cd_m2, self.white_Y_cd_m2 or 0.0)
        elif np.all(values <= 1e-9):
            self.black_Y_cd_m2 = max(Y_cd_m2, 0.0)

    def step(
        self, from_RGB: NDArray[np.float64] | None, to_RGB: NDArray[np.float64]
    ) -> tuple[float, float, bool] | None:
        """Return ``(jump, level, rising)`` in units of white, or ``None`` when unknown."""
        if from_RGB is None or not self.white_Y_cd_m2 or self.black_Y_cd_m2 is None:
            return None
        black = min(self.black_Y_cd_m2 / self.white_Y_cd_m2, 1.0)
        old, new = linearised(from_RGB), linearised(to_RGB)
        level = black + (1.0 - black) * float(new @ LUMA_WEIGHTS)
        jump = (1.0 - black) * float(np.abs(new - old) @ LUMA_WEIGHTS)
        rising = float(new @ LUMA_WEIGHTS) >= float(old @ LUMA_WEIGHTS)
        return self.factor * jump + self.floor * level, level, rising
