"""Curves sampled into ``curv`` tables rise wherever the curve rises (no flat runs near black)."""

from __future__ import annotations

import numpy as np
import pytest

from profiles.icc.curves import ParametricCurve, TabulatedCurve
from profiles.icc.types import read_curv, write_curv


def _gog(gain: float, gamma: float, black: float) -> ParametricCurve:
    """c + (1 − c)·(g·X + 1 − g)^γ as a type 4 ``para``, as calib's GOG curve writes it."""
    scale = (1.0 - black) ** (1.0 / gamma)
    return ParametricCurve(4, (gamma, gain * scale, (1 - gain) * scale, 0.0, 0.0, black, black))


CURVES = {
    "GOG, black 47 codes": _gog(0.98, 2.3, 7e-4),
    "sRGB": ParametricCurve(3, (2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045)),
}


@pytest.mark.parametrize("name", list(CURVES))
def test_a_para_written_to_a_v2_curv_rises_and_stays_on_the_curve(name: str) -> None:
    curve = CURVES[name]
    table = read_curv(write_curv(curve))
    codes = table.codes.astype(int)
    assert np.all(np.diff(codes) >= 1)  # every entry a code above the last
    x = np.linspace(0.0, 1.0, 20001)
    assert np.abs(table.evaluate(x) - curve.evaluate(x)).max() * 65535 <= 1.5
    if name.startswith("GOG"):  # what it replaces: runs of one code near black
        assert np.any(np.diff(TabulatedCurve.from_curve(curve, 4096).codes.astype(int)) == 0)


def test_a_curve_too_flat_for_a_rising_table_keeps_the_plain_one() -> None:
    """A pure 2.2 power from 0 rises by 0.06 codes an entry at 1024 entries: no table of
    1024 or more entries can rise by a code an entry and stay on it, so it is sampled as
    before (the round trip of codes near black stays off there)."""
    curve = ParametricCurve(0, (2.2001,))
    table = TabulatedCurve.from_curve_increasing(curve)
    assert table == TabulatedCurve.from_curve(curve, 4096)


def test_a_flat_stretch_of_the_curve_itself_stays_flat() -> None:
    toe = ParametricCurve(1, (1.0, 1.25, -0.25))  # dark below X = 0.2, then a line
    table = TabulatedCurve.from_curve_increasing(toe)
    x = np.linspace(0.0, 1.0, len(table.values))
    assert np.all(table.codes[x < 0.19] == 0)
    assert np.all(np.diff(table.codes.astype(int))[x[1:] > 0.21] >= 1)
