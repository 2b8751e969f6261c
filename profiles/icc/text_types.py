"""ICC text tag types: ``mluc`` (v4), ``desc`` (v2) and ``text``, one reader and one writer each.

The readers take the whole tag data element and return a ``str``; the writers take a
``str`` and return the element, unpadded. :mod:`profiles.icc.types` puts them in its table.
"""

from __future__ import annotations

from profiles.icc.binary import (
    TYPE_HEADER_SIZE,
    ProfileError,
    check_type_header,
    decode_uInt32,
    encode_uInt16,
    encode_uInt32,
    require,
    type_header,
)

__all__ = ["read_desc", "read_mluc", "read_text", "write_desc", "write_mluc", "write_text"]


def _text_value(value: object, signature: str) -> str:
    if not isinstance(value, str):
        raise ProfileError(f"a {signature!r} value must be a str, got {type(value).__name__}")
    if "\0" in value:
        raise ProfileError(f"a {signature!r} text must not contain NUL characters")
    if value[:1] in ("\ufeff", "\ufffe"):
        # Readers take a leading U+FEFF/U+FFFE as a byte order mark.
        raise ProfileError(f"a {signature!r} text must not start with a byte order mark")
    return value


def _decode_utf16(raw: bytes) -> str:
    """Decode UTF-16 text: big-endian unless a byte order mark says otherwise."""
    raw = raw[: len(raw) - len(raw) % 2]
    encoding = "utf-16-be"
    if raw[:2] in (b"\xfe\xff", b"\xff\xfe"):
        encoding = "utf-16-le" if raw[:2] == b"\xff\xfe" else "utf-16-be"
        raw = raw[2:]
    return raw.decode(encoding, errors="replace").split("\0", 1)[0]


def read_mluc(data: bytes) -> str:
    """Read a ``mluc`` element; return its en-US record, else an English one, else the first."""
    check_type_header(data, "mluc", 16)
    count = decode_uInt32(data, 8)
    record_size = decode_uInt32(data, 12)
    if count == 0:
        return ""
    if record_size < 12:
        raise ProfileError(f"mluc record size {record_size} is below 12")
    if 16 + count * record_size > len(data):
        raise ProfileError(
            f"mluc declares {count} records of {record_size} bytes, "
            f"more than its {len(data)}-byte element holds"
        )
    records: dict[str, tuple[int, int]] = {}
    for index in range(count):
        base = 16 + index * record_size
        locale = data[base : base + 4].decode("latin-1")
        length = decode_uInt32(data, base + 4)
        offset = decode_uInt32(data, base + 8)
        require(data, offset, length, f"mluc record {index} ({locale!r}) string")
        records.setdefault(locale, (offset, length))
    chosen = records.get("enUS")
    if chosen is None:
        english = [key for key in records if key.startswith("en")]
        chosen = records[english[0] if english else next(iter(records))]
    offset, length = chosen
    return _decode_utf16(data[offset : offset + length])


def write_mluc(value: object) -> bytes:
    """Write a ``mluc`` element with one record, en-US, UTF-16BE, no terminator."""
    text = _text_value(value, "mluc").encode("utf-16-be")
    header = type_header("mluc") + encode_uInt32(1) + encode_uInt32(12)
    record = b"enUS" + encode_uInt32(len(text)) + encode_uInt32(16 + 12)
    return header + record + text


def read_desc(data: bytes) -> str:
    """Read a v2 ``desc`` element; prefer its Unicode part when it has one.

    The ASCII part is decoded as Latin-1 (real profiles carry Mac Roman and
    Latin-1 there) up to its first NUL; an unterminated ASCII part is taken
    as it is. A Unicode or ScriptCode part cut short by the element's end is
    ignored, as LittleCMS does.
    """
    check_type_header(data, "desc", 12)
    ascii_count = decode_uInt32(data, 8)
    if ascii_count > len(data) - 12:
        raise ProfileError(f"desc ASCII count {ascii_count} exceeds its {len(data)}-byte element")
    ascii_text = data[12 : 12 + ascii_count].decode("latin-1").split("\0", 1)[0]
    position = 12 + ascii_count
    if position + 8 <= len(data):
        unicode_count = decode_uInt32(data, position + 4)
        start = position + 8
        if unicode_count > 0 and start + 2 * unicode_count <= len(data):
            unicode_text = _decode_utf16(data[start : start + 2 * unicode_count])
            if unicode_text:
                return unicode_text
    return ascii_text


def write_desc(value: object) -> bytes:
    """Write a v2 ``desc`` element.

    The ASCII part carries the text with each non-ASCII character replaced by
    ``?``; when there is such a character the Unicode part (UCS-2/UTF-16BE,
    NUL-terminated) carries the text unchanged. The ScriptCode part is empty.
    """
    text = _text_value(value, "desc")
    ascii_part = text.encode("ascii", errors="replace") + b"\0"
    out = type_header("desc") + encode_uInt32(len(ascii_part)) + ascii_part
    if text.isascii():
        out += encode_uInt32(0) + encode_uInt32(0)
    else:
        wide = text.encode("utf-16-be") + b"\0\0"
        out += encode_uInt32(0) + encode_uInt32(len(wide) // 2) + wide
    return out + encode_uInt16(0) + b"\0" + bytes(67)


def read_text(data: bytes) -> str:
    """Read a ``text`` element (Latin-1 up to the first NUL)."""
    check_type_header(data, "text", TYPE_HEADER_SIZE)
    return data[TYPE_HEADER_SIZE:].decode("latin-1").split("\0", 1)[0]


def write_text(value: object) -> bytes:
    """Write a ``text`` element: 7-bit ASCII, NUL-terminated.

    Raises
    ------
    ProfileError
        If the text is not ASCII (``text`` holds 7-bit ASCII only).
    """
    text = _text_value(value, "text")
    if not text.isascii():
        raise ProfileError(f"a 'text' element holds 7-bit ASCII only, got {text!r}")
    return type_header("text") + text.encode("ascii") + b"\0"
