"""The order to measure patches in, so that big jumps (and long settle waits) are rare.

The cost of a step is the one the settle wait grows with (:class:`calib.timing.settle.
LuminanceGuess`): the luminance-weighted change of the linearised channels relative to the
new patch's level. :func:`measuring_order` walks a plan block by block and keeps the drift
anchors (white and black first, white last) in place.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.timing.settle import LUMA_WEIGHTS, linearised

__all__ = ["measuring_order", "order_for_settling"]


def order_for_settling(
    RGB: ArrayLike, *, start: int | None = None, after: ArrayLike | None = None
) -> NDArray[np.int64]:
    """Return an order of the patches that keeps big jumps rare.

    A greedy walk: from ``start`` (default the darkest patch) always to the unvisited
    patch the display settles on soonest. The cost of a step is the one the settle wait
    grows with (:class:`calib.timing.settle.LuminanceGuess`): the luminance-weighted change of
    the linearised channels (Rec. 709 weights on RGB^2.2) relative to the new patch's
    level, so the walk moves between neighbours in colour, not just in lightness.

    Parameters
    ----------
    RGB
        Normalised code values ``(N, 3)`` in [0, 1].
    start
        Index of the first patch.
    after
        RGB shown before these patches: start from the patch nearest to it (ignored when
        ``start`` is given).

    Returns
    -------
    numpy.ndarray
        A permutation of ``range(N)``.

    Notes
    -----
    This pays where the wait depends on the jump (:class:`calib.timing.settle.SettleModel`): a
    walk of small steps waits a few time constants per patch instead of the ln(contrast)
    time constants a jump from white to black needs.

    Examples
    --------
    >>> order_for_settling([[1, 1, 1], [0, 0, 0], [0.5, 0.5, 0.5], [0.9, 0.9, 0.9]]).tolist()
    [1, 2, 3, 0]
    """
    values = np.asarray(RGB, dtype=np.float64)
    if values.ndim != 2 or values.shape[1] != 3:
        raise ValueError(f"RGB must have shape (N, 3), got {values.shape}")
    if len(values) == 0:
        return np.zeros(0, dtype=np.int64)
    linear = linearised(values)
    level = linear @ LUMA_WEIGHTS + 1e-3

    def cost_to_all(source: NDArray[np.float64]) -> NDArray[np.float64]:
        return (np.abs(linear - source) @ LUMA_WEIGHTS) / level

    if start is not None:
        current = int(start)
    elif after is not None:
        source = linearised(np.reshape(np.asarray(after, dtype=np.float64), 3))
        current = int(np.argmin(cost_to_all(source)))
    else:
        current = int(np.argmin(level))
    visited = np.zeros(len(values), dtype=bool)
    visited[current] = True
    order = [current]
    for _ in range(len(values) - 1):
        cost = cost_to_all(linear[current])
        cost[visited] = np.inf
        current = int(np.argmin(cost))
        visited[current] = True
        order.append(current)
    return np.array(order, dtype=np.int64)


def measuring_order(RGB: ArrayLike, roles: Sequence[str]) -> NDArray[np.int64]:
    """Return the order to measure a plan in so that big luminance jumps are rare.

    Each block of one role (the fitting set, then the verification set) is walked with
    :func:`order_for_settling`, except that white and black patches opening the block keep
    their places at its start, and a white closing it stays last: they are the drift check
    (white, black at the start, white again at the end). Each walk starts from the patch
    nearest in luminance to the one before it.

    Parameters
    ----------
    RGB
        The plan's code values ``(N, 3)``.
    roles
        The role of each patch (``fit``/``verify``).

    Returns
    -------
    numpy.ndarray
        A permutation of ``range(N)``.

    Examples
    --------
    >>> RGB = [[1, 1, 1], [0, 0, 0], [0.9, 0.9, 0.9], [0.1, 0.1, 0.1], [0.5, 0.5, 0.5],
    ...        [1, 1, 1], [0.2, 0.2, 0.2], [0.8, 0.8, 0.8]]
    >>> measuring_order(RGB, ["fit"] * 6 + ["verify"] * 2).tolist()
    [0, 1, 3, 4, 2, 5, 7, 6]
    """
    values = np.asarray(RGB, dtype=np.float64)
    order: list[int] = []
    index = 0
    while index < len(values):
        end = index
        while end < len(values) and roles[end] == roles[index]:
            end += 1
        block = list(range(index, end))
        head: list[int] = []
        while block and _is_anchor(values[block[0]]):
            head.append(block.pop(0))
        tail: list[int] = []
        if block and np.all(values[block[-1]] >= 1.0):
            tail.append(block.pop())
        order.extend(head)
        if block:
            previous = values[order[-1]] if order else None
            walk = order_for_settling(values[block], after=previous)
            order.extend(block[i] for i in walk)
        order.extend(tail)
        index = end
    return np.array(order, dtype=np.int64)


def _is_anchor(rgb: NDArray[np.float64]) -> bool:
    return bool(np.all(rgb >= 1.0) or np.all(rgb <= 0.0))
