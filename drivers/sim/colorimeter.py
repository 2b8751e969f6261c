"""A simulated colorimeter that reads whatever the simulated display currently emits."""

from __future__ import annotations

import math

import numpy as np

from drivers.base import Clock, Closing, DriverError, Reading
from drivers.sim.display import SimulatedDisplay

__all__ = ["SimulatedColorimeter"]


class SimulatedColorimeter(Closing):
    """A colorimeter reading a :class:`SimulatedDisplay`; meets :class:`drivers.base.Colorimeter`.

    Parameters
    ----------
    display
        The display it is pointed at.
    rng
        Source of the measurement noise; defaults to ``numpy.random.default_rng(seed)``.
    seed
        Seed of the default ``rng`` (ignored when ``rng`` is given).
    clock
        Time source; defaults to ``display.clock`` (share it, or the transient is wrong).
    noise_fraction
        Standard deviation of the proportional noise, as a fraction of each of X, Y, Z.
    noise_floor_cd_m2
        Standard deviation of the additive noise at ``min_integration_time_s``, cd/m²; it
        falls as 1/sqrt(integration time) for longer integrations.
    uniform_noise_cd_m2
        Half-widths of additive uniform noise on X, Y, Z, cd/m², whatever the integration
        time (as ArgyllCMS's fake display adds; ``argyll-fake`` of
        :func:`drivers.sim.presets.parse_meter_noise`).
    min_integration_time_s, max_integration_time_s
        Integration time limits, s.
    warmup_drift_fraction
        Fractional excess of the readings right after construction; decays exponentially.
    warmup_time_constant_s
        Time constant of the warm-up drift, s.
    low_light_threshold_cd_m2
        Below this luminance the integration time grows as ``min * threshold / Y``, cd/m².

    Attributes
    ----------
    display
        The display read.
    clock
        The clock advanced by each reading.
    measurement_count
        Readings taken so far.

    Notes
    -----
    :meth:`measure` chooses the integration time from the mean luminance over the first
    ``min_integration_time_s`` (a pre-read, as adaptive meters do), averages the emission
    exactly over ``[now, now + integration time]`` (so a reading taken during the settle
    transient is biased toward the previous patch), sleeps that long on the clock,
    multiplies by the warm-up drift ``1 + f · exp(−t / τ)`` (t since construction), and
    adds independent Gaussian noise per component with standard deviation
    ``sqrt((noise_fraction · X)² + noise_floor²)``, then uniform noise in
    ``±uniform_noise_cd_m2`` (drawn only when it is not zero, so the Gaussian-only readings
    of a seed stay the same). Negative results are clipped to 0 with a
    warning in the :class:`Reading`.
    """

    def __init__(
        self,
        display: SimulatedDisplay,
        *,
        rng: np.random.Generator | None = None,
        seed: int = 0,
        clock: Clock | None = None,
        noise_fraction: float = 0.002,
        noise_floor_cd_m2: float = 0.003,
        uniform_noise_cd_m2: tuple[float, float, float] = (0.0, 0.0, 0.0),
        min_integration_time_s: float = 0.2,
        max_integration_time_s: float = 3.0,
        warmup_drift_fraction: float = 0.0,
        warmup_time_constant_s: float = 600.0,
        low_light_threshold_cd_m2: float = 10.0,
    ) -> None:
        for label, value in (
            ("noise_fraction", noise_fraction),
            ("noise_floor_cd_m2", noise_floor_cd_m2),
            ("warmup_drift_fraction", warmup_drift_fraction),
            *(("uniform_noise_cd_m2", float(u)) for u in uniform_noise_cd_m2),
        ):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{label} must be finite and >= 0, got {value}")
        if len(uniform_noise_cd_m2) != 3:
            raise ValueError(f"uniform_noise_cd_m2 needs 3 values, got {uniform_noise_cd_m2}")
        if not (0.0 < min_integration_time_s <= max_integration_time_s < math.inf):
            raise ValueError(
                "need 0 < min_integration_time_s <= max_integration_time_s < inf, got "
                f"{min_integration_time_s}, {max_integration_time_s}"
            )
        for label, value in (
            ("warmup_time_constant_s", warmup_time_constant_s),
            ("low_light_threshold_cd_m2", low_light_threshold_cd_m2),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{label} must be finite and > 0, got {value}")
        self.display = display
        self.clock: Clock = clock if clock is not None else display.clock
        self._rng = rng if rng is not None else np.random.default_rng(seed)
        source = f"seed {seed}" if rng is None else "rng supplied"
        self._identity = f"tristim simulated colorimeter (display {display.name}, {source})"
        self.noise_fraction = float(noise_fraction)
        self.noise_floor_cd_m2 = float(noise_floor_cd_m2)
        self.uniform_noise_cd_m2 = np.array(uniform_noise_cd_m2, dtype=float)
        self.min_integration_time_s = float(min_integration_time_s)
        self.max_integration_time_s = float(max_integration_time_s)
        self.warmup_drift_fraction = float(warmup_drift_fraction)
        self.warmup_time_constant_s = float(warmup_time_constant_s)
        self.low_light_threshold_cd_m2 = float(low_light_threshold_cd_m2)
        self._start_s = self.clock.monotonic()
        self.measurement_count = 0
        self._closed = False

    @property
    def identity(self) -> str:
        """Get the instrument identity string."""
        return self._identity

    def __repr__(self) -> str:
        return f"SimulatedColorimeter({self._identity!r})"

    def integration_time_s(self, Y_cd_m2: float) -> float:
        """Return the integration time the meter uses at a luminance.

        Parameters
        ----------
        Y_cd_m2
            Luminance, cd/m² (NaN or negative count as darkness).

        Returns
        -------
        float
            ``min * threshold / Y`` below ``low_light_threshold_cd_m2``, else ``min``;
            clipped to ``[min_integration_time_s, max_integration_time_s]``, s.
        """
        Y = float(Y_cd_m2)
        if not Y > 0.0:  # also NaN
            return self.max_integration_time_s
        time_s = self.min_integration_time_s * max(1.0, self.low_light_threshold_cd_m2 / Y)
        return float(min(max(time_s, self.min_integration_time_s), self.max_integration_time_s))

    def measure(self) -> Reading:
        """Take one reading of what the display emits, advancing the clock.

        Returns
        -------
        Reading
            Absolute XYZ, cd/m²; ``timestamp_s`` is the clock time at the end of the
            integration; warnings name low light and noise-floor clipping.

        Raises
        ------
        DriverError
            If the colorimeter was closed.
        """
        if self._closed:
            raise DriverError(f"{self._identity} is closed")
        start_s = self.clock.monotonic()
        # Like an adaptive meter: a pre-read over the shortest integration picks the time.
        Y_preread = self.display.mean_emitted_XYZ_cd_m2(
            start_s, start_s + self.min_integration_time_s
        )[1]
        time_s = self.integration_time_s(float(Y_preread))
        end_s = start_s + time_s
        XYZ = self.display.mean_emitted_XYZ_cd_m2(start_s, end_s)
        self.clock.sleep(time_s)

        if self.warmup_drift_fraction > 0.0:
            elapsed_s = 0.5 * (start_s + end_s) - self._start_s
            XYZ = XYZ * (
                1.0
                + self.warmup_drift_fraction * math.exp(-elapsed_s / self.warmup_time_constant_s)
            )
        floor_cd_m2 = self.noise_floor_cd_m2 * math.sqrt(self.min_integration_time_s / time_s)
        sigma = np.sqrt((self.noise_fraction * XYZ) ** 2 + floor_cd_m2**2)
        XYZ = XYZ + sigma * self._rng.standard_normal(3)
        if np.any(self.uniform_noise_cd_m2 > 0.0):
            XYZ = XYZ + self.uniform_noise_cd_m2 * self._rng.uniform(-1.0, 1.0, 3)

        warnings: list[str] = []
        if time_s > self.min_integration_time_s:
            warnings.append(f"low light: averaged over {time_s:.1f} s")
        if np.any(XYZ < 0.0):
            warnings.append("below the noise floor: negative values clipped to 0")
            XYZ = np.maximum(XYZ, 0.0)
        self.measurement_count += 1
        return Reading(
            XYZ_cd_m2=(float(XYZ[0]), float(XYZ[1]), float(XYZ[2])),
            timestamp_s=float(self.clock.monotonic()),
            integration_time_s=float(time_s),
            instrument=self._identity,
            warnings=tuple(warnings),
        )

    def close(self) -> None:
        """Release the (simulated) instrument; further readings raise :class:`DriverError`."""
        self._closed = True
