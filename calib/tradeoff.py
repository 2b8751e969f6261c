"""Speed against accuracy: every model at every patch count, and the Pareto front.

On a simulated display the accuracy is against the display's noise-free truth
on fresh colours, and the time is the simulated instrument time of the run
(settle + integration per patch). On a measurement file the accuracy is on
the file's patches left out of each training subset, and only the patch count
is known.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_relative, delta_E2000, delta_E_statistics
from calib.errors import CalibError
from calib.model import DISPLAY_MODEL_METHODS, DisplayModel, fit_display_model
from calib.model.readings import reference_white
from calib.patches import PlanSpec, make_plan
from calib.verify import model_delta_E, select_model

__all__ = [
    "DEFAULT_PATCH_COUNTS",
    "TradeoffPoint",
    "pareto_front",
    "tradeoff_display",
    "tradeoff_measurements",
]

DEFAULT_PATCH_COUNTS = (8, 16, 32, 64, 128, 256)


@dataclass(frozen=True)
class TradeoffPoint:
    """One model at one patch count."""

    model: str
    patches: int
    measuring_time_s: float | None
    dE2000_mean: float
    dE2000_p95: float
    auto_choice: bool = False
    pareto: bool = False

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _PCS_Lab(XYZ: NDArray, white: NDArray) -> NDArray:
    import colour

    cat = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        white / white[1], D50_XYZ, transform="Bradford"
    )
    return XYZ_to_Lab_relative((XYZ / white[1]) @ cat.T, D50_XYZ)


def _fit_or_none(method: str, RGB: NDArray, XYZ: NDArray, white: NDArray) -> DisplayModel | None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return fit_display_model(RGB, XYZ, method=method, white_XYZ_cd_m2=white)
        except CalibError:
            return None


def cost_of(points: Sequence[TradeoffPoint]) -> Callable[[TradeoffPoint], float]:
    """Return the cost of a point: its measuring time when every point has one, else its
    patch count."""
    use_time = all(p.measuring_time_s is not None for p in points)

    def cost(p: TradeoffPoint) -> float:
        if use_time and p.measuring_time_s is not None:
            return float(p.measuring_time_s)
        return float(p.patches)

    return cost


def pareto_front(points: Sequence[TradeoffPoint]) -> list[TradeoffPoint]:
    """Mark the points no other point beats on both cost and mean ΔE2000.

    Cost is the measuring time when every point has one, else the patch count.
    """
    cost = cost_of(points)
    marked = []
    for p in points:
        dominated = any(
            (cost(q) <= cost(p) and q.dE2000_mean <= p.dE2000_mean)
            and (cost(q) < cost(p) or q.dE2000_mean < p.dE2000_mean)
            for q in points
        )
        marked.append(TradeoffPoint(**{**p.as_dict(), "pareto": not dominated}))
    return marked


def _plan_for(count: int, seed: int) -> PlanSpec:
    ramp = int(np.clip(round(count / 8), 2, 6))
    grey = int(np.clip(round(count / 6), 3, 9))
    return PlanSpec(
        grey_steps=grey, ramp_steps=ramp, space_filling=count, verification=0, seed=seed
    )


def tradeoff_display(
    preset: str,
    *,
    models: Sequence[str] | None = None,
    patch_counts: Sequence[int] = DEFAULT_PATCH_COUNTS,
    seed: int = 0,
    settle_time_s: float = 0.2,
    evaluation_count: int = 1000,
) -> list[TradeoffPoint]:
    """Measure the simulated display ``preset`` at each patch count and score every model."""
    from calib.sequence import Runner
    from drivers.sim import make_simulation

    models = tuple(models or DISPLAY_MODEL_METHODS)
    rng = np.random.default_rng(seed + 99)
    evaluation = rng.random((evaluation_count, 3))
    points = []
    for count in patch_counts:
        display, meter, generator = make_simulation(preset, seed=seed + count)
        plan = make_plan(_plan_for(count, seed))
        start = display.clock.monotonic()
        runner = Runner(generator, meter, display.clock, settle_time_s=settle_time_s)
        readings = runner.run(plan.RGB, plan.sample_ids)
        time_s = display.clock.monotonic() - start
        XYZ = np.array([r.reading.XYZ_cd_m2 for r in readings])
        white = reference_white(plan.RGB, XYZ)
        truth_white = display.XYZ_cd_m2(np.ones(3))
        truth = _PCS_Lab(display.XYZ_cd_m2(evaluation), truth_white)
        try:
            auto = select_model(plan.RGB, XYZ, candidates=models, white_XYZ_cd_m2=white).method
        except CalibError:
            auto = None
        for name in models:
            model = _fit_or_none(name, plan.RGB, XYZ, white)
            if model is None:
                continue
            predicted = _PCS_Lab(model.XYZ_cd_m2(evaluation), model.white_XYZ_cd_m2)
            stats = delta_E_statistics(delta_E2000(predicted, truth))
            points.append(
                TradeoffPoint(
                    name, len(plan), float(time_s), stats["mean"], stats["p95"], name == auto
                )
            )
    return pareto_front(points)


def tradeoff_measurements(
    RGB: NDArray,
    XYZ_cd_m2: NDArray,
    *,
    models: Sequence[str] | None = None,
    patch_counts: Sequence[int] | None = None,
    seed: int = 0,
    white_XYZ_cd_m2: NDArray | None = None,
) -> list[TradeoffPoint]:
    """Train each model on random subsets of a measurement file; score on the rest."""
    models = tuple(models or DISPLAY_MODEL_METHODS)
    RGB = np.asarray(RGB, dtype=float)
    XYZ_cd_m2 = np.asarray(XYZ_cd_m2, dtype=float)
    white = reference_white(RGB, XYZ_cd_m2) if white_XYZ_cd_m2 is None else white_XYZ_cd_m2
    from calib.verify import anchor_mask

    anchors = np.flatnonzero(anchor_mask(RGB))
    others = np.flatnonzero(~anchor_mask(RGB))
    if len(others) < 8:
        raise CalibError(f"too few patches for a trade-off: {len(others)} besides the anchors")
    if patch_counts is None:
        patch_counts = [n for n in (8, 16, 32, 64, 128, 256, 512) if n <= len(others) // 2]
    rng = np.random.default_rng(seed)
    points = []
    for count in patch_counts:
        chosen = rng.permutation(others)
        train = np.concatenate([anchors, chosen[:count]])
        test = chosen[count:]
        try:
            auto = select_model(
                RGB[train], XYZ_cd_m2[train], candidates=models, white_XYZ_cd_m2=white
            ).method
        except CalibError:
            auto = None
        for name in models:
            model = _fit_or_none(name, RGB[train], XYZ_cd_m2[train], white)
            if model is None:
                continue
            stats = delta_E_statistics(model_delta_E(model, RGB[test], XYZ_cd_m2[test], white))
            points.append(
                TradeoffPoint(name, len(train), None, stats["mean"], stats["p95"], name == auto)
            )
    return pareto_front(points)
