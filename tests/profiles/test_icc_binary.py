"""Big-endian primitives of profiles.icc.binary against values ICC.1 fixes."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from profiles.errors import FileFormatError
from profiles.icc.binary import (
    ProfileError,
    decode_dateTime,
    decode_s15Fixed16,
    decode_signature,
    decode_u8Fixed8,
    decode_u16Fixed16,
    decode_uInt16_array,
    decode_uInt32,
    encode_dateTime,
    encode_s15Fixed16,
    encode_signature,
    encode_u8Fixed8,
    encode_u16Fixed16,
    encode_uInt16_array,
    pad4,
    padding_length,
)
from tests.helpers import TOLERANCE_S15F16


class TestS15Fixed16:
    def test_D50_encodings(self):
        # ICC.1:2010 7.2.16: the PCS illuminant is 0000F6D6h, 00010000h, 0000D32Dh.
        assert encode_s15Fixed16([0.9642, 1.0, 0.8249]) == bytes.fromhex("0000F6D6000100000000D32D")

    def test_known_values(self):
        # ICC.1:2010 4.6 s15Fixed16Number examples.
        cases = {
            -32768.0: "80000000",
            0.0: "00000000",
            1.0: "00010000",
            32767.0 + 65535.0 / 65536.0: "7FFFFFFF",
            -1.0: "FFFF0000",
            1.0 / 65536.0: "00000001",
            -1.0 / 65536.0: "FFFFFFFF",
        }
        for value, expected in cases.items():
            assert encode_s15Fixed16(value) == bytes.fromhex(expected), value

    def test_round_to_nearest(self):
        assert encode_s15Fixed16(0.49 / 65536) == bytes(4)
        assert encode_s15Fixed16(0.51 / 65536) == bytes.fromhex("00000001")

    def test_decode_round_trip(self):
        raw = bytes.fromhex("0000F6D6000100000000D32DFFFF000080000000")
        values = decode_s15Fixed16(raw, 0, 5)
        np.testing.assert_array_equal(values, [63190 / 65536, 1.0, 54061 / 65536, -1.0, -32768.0])
        assert encode_s15Fixed16(values) == raw

    def test_n_dimensional(self):
        values = np.arange(12, dtype=float).reshape(2, 2, 3) / 7.0
        assert len(encode_s15Fixed16(values)) == 48
        decoded = decode_s15Fixed16(encode_s15Fixed16(values), 0, 12).reshape(2, 2, 3)
        np.testing.assert_allclose(decoded, values, atol=TOLERANCE_S15F16)

    def test_out_of_range_and_nan(self):
        for bad in (32768.0, -32768.1, np.nan, np.inf, -np.inf):
            with pytest.raises(ProfileError):
                encode_s15Fixed16([0.0, bad])

    def test_truncated(self):
        with pytest.raises(ProfileError, match="truncated"):
            decode_s15Fixed16(bytes(7), 0, 2)


def test_u16Fixed16():
    assert encode_u16Fixed16([1.0, 65535.0 + 65535 / 65536]) == bytes.fromhex("00010000FFFFFFFF")
    assert decode_u16Fixed16(bytes.fromhex("80000000"))[0] == 32768.0
    with pytest.raises(ProfileError):
        encode_u16Fixed16(-0.5)


def test_u8Fixed8():
    assert encode_u8Fixed8(2.2) == bytes.fromhex("0233")  # 563 / 256
    assert encode_u8Fixed8(1.0) == bytes.fromhex("0100")
    assert decode_u8Fixed8(bytes.fromhex("01CD"))[0] == 461 / 256
    with pytest.raises(ProfileError):
        encode_u8Fixed8(256.0)


def test_uInt16_arrays():
    raw = encode_uInt16_array(np.array([0, 1, 0xFFFF]))
    assert raw == bytes.fromhex("00000001FFFF")
    np.testing.assert_array_equal(decode_uInt16_array(raw, 0, 3), [0, 1, 65535])
    with pytest.raises(ProfileError):
        encode_uInt16_array(np.array([70000]))
    with pytest.raises(ProfileError):
        encode_uInt16_array(np.array([0.5]))
    with pytest.raises(ProfileError, match="truncated"):
        decode_uInt16_array(raw, 2, 3)


def test_uInt32_bounds():
    assert decode_uInt32(bytes.fromhex("00000100"), 0) == 256
    with pytest.raises(ProfileError):
        decode_uInt32(bytes(3), 0)
    with pytest.raises(ProfileError):
        decode_uInt32(bytes(8), 6)


def test_dateTime():
    moment = dt.datetime(2024, 2, 29, 23, 59, 58, tzinfo=dt.UTC)
    raw = encode_dateTime(moment)
    assert raw == bytes.fromhex("07E80002001D0017003B003A")
    assert decode_dateTime(raw) == moment
    # Aware times are converted to UTC; naive ones are taken as UTC.
    plus_two = dt.timezone(dt.timedelta(hours=2))
    assert encode_dateTime(dt.datetime(2024, 3, 1, 1, 59, 58, tzinfo=plus_two)) == raw
    assert encode_dateTime(dt.datetime(2024, 2, 29, 23, 59, 58)) == raw
    assert encode_dateTime(None) == bytes(12)
    assert decode_dateTime(bytes(12)) is None
    assert decode_dateTime(bytes.fromhex("07E8000D0001000000000000")) is None


def test_signatures():
    assert encode_signature("mntr") == b"mntr"
    assert decode_signature(b"XYZ ") == "XYZ "
    for bad in ("abc", "abcde", "\u20ac\u20ac\u20ac\u20ac"):
        with pytest.raises(ProfileError):
            encode_signature(bad)


def test_padding():
    assert [padding_length(n) for n in range(6)] == [0, 3, 2, 1, 0, 3]
    assert pad4(b"abcde") == b"abcde\0\0\0"
    assert pad4(b"abcd") == b"abcd"


def test_error_is_a_file_format_error():
    assert issubclass(ProfileError, FileFormatError)
    assert issubclass(ProfileError, ValueError)
