"""The ``lut`` model's inverse: the B2A table, PCS XYZ to device RGB.

Laid along the display's own gamut (a matrix from PCS XYZ to the model's primaries, the
inverse A curves, then a CLUT close to the identity for an additive display) and solved
node by node by damped Gauss-Newton; out of gamut it clips to the nearest colour shown,
lightness first.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast
from calib.errors import CalibError
from calib.model.lut.grid import A_CURVE_ENTRIES, OPPONENT, Lab_slope, grid_nodes
from calib.model.lut.nearest import KDTree
from profiles.icc.clut import CLUT, tetrahedral_weights
from profiles.icc.curves import Curve, TabulatedCurve
from profiles.icc.lut import PCS_XYZ_SCALE, LutBToA, PCS_encoded_to_XYZ, XYZ_to_PCS_encoded

if TYPE_CHECKING:
    from calib.model.lut.model import LutDisplayModel

__all__ = ["B2A_GRID_POINTS", "inverse_lut"]

#: Nodes per axis of the B2A CLUT.
B2A_GRID_POINTS = 33
#: Weight of ΔL* against Δa*, Δb* when a B2A node is out of gamut: colours
#: darker than black go to black, brighter than white to white, and others
#: keep their lightness before their chroma.
_CLIP_LIGHTNESS_WEIGHT = 2.0
#: The inversion's metric: CIELAB with L* weighted.
_LAB_WEIGHTS = np.array([_CLIP_LIGHTNESS_WEIGHT, 1.0, 1.0])
#: Node coordinates this far below zero (quantisation) do not widen the B2A basis.
_ENCLOSING_TOLERANCE = 2e-4


def _tabulated(curves: tuple[Curve, ...] | None) -> tuple[TabulatedCurve, ...]:
    """Return the A curves of a ``lut`` model's table: always tables, never ``para``."""
    assert curves is not None and all(isinstance(c, TabulatedCurve) for c in curves)
    return tuple(c for c in curves if isinstance(c, TabulatedCurve))


def _enclosing_mix(coordinates: NDArray[np.float64], tolerance: float) -> float:
    """Return δ ≤ 0.5 so that (1 − δ)·b + δ·Σb ≥ −tolerance for every row b."""
    total = coordinates.sum(axis=1, keepdims=True)
    negative = coordinates < -tolerance
    if not np.any(negative):
        return 0.0
    room = np.broadcast_to(total, coordinates.shape) - coordinates
    if np.any(negative & (room <= 0)):
        return 0.5
    with np.errstate(divide="ignore", invalid="ignore"):
        needed = np.where(negative, (-coordinates - tolerance) / room, 0.0)
    return float(min(0.5, 1.05 * needed.max()))


@dataclass(frozen=True)
class _Evaluated:
    """CLUT inputs looked up: the tetrahedra's node indices and PCS XYZ, the XYZ."""

    indices: NDArray[np.intp]
    vertices: NDArray[np.float64]
    XYZ: NDArray[np.float64]

    def subset(self, rows: NDArray[np.intp] | NDArray[np.bool_]) -> _Evaluated:
        return _Evaluated(self.indices[rows], self.vertices[rows], self.XYZ[rows])


def _Lab(
    table: NDArray[np.float64], grid_points: int, drive: NDArray[np.float64]
) -> tuple[NDArray[np.float64], _Evaluated]:
    """Return PCS CIELAB of CLUT inputs (N, 3), L* times :data:`_CLIP_LIGHTNESS_WEIGHT`
    (the inversion's metric), and what :func:`_slope` needs of them."""
    indices, weights = tetrahedral_weights(drive, grid_points)
    vertices = table[indices] * PCS_XYZ_SCALE  # (N, 4, 3) PCS XYZ
    XYZ = np.einsum("nk,nkc->nc", weights, vertices)
    return XYZ_to_Lab_fast(XYZ, D50_XYZ) * _LAB_WEIGHTS, _Evaluated(indices, vertices, XYZ)


def _slope(evaluated: _Evaluated, grid_points: int) -> NDArray[np.float64]:
    """Return the Jacobian (N, 3, 3) of :func:`_Lab`'s CIELAB in the CLUT inputs.

    The CLUT is linear on each tetrahedron, and each edge of the path from its
    first vertex steps along one axis, so the slope along that axis is the
    difference of the two vertices over the node spacing.
    """
    indices, vertices, XYZ = evaluated.indices, evaluated.vertices, evaluated.XYZ
    slope_XYZ = np.zeros((len(XYZ), 3, 3))
    rows = np.arange(len(XYZ))
    for k in range(3):  # each step of the path along its own axis: stride g², g or 1
        stride = indices[:, k + 1] - indices[:, k]
        axis = np.where(stride == grid_points * grid_points, 0, np.where(stride == 1, 2, 1))
        slope_XYZ[rows, :, axis] = (vertices[:, k + 1] - vertices[:, k]) * (grid_points - 1)
    f_slope = Lab_slope(XYZ / D50_XYZ) / D50_XYZ  # d f(X/Xn) / dX
    d_Lab_d_XYZ = (_LAB_WEIGHTS[:, None] * OPPONENT)[None, :, :] * f_slope[:, None, :]
    return d_Lab_d_XYZ @ slope_XYZ


def _damped_step(
    J: NDArray[np.float64], r: NDArray[np.float64], damping: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Return the damped Gauss-Newton steps (N, 3): (JᵀJ + λ·diag(JᵀJ) + 1e-12) δ = −Jᵀr.

    The 3 × 3 symmetric systems solved in closed form (the adjugate), all at once.
    """
    Jt = J.transpose(2, 1, 0)  # (3 unknowns, 3 residuals, N)
    a, d, f = (np.einsum("in,in->n", Jt[k], Jt[k]) for k in range(3))
    b = np.einsum("in,in->n", Jt[0], Jt[1])
    c = np.einsum("in,in->n", Jt[0], Jt[2])
    e = np.einsum("in,in->n", Jt[1], Jt[2])
    x, y, z = np.einsum("kin,ni->kn", Jt, r)
    a = a + (damping * a + 1e-12)
    d = d + (damping * d + 1e-12)
    f = f + (damping * f + 1e-12)
    co_a, co_b, co_c = d * f - e * e, c * e - b * f, b * e - c * d
    co_d, co_e, co_f = a * f - c * c, b * c - a * e, a * d - b * b
    scale = -1.0 / (a * co_a + b * co_b + c * co_c)
    return np.stack(
        [
            (co_a * x + co_b * y + co_c * z) * scale,
            (co_b * x + co_d * y + co_e * z) * scale,
            (co_c * x + co_e * y + co_f * z) * scale,
        ],
        axis=-1,
    )


def _invert(
    model: LutDisplayModel, Lab_target: NDArray[np.float64], guess_RGB: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Device RGB in [0, 1]³ whose PCS CIELAB is nearest each target, (N, 3).

    Nearest in ΔE76 with L* weighted by :data:`_CLIP_LIGHTNESS_WEIGHT`: exact in
    gamut; out of gamut it keeps lightness first.

    Solved by damped Gauss-Newton for the CLUT input (each channel's linear
    drive, where the model is piecewise linear and its slope never vanishes),
    from the better of ``guess_RGB`` and the nearest of 17³ device samples;
    then mapped back through the inverse A curves.
    """
    clut = model.a2b.clut
    a_curves = _tabulated(model.a2b.a_curves)
    assert clut is not None
    g = clut.grid_points[0]
    table = clut.table.reshape(-1, 3)

    def to_drive(RGB: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.stack([c.evaluate(RGB[:, i]) for i, c in enumerate(a_curves)], axis=-1)

    Lab_target = Lab_target * np.array([_CLIP_LIGHTNESS_WEIGHT, 1.0, 1.0])
    seeds = to_drive(grid_nodes(17))
    seeds_Lab, _ = _Lab(table, g, seeds)
    drive = to_drive(guess_RGB)
    Lab, guessed = _Lab(table, g, drive)
    guess_distance = np.linalg.norm(Lab - Lab_target, axis=1)
    # only seeds nearer than the node's own start matter
    distance, nearest = KDTree.build(seeds_Lab).query(Lab_target, bound=guess_distance)
    use_seed = (nearest < len(seeds)) & (distance < guess_distance)
    jacobian = np.empty((len(drive), 3, 3))
    jacobian[~use_seed] = _slope(guessed.subset(~use_seed), g)
    drive[use_seed] = seeds[nearest[use_seed]]
    Lab[use_seed], seeded = _Lab(table, g, drive[use_seed])
    jacobian[use_seed] = _slope(seeded, g)
    error = Lab - Lab_target
    cost = np.sum(error**2, axis=1)
    damping = np.full(len(drive), 1e-4)
    active = np.ones(len(drive), dtype=bool)
    for _ in range(25):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        delta = _damped_step(jacobian[idx], error[idx], damping[idx])
        candidate = np.clip(drive[idx] + delta, 0.0, 1.0)
        new_Lab, evaluated = _Lab(table, g, candidate)
        new_error = new_Lab - Lab_target[idx]
        new_cost = np.sum(new_error**2, axis=1)
        better = new_cost < cost[idx]
        gain = cost[idx] - new_cost
        moved = np.max(np.abs(candidate - drive[idx]), axis=1)
        accepted = idx[better]
        drive[accepted] = candidate[better]
        error[accepted] = new_error[better]
        jacobian[accepted] = _slope(evaluated.subset(better), g)  # the steps taken only
        cost[accepted] = new_cost[better]
        damping[idx] = np.where(better, damping[idx] / 4.0, damping[idx] * 4.0)
        stalled = better & ((gain <= 1e-9 * (1.0 + cost[idx])) | (moved < 1e-9))
        done = (cost[idx] < 1e-10) | stalled | (damping[idx] > 1e6)
        active[idx[done]] = False
    return np.stack([c.evaluate_inverse(drive[:, i]) for i, c in enumerate(a_curves)], axis=-1)


def inverse_lut(model: LutDisplayModel, grid_points: int = B2A_GRID_POINTS) -> LutBToA:
    """Return the B2A table of a ``lut`` model: PCS XYZ → device RGB.

    Parameters
    ----------
    model
        The fitted model.
    grid_points
        Nodes per axis of the inverse CLUT.

    Returns
    -------
    LutBToA
        Identity B curves; a matrix (no offset) from PCS XYZ to the shaper's
        linear RGB, its primaries widened just enough that every A2B node
        has non-negative coordinates and scaled so they end at 1; M curves,
        the inverse A curves, so the CLUT input is close to the device RGB;
        the CLUT, holding at each node the device RGB whose colour is nearest
        in CIELAB (ΔE76 with ΔL* counted twice): the exact inverse in gamut,
        out of gamut the closest colour the display shows, lightness first
        (below black: black; above white: white); identity A curves.

    Notes
    -----
    The grid is aligned with the display's gamut, so nearly every node is
    in gamut and, for an additive display, the CLUT is nearly the identity.
    Each node is inverted by damped Gauss-Newton, started from the node itself
    or the nearest of 17³ device samples, within [0, 1]³. Matrix output outside [0, 1] is clipped,
    a per-channel clip in linear RGB, before the CLUT's own.
    """
    assert model.a2b.clut is not None and model.a2b.a_curves is not None
    g = model.grid_points
    nodes_PCS = PCS_encoded_to_XYZ(model.a2b.clut.table.reshape(-1, 3))
    black = nodes_PCS[0]
    corners = nodes_PCS[[(g - 1) * g * g, (g - 1) * g, g - 1]]
    primaries = (corners - black).T
    if not np.isfinite(np.linalg.cond(primaries)) or np.linalg.cond(primaries) > 1e8:
        raise CalibError("lut: the model's primaries are not independent; no inverse table")
    to_basis = np.linalg.inv(primaries)
    relative = (nodes_PCS - black) @ to_basis.T
    black_coordinates = black @ to_basis.T
    mix = max(
        _enclosing_mix(relative, _ENCLOSING_TOLERANCE),
        _enclosing_mix(black_coordinates[None, :], 0.0),
    )
    widen = (1.0 - mix) * np.eye(3) + mix * np.ones((3, 3))
    top = np.max(nodes_PCS @ to_basis.T @ widen.T, axis=0)
    top = np.where(top > 1e-6, top, 1.0)
    matrix = np.diag(1.0 / top) @ widen @ to_basis * PCS_XYZ_SCALE
    identity = (TabulatedCurve.identity(),) * 3
    stages = LutBToA(identity, np.column_stack([matrix, np.zeros(3)]), identity, None, None)
    assert stages.matrix is not None
    black_level = np.clip(XYZ_to_PCS_encoded(black) @ stages.matrix[:, :3].T, 0.0, 0.999)
    ramp = np.linspace(0.0, 1.0, A_CURVE_ENTRIES)
    m_curves = tuple(
        TabulatedCurve(curve.evaluate_inverse(np.clip((ramp - k) / (1.0 - k), 0.0, 1.0)))
        for curve, k in zip(_tabulated(model.a2b.a_curves), black_level, strict=True)
    )
    u = grid_nodes(grid_points)
    linear = np.stack([c.evaluate_inverse(u[:, i]) for i, c in enumerate(m_curves)], axis=-1)
    encoded = linear @ np.linalg.inv(stages.matrix[:, :3]).T
    RGB = _invert(model, XYZ_to_Lab_fast(PCS_encoded_to_XYZ(encoded), D50_XYZ), u)
    table = RGB.reshape(grid_points, grid_points, grid_points, 3)
    return LutBToA(identity, stages.matrix, m_curves, CLUT(table, precision=2), identity)
