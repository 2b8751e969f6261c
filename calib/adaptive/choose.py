"""Where the next patches of an adaptive round go.

Most continue a Sobol pool over the whole cube, which keeps it evenly covered, as a LUT
needs; the rest go where the fit is least certain: where the candidates disagree and where
the nearest patch measured so far cross-validated worst, kept apart from each other and from
what is measured already.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from calib.model.base import DisplayModel
from calib.verify import model_delta_E

__all__ = ["choose_patches", "ramps_not_in", "sobol_pool"]


def ramps_not_in(RGB: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the fixed plan's primary ramps (6 steps) and grey ramp (9) not yet measured."""
    from calib.patches import patch_set_grey_ramp, patch_set_primary_ramps

    ramps = np.vstack([patch_set_primary_ramps(6), patch_set_grey_ramp(9)])
    known = np.all(np.abs(ramps[:, None, :] - RGB[None, :, :]) < 1e-9, axis=2).any(axis=1)
    return ramps[~known]


def sobol_pool(seed: int, size_log2: int = 12) -> NDArray[np.float64]:
    from scipy.stats import qmc

    return qmc.Sobol(d=3, scramble=True, seed=30_000 + seed).random_base2(size_log2)


def choose_patches(
    pool: NDArray[np.float64],
    used: NDArray[np.bool_],
    RGB: NDArray[np.float64],
    fits: dict[str, DisplayModel],
    chosen: str,
    heldout: NDArray[np.float64] | None,
    white: NDArray[np.float64],
    count: int,
    targeted_fraction: float,
) -> NDArray[np.int64]:
    """Return the pool indices of the next ``count`` patches (and mark them used).

    Most come in the pool's own (Sobol) order, which keeps the whole cube evenly covered,
    as a LUT needs; the rest, ``targeted_fraction``, go where the fit is least certain:
    where the candidates disagree and where the nearest measured patch cross-validated
    worst, kept apart from each other and from what is measured.
    """
    from scipy.spatial import cKDTree

    from calib.verify import anchor_mask

    targeted = int(round(targeted_fraction * count))
    free = np.flatnonzero(~used)
    picked = list(free[: count - targeted])
    used[picked] = True
    free = np.flatnonzero(~used)
    if targeted == 0 or len(free) == 0:
        return np.array(picked, dtype=np.int64)
    candidates = pool[free]
    known = np.vstack([RGB, pool[picked]]) if picked else RGB
    # Distances in code values, which displays encode roughly perceptually.
    gap, _ = cKDTree(known).query(candidates)
    _, nearest = cKDTree(RGB).query(candidates)
    base = fits[chosen]
    scale = float(base.white_XYZ_cd_m2[1])
    disagreement = np.zeros(len(candidates))
    for name, other in fits.items():
        if name != chosen:
            predicted = other.XYZ_cd_m2(candidates) * (scale / float(other.white_XYZ_cd_m2[1]))
            disagreement = np.maximum(
                disagreement, model_delta_E(base, candidates, predicted, white)
            )
    local = np.zeros(len(candidates))
    if heldout is not None:
        per_patch = np.zeros(len(RGB))
        per_patch[np.flatnonzero(~anchor_mask(RGB))] = heldout
        local = per_patch[nearest]
    score = disagreement + local
    spacing = 0.5 * (len(known) + targeted) ** (-1.0 / 3.0)
    chosen_here: list[int] = []
    for _ in range(min(targeted, len(candidates))):
        weight = score * np.minimum(gap / spacing, 1.0) + 1e-3 * np.minimum(gap, spacing)
        if chosen_here:
            weight[chosen_here] = -np.inf
        index = int(np.argmax(weight))
        chosen_here.append(index)
        gap = np.minimum(gap, np.linalg.norm(candidates - candidates[index], axis=1))
    extra = free[chosen_here]
    used[extra] = True
    return np.array([*picked, *extra], dtype=np.int64)
