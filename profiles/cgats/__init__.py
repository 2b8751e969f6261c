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

from profiles.cgats.reader import parse_cgats, read_cgats
from profiles.cgats.table import CGATSError, CGATSTable
from profiles.cgats.writer import format_cgats, format_cgats_header, format_cgats_row, write_cgats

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
