"""ICC LUT tag values (``mft2``, ``mAB ``, ``mBA ``).

The value classes hold what the tag holds, quantised as the file stores it,
and evaluate it as a CMM does, in floating point: per-channel curves with
linear interpolation between table entries, and the colour lookup table
(:class:`~profiles.icc.clut.CLUT`, re-exported here with
:func:`~profiles.icc.clut.tetrahedral_weights`) by tetrahedral interpolation.

Encodings (ICC.1:2010 10.8-10.12; ICC.1:2001-04 6.5.7):

=============  ==============================================================
value          encoding
=============  ==============================================================
curves         ``curv``/``para`` elements (``mAB``/``mBA``); uInt16 tables
               (``mft2``), each table entry ``round(v * 65535)``
CLUT           grid points per input (2-255), then the output values at each
               node, first input varying slowest; 1- or 2-byte precision
               (``mft2``: 2 bytes)
PCS XYZ        u1Fixed15 in 16 bits: code ``k`` is ``X = k / 32768`` (1.0 is
               0x8000); a normalised value ``v`` in [0, 1] is
               ``X = v * 65535 / 32768`` (:data:`PCS_XYZ_SCALE`)
matrix         s15Fixed16Number; ``mft2``: 3×3 applied to XYZ input only;
               ``mAB``/``mBA``: 3×3 and an offset
=============  ==============================================================
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from profiles.icc.binary import ProfileError
from profiles.icc.clut import CLUT, MAX_CHANNELS, tetrahedral_weights
from profiles.icc.curves import Curve, ParametricCurve, TabulatedCurve

__all__ = [
    "CLUT",
    "LUT16_MAX_TABLE_ENTRIES",
    "PCS_XYZ_SCALE",
    "Lut16",
    "LutAToB",
    "LutBToA",
    "PCS_encoded_to_XYZ",
    "XYZ_to_PCS_encoded",
    "lut16_from_lut",
    "tetrahedral_weights",
]

#: PCS XYZ of a normalised value 1.0 (0xFFFF as u1Fixed15): X = v · 65535 / 32768.
PCS_XYZ_SCALE = 65535.0 / 32768.0

#: Most entries an ``mft2`` input or output table may have (ICC.1:2001-04 6.5.7).
LUT16_MAX_TABLE_ENTRIES = 4096


def XYZ_to_PCS_encoded(XYZ: ArrayLike) -> NDArray[np.float64]:
    """Return PCS XYZ (D50, white Y = 1) as the normalised [0, 1] values a LUT holds.

    Values outside [0, 1 + 32767/32768] are clipped to what the encoding holds.
    """
    return np.clip(np.asarray(XYZ, dtype=np.float64) / PCS_XYZ_SCALE, 0.0, 1.0)


def PCS_encoded_to_XYZ(values: ArrayLike) -> NDArray[np.float64]:
    """Return PCS XYZ (D50, white Y = 1) of normalised [0, 1] LUT values."""
    return np.asarray(values, dtype=np.float64) * PCS_XYZ_SCALE


def _evaluate_curves(curves: Sequence[Curve], values: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.stack([curve.evaluate(values[..., i]) for i, curve in enumerate(curves)], axis=-1)


def _as_curves(curves: Sequence[Curve], count: int, what: str) -> tuple[Curve, ...]:
    curves = tuple(curves)
    if len(curves) != count or not all(
        isinstance(c, ParametricCurve | TabulatedCurve) for c in curves
    ):
        raise ProfileError(f"{what} must be {count} ParametricCurve/TabulatedCurve objects")
    return curves


def _tables_among(curves: tuple[Curve, ...]) -> tuple[TabulatedCurve, ...]:
    """Return the curves that are tables (no gamma, at least 2 entries), in order."""
    return tuple(
        c
        for c in curves
        if isinstance(c, TabulatedCurve) and c.gamma is None and len(c.values) >= 2
    )


def _as_table_curves(curves: Sequence[Curve], what: str) -> tuple[TabulatedCurve, ...]:
    curves = tuple(curves)
    tables = _tables_among(curves)
    if not tables or len(tables) != len(curves):
        raise ProfileError(f"{what} must be tables (TabulatedCurve with at least 2 entries)")
    sizes = {len(c.values) for c in tables}
    if len(sizes) != 1 or not 2 <= sizes.pop() <= LUT16_MAX_TABLE_ENTRIES:
        raise ProfileError(
            f"{what} must all have the same number of entries, 2-{LUT16_MAX_TABLE_ENTRIES}"
        )
    return tables


@dataclass(frozen=True, eq=False)
class Lut16:
    """An ICC ``lut16Type`` (``mft2``): matrix, input tables, CLUT, output tables.

    Parameters
    ----------
    input_tables
        One :class:`TabulatedCurve` per input, all with the same number of
        entries (2-4096).
    clut
        The CLUT (2-byte precision, the same grid points on every input).
    output_tables
        One :class:`TabulatedCurve` per output, all the same length.
    matrix
        3×3, applied to the input first; ICC.1 permits anything but the
        identity only when the input is PCS XYZ. Stored quantised to
        s15Fixed16Number, as the file holds it.

    References
    ----------
    ICC.1:2010 10.10 lut16Type; ICC.1:2001-04 6.5.7.
    """

    input_tables: tuple[TabulatedCurve, ...]
    clut: CLUT
    output_tables: tuple[TabulatedCurve, ...]
    matrix: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        inputs = _as_table_curves(self.input_tables, "mft2 input tables")
        outputs = _as_table_curves(self.output_tables, "mft2 output tables")
        if not isinstance(self.clut, CLUT) or self.clut.precision != 2:
            raise ProfileError("an mft2 CLUT must be a CLUT of 2-byte precision")
        if len(set(self.clut.grid_points)) != 1:
            raise ProfileError(f"mft2 needs equal grid points, got {self.clut.grid_points}")
        if (len(inputs), len(outputs)) != (self.clut.input_channels, self.clut.output_channels):
            raise ProfileError(
                f"mft2 has {len(inputs)} input and {len(outputs)} output tables for a "
                f"{self.clut.input_channels}-in {self.clut.output_channels}-out CLUT"
            )
        matrix = np.asarray(self.matrix, dtype=np.float64)
        if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)):
            raise ProfileError(f"the mft2 matrix must be finite 3×3, got shape {matrix.shape}")
        object.__setattr__(self, "input_tables", inputs)
        object.__setattr__(self, "output_tables", outputs)
        object.__setattr__(self, "matrix", _quantise_s15Fixed16(matrix))

    def evaluate(self, values: ArrayLike) -> NDArray[np.float64]:
        """Evaluate the LUT on normalised inputs (..., i) in [0, 1]; return (..., o)."""
        x = np.asarray(values, dtype=np.float64)
        if x.shape[-1] == 3 and not np.array_equal(self.matrix, np.eye(3)):
            x = np.clip(x @ self.matrix.T, 0.0, 1.0)
        x = _evaluate_curves(self.input_tables, x)
        return _evaluate_curves(self.output_tables, self.clut.evaluate(x))


def _quantise_s15Fixed16(array: NDArray[np.float64]) -> NDArray[np.float64]:
    """Round to the s15Fixed16Number the file stores (as the binary layer does)."""
    if np.any(np.abs(array) >= 32767.0):
        raise ProfileError(f"matrix coefficients out of the s15Fixed16 range: {array.tolist()}")
    return np.floor(array * 65536.0 + 0.5) / 65536.0


def _check_matrix_offset(matrix: ArrayLike | None) -> NDArray[np.float64] | None:
    if matrix is None:
        return None
    array = np.asarray(matrix, dtype=np.float64)
    if array.shape != (3, 4) or not np.all(np.isfinite(array)):
        raise ProfileError(f"a LUT matrix must be finite 3×4 (3×3 and offset), got {array.shape}")
    return _quantise_s15Fixed16(array)


@dataclass(frozen=True, eq=False)
class _LutAB:
    """Fields shared by ``mAB `` and ``mBA ``; see :class:`LutAToB`."""

    b_curves: tuple[Curve, ...]
    matrix: NDArray[np.float64] | None = None
    m_curves: tuple[Curve, ...] | None = None
    clut: CLUT | None = None
    a_curves: tuple[Curve, ...] | None = None

    def _check(self, a_side: str) -> None:
        b_count = len(tuple(self.b_curves))
        if not 1 <= b_count <= MAX_CHANNELS:
            raise ProfileError(f"B curves: 1-{MAX_CHANNELS} curves, got {b_count}")
        object.__setattr__(self, "b_curves", _as_curves(self.b_curves, b_count, "B curves"))
        if (self.matrix is None) != (self.m_curves is None):
            raise ProfileError("the matrix and the M curves come together or not at all")
        if self.matrix is not None and self.m_curves is not None:
            if b_count != 3:
                raise ProfileError("a matrix needs 3 channels on the B side")
            object.__setattr__(self, "matrix", _check_matrix_offset(self.matrix))
            object.__setattr__(self, "m_curves", _as_curves(self.m_curves, 3, "M curves"))
        if (self.clut is None) != (self.a_curves is None):
            raise ProfileError("the CLUT and the A curves come together or not at all")
        if self.clut is not None and self.a_curves is not None:
            if not isinstance(self.clut, CLUT):
                raise ProfileError("clut must be a CLUT")
            a_count = len(tuple(self.a_curves))
            object.__setattr__(self, "a_curves", _as_curves(self.a_curves, a_count, "A curves"))
            clut_a, clut_b = (
                (self.clut.input_channels, self.clut.output_channels)
                if a_side == "input"
                else (self.clut.output_channels, self.clut.input_channels)
            )
            if clut_a != a_count or clut_b != b_count:
                raise ProfileError(
                    f"the CLUT ({self.clut.input_channels} in, {self.clut.output_channels} "
                    f"out) does not join {a_count} A curves and {b_count} B curves"
                )

    @property
    def a_channels(self) -> int:
        """Get the channel count on the device (A) side."""
        return len(self.a_curves) if self.a_curves is not None else len(self.b_curves)

    def _apply_matrix(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        assert self.matrix is not None
        return np.clip(x @ self.matrix[:, :3].T + self.matrix[:, 3], 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class LutAToB(_LutAB):
    """An ICC ``lutAToBType`` (``mAB ``): A curves → CLUT → M curves → matrix → B curves.

    Parameters
    ----------
    b_curves
        One curve per output (PCS side).
    matrix
        3×4: a 3×3 matrix and an offset column, on normalised values; with
        ``m_curves`` or neither. Stored quantised to s15Fixed16Number.
    m_curves
        Three curves between the CLUT and the matrix.
    clut
        The CLUT, with ``a_curves`` or neither.
    a_curves
        One curve per input (device side).

    Notes
    -----
    ICC.1:2010 10.10 permits B; M, matrix, B; A, CLUT, B; and all five.
    Curves are :class:`~profiles.icc.curves.TabulatedCurve` (``curv``) or
    :class:`~profiles.icc.curves.ParametricCurve` (``para``).
    """

    def __post_init__(self) -> None:
        self._check("input")

    @property
    def input_channels(self) -> int:
        """Get the number of inputs."""
        return self.a_channels

    @property
    def output_channels(self) -> int:
        """Get the number of outputs."""
        return len(self.b_curves)

    def evaluate(self, values: ArrayLike) -> NDArray[np.float64]:
        """Evaluate on normalised inputs (..., i) in [0, 1]; return (..., o) in [0, 1]."""
        x = np.asarray(values, dtype=np.float64)
        if self.clut is not None:
            assert self.a_curves is not None
            x = self.clut.evaluate(_evaluate_curves(self.a_curves, x))
        if self.matrix is not None:
            assert self.m_curves is not None
            x = self._apply_matrix(_evaluate_curves(self.m_curves, x))
        return _evaluate_curves(self.b_curves, x)


@dataclass(frozen=True, eq=False)
class LutBToA(_LutAB):
    """An ICC ``lutBToAType`` (``mBA ``): B curves → matrix → M curves → CLUT → A curves.

    The fields are those of :class:`LutAToB`, applied in the other order:
    ``b_curves`` take the inputs (PCS side), ``a_curves`` give the outputs.
    """

    def __post_init__(self) -> None:
        self._check("output")

    @property
    def input_channels(self) -> int:
        """Get the number of inputs."""
        return len(self.b_curves)

    @property
    def output_channels(self) -> int:
        """Get the number of outputs."""
        return self.a_channels

    def evaluate(self, values: ArrayLike) -> NDArray[np.float64]:
        """Evaluate on normalised inputs (..., i) in [0, 1]; return (..., o) in [0, 1]."""
        x = _evaluate_curves(self.b_curves, np.asarray(values, dtype=np.float64))
        if self.matrix is not None:
            assert self.m_curves is not None
            x = _evaluate_curves(self.m_curves, self._apply_matrix(x))
        if self.clut is not None:
            assert self.a_curves is not None
            x = _evaluate_curves(self.a_curves, self.clut.evaluate(x))
        return x


def _to_tables(curves: Sequence[Curve]) -> tuple[TabulatedCurve, ...]:
    """Curves as equal-length tables: kept when they already are, else sampled."""
    curves = tuple(curves)
    if all(isinstance(c, TabulatedCurve) and c.is_identity for c in curves):
        return tuple(TabulatedCurve((0.0, 1.0)) for _ in curves)
    tables = _tables_among(curves)
    sizes = {len(c.values) for c in tables}
    if len(tables) == len(curves) and len(sizes) == 1 and sizes.pop() <= LUT16_MAX_TABLE_ENTRIES:
        return tables
    size = max(len(TabulatedCurve.from_curve_increasing(c).values) for c in curves)
    return tuple(TabulatedCurve.from_curve_increasing(c, size, size) for c in curves)


def lut16_from_lut(lut: LutAToB | LutBToA) -> Lut16:
    """Return the ``mft2`` holding the same function as an ``mAB``/``mBA`` (for v2).

    Converts an A curves → CLUT → B curves ``mAB``, and an ``mBA`` of B curves
    → CLUT → A curves or of identity B curves → matrix without offset → M
    curves → CLUT → A curves (an ``mft2`` has a matrix before its input
    tables; ICC.1 applies it to PCS XYZ input only). Curves that are
    equal-length tables (up to 4096 entries) are kept as they are, so the
    result evaluates identically; identity curves become 2-entry tables
    (also exact); other curves are sampled at 4096 entries.

    Raises
    ------
    ProfileError
        If the LUT has no CLUT, or a stage an ``mft2`` cannot hold.
    """
    if lut.clut is None or lut.a_curves is None:
        raise ProfileError("a LUT without a CLUT does not convert to mft2")
    clut = lut.clut if lut.clut.precision == 2 else CLUT(lut.clut.table, precision=2)
    if isinstance(lut, LutAToB):
        if lut.matrix is not None:
            raise ProfileError("an mAB with M curves and a matrix does not convert to mft2")
        return Lut16(_to_tables(lut.a_curves), clut, _to_tables(lut.b_curves))
    if lut.matrix is None or lut.m_curves is None:
        return Lut16(_to_tables(lut.b_curves), clut, _to_tables(lut.a_curves))
    identity_b = all(isinstance(c, TabulatedCurve) and c.is_identity for c in lut.b_curves)
    if not identity_b or np.any(lut.matrix[:, 3] != 0.0):
        raise ProfileError("an mBA converts to mft2 only with identity B curves and no offset")
    return Lut16(_to_tables(lut.m_curves), clut, _to_tables(lut.a_curves), matrix=lut.matrix[:, :3])
