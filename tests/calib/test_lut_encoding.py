"""The ``lut`` model's A curves: tables that give every 16-bit input code its own CLUT input."""

from __future__ import annotations

import numpy as np

from calib.model.curves import PowerCurve
from calib.model.lut.encoding import a_curves, rising_table
from calib.model.matrix import MatrixDisplayModel
from profiles.icc.curves import TabulatedCurve

CODES = np.arange(65536) / 65535.0


def test_the_a_curves_rise_at_every_code_and_stay_near_the_shaper_curves():
    curves = (PowerCurve(2.2, 2e-4), PowerCurve(2.4, 8e-4), PowerCurve(2.6, 0.0))
    shaper = MatrixDisplayModel(method="matrix-gamma", matrix_cd_m2=np.eye(3), curves=curves)
    tables = a_curves(shaper)
    assert len({len(table.values) for table in tables}) == 1  # one mft2 holds them as they are
    for table, curve in zip(tables, curves, strict=True):
        shape = (curve.evaluate(CODES) - curve.black_share) / (1.0 - curve.black_share)
        assert np.all(np.diff(table.evaluate(CODES)) > 0)  # every code a CLUT input of its own
        assert np.abs(table.evaluate(CODES) - shape).max() * 65535 <= 2.5
        # what they replace: rounded one by one, 4096 entries show one input for many codes
        rounded = TabulatedCurve(shape[np.round(np.linspace(0, 65535, 4096)).astype(int)])
        assert np.sum(np.diff(rounded.evaluate(CODES)) == 0) > 100


def test_a_rising_table_keeps_a_flat_stretch_of_the_curve_flat():
    x = np.linspace(0.0, 1.0, 256)
    values = np.clip(1.25 * x - 0.25, 0.0, 1.0) ** 2.4  # dark below x = 0.2
    codes = rising_table(values).codes.astype(int)
    assert np.all(codes[x <= 0.2] == 0)
    assert np.diff(codes)[x[1:] > 0.2].min() >= 1
    # where the curve rises by more than a code an entry the table is the rounded one
    steep = x > 0.5
    assert np.array_equal(codes[steep], np.round(values[steep] * 65535).astype(int))
