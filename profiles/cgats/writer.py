"""Writing CGATS text as ArgyllCMS writes it: header, field names, data rows."""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path

from profiles.atomic import write_atomic
from profiles.cgats.table import (
    FIELD_NAME,
    IDENTIFIER,
    KEYWORD_NAME,
    QUOTED_FIELDS,
    RESERVED_WORDS,
    CGATSError,
    CGATSTable,
)

__all__ = ["format_cgats", "format_cgats_header", "format_cgats_row", "write_cgats"]


def _check_name(name: object, what: str, pattern: re.Pattern[str]) -> str:
    if not isinstance(name, str) or not pattern.match(name) or name in RESERVED_WORDS:
        raise CGATSError(f"invalid {what} {name!r}")
    return name


def _format_value(value: object, quoted: bool, what: str) -> str:
    if not isinstance(value, str):
        raise CGATSError(f"{what} must be text, not {type(value).__name__}")
    if '"' in value or "\n" in value or "\r" in value:
        raise CGATSError(f"{what} {value!r} holds a double quote or a line break")
    if (
        quoted
        or value == ""
        or value.startswith("#")
        or value in RESERVED_WORDS
        or any(c.isspace() for c in value)
    ):
        return f'"{value}"'
    return value


def _format_keyword(name: str, value: object) -> str:
    _check_name(name, "keyword name", KEYWORD_NAME)
    if name.startswith(("BEGIN_", "END_")):
        raise CGATSError(f"keyword name {name!r} would read as a block delimiter")
    if not isinstance(value, str):
        raise CGATSError(f"value of keyword {name} must be text, not {type(value).__name__}")
    if "\r" in value:
        raise CGATSError(f"value of keyword {name} holds a carriage return")
    if '"' not in value and "\n" not in value:
        return f'{name} "{value}"\n'
    lines = value.split("\n")
    if any(line.strip() == f"END_{name}" for line in lines):
        raise CGATSError(f"value of keyword {name} holds its own block end END_{name}")
    return "".join([f"BEGIN_{name}\n", *(f"{line}\n" for line in lines), f"END_{name}\n"])


def format_cgats_header(table: CGATSTable, *, number_of_sets: int | None = None) -> str:
    """Return a table's text up to and including its ``BEGIN_DATA`` line.

    Parameters
    ----------
    table
        The table; its rows are not used.
    number_of_sets
        Value of the ``NUMBER_OF_SETS`` line, or ``None`` to leave it out (a
        journal that is appended to).

    Raises
    ------
    CGATSError
        An invalid identifier, keyword or field name.
    """
    _check_name(table.file_type, "file identifier", IDENTIFIER)
    if not table.fields:
        raise CGATSError(f"{table.file_type} table has no fields")
    for name in table.fields:
        _check_name(name, "field name", FIELD_NAME)
    if len(set(table.fields)) != len(table.fields):
        raise CGATSError(f"duplicate field names in {' '.join(table.fields)}")
    parts = [f"{table.file_type}\n\n"]
    parts.extend(_format_keyword(name, value) for name, value in table.keywords.items())
    if table.keywords:
        parts.append("\n")
    parts.append(f"NUMBER_OF_FIELDS {len(table.fields)}\nBEGIN_DATA_FORMAT\n")
    parts.append(" ".join(table.fields) + "\nEND_DATA_FORMAT\n\n")
    if number_of_sets is not None:
        parts.append(f"NUMBER_OF_SETS {int(number_of_sets)}\n")
    parts.append("BEGIN_DATA\n")
    return "".join(parts)


def format_cgats_row(fields: Sequence[str], values: Sequence[str]) -> str:
    """Return one data line (with its newline) for ``values`` under ``fields``.

    Values are written bare, or quoted when they hold spaces, are empty, start
    with ``#`` or belong to a field ArgyllCMS quotes (``SAMPLE_NAME``, ``SAMPLE_LOC``).

    Raises
    ------
    CGATSError
        Wrong number of values, or a value holding a double quote or line break.
    """
    if len(values) != len(fields):
        raise CGATSError(f"row has {len(values)} values, expected {len(fields)}")
    cells = [
        _format_value(value, name in QUOTED_FIELDS, f"value of field {name}")
        for name, value in zip(fields, values)
    ]
    return " ".join(cells) + "\n"


def format_cgats(tables: Sequence[CGATSTable]) -> str:
    """Return the CGATS text of ``tables``, one after the other.

    Raises
    ------
    CGATSError
        A table cannot be written (see :func:`format_cgats_header` and
        :func:`format_cgats_row`).
    """
    if not tables:
        raise CGATSError("no tables to write")
    parts: list[str] = []
    for table in tables:
        parts.append(format_cgats_header(table, number_of_sets=len(table.rows)))
        parts.extend(format_cgats_row(table.fields, row) for row in table.rows)
        parts.append("END_DATA\n")
    return "".join(parts)


def write_cgats(path: str | os.PathLike[str], tables: Sequence[CGATSTable]) -> Path:
    """Write ``tables`` to a CGATS file atomically (the old file or the whole new one).

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    CGATSError
        A table cannot be written; the message names ``path``.
    """
    try:
        text = format_cgats(tables)
    except CGATSError as error:
        raise CGATSError(error.reason, path=path) from None
    return write_atomic(path, text)
