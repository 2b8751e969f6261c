"""CGATS.17 text files as ArgyllCMS reads and writes them (.ti1, .ti3, .cal, ...).

A file holds one or more tables. Each table starts with a file-type identifier
on a line of its own (``CTI1``, ``CTI3``, ``CAL``, ...), then keyword lines
(``NAME "value"`` or ``NAME value``), the field names between
``BEGIN_DATA_FORMAT`` and ``END_DATA_FORMAT``, and the data sets between
``BEGIN_DATA`` and ``END_DATA``, one set a line. ``NUMBER_OF_FIELDS`` and
``NUMBER_OF_SETS`` state the table's size and are checked against it.
``KEYWORD "NAME"`` declarations are accepted and dropped (ArgyllCMS does not
need them). ``#`` at the start of a token starts a comment.

Multi-line keyword blocks as DisplayCAL writes them
(``BEGIN_ARGYLL_COLPROF_ARGS`` ... ``END_ARGYLL_COLPROF_ARGS``) are kept as a
keyword named after the block whose value is the block's lines joined by
``"\\n"``; a keyword value holding a newline or a double quote is written back
as such a block.

Every fault in a file raises :class:`CGATSError`, whose one-line message names
the file, the line where known, and what is wrong.

References
----------
ANSI CGATS.17-2009, Graphic technology - Exchange format for colour and process
control data using XML or ASCII text.
ArgyllCMS, "File Formats", https://www.argyllcms.com/doc/File_Formats.html

Examples
--------
>>> table = CGATSTable("CTI1", {"COLOR_REP": "RGB"}, ["SAMPLE_ID", "RGB_R"], [["1", "100"]])
>>> print(format_cgats([table]), end="")
CTI1
<BLANKLINE>
COLOR_REP "RGB"
<BLANKLINE>
NUMBER_OF_FIELDS 2
BEGIN_DATA_FORMAT
SAMPLE_ID RGB_R
END_DATA_FORMAT
<BLANKLINE>
NUMBER_OF_SETS 1
BEGIN_DATA
1 100
END_DATA
>>> parse_cgats(format_cgats([table]))[0].column("RGB_R")
array([100.])
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from profiles.atomic import write_atomic
from profiles.errors import FileFormatError

__all__ = [
    "CGATSError",
    "CGATSTable",
    "parse_cgats",
    "read_cgats",
    "format_cgats",
    "format_cgats_header",
    "format_cgats_row",
    "write_cgats",
]

NDArrayFloat = npt.NDArray[np.float64]

#: Structural words; never keyword names.
RESERVED_WORDS = frozenset(
    {
        "NUMBER_OF_FIELDS",
        "NUMBER_OF_SETS",
        "BEGIN_DATA_FORMAT",
        "END_DATA_FORMAT",
        "BEGIN_DATA",
        "END_DATA",
        "KEYWORD",
    }
)

#: Fields holding text; every other field with a prefix below must be numeric.
STRING_FIELDS = frozenset({"SAMPLE_ID", "SAMPLE_NAME", "SAMPLE_LOC"})
NUMERIC_FIELD_PREFIXES = (
    "RGB_",
    "XYZ_",
    "LAB_",
    "XYY_",
    "LCH_",
    "CMYK_",
    "CMY_",
    "SPEC_",
    "STDEV_",
    "D_",
)
# Fields ArgyllCMS writes quoted.
_QUOTED_FIELDS = frozenset({"SAMPLE_NAME", "SAMPLE_LOC"})

_IDENTIFIER = re.compile(r"[A-Za-z0-9][^\s\"#]*\Z")
_KEYWORD_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_FIELD_NAME = re.compile(r"[A-Za-z0-9_][^\s\"#]*\Z")
_INTEGER = re.compile(r"[0-9]+\Z")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity|1\.#(?:inf|ind|qnan|snan)[0-9]*)\Z", re.I)
_LINE_BREAK = re.compile(r"\r\n|\r|\n")


class CGATSError(FileFormatError):
    """A CGATS file, or a table about to be written, is malformed.

    Parameters
    ----------
    reason
        What is wrong, one line.
    path
        The file concerned, when known.
    line
        The 1-based line number, when known.

    Attributes
    ----------
    reason, path, line
        As given; ``str(error)`` is ``"<path>: line <n>: <reason>"``.
    """

    def __init__(
        self, reason: str, *, path: str | os.PathLike[str] | None = None, line: int | None = None
    ) -> None:
        self.reason = " ".join(str(reason).split())
        self.path = None if path is None else str(path)
        self.line = line
        where = self.path if self.path is not None else "CGATS data"
        if line is not None:
            where = f"{where}: line {line}"
        super().__init__(f"{where}: {self.reason}")


@dataclass
class CGATSTable:
    """One CGATS table: identifier, keywords, field names and rows of text values.

    Parameters
    ----------
    file_type
        The identifier line, e.g. ``"CTI3"`` or ``"CAL"``.
    keywords
        Keyword values in file order (``DESCRIPTOR``, ``ORIGINATOR``,
        ``CREATED``, ...), excluding ``NUMBER_OF_FIELDS``/``NUMBER_OF_SETS``,
        which are derived from ``fields`` and ``rows`` when writing.
    fields
        Field names from ``BEGIN_DATA_FORMAT``.
    rows
        One list of ``len(fields)`` text values per data set.
    source
        The file the table was read from (for messages), or ``None``.
    lines
        1-based line numbers of the table start (key ``""``), of each keyword,
        of ``BEGIN_DATA_FORMAT`` and of ``BEGIN_DATA``, when read from a file.
    row_lines
        1-based line number of each row, when read from a file.
    complete
        ``False`` when the file ended before ``END_DATA`` (incomplete reads only).
    dropped_lines
        Partial data lines dropped at the end of an incomplete file.
    """

    file_type: str
    keywords: dict[str, str] = field(default_factory=dict)
    fields: list[str] = field(default_factory=list)
    rows: list[list[str]] = field(default_factory=list)
    source: str | None = field(default=None, compare=False, repr=False)
    lines: dict[str, int] = field(default_factory=dict, compare=False, repr=False)
    row_lines: list[int] | None = field(default=None, compare=False, repr=False)
    complete: bool = field(default=True, compare=False)
    dropped_lines: int = field(default=0, compare=False)

    def fault(
        self, reason: str, *, keyword: str | None = None, row: int | None = None
    ) -> CGATSError:
        """Return (not raise) a :class:`CGATSError` located at a keyword or row.

        Parameters
        ----------
        reason
            What is wrong.
        keyword
            Keyword (or ``"BEGIN_DATA_FORMAT"``/``"BEGIN_DATA"``) whose line to name;
            the table's first line when the keyword is absent.
        row
            0-based row index whose line to name; takes precedence over ``keyword``.
        """
        line = None
        if row is not None and self.row_lines is not None and len(self.row_lines) == len(self.rows):
            line = self.row_lines[row]
            if "SAMPLE_ID" in self.fields and row < len(self.rows):
                sample_id = self.rows[row][self.fields.index("SAMPLE_ID")]
                reason = f"{reason} (SAMPLE_ID {sample_id})"
        elif keyword is not None:
            line = self.lines.get(keyword, self.lines.get(""))
        return CGATSError(reason, path=self.source, line=line)

    def has_fields(self, *names: str) -> bool:
        """Return whether every field in ``names`` is present."""
        return all(name in self.fields for name in names)

    def field_index(self, name: str) -> int:
        """Return the column index of field ``name``.

        Raises
        ------
        CGATSError
            The field is missing.
        """
        try:
            return self.fields.index(name)
        except ValueError:
            raise self.fault(
                f"{self.file_type} table has no field {name} (fields: {' '.join(self.fields)})",
                keyword="BEGIN_DATA_FORMAT",
            ) from None

    def strings(self, name: str) -> list[str]:
        """Return the text values of field ``name``, one per row."""
        index = self.field_index(name)
        return [row[index] for row in self.rows]

    def column(self, name: str) -> NDArrayFloat:
        """Return field ``name`` as a float array of shape ``(N,)``.

        Values are returned on the file's own scale (e.g. ``RGB_R`` on 0-100).

        Raises
        ------
        CGATSError
            The field is missing, or a value is not a finite number; the
            message names the line and the ``SAMPLE_ID``.
        """
        return self.array(name)[:, 0]

    def array(self, *names: str) -> NDArrayFloat:
        """Return fields ``names`` as a float array of shape ``(N, len(names))``.

        Values are returned on the file's own scale.

        Raises
        ------
        CGATSError
            A field is missing, or a value is not a finite number; the message
            names the line, field and ``SAMPLE_ID``.
        """
        indices = [self.field_index(name) for name in names]
        out = np.empty((len(self.rows), len(indices)), dtype=np.float64)
        for r, row in enumerate(self.rows):
            for c, (name, index) in enumerate(zip(names, indices)):
                out[r, c] = self._number(row[index], name, r)
        return out

    def _number(self, text: str, name: str, row: int) -> float:
        if _NUMBER.match(text):
            value = float(text)
            if math.isfinite(value):
                return value
        if _NON_FINITE.match(text) or _NUMBER.match(text):
            raise self.fault(f"non-finite value {text!r} in field {name}", row=row)
        raise self.fault(f"non-numeric value {text!r} in numeric field {name}", row=row)


def _is_numeric_field(name: str) -> bool:
    return name not in STRING_FIELDS and name.startswith(NUMERIC_FIELD_PREFIXES)


class _Quoted(str):
    """A token that was written in double quotes (never a structural word)."""

    __slots__ = ()


class _LineFault(Exception):
    """Raised by the tokenizer; turned into a CGATSError with path and line."""


def _tokenize(text: str) -> list[str]:
    """Split one line into tokens: bare words and ``"quoted strings"``.

    A ``#`` at the start of a token starts a comment; inside a bare token it is
    kept (so Windows' ``1.#QNAN`` stays one, non-finite, token).
    """
    tokens: list[str] = []
    i, n = 0, len(text)
    while i < n:
        char = text[i]
        if char.isspace():
            i += 1
        elif char == "#":
            break
        elif char == '"':
            end = text.find('"', i + 1)
            if end < 0:
                raise _LineFault("unterminated quoted string")
            tokens.append(_Quoted(text[i + 1 : end]))
            i = end + 1
            if i < n and not text[i].isspace():
                raise _LineFault(f"text straight after a quoted string: {text[i:][:20]!r}")
        else:
            end = i
            while end < n and not text[end].isspace() and text[end] != '"':
                end += 1
            if end < n and text[end] == '"':
                raise _LineFault(f"double quote inside a value: {text[i:][:20]!r}")
            tokens.append(text[i:end])
            i = end
    return tokens


class _Parser:
    """Line-oriented CGATS parser; one instance per file."""

    def __init__(self, text: str, source: str, allow_incomplete: bool) -> None:
        self.source = source
        self.allow_incomplete = allow_incomplete
        self.ends_with_newline = text.endswith(("\n", "\r"))
        self.lines = _LINE_BREAK.split(text)
        if self.ends_with_newline or self.lines[-1] == "":
            self.lines.pop()
        self.i = 0

    def error(self, reason: str, line: int | None = None) -> CGATSError:
        return CGATSError(reason, path=self.source, line=self.i + 1 if line is None else line)

    def tokens(self, index: int) -> list[str]:
        try:
            return _tokenize(self.lines[index])
        except _LineFault as fault:
            raise self.error(str(fault), index + 1) from None

    def skip_blank(self) -> None:
        """Skip blank and comment-only lines."""
        while self.i < len(self.lines):
            text = self.lines[self.i].strip()
            if text and not text.startswith("#"):
                return
            self.i += 1

    def parse(self) -> list[CGATSTable]:
        tables: list[CGATSTable] = []
        while True:
            self.skip_blank()
            if self.i >= len(self.lines):
                break
            if tables and not tables[-1].complete:  # pragma: no cover - incomplete only at EOF
                raise self.error("data after an unfinished table")
            tables.append(self.parse_table(len(tables) + 1))
        if not tables:
            line = max(1, len(self.lines))
            raise CGATSError("empty file: no CGATS table", path=self.source, line=line)
        return tables

    def parse_table(self, number: int) -> CGATSTable:
        table = self.parse_identifier(number)
        name = f"table {number} ({table.file_type})"
        declared: dict[str, int] = {}
        fields = self.parse_header(table, name, declared)
        if "NUMBER_OF_FIELDS" in declared and declared["NUMBER_OF_FIELDS"] != len(fields):
            raise self.error(
                f"NUMBER_OF_FIELDS is {declared['NUMBER_OF_FIELDS']} but BEGIN_DATA_FORMAT lists "
                f"{len(fields)} fields",
                table.lines["NUMBER_OF_FIELDS"],
            )
        table.fields = fields
        table.lines["BEGIN_DATA"] = self.i + 1
        self.i += 1
        self.parse_data(table, name)
        self.check_sets(table, name, declared.get("NUMBER_OF_SETS"))
        for column, field_name in enumerate(table.fields):
            if _is_numeric_field(field_name):
                for r, row in enumerate(table.rows):
                    table._number(row[column], field_name, r)
        return table

    def parse_identifier(self, number: int) -> CGATSTable:
        """Read the file-type identifier line that starts table ``number``."""
        try:
            tokens: list[str] = _tokenize(self.lines[self.i])
        except _LineFault:
            tokens = []
        if len(tokens) != 1 or not _IDENTIFIER.match(tokens[0]) or tokens[0] in RESERVED_WORDS:
            found = self.lines[self.i].strip()[:40]
            what = "file" if number == 1 else f"table {number}"
            raise self.error(
                f"not a CGATS {what}: expected a file identifier such as CTI3 on a line of "
                f"its own, found {found!r}"
            )
        table = CGATSTable(tokens[0], source=self.source)
        table.lines[""] = self.i + 1
        self.i += 1
        return table

    def parse_header(self, table: CGATSTable, name: str, declared: dict[str, int]) -> list[str]:
        """Read the keyword lines and the field names up to ``BEGIN_DATA``; return the fields.

        ``NUMBER_OF_FIELDS`` and ``NUMBER_OF_SETS`` go into ``declared``.
        """
        fields: list[str] | None = None
        while True:
            if self.i >= len(self.lines):
                missing = "BEGIN_DATA_FORMAT" if fields is None else "BEGIN_DATA"
                raise self.error(
                    f"unexpected end of file in {name}: missing {missing}", len(self.lines)
                )
            tokens = self.tokens(self.i)
            if not tokens:
                self.i += 1
                continue
            head = tokens[0]
            if isinstance(head, _Quoted):
                raise self.error(f"expected a keyword name in the header of {name}, found {head!r}")
            if head == "BEGIN_DATA":
                if fields is None:
                    raise self.error(f"BEGIN_DATA without BEGIN_DATA_FORMAT in {name}")
                if len(tokens) > 1:
                    raise self.error(f"unexpected text after BEGIN_DATA: {tokens[1]!r}")
                return fields
            if head == "BEGIN_DATA_FORMAT":
                if fields is not None:
                    raise self.error(f"second BEGIN_DATA_FORMAT in {name}")
                if len(tokens) > 1:
                    raise self.error(f"unexpected text after BEGIN_DATA_FORMAT: {tokens[1]!r}")
                table.lines["BEGIN_DATA_FORMAT"] = self.i + 1
                fields = self.parse_format()
                continue
            if head in ("END_DATA", "END_DATA_FORMAT"):
                raise self.error(f"{head} without a matching BEGIN in {name}")
            if len(tokens) == 1 and head.startswith("BEGIN_") and _KEYWORD_NAME.match(head):
                self.parse_block(table, head[len("BEGIN_") :])
                continue
            self.parse_header_line(table, name, tokens, declared)
            self.i += 1

    def parse_header_line(
        self, table: CGATSTable, name: str, tokens: list[str], declared: dict[str, int]
    ) -> None:
        """Read a count, a ``KEYWORD`` declaration or a keyword line."""
        head = tokens[0]
        if head in ("NUMBER_OF_FIELDS", "NUMBER_OF_SETS"):
            if len(tokens) != 2 or not _INTEGER.match(tokens[1]):
                value = " ".join(tokens[1:])
                raise self.error(f"{head} must be a non-negative integer, found {value!r}")
            if head in table.lines:
                raise self.error(f"second {head} in {name}")
            table.lines[head] = self.i + 1
            declared[head] = int(tokens[1])
            return
        if head == "KEYWORD":
            if len(tokens) != 2 or not _KEYWORD_NAME.match(tokens[1]):
                raise self.error('KEYWORD must declare one name, as in KEYWORD "NAME"')
            return
        if _NUMBER.match(head) or not _KEYWORD_NAME.match(head):
            raise self.error(f"expected a keyword line in the header of {name}, found {head!r}")
        if len(tokens) == 1:
            raise self.error(f"keyword {head} has no value")
        if len(tokens) > 2:
            raise self.error(
                f"keyword {head} has {len(tokens) - 1} values; a value with spaces must be quoted"
            )
        self.add_keyword(table, head, str(tokens[1]))

    def add_keyword(self, table: CGATSTable, name: str, value: str) -> None:
        if name in table.keywords and table.keywords[name] != value:
            raise self.error(
                f"keyword {name} given twice with different values (first on line "
                f"{table.lines[name]})"
            )
        table.keywords.setdefault(name, value)
        table.lines.setdefault(name, self.i + 1)

    def parse_block(self, table: CGATSTable, name: str) -> None:
        start = self.i
        end_word = f"END_{name}"
        for end in range(start + 1, len(self.lines)):
            if self.lines[end].strip() == end_word:
                self.add_keyword(table, name, "\n".join(self.lines[start + 1 : end]))
                self.i = end + 1
                return
        raise self.error(f"BEGIN_{name} without {end_word}", start + 1)

    def parse_format(self) -> list[str]:
        start = self.i
        self.i += 1
        fields: list[str] = []
        while self.i < len(self.lines):
            tokens = self.tokens(self.i)
            if tokens and tokens[0] in RESERVED_WORDS and not isinstance(tokens[0], _Quoted):
                if tokens[0] != "END_DATA_FORMAT":
                    break
                if len(tokens) > 1:
                    raise self.error(f"unexpected text after END_DATA_FORMAT: {tokens[1]!r}")
                if not fields:
                    raise self.error("BEGIN_DATA_FORMAT lists no fields", start + 1)
                self.i += 1
                return fields
            for token in tokens:
                if not _FIELD_NAME.match(token) or token in RESERVED_WORDS:
                    raise self.error(f"invalid field name {token!r}")
                if token in fields:
                    raise self.error(f"field {token} listed twice")
                fields.append(str(token))
            self.i += 1
        raise self.error("BEGIN_DATA_FORMAT without END_DATA_FORMAT", start + 1)

    def parse_data(self, table: CGATSTable, name: str) -> None:
        width = len(table.fields)
        rows: list[list[str]] = []
        row_lines: list[int] = []
        last = len(self.lines) - 1
        while self.i < len(self.lines):
            partial_tail = self.i == last and not self.ends_with_newline
            try:
                tokens = _tokenize(self.lines[self.i])
            except _LineFault as fault:
                if partial_tail and self.allow_incomplete:
                    table.dropped_lines, table.complete = 1, False
                    self.i += 1
                    break
                raise self.error(str(fault)) from None
            structural = bool(tokens) and not isinstance(tokens[0], _Quoted)
            if structural and tokens[0] == "END_DATA":
                if len(tokens) > 1:
                    raise self.error(f"unexpected text after END_DATA: {tokens[1]!r}")
                self.i += 1
                break
            if partial_tail and self.allow_incomplete and tokens:
                # An unterminated last line may have been cut mid-number.
                table.dropped_lines, table.complete = 1, False
                self.i += 1
                break
            if tokens:
                if structural and tokens[0] in RESERVED_WORDS:
                    raise self.error(f"{tokens[0]} inside the data of {name}; missing END_DATA?")
                if len(tokens) != width:
                    raise self.error(
                        f"row has {len(tokens)} values, expected {width} ({' '.join(table.fields)})"
                    )
                rows.append([str(token) for token in tokens])
                row_lines.append(self.i + 1)
            self.i += 1
        else:
            if not self.allow_incomplete:
                raise self.error(
                    f"unexpected end of file in the data of {name}: missing END_DATA",
                    max(1, len(self.lines)),
                )
            table.complete = False
        table.rows = rows
        table.row_lines = row_lines

    def check_sets(self, table: CGATSTable, name: str, declared: int | None) -> None:
        count = len(table.rows)
        if declared is None:
            if not self.allow_incomplete:
                raise self.error(f"missing NUMBER_OF_SETS in {name}", table.lines["BEGIN_DATA"])
            return
        if declared == count or (not table.complete and count < declared):
            return
        raise self.error(
            f"NUMBER_OF_SETS is {declared} but {name} has {count} rows",
            table.lines["NUMBER_OF_SETS"],
        )


def parse_cgats(
    text: str, *, source: str = "<string>", allow_incomplete: bool = False
) -> list[CGATSTable]:
    """Parse CGATS text into its tables.

    Parameters
    ----------
    text
        The whole file as text.
    source
        Name of the text's origin, used in error messages.
    allow_incomplete
        Accept a last table without ``NUMBER_OF_SETS`` or ``END_DATA`` (an
        interrupted journal). Its unterminated last line, which may have been
        cut mid-number, is dropped and counted in ``dropped_lines``.

    Returns
    -------
    list of CGATSTable
        The tables in file order.

    Raises
    ------
    CGATSError
        The text is not well-formed CGATS; the message names the line.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    return _Parser(text, source, allow_incomplete).parse()


def read_cgats(path: str | os.PathLike[str], *, allow_incomplete: bool = False) -> list[CGATSTable]:
    """Read every table of a CGATS file.

    Parameters
    ----------
    path
        The file. UTF-8 text, with Latin-1 accepted as a fallback.
    allow_incomplete
        As in :func:`parse_cgats`; trailing NUL bytes (left by a crash on some
        file systems) are then dropped as well.

    Returns
    -------
    list of CGATSTable

    Raises
    ------
    CGATSError
        The file is empty, binary, or not well-formed CGATS.
    OSError
        The file cannot be read.
    """
    raw = Path(path).read_bytes()
    dropped_nul = False
    if allow_incomplete and raw.endswith(b"\x00"):
        raw = raw.rstrip(b"\x00")
        dropped_nul = True
    nul = raw.find(b"\x00")
    if nul >= 0:
        line = raw.count(b"\n", 0, nul) + 1
        raise CGATSError("binary data (NUL byte), not a CGATS text file", path=path, line=line)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    tables = parse_cgats(text, source=str(path), allow_incomplete=allow_incomplete)
    if dropped_nul and tables[-1].dropped_lines == 0 and not tables[-1].complete:
        tables[-1].dropped_lines = 1
    return tables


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
    _check_name(name, "keyword name", _KEYWORD_NAME)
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
    _check_name(table.file_type, "file identifier", _IDENTIFIER)
    if not table.fields:
        raise CGATSError(f"{table.file_type} table has no fields")
    for name in table.fields:
        _check_name(name, "field name", _FIELD_NAME)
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
        _format_value(value, name in _QUOTED_FIELDS, f"value of field {name}")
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
