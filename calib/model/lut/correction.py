"""The ``lut`` model's CLUT correction: ridge regression on the grid, smoothing by leave-one-out.

The correction is the reading minus the base, in opponent units, at the g³ nodes. Its
penalty is the squared second differences along each grid axis plus a small ridge toward
zero (toward the base); the weight of the penalty is chosen per opponent component by
exact leave-one-out cross-validation over :data:`SMOOTHING_WEIGHTS`, all from one
eigendecomposition (Wahba 1990, ch. 4). Repeated readings of one patch share one row of
the regression, so its size (time and memory) is that of the distinct patches, however
often each was read.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from profiles.icc.clut import tetrahedral_weights

__all__ = ["SMOOTHING_WEIGHTS", "Correction", "fit_correction"]

#: Candidate penalty weights, 10^-9 … 10^3 in thirds of a decade.
SMOOTHING_WEIGHTS = np.logspace(-9.0, 3.0, 37)
#: Ridge weight relative to the curvature penalty (prior pull toward M·T).
_RIDGE = 1e-2
#: A fitted luminance may fall by at most this share of white from one node to
#: the next along an axis before the smoothing of the Y component is raised (a
#: display's ABL can lower it by about 2 %: the simulated WOLED does).
_MONOTONE_TOLERANCE = 0.05


@functools.lru_cache(maxsize=4)
def _prior_root(grid_points: int) -> NDArray[np.float64]:
    """Return K with K·Kᵀ = R⁻¹, R the correction's penalty (per component).

    R = PᵀP / rows(P) + ridge · I, P the second differences along each axis of
    the g³ grid divided by the squared node spacing (second derivatives).
    """
    g = grid_points
    n = g**3
    index = np.arange(n).reshape(g, g, g)
    spacing = 1.0 / (g - 1)
    # PᵀP from P's three entries a row (1, -2, 1 over the squared spacing), summed
    # straight into the n × n matrix: P (3(g-2)g² × n) is never formed
    gram = np.zeros((n, n))
    stencil = np.array([1.0, -2.0, 1.0]) / spacing**2
    rows = 0
    for axis in range(3):
        moved = np.moveaxis(index, axis, 0)
        columns = np.stack([moved[:-2].ravel(), moved[1:-1].ravel(), moved[2:].ravel()])
        rows += columns.shape[1]
        for i in range(3):
            for j in range(3):
                np.add.at(gram, (columns[i], columns[j]), stencil[i] * stencil[j])
    R = gram / rows + _RIDGE * np.eye(n)
    L = np.linalg.cholesky(R)
    root = np.linalg.solve(L.T, np.eye(n))  # L⁻ᵀ: R⁻¹ = L⁻ᵀ L⁻¹
    root.setflags(write=False)
    return root


@dataclass(frozen=True)
class Correction:
    """The fitted correction and how it was smoothed."""

    values: NDArray[np.float64]  # (n, 3) opponent-space correction at the nodes
    smoothing: tuple[float, float, float]
    degrees_of_freedom: float
    raised_for_monotony: bool


def _spectrum(
    design: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], Callable[[NDArray], NDArray]]:
    """Return U, s² and β(c) of the ridge regression on ``design`` (N × n).

    U (N × r) has orthonormal columns spanning the fits, s² the squared
    singular values; the ridge solution for penalty weight μ is
    ``β((Uᵀy) / (s² + μ))``. Computed from the eigenvectors of the smaller Gram
    matrix, which is much cheaper than an SVD for these shapes.
    """
    count, size = design.shape
    if count <= size:
        s2, U = np.linalg.eigh(design @ design.T)
        s2 = np.maximum(s2, 0.0)
        return U, s2, lambda c: design.T @ (U @ c)
    s2, V = np.linalg.eigh(design.T @ design)
    keep = s2 > 1e-12 * max(float(s2.max()), 1e-300)
    s2, V = s2[keep], V[:, keep]
    s = np.sqrt(s2)
    U = (design @ V) / s
    return U, s2, lambda c: V @ (s * c)


def _merged(
    a: NDArray[np.float64], residual: NDArray[np.float64], weight: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Return the distinct CLUT inputs, each patch's group, the groups' weights and targets.

    Repeated readings of one patch share one design row, so the regression on the groups
    (weight √Σw², target Σw²·r / √Σw²) has the same normal equations, hence the same
    solution, as on the patches, at the size of the distinct patches.
    """
    distinct, group = np.unique(a, axis=0, return_inverse=True)
    group = group.reshape(-1)
    squared = np.bincount(group, weight**2, minlength=len(distinct))
    group_weight = np.sqrt(squared)
    target = np.column_stack(
        [np.bincount(group, weight**2 * residual[:, k], minlength=len(distinct)) for k in range(3)]
    )
    return distinct, group, group_weight, target / group_weight[:, None]


def fit_correction(
    a: NDArray[np.float64],
    residual: NDArray[np.float64],
    weight: NDArray[np.float64],
    node_scale: NDArray[np.float64],
    base_Y: NDArray[np.float64],
    grid_points: int,
) -> Correction:
    """Ridge-regress the opponent residuals on the grid; pick each weight by leave-one-out.

    ``a`` (N, 3) CLUT inputs of the patches; ``residual`` (N, 3) reading minus
    base in opponent units; ``weight`` (N,) the perceptual weight
    f′(Y); ``node_scale`` (n,) the prior scale of the correction per node;
    ``base_Y`` (n,) the base luminance at the nodes (white = 1). The regression's size
    is that of the distinct patches (:func:`_merged`); leave-one-out leaves out one
    reading at a time, as on the patches.
    """
    count = len(a)
    distinct, group, group_weight, group_target = _merged(a, residual, weight)
    indices, weights = tetrahedral_weights(distinct, grid_points)
    root = _prior_root(grid_points)
    design_weights = weights * node_scale[indices] * group_weight[:, None]
    design = np.zeros((len(distinct), root.shape[1]))
    for k in range(indices.shape[1]):
        design += design_weights[:, k, None] * root[indices[:, k]]
    target = weight[:, None] * residual
    U, s2, beta_of = _spectrum(design)
    projected = U.T @ group_target
    U2 = U**2
    share = weight / group_weight[group]  # a reading's part of its group's row

    def shrink(smoothing: float) -> NDArray[np.float64]:
        return s2 / (s2 + count * smoothing)

    # Every candidate weight at once: the shrinkage factors (r, weights), the leverages
    # (N, weights, the same for the three components) and each component's fits.
    shrinks = s2[:, None] / (s2[:, None] + count * SMOOTHING_WEIGHTS[None, :])
    leverage = np.minimum(share[:, None] ** 2 * (U2 @ shrinks)[group], 1.0 - 1e-9)
    chosen = []
    for component in range(3):
        fitted = share[:, None] * (U @ (shrinks * projected[:, component, None]))[group]
        held_out = (target[:, component, None] - fitted) / (1.0 - leverage)
        chosen.append(int(np.argmin(np.mean(held_out**2, axis=0))))

    def solve(component: int, choice: int) -> NDArray[np.float64]:
        coefficients = projected[:, component] / (s2 + count * SMOOTHING_WEIGHTS[choice])
        return node_scale * (root @ beta_of(coefficients))

    values = np.column_stack([solve(k, chosen[k]) for k in range(3)])
    raised = False
    g = grid_points
    while True:
        Y = (base_Y + values[:, 0] / 116.0).reshape(g, g, g)
        drop = min(float(np.diff(Y, axis=axis).min()) for axis in range(3))
        if drop >= -_MONOTONE_TOLERANCE or chosen[0] == len(SMOOTHING_WEIGHTS) - 1:
            break
        chosen[0] += 1
        raised = True
        values[:, 0] = solve(0, chosen[0])
    dof = float(sum(np.sum(shrink(SMOOTHING_WEIGHTS[c])) for c in chosen))
    smoothing_L, smoothing_a, smoothing_b = (float(SMOOTHING_WEIGHTS[c]) for c in chosen)
    return Correction(values, (smoothing_L, smoothing_a, smoothing_b), dof, raised)
