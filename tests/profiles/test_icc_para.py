"""``para`` curves of every function type (0-4): written, read back, and as LittleCMS evaluates.

Referees: LittleCMS through ``profiles.lcms`` (liblcms2) and ``transicc``; Pillow's
ImageCms opens the files when installed.
"""

from __future__ import annotations

import io
import re
import subprocess

import numpy as np
import pytest

from profiles import lcms
from profiles.icc import ParametricCurve, build_display_profile, read_profile, write_profile
from profiles.icc.types import read_para, write_para
from tests.helpers import require_tool

D50 = np.array([0.9642, 1.0, 0.8249])
#: One curve of each type, as a display's tone curve could be (Y(1) about 1).
PARA = {
    0: ParametricCurve(0, (2.2,)),
    1: ParametricCurve(1, (2.4, 1.05, -0.05)),
    2: ParametricCurve(2, (2.3, 0.97, 0.02, 0.002)),
    3: ParametricCurve(3, (2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045)),
    4: ParametricCurve(4, (2.35, 0.94, 0.05, 0.08, 0.04, 0.001, 0.001)),
}


def _Lab(XYZ: np.ndarray) -> np.ndarray:
    import colour

    return colour.XYZ_to_Lab(XYZ, colour.XYZ_to_xy(D50))


def _delta_E(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    import colour

    return colour.delta_E(a, b, method="CIE 2000")


def _profile_bytes(curves: list[ParametricCurve], version: int = 4) -> bytes:
    import colour

    primaries = np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]])
    matrix = colour.normalised_primary_matrix(primaries, np.array([0.3127, 0.3290]))
    profile = build_display_profile(
        colorants_XYZ=matrix,
        white_XYZ=matrix.sum(axis=1),
        curves=curves,
        luminance_cd_m2=120.0,
        description="tristim para types",
        version=version,
    )
    return profile.to_bytes()


def _RGB() -> np.ndarray:
    ramp = np.linspace(0, 1, 65)
    single = [np.column_stack([ramp * (i == j) for j in range(3)]) for i in range(3)]
    return np.vstack(
        [*single, np.repeat(ramp[:, None], 3, 1), np.random.default_rng(4).random((64, 3))]
    )


@pytest.mark.parametrize("function_type", sorted(PARA))
def test_every_para_type_reads_back_as_written(function_type):
    curve = PARA[function_type]
    back = read_para(write_para(curve))
    assert back.function_type == function_type
    np.testing.assert_allclose(back.params, curve.params, atol=2**-16)
    x = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(back.evaluate(x), curve.evaluate(x), atol=1e-4)


@pytest.mark.lcms
@pytest.mark.parametrize("types", [(0, 1, 2), (3, 4, 2), (4, 3, 1)])
def test_littlecms_evaluates_every_para_type_as_we_do(types):
    data = _profile_bytes([PARA[t] for t in types])
    written = read_profile(data)
    assert [c.function_type for c in written.curves] == list(types)
    RGB = _RGB()
    delta_E = _delta_E(lcms.transform_RGB_to_Lab(data, RGB), _Lab(written.RGB_to_XYZ(RGB)))
    assert delta_E.max() < 0.005, delta_E.max()


@pytest.mark.lcms
def test_transicc_evaluates_types_1_and_2_as_we_do(tmp_path):
    transicc = require_tool("transicc")
    path = write_profile(
        read_profile(_profile_bytes([PARA[1], PARA[2], PARA[1]])), tmp_path / "p.icc"
    )
    RGB = _RGB()
    lines = "\n".join(" ".join(f"{255 * v:.8f}" for v in rgb) for rgb in RGB) + "\n"
    result = subprocess.run(
        [transicc, f"-i{path}", "-o*Lab", "-t1", "-n"],
        input=lines,
        capture_output=True,
        text=True,
        timeout=20,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    rows = [
        [float(v) for v in re.findall(r"-?\d+\.\d+", line)] for line in result.stdout.splitlines()
    ]
    Lab = np.array([row for row in rows if len(row) == 3])
    assert Lab.shape == RGB.shape
    delta_E = _delta_E(Lab, _Lab(read_profile(path).RGB_to_XYZ(RGB)))
    assert delta_E.max() < 0.005, delta_E.max()


def test_a_v2_profile_holds_the_para_as_a_table_of_the_same_curve():
    data = _profile_bytes([PARA[3], PARA[4], PARA[2]], version=2)
    x = np.linspace(0, 1, 1001)
    for curve, written in zip((PARA[3], PARA[4], PARA[2]), read_profile(data).curves, strict=True):
        assert not isinstance(written, ParametricCurve)
        np.testing.assert_allclose(written.evaluate(x), curve.evaluate(x), atol=2e-5)


def test_pillow_opens_a_profile_of_para_curves():
    ImageCms = pytest.importorskip("PIL.ImageCms", reason="Pillow is not installed")
    profile = ImageCms.ImageCmsProfile(io.BytesIO(_profile_bytes(list(PARA.values())[2:])))
    assert profile.profile.version >= 4
