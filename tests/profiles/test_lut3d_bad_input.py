"""Malformed 3-D LUT files: each gets one line naming the file, the line and the fault."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from profiles.lut3d import LUT3D, LUT3DError, identity_table, read_lut3d
from profiles.lut3d.cube import format_cube
from profiles.lut3d.eecolor import format_eecolor
from profiles.lut3d.threedl import format_3dl


def _rows(size: int) -> list[str]:
    return [line for line in format_cube(LUT3D(identity_table(size))).splitlines()[3:]]


CUBE_ROWS = _rows(2)  # eight data lines
CUBE = ['TITLE "bad"', "LUT_3D_SIZE 2", *CUBE_ROWS]  # data on lines 3..10


def cube(*, head: list[str] | None = None, rows: list[str] | None = None) -> str:
    return "\n".join([*(head if head is not None else CUBE[:2]), *(rows or CUBE_ROWS)]) + "\n"


def replaced(rows: list[str], index: int, value: str) -> list[str]:
    return [*rows[:index], value, *rows[index + 1 :]]


CUBE_CASES = {
    "data before the size": (cube(head=['TITLE "x"']), 2, "table data before LUT_3D_SIZE"),
    "no size at all": ('TITLE "x"\n# only a comment\n', 2, "no LUT_3D_SIZE line"),
    "too few entries": (cube(rows=CUBE_ROWS[:7]), 9, "ends after 7 of the 8 entries"),
    "too many entries": (cube(rows=[*CUBE_ROWS, "0 0 0"]), 11, "entry 9: more than the 8"),
    "not a number": (cube(rows=replaced(CUBE_ROWS, 4, "0.1 abc 0.3")), 7, "'abc' is not a number"),
    "NaN": (cube(rows=replaced(CUBE_ROWS, 5, "0.1 nan 0.3")), 8, "'0.1 nan 0.3' is not finite"),
    "infinity": (cube(rows=replaced(CUBE_ROWS, 0, "inf 0 0")), 3, "is not finite"),
    "two values": (
        cube(rows=replaced(CUBE_ROWS, 2, "0.5 0.5")),
        5,
        "2 values on a data line, not 3",
    ),
    "four values": (cube(rows=replaced(CUBE_ROWS, 7, "1 1 1 1")), 10, "4 values on a data line"),
    "domain min not below max": (
        cube(head=["LUT_3D_SIZE 2", "DOMAIN_MIN 0 0 0", "DOMAIN_MAX 1 0 1"]),
        3,
        "domain minimum (0.0, 0.0, 0.0) is not below maximum (1.0, 0.0, 1.0)",
    ),
    "domain max below the default min": (
        cube(head=["LUT_3D_SIZE 2", "DOMAIN_MAX 1 -1 1"]),
        2,
        "domain minimum (0.0, 0.0, 0.0) is not below maximum (1.0, -1.0, 1.0)",
    ),
    "input range reversed": (
        cube(head=["LUT_3D_SIZE 2", "LUT_3D_INPUT_RANGE 1 0"]),
        2,
        "domain minimum (1.0, 1.0, 1.0) is not below maximum (0.0, 0.0, 0.0)",
    ),
    "domain with two numbers": (cube(head=["LUT_3D_SIZE 2", "DOMAIN_MIN 0 0"]), 2, "2 values"),
    "domain NaN": (cube(head=["LUT_3D_SIZE 2", "DOMAIN_MAX 1 nan 1"]), 2, "is not finite"),
    "input range and domain": (
        cube(head=["LUT_3D_SIZE 2", "DOMAIN_MIN 0 0 0", "LUT_3D_INPUT_RANGE 0 1"]),
        3,
        "LUT_3D_INPUT_RANGE and DOMAIN_MIN/DOMAIN_MAX both given",
    ),
    "a 1-D LUT": (
        "LUT_1D_SIZE 2\n0 0 0\n1 1 1\n",
        1,
        "LUT_1D_SIZE: a 1-D LUT (or 1-D shaper) is not supported",
    ),
    "a 1-D shaper first": (cube(head=["LUT_1D_SIZE 2", "LUT_3D_SIZE 2"]), 1, "1-D"),
    "size over 129": (cube(head=["LUT_3D_SIZE 130"]), 1, "LUT_3D_SIZE 130 is over the maximum 129"),
    "size 1": (cube(head=["LUT_3D_SIZE 1"]), 1, "LUT_3D_SIZE 1 is under the minimum 2"),
    "size not an integer": (
        cube(head=["LUT_3D_SIZE 2.5"]),
        1,
        "LUT_3D_SIZE '2.5' is not an integer",
    ),
    "size twice": (
        cube(head=["LUT_3D_SIZE 2", "LUT_3D_SIZE 2"]),
        2,
        "LUT_3D_SIZE again (first on line 1)",
    ),
    "unknown keyword": (
        cube(head=["LUT_3D_SIZE 2", "LUT_4D_SIZE 2"]),
        2,
        "unknown keyword 'LUT_4D_SIZE'",
    ),
    "keyword after data": (
        cube(rows=[*CUBE_ROWS[:4], 'TITLE "late"', *CUBE_ROWS[4:]]),
        7,
        "keyword 'TITLE' after the table data",
    ),
    "unclosed title": (cube(head=['TITLE "open', "LUT_3D_SIZE 2"]), 1, "TITLE must be"),
}


def _check(error: LUT3DError, path: Path, line: int, fragment: str) -> None:
    message = str(error)
    assert "\n" not in message
    assert message.startswith(f"{path}:{line}: "), message
    assert fragment in message
    assert (error.path, error.line) == (str(path), line)


def test_cube_not_utf8_or_binary(tmp_path: Path) -> None:
    path = tmp_path / "bin.cube"
    path.write_bytes(b"LUT_3D_SIZE 2\n0 0 0\n\xff\xfe 0 0\n")
    with pytest.raises(LUT3DError) as caught:
        read_lut3d(path)
    _check(caught.value, path, 3, "not UTF-8 text")
    path.write_bytes(b"LUT_3D_SIZE 2\n\x00\x01\x02")
    with pytest.raises(LUT3DError) as caught:
        read_lut3d(path)
    _check(caught.value, path, 2, "a NUL byte")


def test_cube_accepts_what_the_specification_allows(tmp_path: Path) -> None:
    text = "\r\n".join(
        [
            "# leading comment",
            "",
            "LUT_3D_SIZE 2",
            'TITLE "after the size"',
            "LUT_3D_INPUT_RANGE -1 2",
            *CUBE_ROWS[:3],
            "# a comment in the data",
            "",
            *CUBE_ROWS[3:],
        ]
    )
    path = tmp_path / "ok.cube"
    path.write_text(text)
    lut = read_lut3d(path)
    assert (lut.title, lut.domain_min, lut.domain_max) == (
        "after the size",
        (-1.0,) * 3,
        (2.0,) * 3,
    )
    assert lut.comments == ("leading comment",)
    np.testing.assert_array_equal(lut.table, identity_table(2))


# -- .3dl --------------------------------------------------------------------------------

# Mesh on line 3, data on lines 4..30, then a blank line and the trailer "LUT8", "gamma 1.0".
THREEDL = format_3dl(LUT3D(identity_table(3)), 12).splitlines()


def threedl(lines: list[str]) -> str:
    return "\n".join(lines) + "\n"


THREEDL_CASES = {
    "empty": ("", 1, "no mesh line"),
    "mesh not at 0": (threedl(replaced(THREEDL, 2, "1 512 1023")), 3, "must start at 0"),
    "mesh top": (
        threedl(replaced(THREEDL, 2, "0 500 1000")),
        3,
        "ends at 1000, not 1023, 4095 or 65535",
    ),
    "uneven mesh": (threedl(replaced(THREEDL, 2, "0 300 1023")), 3, "not evenly spaced"),
    "mesh text": (threedl(replaced(THREEDL, 2, "0 x 1023")), 3, "must be integers"),
    "header size mismatch": (
        threedl(replaced(THREEDL, 1, "Mesh 2 12")),
        3,
        "3 mesh points, but 'Mesh 2' on line 2 says 5",
    ),
    "header bits": (threedl(replaced(THREEDL, 1, "Mesh 1 13")), 2, "output depth 13 bits"),
    "header form": (threedl(replaced(THREEDL, 1, "Mesh 1")), 2, "'Mesh <m> <bits>'"),
    "too few entries": (
        threedl(THREEDL[:-4] + THREEDL[-2:]),
        29,
        "ends after 26 of the 27 entries",
    ),
    "too many entries": (
        threedl(THREEDL[:-2] + ["0 0 0"] + THREEDL[-2:]),
        32,
        "entry 28: more than the 27",
    ),
    "not an integer": (threedl(replaced(THREEDL, 5, "0 12.5 0")), 6, "holds a non-integer"),
    "over the depth": (
        threedl(replaced(THREEDL, 6, "4096 0 0")),
        7,
        "'4096 0 0' is outside 0..4095 (12-bit output)",
    ),
    "negative": (threedl(replaced(THREEDL, 9, "0 -1 0")), 10, "is outside 0..4095"),
    "two values": (threedl(replaced(THREEDL, 4, "0 0")), 5, "2 values on a data line"),
    "a word in the data": (
        threedl(replaced(THREEDL, 8, "LUT16")),
        9,
        "keyword 'LUT16' after the table data",
    ),
    "mesh over 129": (
        "0 " + " ".join(str(round(i * 1023 / 129)) for i in range(1, 130)) + "\n",
        1,
        "over the maximum size 129",
    ),
}


# -- eeColor ------------------------------------------------------------------------------


@functools.cache
def eecolor_lines() -> tuple[str, ...]:
    return tuple(format_eecolor(LUT3D(identity_table(65))).splitlines())


EECOLOR_CASES = {
    "one line short": (lambda rows: rows[:-1], 262143, "ends after 262143 of the 262144 entries"),
    "one line more": (lambda rows: [*rows, rows[0]], 262145, "entry 262145: more than"),
    "five values": (
        lambda rows: replaced(rows, 10, "0 0 0 0 0"),
        11,
        "5 values on a data line, not 6",
    ),
    "off the grid": (
        lambda rows: replaced(rows, 20, " 0.5 0.51 0 0 0 0"),
        21,
        "input 0.5 0.51 0 is not a point k/64",
    ),
    "a point twice": (
        lambda rows: replaced(rows, 30, rows[29]),
        31,
        "input 0.000000 0.453125 0.000000 again",
    ),
    "output over 1": (
        lambda rows: replaced(rows, 40, rows[40][:27] + " 0 1.5 0"),
        41,
        "output 0 1.5 0 is outside 0..1",
    ),
    "NaN": (lambda rows: replaced(rows, 50, " 0 0 0 nan 0 0"), 51, "is not finite"),
}


def _eecolor(change: Callable[[list[str]], list[str]]) -> Callable[[], str]:
    return lambda: "\n".join(change(list(eecolor_lines()))) + "\n"


#: Every case by (file suffix, name): the content (or what makes it), the line, the fault.
CASES: dict[tuple[str, str], tuple[str | Callable[[], str], int, str]] = {
    **{(".cube", name): case for name, case in CUBE_CASES.items()},
    **{(".3dl", name): case for name, case in THREEDL_CASES.items()},
    **{
        (".txt", name): (_eecolor(change), *rest) for name, (change, *rest) in EECOLOR_CASES.items()
    },
}


@pytest.mark.parametrize(("suffix", "case"), sorted(CASES))
def test_malformed_file(tmp_path: Path, suffix: str, case: str) -> None:
    content, line, fragment = CASES[suffix, case]
    path = tmp_path / f"bad{suffix}"
    path.write_text(content if isinstance(content, str) else content())
    with pytest.raises(LUT3DError) as caught:
        read_lut3d(path)
    _check(caught.value, path, line, fragment)
