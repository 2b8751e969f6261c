"""ICC tag types: one reader and one writer per type, in one table.

Each reader takes the whole tag data element (starting with its four-byte type
signature, exactly ``size`` bytes long as the tag table says) and returns a
Python value; each writer takes that value and returns the element, unpadded.
Readers check every count against the element's size before they allocate.
The text types' pairs are in :mod:`profiles.icc.text_types`.

=========  =====================================  ==========================
type       Python value                           ICC.1:2010 clause
=========  =====================================  ==========================
``XYZ ``   ndarray (3,) for one number, (N, 3)    10.31 XYZType
``sf32``   ndarray (N,)                           10.22 s15Fixed16ArrayType
``curv``   :class:`TabulatedCurve`                10.5 curveType
``para``   :class:`ParametricCurve`               10.18 parametricCurveType
``mluc``   str (the en-US record, else the first) 10.15 multiLocalizedUnicodeType
``desc``   str (Unicode part, else ASCII part)    ICC.1:2001-04 6.5.17 textDescriptionType
``text``   str (up to the first NUL)              10.24 (v4) / 6.5.18 (v2) textType
``mft2``   :class:`~profiles.icc.lut.Lut16`       10.10 lut16Type
``mAB ``   :class:`~profiles.icc.lut.LutAToB`     10.12 lutAToBType
``mBA ``   :class:`~profiles.icc.lut.LutBToA`     10.13 lutBToAType
``vcgt``   VideoCardGamma (profiles.icc.vcgt)     Apple's, not in ICC.1
=========  =====================================  ==========================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from profiles.icc.binary import (
    TYPE_HEADER_SIZE,
    ProfileError,
    check_type_header,
    decode_s15Fixed16,
    decode_signature,
    decode_u8Fixed8,
    decode_uInt16,
    decode_uInt16_array,
    decode_uInt32,
    encode_s15Fixed16,
    encode_u8Fixed8,
    encode_uInt16,
    encode_uInt16_array,
    encode_uInt32,
    pad4,
    padding_length,
    require,
    type_header,
)
from profiles.icc.curves import (
    PARAMETRIC_PARAMETER_COUNTS,
    Curve,
    ParametricCurve,
    TabulatedCurve,
)
from profiles.icc.lut import CLUT, LUT16_MAX_TABLE_ENTRIES, Lut16, LutAToB, LutBToA
from profiles.icc.text_types import (
    read_desc,
    read_mluc,
    read_text,
    write_desc,
    write_mluc,
    write_text,
)
from profiles.icc.vcgt import read_vcgt, write_vcgt

__all__ = [
    "CURV_SAMPLES",
    "LUT_TYPE_HANDLERS",
    "TYPE_HANDLERS",
    "TypeHandler",
    "read_mAB",
    "read_mBA",
    "read_mft2",
    "read_type",
    "type_handler",
    "type_signature_of",
    "write_mAB",
    "write_mBA",
    "write_mft2",
    "write_type",
]

#: Entries of the ``curv`` written for a parametric curve a ``para`` cannot hold
#: (v2 profiles): enough for a tabulated shaper.
CURV_SAMPLES = 4096

# -- XYZ ----------------------------------------------------------------------


def read_XYZ(data: bytes) -> np.ndarray:
    """Read an ``XYZ `` element: (3,) for one XYZNumber, (N, 3) for several."""
    check_type_header(data, "XYZ ", TYPE_HEADER_SIZE + 12)
    count = (len(data) - TYPE_HEADER_SIZE) // 12
    XYZ = decode_s15Fixed16(data, TYPE_HEADER_SIZE, 3 * count).reshape(count, 3)
    return XYZ[0] if count == 1 else XYZ


def write_XYZ(value: object) -> bytes:
    """Write an ``XYZ `` element from an array of shape (3,) or (N, 3)."""
    XYZ = np.asarray(value, dtype=np.float64)
    if XYZ.ndim not in (1, 2) or XYZ.shape[-1] != 3 or XYZ.size == 0:
        raise ProfileError(f"an XYZ value must have shape (3,) or (N, 3), got {XYZ.shape}")
    return type_header("XYZ ") + encode_s15Fixed16(XYZ)


# -- sf32 ---------------------------------------------------------------------


def read_sf32(data: bytes) -> np.ndarray:
    """Read an ``sf32`` element as an array of shape (N,)."""
    check_type_header(data, "sf32", TYPE_HEADER_SIZE)
    count = (len(data) - TYPE_HEADER_SIZE) // 4
    return decode_s15Fixed16(data, TYPE_HEADER_SIZE, count)


def write_sf32(value: object) -> bytes:
    """Write an ``sf32`` element from an array of any shape (flattened, row-major)."""
    array = np.asarray(value, dtype=np.float64)
    return type_header("sf32") + encode_s15Fixed16(array.reshape(-1))


# -- curv ---------------------------------------------------------------------


def read_curv(data: bytes) -> TabulatedCurve:
    """Read a ``curv`` element (0 entries: identity; 1: u8Fixed8 gamma; n: table)."""
    check_type_header(data, "curv", TYPE_HEADER_SIZE + 4)
    count = decode_uInt32(data, TYPE_HEADER_SIZE)
    available = (len(data) - TYPE_HEADER_SIZE - 4) // 2
    if count > available:
        raise ProfileError(f"curv declares {count} entries but the element holds {available}")
    if count == 0:
        return TabulatedCurve.identity()
    if count == 1:
        return TabulatedCurve.from_gamma(float(decode_u8Fixed8(data, TYPE_HEADER_SIZE + 4)[0]))
    codes = decode_uInt16_array(data, TYPE_HEADER_SIZE + 4, count)
    return TabulatedCurve(codes / 65535.0)


def _u8Fixed8_exact(gamma: float) -> bool:
    return 0.0 <= gamma < 256.0 and float(gamma * 256.0).is_integer()


def write_curv(value: object) -> bytes:
    """Write a ``curv`` element.

    A :class:`TabulatedCurve` is written as it is. A :class:`ParametricCurve`
    (a ``para`` a v2 profile cannot hold) becomes a single-entry gamma when it
    is type 0 with an exponent a u8Fixed8Number holds exactly, and otherwise a
    table of up to :data:`CURV_SAMPLES` entries sampled from it that rises wherever it
    rises (:meth:`TabulatedCurve.from_curve_increasing`: every code value a colour of
    its own, so that the profile's inverse gives codes near black back).
    """
    if isinstance(value, ParametricCurve):
        if value.function_type == 0 and _u8Fixed8_exact(value.gamma):
            value = TabulatedCurve.from_gamma(value.gamma)
        else:
            value = TabulatedCurve.from_curve_increasing(value, CURV_SAMPLES)
    if not isinstance(value, TabulatedCurve):
        raise ProfileError(f"a curv value must be a curve, got {type(value).__name__}")
    if value.gamma is not None:
        return type_header("curv") + encode_uInt32(1) + encode_u8Fixed8(value.gamma)
    codes = value.codes
    return type_header("curv") + encode_uInt32(codes.size) + encode_uInt16_array(codes)


# -- para ---------------------------------------------------------------------


def read_para(data: bytes) -> ParametricCurve:
    """Read a ``para`` element."""
    check_type_header(data, "para", TYPE_HEADER_SIZE + 4)
    function_type = decode_uInt16(data, TYPE_HEADER_SIZE)
    if function_type not in PARAMETRIC_PARAMETER_COUNTS:
        raise ProfileError(f"para function type {function_type} is not one of 0-4")
    count = PARAMETRIC_PARAMETER_COUNTS[function_type]
    require(data, TYPE_HEADER_SIZE + 4, 4 * count, f"para type {function_type} parameters")
    params = decode_s15Fixed16(data, TYPE_HEADER_SIZE + 4, count)
    return ParametricCurve(function_type, tuple(float(p) for p in params))


def write_para(value: object) -> bytes:
    """Write a ``para`` element from a :class:`ParametricCurve`."""
    if not isinstance(value, ParametricCurve):
        raise ProfileError(f"a para value must be a ParametricCurve, got {type(value).__name__}")
    return (
        type_header("para")
        + encode_uInt16(value.function_type)
        + bytes(2)
        + encode_s15Fixed16(value.params)
    )


# -- LUTs: mft2, mAB, mBA ------------------------------------------------------

_MAX_LUT_CHANNELS = 15
#: Largest CLUT a reader accepts, in values (a 33^4 × 15 CLUT is ~18 M).
_MAX_CLUT_VALUES = 64 * 1024 * 1024


def _clut_size(grid_points: tuple[int, ...], outputs: int, what: str) -> int:
    if any(g < 2 for g in grid_points):
        raise ProfileError(f"{what}: CLUT grid points {list(grid_points)} must be at least 2")
    size = int(np.prod(np.asarray(grid_points, dtype=np.int64))) * outputs
    if size > _MAX_CLUT_VALUES:
        raise ProfileError(f"{what}: a CLUT of {size} values is larger than any profile holds")
    return size


def _check_channels(inputs: int, outputs: int, what: str) -> None:
    if not (1 <= inputs <= _MAX_LUT_CHANNELS and 1 <= outputs <= _MAX_LUT_CHANNELS):
        raise ProfileError(
            f"{what}: {inputs} input and {outputs} output channels (1-{_MAX_LUT_CHANNELS} each)"
        )


def read_mft2(data: bytes) -> Lut16:
    """Read a ``mft2`` (lut16Type) element."""
    check_type_header(data, "mft2", 52)
    inputs, outputs, grid = data[8], data[9], data[10]
    _check_channels(inputs, outputs, "mft2")
    matrix = decode_s15Fixed16(data, 12, 9).reshape(3, 3)
    n_in = decode_uInt16(data, 48)
    n_out = decode_uInt16(data, 50)
    for label, count in (("input", n_in), ("output", n_out)):
        if not 2 <= count <= LUT16_MAX_TABLE_ENTRIES:
            raise ProfileError(
                f"mft2 {label} tables have {count} entries (2-{LUT16_MAX_TABLE_ENTRIES})"
            )
    clut_values = _clut_size((grid,) * inputs, outputs, "mft2")
    total = inputs * n_in + clut_values + outputs * n_out
    require(data, 52, 2 * total, "mft2 tables and CLUT")
    codes = decode_uInt16_array(data, 52, total).astype(np.float64) / 65535.0
    position = inputs * n_in
    input_tables = tuple(TabulatedCurve(codes[i * n_in : (i + 1) * n_in]) for i in range(inputs))
    table = codes[position : position + clut_values].reshape((grid,) * inputs + (outputs,))
    position += clut_values
    output_tables = tuple(
        TabulatedCurve(codes[position + i * n_out : position + (i + 1) * n_out])
        for i in range(outputs)
    )
    return Lut16(input_tables, CLUT(table, precision=2), output_tables, matrix)


def write_mft2(value: object) -> bytes:
    """Write a ``mft2`` (lut16Type) element from a :class:`~profiles.icc.lut.Lut16`."""
    if not isinstance(value, Lut16):
        raise ProfileError(
            f"no writer for a mft2 from a {type(value).__name__}: give a profiles.icc.lut.Lut16"
        )
    clut = value.clut
    n_in = len(value.input_tables[0].values)
    n_out = len(value.output_tables[0].values)
    head = (
        type_header("mft2")
        + bytes((clut.input_channels, clut.output_channels, clut.grid_points[0], 0))
        + encode_s15Fixed16(value.matrix)
        + encode_uInt16(n_in)
        + encode_uInt16(n_out)
    )
    tables_in = b"".join(encode_uInt16_array(t.codes) for t in value.input_tables)
    tables_out = b"".join(encode_uInt16_array(t.codes) for t in value.output_tables)
    return head + tables_in + encode_uInt16_array(clut.codes.reshape(-1)) + tables_out


def _read_curve_at(data: bytes, offset: int, what: str) -> tuple[Curve, int]:
    """Read the ``curv``/``para`` element at ``offset``; return it and its padded size."""
    require(data, offset, 12, what)
    signature = decode_signature(data, offset)
    if signature == "curv":
        size = 12 + 2 * decode_uInt32(data, offset + 8)
    elif signature == "para":
        function_type = decode_uInt16(data, offset + 8)
        if function_type not in PARAMETRIC_PARAMETER_COUNTS:
            raise ProfileError(f"{what}: para function type {function_type} is not one of 0-4")
        size = 12 + 4 * PARAMETRIC_PARAMETER_COUNTS[function_type]
    else:
        raise ProfileError(f"{what}: expected a 'curv' or 'para' element, found {signature!r}")
    require(data, offset, size, what)
    element = data[offset : offset + size]
    curve: Curve = read_curv(element) if signature == "curv" else read_para(element)
    return curve, size + padding_length(size)


def _read_curve_set(data: bytes, offset: int, count: int, what: str) -> tuple[Curve, ...]:
    curves: list[Curve] = []
    for index in range(count):
        curve, size = _read_curve_at(data, offset, f"{what} {index}")
        curves.append(curve)
        offset += size
    return tuple(curves)


def _write_curve(curve: object) -> bytes:
    if isinstance(curve, ParametricCurve):
        return write_para(curve)
    return write_curv(curve)


def _read_clut(data: bytes, offset: int, inputs: int, outputs: int, what: str) -> CLUT:
    require(data, offset, 20, f"{what} CLUT header")
    grid = tuple(data[offset : offset + inputs])
    if any(data[offset + inputs : offset + 16]):
        raise ProfileError(f"{what}: grid points given for unused CLUT inputs")
    precision = data[offset + 16]
    if precision not in (1, 2):
        raise ProfileError(f"{what}: CLUT precision {precision} is not 1 or 2 bytes")
    count = _clut_size(grid, outputs, what)
    require(data, offset + 20, precision * count, f"{what} CLUT data")
    if precision == 2:
        values = decode_uInt16_array(data, offset + 20, count).astype(np.float64) / 65535.0
    else:
        raw = np.frombuffer(data, dtype=np.uint8, count=count, offset=offset + 20)
        values = raw.astype(np.float64) / 255.0
    return CLUT(values.reshape(grid + (outputs,)), precision=precision)


def _write_clut(clut: CLUT) -> bytes:
    grid = bytes(clut.grid_points) + bytes(16 - clut.input_channels)
    head = grid + bytes((clut.precision, 0, 0, 0))
    codes = clut.codes.reshape(-1)
    body = encode_uInt16_array(codes) if clut.precision == 2 else codes.astype(np.uint8).tobytes()
    return head + body


def _read_lut_ab(data: bytes, signature: str) -> LutAToB | LutBToA:
    check_type_header(data, signature, 32)
    inputs, outputs = data[8], data[9]
    _check_channels(inputs, outputs, signature)
    offset_b, offset_matrix, offset_m, offset_clut, offset_a = (
        decode_uInt32(data, 12 + 4 * k) for k in range(5)
    )
    a_to_b = signature == "mAB "
    a_count, b_count = (inputs, outputs) if a_to_b else (outputs, inputs)
    if offset_b == 0:
        raise ProfileError(f"{signature!r} has no B curves (they are required)")
    b_curves = _read_curve_set(data, offset_b, b_count, f"{signature!r} B curve")
    matrix = m_curves = clut = a_curves = None
    if offset_matrix:
        require(data, offset_matrix, 48, f"{signature!r} matrix")
        values = decode_s15Fixed16(data, offset_matrix, 12)
        matrix = np.column_stack([values[:9].reshape(3, 3), values[9:]])
    if offset_m:
        m_curves = _read_curve_set(data, offset_m, 3, f"{signature!r} M curve")
    if offset_clut:
        clut_in, clut_out = (a_count, b_count) if a_to_b else (b_count, a_count)
        clut = _read_clut(data, offset_clut, clut_in, clut_out, repr(signature))
    if offset_a:
        a_curves = _read_curve_set(data, offset_a, a_count, f"{signature!r} A curve")
    kind = LutAToB if a_to_b else LutBToA
    return kind(b_curves, matrix, m_curves, clut, a_curves)


def _write_lut_ab(value: LutAToB | LutBToA, signature: str) -> bytes:
    a_to_b = signature == "mAB "
    inputs, outputs = value.input_channels, value.output_channels
    elements: dict[str, bytes] = {}
    elements["B"] = b"".join(pad4(_write_curve(c)) for c in value.b_curves)
    if value.matrix is not None and value.m_curves is not None:
        matrix = value.matrix
        coefficients = np.concatenate([matrix[:, :3].ravel(), matrix[:, 3]])
        elements["matrix"] = encode_s15Fixed16(coefficients)
        elements["M"] = b"".join(pad4(_write_curve(c)) for c in value.m_curves)
    if value.clut is not None and value.a_curves is not None:
        elements["CLUT"] = pad4(_write_clut(value.clut))
        elements["A"] = b"".join(pad4(_write_curve(c)) for c in value.a_curves)
    order = ("A", "CLUT", "M", "matrix", "B") if a_to_b else ("B", "matrix", "M", "CLUT", "A")
    offsets: dict[str, int] = {}
    body = b""
    for name in order:
        if name in elements:
            offsets[name] = 32 + len(body)
            body += elements[name]
    head = type_header(signature) + bytes((inputs, outputs, 0, 0))
    for name in ("B", "matrix", "M", "CLUT", "A"):
        head += encode_uInt32(offsets.get(name, 0))
    return head + body


def read_mAB(data: bytes) -> LutAToB:
    """Read a ``mAB `` (lutAToBType) element."""
    value = _read_lut_ab(data, "mAB ")
    assert isinstance(value, LutAToB)
    return value


def write_mAB(value: object) -> bytes:
    """Write a ``mAB `` (lutAToBType) element from a :class:`~profiles.icc.lut.LutAToB`."""
    if not isinstance(value, LutAToB):
        raise ProfileError(
            f"no writer for a mAB from a {type(value).__name__}: give a profiles.icc.lut.LutAToB"
        )
    return _write_lut_ab(value, "mAB ")


def read_mBA(data: bytes) -> LutBToA:
    """Read a ``mBA `` (lutBToAType) element."""
    value = _read_lut_ab(data, "mBA ")
    assert isinstance(value, LutBToA)
    return value


def write_mBA(value: object) -> bytes:
    """Write a ``mBA `` (lutBToAType) element from a :class:`~profiles.icc.lut.LutBToA`."""
    if not isinstance(value, LutBToA):
        raise ProfileError(
            f"no writer for a mBA from a {type(value).__name__}: give a profiles.icc.lut.LutBToA"
        )
    return _write_lut_ab(value, "mBA ")


# -- the table ----------------------------------------------------------------


@dataclass(frozen=True)
class TypeHandler:
    """The reader and the writer of one ICC tag type."""

    signature: str
    read: Callable[[bytes], object]
    write: Callable[[object], bytes]
    description: str


TYPE_HANDLERS: dict[str, TypeHandler] = {
    handler.signature: handler
    for handler in (
        TypeHandler("XYZ ", read_XYZ, write_XYZ, "XYZType"),
        TypeHandler("sf32", read_sf32, write_sf32, "s15Fixed16ArrayType"),
        TypeHandler("curv", read_curv, write_curv, "curveType"),
        TypeHandler("para", read_para, write_para, "parametricCurveType"),
        TypeHandler("mluc", read_mluc, write_mluc, "multiLocalizedUnicodeType"),
        TypeHandler("desc", read_desc, write_desc, "textDescriptionType"),
        TypeHandler("text", read_text, write_text, "textType"),
        TypeHandler("vcgt", read_vcgt, write_vcgt, "videoCardGammaType (Apple)"),
    )
}

#: The multi-dimensional LUT types, a second table beside :data:`TYPE_HANDLERS`;
#: :func:`type_handler` (and so every reader and writer) consults both.
LUT_TYPE_HANDLERS: dict[str, TypeHandler] = {
    handler.signature: handler
    for handler in (
        TypeHandler("mft2", read_mft2, write_mft2, "lut16Type"),
        TypeHandler("mAB ", read_mAB, write_mAB, "lutAToBType"),
        TypeHandler("mBA ", read_mBA, write_mBA, "lutBToAType"),
    )
}


def type_handler(signature: str) -> TypeHandler | None:
    """Return the handler of a tag type, from either table, or None."""
    return TYPE_HANDLERS.get(signature) or LUT_TYPE_HANDLERS.get(signature)


def type_signature_of(data: bytes) -> str:
    """Return the type signature at the start of a tag data element."""
    return decode_signature(data, 0)


def read_type(data: bytes) -> object:
    """Decode a tag data element whose type :func:`type_handler` knows."""
    signature = type_signature_of(data)
    handler = type_handler(signature)
    if handler is None:
        raise ProfileError(f"no reader for tag type {signature!r}")
    return handler.read(data)


def write_type(signature: str, value: object) -> bytes:
    """Encode ``value`` as a tag data element of type ``signature`` (unpadded)."""
    handler = type_handler(signature)
    if handler is None:
        raise ProfileError(f"no writer for tag type {signature!r}")
    return handler.write(value)
