"""A CGATS table in memory (:class:`CGATSTable`), its error, and the format's lexical rules."""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from profiles.errors import FileFormatError

__all__ = [
    "FIELD_NAME",
    "IDENTIFIER",
    "INTEGER",
    "KEYWORD_NAME",
    "LINE_BREAK",
    "NON_FINITE",
    "NUMBER",
    "NUMERIC_FIELD_PREFIXES",
    "QUOTED_FIELDS",
    "RESERVED_WORDS",
    "STRING_FIELDS",
    "CGATSError",
    "CGATSTable",
    "is_numeric_field",
]

NDArrayFloat = npt.NDArray[np.float64]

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
#: Fields ArgyllCMS writes quoted.
QUOTED_FIELDS = frozenset({"SAMPLE_NAME", "SAMPLE_LOC"})

# The CGATS.17 lexical rules, shared by the reader and the writer.
IDENTIFIER = re.compile(r"[A-Za-z0-9][^\s\"#]*\Z")
KEYWORD_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
FIELD_NAME = re.compile(r"[A-Za-z0-9_][^\s\"#]*\Z")
INTEGER = re.compile(r"[0-9]+\Z")
NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity|1\.#(?:inf|ind|qnan|snan)[0-9]*)\Z", re.I)
LINE_BREAK = re.compile(r"\r\n|\r|\n")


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
        if NUMBER.match(text):
            value = float(text)
            if math.isfinite(value):
                return value
        if NON_FINITE.match(text) or NUMBER.match(text):
            raise self.fault(f"non-finite value {text!r} in field {name}", row=row)
        raise self.fault(f"non-numeric value {text!r} in numeric field {name}", row=row)


def is_numeric_field(name: str) -> bool:
    return name not in STRING_FIELDS and name.startswith(NUMERIC_FIELD_PREFIXES)
