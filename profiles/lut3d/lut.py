"""The :class:`LUT3D` table, its error type and the size limits every format shares."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from profiles.errors import FileFormatError

__all__ = [
    "LUT3D",
    "LUT3DError",
    "MAX_LUT3D_SIZE",
    "MIN_LUT3D_SIZE",
    "check_size",
    "identity_table",
]

#: Largest grid a file may hold: 129 points a side (2 146 689 entries). Larger grids are
#: more than any display, LUT box or grading tool uses (65 is the usual maximum) and take
#: hundreds of megabytes as text and memory.
MAX_LUT3D_SIZE = 129
#: Smallest grid: two points a side (the corners of the cube).
MIN_LUT3D_SIZE = 2


class LUT3DError(FileFormatError):
    """A 3-D LUT, or a LUT file, is malformed or cannot be held by the chosen format.

    ``str(error)`` is one line: ``"<path>:<line>: <reason>"`` when the file and line are
    known, ``"<path>: <reason>"`` or just ``"<reason>"`` otherwise.

    Attributes
    ----------
    reason, path, line
        What is wrong (one line), the file concerned and the 1-based line, where known.
    """

    def __init__(
        self, reason: str, *, path: str | os.PathLike[str] | None = None, line: int | None = None
    ) -> None:
        self.reason = " ".join(str(reason).split())
        self.path = None if path is None else os.fspath(path)
        self.line = line
        where = self.path
        if where is not None and line is not None:
            where = f"{where}:{line}"
        super().__init__(self.reason if where is None else f"{where}: {self.reason}")


def identity_table(size: int) -> NDArray[np.float64]:
    """Return the ``(size, size, size, 3)`` table that maps every grid point to itself.

    Examples
    --------
    >>> identity_table(3)[2, 1, 0].tolist()
    [1.0, 0.5, 0.0]
    """
    check_size(size)
    axis = np.linspace(0.0, 1.0, size)
    R, G, B = np.meshgrid(axis, axis, axis, indexing="ij")
    return np.stack([R, G, B], axis=-1)


def check_size(size: int) -> None:
    """Raise :class:`LUT3DError` unless ``MIN_LUT3D_SIZE <= size <= MAX_LUT3D_SIZE``."""
    if size > MAX_LUT3D_SIZE:
        raise LUT3DError(
            f"size {size} is over the maximum {MAX_LUT3D_SIZE} (larger grids are more than "
            "any LUT consumer uses and take hundreds of MB)"
        )
    if size < MIN_LUT3D_SIZE:
        raise LUT3DError(f"size {size} is under the minimum {MIN_LUT3D_SIZE}")


def _triple(value: ArrayLike, name: str) -> tuple[float, float, float]:
    array = np.asarray(value, dtype=np.float64).reshape(-1)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise LUT3DError(f"{name} must be three finite numbers, not {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))


@dataclass(frozen=True, eq=False)
class LUT3D:
    """A 3-D lookup table from RGB to RGB.

    Parameters
    ----------
    table
        Output RGB at each grid point, shape ``(N, N, N, 3)``, indexed ``table[r, g, b]``
        (red index first). Values are floats, nominally in [0, 1]; ``.cube`` holds any
        finite value, the integer formats only [0, 1].
    title
        A one-line title (``.cube`` ``TITLE``).
    domain_min, domain_max
        Input values at the first and the last grid point of each axis (R, G, B).
    comments
        One-line comments written at the top of the file (without ``#``).

    The table is copied into a read-only float64 array; an invalid table raises
    :class:`LUT3DError`.

    Examples
    --------
    >>> lut = LUT3D(identity_table(17))
    >>> lut.size
    17
    >>> lut.apply([0.25, 0.5, 0.3]).round(6).tolist()
    [0.25, 0.5, 0.3]
    """

    table: NDArray[np.float64]
    title: str = ""
    domain_min: tuple[float, float, float] = (0.0, 0.0, 0.0)
    domain_max: tuple[float, float, float] = (1.0, 1.0, 1.0)
    comments: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        table = np.array(self.table, dtype=np.float64)
        n = table.shape[0] if table.ndim == 4 else 0
        if table.ndim != 4 or table.shape != (n, n, n, 3):
            raise LUT3DError(f"table shape {table.shape} is not (N, N, N, 3)")
        check_size(n)
        if not np.all(np.isfinite(table)):
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(table))[0][:3])
            raise LUT3DError(f"table{list(bad)} is not finite")
        table.setflags(write=False)
        low = _triple(self.domain_min, "domain_min")
        high = _triple(self.domain_max, "domain_max")
        if not all(a < b for a, b in zip(low, high)):
            raise LUT3DError(f"domain_min {low} is not below domain_max {high} on every axis")
        for text in (self.title, *self.comments):
            if "\n" in text or "\r" in text:
                raise LUT3DError(f"title and comments must be one line each, not {text!r}")
        object.__setattr__(self, "table", table)
        object.__setattr__(self, "domain_min", low)
        object.__setattr__(self, "domain_max", high)
        object.__setattr__(self, "comments", tuple(self.comments))

    def __eq__(self, other: object) -> bool:
        """Equal when every field is, the table value for value."""
        if not isinstance(other, LUT3D):
            return NotImplemented
        return np.array_equal(self.table, other.table) and (
            self.title,
            self.domain_min,
            self.domain_max,
            self.comments,
        ) == (other.title, other.domain_min, other.domain_max, other.comments)

    __hash__ = None  # type: ignore[assignment]  # mutable-looking array inside

    @property
    def size(self) -> int:
        """Grid points along each axis (N)."""
        return int(self.table.shape[0])

    def apply(
        self, RGB: ArrayLike, method: Literal["trilinear", "tetrahedral"] = "trilinear"
    ) -> NDArray[np.float64]:
        """Look ``RGB`` (shape ``(..., 3)``, in the domain's scale) up in the table.

        Inputs outside the domain are clamped to it. ``method`` is ``"trilinear"`` (the
        eight surrounding points) or ``"tetrahedral"`` (the four points of the tetrahedron
        holding the input, as DaVinci Resolve and most LUT boxes interpolate).
        """
        from profiles.lut3d.interpolate import INTERPOLATORS

        if method not in INTERPOLATORS:
            raise LUT3DError(f"unknown interpolation {method!r}; use one of {list(INTERPOLATORS)}")
        RGB = np.asarray(RGB, dtype=np.float64)
        if RGB.shape[-1:] != (3,):
            raise LUT3DError(f"RGB must have shape (..., 3), not {RGB.shape}")
        if not np.all(np.isfinite(RGB)):
            raise LUT3DError("RGB holds NaN or infinity")
        low = np.asarray(self.domain_min)
        high = np.asarray(self.domain_max)
        grid = (np.clip(RGB, low, high) - low) / (high - low) * (self.size - 1)
        return INTERPOLATORS[method](self.table, grid)
