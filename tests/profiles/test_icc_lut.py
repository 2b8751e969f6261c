"""LUT tag types (mft2, mAB, mBA), tetrahedral interpolation, LUT profiles as referees read them.

Type layer: every reader/writer pair round-trips byte for byte; layouts follow
ICC.1 (offsets, CLUT header, u1Fixed15 PCS XYZ); malformed elements raise
:class:`ProfileError`. Referees: a synthetic LUT display profile (no fitted
model, see ``tests/calib/test_lut_model.py`` for those) read by LittleCMS (v4
and v2), ``xicclu`` and ``iccdump`` (v2).
"""

from __future__ import annotations

import re
import struct
import subprocess

import numpy as np
import pytest

from profiles import lcms
from profiles.icc.binary import ProfileError
from profiles.icc.build import build_lut_display_profile
from profiles.icc.curves import ParametricCurve, TabulatedCurve
from profiles.icc.lut import (
    CLUT,
    PCS_XYZ_SCALE,
    Lut16,
    LutAToB,
    LutBToA,
    PCS_encoded_to_XYZ,
    XYZ_to_PCS_encoded,
    lut16_from_lut,
    tetrahedral_weights,
)
from profiles.icc.profile import read_profile, write_profile
from profiles.icc.tags import LUT_TAG_SPECS, decode_tag, encode_tag, tag_type_for
from profiles.icc.types import read_type, write_type
from tests.helpers import TOLERANCE_ABSOLUTE_TESTS, TOLERANCE_FLOAT, require_tool

IDENTITY = (TabulatedCurve.identity(),) * 3
D50 = np.array([0.9642, 1.0, 0.8249])


def _tables(gammas=(2.2, 2.3, 2.4), entries=256) -> tuple[TabulatedCurve, ...]:
    return tuple(TabulatedCurve(np.linspace(0, 1, entries) ** g) for g in gammas)


def _clut(grid=5, outputs=3, seed=0, inputs=3) -> CLUT:
    return CLUT(np.random.default_rng(seed).random((grid,) * inputs + (outputs,)))


def _matrix_offset() -> np.ndarray:
    return np.column_stack([[[0.9, 0.05, 0.0], [0.02, 0.8, 0.1], [0.0, 0.1, 0.7]], [0.01, 0, 0.02]])


LUTS = {
    "mAB A-CLUT-B": LutAToB(IDENTITY, None, None, _clut(), _tables()),
    "mAB all five": LutAToB(
        (ParametricCurve(0, (1.125,)),) * 3, _matrix_offset(), _tables(), _clut(grid=3), _tables()
    ),
    "mAB B only": LutAToB(_tables()),
    "mAB 8-bit CLUT": LutAToB(IDENTITY, None, None, CLUT(_clut().table, precision=1), _tables()),
    "mBA B-CLUT-A": LutBToA(_tables(), None, None, _clut(grid=4), IDENTITY),
    "mBA all five": LutBToA(IDENTITY, _matrix_offset(), _tables(), _clut(grid=3), _tables()),
    "mft2": Lut16(_tables(entries=4096), _clut(grid=9), _tables(entries=2)),
    "mft2 matrix": Lut16(_tables(), _clut(), _tables(), matrix=_matrix_offset()[:, :3]),
}
SIGNATURE = {LutAToB: "mAB ", LutBToA: "mBA ", Lut16: "mft2"}


# -- tetrahedral interpolation -------------------------------------------------------


class TestTetrahedralWeights:
    def test_reference_values(self):
        indices, weights = tetrahedral_weights([[0.25, 0.5, 0.0], [1.0, 1.0, 1.0]], 2)
        assert indices.tolist() == [[0, 2, 6, 7], [0, 4, 6, 7]]
        np.testing.assert_allclose(weights, [[0.5, 0.25, 0.25, 0.0], [0, 0, 0, 1]])

    def test_affine_functions_are_exact(self, rng):
        g = 9
        axis = np.linspace(0, 1, g)
        nodes = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
        M = rng.normal(size=(3, 3))
        values = nodes @ M.T + [0.1, 0.2, 0.3]
        u = rng.random((500, 3))
        indices, weights = tetrahedral_weights(u, g)
        interpolated = np.einsum("nk,nkc->nc", weights, values[indices])
        np.testing.assert_allclose(interpolated, u @ M.T + [0.1, 0.2, 0.3], atol=TOLERANCE_FLOAT)

    def test_weights_are_barycentric_and_nodes_in_range(self, rng):
        u = np.vstack([rng.random((200, 3)), np.eye(3), np.zeros((1, 3)), np.ones((1, 3))])
        indices, weights = tetrahedral_weights(u, 5)
        np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=TOLERANCE_ABSOLUTE_TESTS)
        assert weights.min() >= 0 and indices.min() >= 0 and indices.max() < 125

    def test_nan_and_out_of_range(self):
        indices, weights = tetrahedral_weights([[np.nan, 0, 0], [-1, 2, 0.5]], 3)
        assert np.all(np.isnan(weights[0]))
        _, clipped = tetrahedral_weights([[0, 1, 0.5]], 3)
        np.testing.assert_allclose(weights[1], clipped[0])

    def test_needs_two_grid_points(self):
        with pytest.raises(ValueError, match="at least 2"):
            tetrahedral_weights([[0, 0, 0]], 1)


class TestCLUT:
    def test_nodes_are_returned_exactly(self):
        clut = _clut(grid=5)
        axis = np.linspace(0, 1, 5)
        nodes = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1)
        np.testing.assert_allclose(clut.evaluate(nodes), clut.table, atol=TOLERANCE_FLOAT)

    def test_quantised_to_its_precision(self):
        table = np.full((2, 2, 2, 3), 0.3)
        assert CLUT(table).table[0, 0, 0, 0] == round(0.3 * 65535) / 65535
        assert CLUT(table, precision=1).table[0, 0, 0, 0] == round(0.3 * 255) / 255

    def test_n_dimensional_input(self, rng):
        clut = _clut()
        u = rng.random((4, 5, 3))
        out = clut.evaluate(u)
        assert out.shape == (4, 5, 3)
        np.testing.assert_allclose(out[2, 3], clut.evaluate(u[2, 3]))

    @pytest.mark.parametrize(
        "table, precision, message",
        [
            (np.zeros((1, 2, 2, 3)), 2, "grid points"),
            (np.full((2, 2, 2, 3), 1.5), 2, r"\[0, 1\]"),
            (np.full((2, 2, 2, 3), np.nan), 2, "non-finite"),
            (np.zeros((2, 2, 2, 3)), 4, "precision"),
            (np.zeros(3), 2, "shape"),
        ],
    )
    def test_bad_tables(self, table, precision, message):
        with pytest.raises(ProfileError, match=message):
            CLUT(table, precision=precision)


# -- the types -----------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(LUTS))
def test_write_read_write_is_byte_exact_and_evaluates_alike(name, rng):
    value = LUTS[name]
    signature = SIGNATURE[type(value)]
    element = write_type(signature, value)
    assert element[:4] == signature.encode() and element[4:8] == bytes(4)
    decoded = read_type(element)
    assert type(decoded) is type(value)
    assert write_type(signature, decoded) == element
    x = rng.random((200, value.clut.input_channels if value.clut else 3))
    np.testing.assert_allclose(decoded.evaluate(x), value.evaluate(x), atol=TOLERANCE_FLOAT)


def test_mAB_layout():
    element = write_type("mAB ", LUTS["mAB A-CLUT-B"])
    inputs, outputs = element[8], element[9]
    offsets = struct.unpack(">5I", element[12:32])  # B, matrix, M, CLUT, A
    assert (inputs, outputs) == (3, 3)
    assert offsets[1] == offsets[2] == 0  # no matrix, no M curves
    assert all(offset % 4 == 0 for offset in offsets)
    clut = offsets[3]
    assert list(element[clut : clut + 16]) == [5, 5, 5] + [0] * 13
    assert element[clut + 16] == 2 and element[clut + 17 : clut + 20] == bytes(3)
    assert element[offsets[0] : offsets[0] + 4] == b"curv"
    assert element[offsets[4] : offsets[4] + 4] == b"curv"


def test_mft2_layout_and_first_input_slowest():
    table = np.zeros((2, 2, 2, 3))
    table[1, 0, 0] = [1.0, 0.0, 0.0]  # only the first input high: the last node block
    value = Lut16(_tables(entries=2), CLUT(table), _tables(entries=2))
    element = write_type("mft2", value)
    assert element[8:12] == bytes((3, 3, 2, 0))
    assert struct.unpack(">9i", element[12:48]) == (65536, 0, 0, 0, 65536, 0, 0, 0, 65536)
    assert struct.unpack(">2H", element[48:52]) == (2, 2)
    codes = struct.unpack(">24H", element[52 + 12 : 52 + 12 + 48])
    assert codes.index(65535) == 4 * 3  # node (1, 0, 0) is the fifth of eight


def test_pcs_xyz_encoding_is_u1Fixed15():
    assert PCS_XYZ_SCALE == 65535 / 32768
    codes = CLUT(XYZ_to_PCS_encoded(np.full((2, 2, 2, 3), 1.0))).codes
    assert codes[0, 0, 0, 0] == 0x8000
    np.testing.assert_allclose(PCS_encoded_to_XYZ(0x8000 / 65535), 1.0)
    assert XYZ_to_PCS_encoded([3.0, -1.0, 0.5]).tolist() == [1.0, 0.0, 0.5 / PCS_XYZ_SCALE]


@pytest.mark.parametrize(
    "signature, mutate, message",
    [
        ("mft2", lambda e: e[:60], "truncated"),
        ("mft2", lambda e: e[:10] + bytes([1]) + e[11:], "grid points"),
        ("mft2", lambda e: e[:48] + struct.pack(">H", 5000) + e[50:], "entries"),
        ("mft2", lambda e: e[:8] + bytes([0]) + e[9:], "channels"),
        ("mAB ", lambda e: e[:12] + bytes(4) + e[16:], "no B curves"),
        ("mAB ", lambda e: e[:-40], "truncated"),
        ("mAB ", lambda e: e[:8] + bytes([16]) + e[9:], "channels"),
    ],
)
def test_malformed_elements(signature, mutate, message):
    value = LUTS["mft2"] if signature == "mft2" else LUTS["mAB A-CLUT-B"]
    element = mutate(write_type(signature, value))
    with pytest.raises(ProfileError, match=message):
        read_type(element)


def test_malformed_CLUT_header_and_curve():
    element = bytearray(write_type("mAB ", LUTS["mAB A-CLUT-B"]))
    clut = struct.unpack(">I", element[24:28])[0]
    bad_precision = element.copy()
    bad_precision[clut + 16] = 3
    with pytest.raises(ProfileError, match="precision"):
        read_type(bytes(bad_precision))
    bad_curve = element.copy()
    a = struct.unpack(">I", element[28:32])[0]
    bad_curve[a : a + 4] = b"XYZ "
    with pytest.raises(ProfileError, match="'curv' or 'para'"):
        read_type(bytes(bad_curve))


def test_wrong_python_values():
    with pytest.raises(ProfileError, match="no writer"):
        write_type("mAB ", LUTS["mBA B-CLUT-A"])
    with pytest.raises(ProfileError, match="together"):
        LutAToB(IDENTITY, None, None, _clut(), None)
    with pytest.raises(ProfileError, match="together"):
        LutAToB(IDENTITY, _matrix_offset(), None)
    with pytest.raises(ProfileError, match="does not join"):
        LutAToB(IDENTITY, None, None, _clut(outputs=4), _tables())
    with pytest.raises(ProfileError, match="same number of entries"):
        Lut16((*_tables()[:2], TabulatedCurve((0.0, 1.0))), _clut(), _tables())


# -- tags ------------------------------------------------------------------------------


class TestLutTags:
    def test_types_by_version(self):
        assert tag_type_for("A2B0", LUTS["mAB A-CLUT-B"], 4) == "mAB "
        assert tag_type_for("B2A1", LUTS["mBA B-CLUT-A"], 4) == "mBA "
        assert tag_type_for("A2B0", LUTS["mft2"], 2) == "mft2"
        assert tag_type_for("B2A0", LUTS["mft2"], 4) == "mft2"
        with pytest.raises(ProfileError, match="v4 only"):
            tag_type_for("A2B0", LUTS["mAB A-CLUT-B"], 2)
        with pytest.raises(ProfileError, match="LutAToB"):
            tag_type_for("A2B0", LUTS["mBA B-CLUT-A"], 4)
        for signature in ("A2B0", "A2B1", "A2B2", "B2A0", "B2A1", "B2A2"):
            assert "mft1" in LUT_TAG_SPECS[signature].types_v2

    def test_tags_decode_and_foreign_types_stay_raw(self):
        element = encode_tag("A2B0", LUTS["mAB A-CLUT-B"], 4)
        assert isinstance(decode_tag("A2B0", element), LutAToB)
        lut8 = b"mft1" + bytes(60)  # lut8Type: permitted, not decoded
        assert decode_tag("A2B0", lut8) == lut8

    def test_lut16_from_lut_is_exact(self, rng):
        x = rng.random((300, 3))
        for name in ("mAB A-CLUT-B", "mBA B-CLUT-A"):
            lut = LUTS[name]
            np.testing.assert_allclose(
                lut16_from_lut(lut).evaluate(x), lut.evaluate(x), atol=TOLERANCE_FLOAT
            )
        b2a = LutBToA(IDENTITY, np.column_stack([np.eye(3) * 0.8, np.zeros(3)]), _tables(),
                      _clut(), IDENTITY)  # fmt: skip
        np.testing.assert_allclose(
            lut16_from_lut(b2a).evaluate(x), b2a.evaluate(x), atol=TOLERANCE_FLOAT
        )
        with pytest.raises(ProfileError, match="offset"):
            lut16_from_lut(LUTS["mBA all five"])


# -- a LUT display profile, as LittleCMS and ArgyllCMS read it -------------------------


def _synthetic_profile(version: int):
    """A non-additive display: XYZ = M·(d + 0.08·d_G·d_R ...), white at D50 after chad."""
    import colour

    g = 9
    axis = np.linspace(0, 1, g)
    drive = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1)
    primaries = colour.normalised_primary_matrix(
        np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]]), np.array([0.3127, 0.329])
    )
    white = primaries.sum(axis=1)
    chad = colour.adaptation.matrix_chromatic_adaptation_VonKries(white, D50, transform="Bradford")
    mixed = drive * (1 - 0.08 * drive[..., [1, 2, 0]]) + 0.002
    XYZ = mixed @ (chad @ primaries).T
    XYZ /= XYZ[-1, -1, -1, 1]
    a2b = LutAToB(IDENTITY, None, None, CLUT(XYZ_to_PCS_encoded(XYZ)), _tables(entries=4096))
    # B2A: PCS straight into a CLUT whose nodes hold the matrix inverse, clipped
    nodes = PCS_encoded_to_XYZ(np.stack(np.meshgrid(*[np.linspace(0, 1, 17)] * 3,
                                                    indexing="ij"), -1))  # fmt: skip
    RGB = np.clip(nodes @ np.linalg.inv(chad @ primaries).T, 0, 1) ** (1 / 2.2)
    b2a = LutBToA(IDENTITY, None, None, CLUT(RGB), IDENTITY)
    profile = build_lut_display_profile(
        a2b=a2b,
        b2a=b2a,
        colorants_XYZ=primaries,
        white_XYZ=white,
        curves=[TabulatedCurve(np.linspace(0, 1, 4096) ** 2.2)] * 3,
        luminance_cd_m2=120.0,
        description=f"tristim synthetic LUT v{version}",
        version=version,
    )
    return a2b, b2a, profile


def _Lab(XYZ: np.ndarray) -> np.ndarray:
    import colour

    return colour.XYZ_to_Lab(XYZ, colour.XYZ_to_xy(D50))


def _dE(XYZ_a: np.ndarray, XYZ_b: np.ndarray) -> np.ndarray:
    import colour

    return colour.delta_E(_Lab(XYZ_a), _Lab(XYZ_b), method="CIE 2000")


@pytest.fixture(scope="module")
def lut_profiles(tmp_path_factory):
    directory = tmp_path_factory.mktemp("lut")
    out = {}
    for version in (4, 2):
        a2b, b2a, profile = _synthetic_profile(version)
        out[version] = (a2b, b2a, write_profile(profile, directory / f"lut-v{version}.icc"))
    return out


@pytest.mark.parametrize("version", [4, 2])
def test_profile_reads_back_with_every_tag(lut_profiles, version, rng):
    a2b, b2a, path = lut_profiles[version]
    profile = read_profile(path)
    assert profile.validate() == []
    assert profile.version[0] == version
    expected = {4: (LutAToB, LutBToA), 2: (Lut16, Lut16)}[version]
    assert isinstance(profile.tags["A2B0"], expected[0])
    assert isinstance(profile.tags["B2A1"], expected[1])
    # intent 0 and 1 share one element
    table = {entry.signature: entry.offset for entry in profile.tag_table}
    assert table["A2B0"] == table["A2B1"] and table["B2A0"] == table["B2A1"]
    x = rng.random((100, 3))
    np.testing.assert_allclose(
        profile.tags["A2B0"].evaluate(x), a2b.evaluate(x), atol=TOLERANCE_FLOAT
    )
    if version == 4:
        assert profile.profile_id_valid


@pytest.mark.lcms
@pytest.mark.parametrize("version", [4, 2])
def test_littlecms_evaluates_as_we_do(lut_profiles, version, rng):
    a2b, b2a, path = lut_profiles[version]
    with lcms.open_profile(path) as handle:
        assert handle.is_clut("relative", "input") and handle.is_clut("relative", "output")
        assert handle.has_tag("A2B1") and handle.is_matrix_shaper
    axis = np.linspace(0, 1, 9)
    grid_RGB = np.stack(
        np.meshgrid(*[c.evaluate_inverse(axis) for c in a2b.a_curves], indexing="ij"), -1
    ).reshape(-1, 3)
    RGB = np.vstack([grid_RGB, rng.random((1000, 3))])
    ours = PCS_encoded_to_XYZ(a2b.evaluate(RGB))
    theirs = lcms.transform_RGB_to_XYZ(path, RGB)
    dE = _dE(ours, theirs)
    assert dE[: len(grid_RGB)].max() < 0.01
    # LittleCMS's 16-bit arithmetic: a code or so, up to ~0.15 ΔE2000 only near black
    assert np.percentile(dE, 99) < 0.05 and np.abs(ours - theirs).max() < 3 / 32768
    XYZ = ours[len(grid_RGB) :]
    back = lcms.transform_XYZ_to_RGB(path, XYZ)
    np.testing.assert_allclose(back, b2a.evaluate(XYZ_to_PCS_encoded(XYZ)), atol=2e-3)


@pytest.mark.argyll
def test_argyll_reads_and_evaluates_the_v2_profile(lut_profiles, rng):
    a2b, b2a, path = lut_profiles[2]
    output = subprocess.run(
        ["timeout", "20", require_tool("iccdump"), "-v3", str(path)],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, check=False,
    )  # fmt: skip
    text = output.stdout + output.stderr
    assert output.returncode == 0, text
    assert not re.search(r"warning|error|unable", text, re.IGNORECASE), text
    for signature in ("A2B0", "A2B1", "B2A0", "B2A1"):
        assert f"sig      '{signature}'\n  type     'mft2'" in text
    RGB = rng.random((300, 3))
    lines = "\n".join(" ".join(f"{v:.10f}" for v in row) for row in RGB) + "\n"
    result = subprocess.run(
        ["timeout", "20", require_tool("xicclu"), "-v0", "-ff", "-ir", "-px", str(path)],
        input=lines, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    theirs = np.array([[float(v) for v in line.split()[:3]] for line in result.stdout.splitlines()])
    ours = PCS_encoded_to_XYZ(a2b.evaluate(RGB))
    assert _dE(ours, theirs).max() < 0.01  # ArgyllCMS interpolates in floating point too
