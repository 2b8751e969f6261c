"""Reading CGATS text: a tokenizer and a line-oriented parser, one instance per file."""

from __future__ import annotations

import os
from pathlib import Path

from profiles.cgats.table import (
    FIELD_NAME,
    IDENTIFIER,
    INTEGER,
    KEYWORD_NAME,
    LINE_BREAK,
    NUMBER,
    RESERVED_WORDS,
    CGATSError,
    CGATSTable,
    is_numeric_field,
)

__all__ = ["parse_cgats", "read_cgats"]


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
        self.lines = LINE_BREAK.split(text)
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
            if is_numeric_field(field_name):
                for r, row in enumerate(table.rows):
                    table._number(row[column], field_name, r)
        return table

    def parse_identifier(self, number: int) -> CGATSTable:
        """Read the file-type identifier line that starts table ``number``."""
        try:
            tokens: list[str] = _tokenize(self.lines[self.i])
        except _LineFault:
            tokens = []
        if len(tokens) != 1 or not IDENTIFIER.match(tokens[0]) or tokens[0] in RESERVED_WORDS:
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
            if len(tokens) == 1 and head.startswith("BEGIN_") and KEYWORD_NAME.match(head):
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
            if len(tokens) != 2 or not INTEGER.match(tokens[1]):
                value = " ".join(tokens[1:])
                raise self.error(f"{head} must be a non-negative integer, found {value!r}")
            if head in table.lines:
                raise self.error(f"second {head} in {name}")
            table.lines[head] = self.i + 1
            declared[head] = int(tokens[1])
            return
        if head == "KEYWORD":
            if len(tokens) != 2 or not KEYWORD_NAME.match(tokens[1]):
                raise self.error('KEYWORD must declare one name, as in KEYWORD "NAME"')
            return
        if NUMBER.match(head) or not KEYWORD_NAME.match(head):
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
                if not FIELD_NAME.match(token) or token in RESERVED_WORDS:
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
