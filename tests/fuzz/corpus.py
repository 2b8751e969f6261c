"""A seeded corpus of hostile files: mutants of good ICC profiles, ``.ti3``/``.ti1``/``.cal``
files and journals, made afresh by each run (nothing is stored but this script).

Each mutant is one small, well-understood change to a good file: bytes flipped, the file
cut short, a header or tag-table field rewritten, a CGATS line dropped, doubled or given
a value that is not a number, a count that lies. :func:`make_corpus` writes them into a
folder and returns what to run on each: the ``calib`` command line a user would type.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Case", "make_corpus"]

#: Values a CGATS number field is replaced with.
HOSTILE_NUMBERS = (
    "nan", "inf", "-inf", "-0", "1e308", "-1e308", "", "x", "0x10", "1,5", "\xff", "99" * 40,
)  # fmt: skip


@dataclass(frozen=True)
class Case:
    """A mutant and the command that reads it."""

    kind: str
    argv: tuple[str, ...]


def _icc_mutants(good: bytes, rng: np.random.Generator, count: int) -> list[bytes]:
    mutants = []
    tag_count = struct.unpack(">I", good[128:132])[0]
    for index in range(count):
        data = bytearray(good)
        kind = index % 6
        if kind == 0:  # a few random bytes anywhere
            for offset in rng.integers(0, len(data), size=int(rng.integers(1, 8))):
                data[offset] = int(rng.integers(0, 256))
        elif kind == 1:  # cut short
            data = data[: int(rng.integers(0, len(data)))]
        elif kind == 2:  # a header field: size, version, class, colour space, PCS
            field = int(rng.choice([0, 8, 12, 16, 20, 36, 64, 68]))
            data[field : field + 4] = struct.pack(">I", int(rng.integers(0, 2**32)))
        elif kind == 3 and tag_count:  # a tag's offset or size in the tag table
            entry = 132 + 12 * int(rng.integers(0, tag_count)) + int(rng.choice([4, 8]))
            value = int(rng.choice([0, 1, len(data), 2**31, 2**32 - 1, int(rng.integers(0, 4096))]))
            data[entry : entry + 4] = struct.pack(">I", value)
        elif kind == 4 and tag_count:  # inside a tag's data: s15Fixed16 values, curve counts
            entry = 132 + 12 * int(rng.integers(0, tag_count))
            offset, size = struct.unpack(">II", data[entry + 4 : entry + 12])
            if offset + size <= len(data) and size > 12:
                where = offset + 8 + 4 * int(rng.integers(0, (size - 8) // 4))
                value = int(rng.choice([0, 0x80000000, 0x7FFFFFFF, int(rng.integers(0, 2**32))]))
                data[where : where + 4] = struct.pack(">I", value)
        else:  # the tag count
            data[128:132] = struct.pack(">I", int(rng.choice([0, 1, 1000, 2**31])))
        mutants.append(bytes(data))
    return mutants


def _line_mutants(text: str, rng: np.random.Generator, count: int) -> list[str]:
    lines = text.splitlines()
    data_start = lines.index("BEGIN_DATA") + 1
    data_end = lines.index("END_DATA") if "END_DATA" in lines else len(lines)  # a journal
    mutants = []
    for index in range(count):
        out = list(lines)
        kind = index % 6
        row = int(rng.integers(data_start, data_end))
        if kind == 0:  # a value that is not a number
            values = out[row].split()
            values[int(rng.integers(1, len(values)))] = str(rng.choice(HOSTILE_NUMBERS))
            out[row] = " ".join(values)
        elif kind == 1:  # a line dropped
            del out[int(rng.integers(0, len(out)))]
        elif kind == 2:  # a data row doubled (a duplicate sample id)
            out.insert(row, out[row])
        elif kind == 3:  # NUMBER_OF_SETS lies (a journal has none: a keyword block is cut)
            sets = [i for i, line in enumerate(out) if line.startswith("NUMBER_OF_SETS")]
            if sets:
                out[sets[0]] = f"NUMBER_OF_SETS {int(rng.choice([0, 1, 10**9, -3]))}"
            else:
                del out[next(i for i, line in enumerate(out) if line.startswith("END_TRISTIM"))]
        elif kind == 4:  # a row with a value too few or too many
            values = out[row].split()
            out[row] = " ".join(values[:-1] if rng.random() < 0.5 else [*values, "1.0"])
        else:  # cut short anywhere
            joined = "\n".join(out)
            return_at = int(rng.integers(0, len(joined)))
            mutants.append(joined[:return_at])
            continue
        mutants.append("\n".join(out) + "\n")
    return mutants


def make_corpus(
    folder: Path, seeds: dict[str, Path], *, per_kind: dict[str, int], seed: int
) -> list[Case]:
    """Write the mutants of each good file in ``seeds`` into ``folder``; return the cases.

    ``seeds`` maps a kind (``icc``, ``ti3``, ``ti1``, ``cal``, ``journal``) to a good file of
    that kind; ``per_kind[kind]`` mutants are made of each.
    """
    rng = np.random.default_rng(seed)
    cases: list[Case] = []
    commands: dict[str, Callable[[str], tuple[str, ...]]] = {
        "icc": lambda f: ("info", f),
        "gamut": lambda f: ("gamut", f, "--json"),
        "ti3": lambda f: ("profile", f, "-o", f + ".icc", "--json"),
        "ti1": lambda f: ("measure", f, "-o", f + ".ti3", "--settle", "0.1", "--json"),
        "cal": lambda f: ("_read_cal", f),
        "journal": lambda f: ("calibrate", "--resume", f, "-o", f + ".icc", "--json"),
    }
    for kind, good in seeds.items():
        suffix = {"icc": ".icc", "gamut": ".icc", "journal": ".journal.ti3"}.get(kind, f".{kind}")
        if kind in ("icc", "gamut"):
            mutants: list[bytes] = _icc_mutants(good.read_bytes(), rng, per_kind[kind])
        else:
            text = good.read_text(encoding="utf-8")
            mutants = [
                m.encode("utf-8", "surrogateescape")
                for m in _line_mutants(text, rng, per_kind[kind])
            ]
        for index, data in enumerate(mutants):
            path = folder / f"{kind}-{index:03d}{suffix}"
            path.write_bytes(data)
            cases.append(Case(kind, commands[kind](str(path))))
    return cases
