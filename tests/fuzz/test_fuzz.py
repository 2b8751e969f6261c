"""Hostile files end in a one-line error or a valid result, in bounded time and memory.

A seeded corpus (:mod:`tests.fuzz.corpus`: a few hundred mutants of good ICC profiles,
``.ti3``, ``.ti1``, ``.cal`` files and journals) is run through the commands a user would
run on them, in one process under an address-space limit with a time bound per case
(:mod:`tests.fuzz.run_cases`). Every case must exit 0, or 1 or 2 with exactly one
``calib: error:`` line; never an internal error, an escaped exception or a time-out. The
readers also meet hypothesis' arbitrary bytes and text.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from profiles.errors import FileFormatError
from tests.fuzz.corpus import make_corpus
from tests.helpers import run_calib_in_process

ROOT = Path(__file__).resolve().parents[2]
#: The bounds every case must end within.
ADDRESS_SPACE_BYTES = 4 * 1024**3
CASE_SECONDS = 60
PER_KIND = {"icc": 80, "gamut": 30, "ti3": 30, "ti1": 10, "cal": 40, "journal": 10}


def _seeds(folder: Path) -> dict[str, Path]:
    """Good files of every kind, made here."""
    from drivers.sim import SimulatedDisplay
    from profiles.argyll import write_cal, write_ti1, write_ti3
    from profiles.icc import ParametricCurve, build_display_profile, write_profile

    display = SimulatedDisplay("ips")
    RGB = np.vstack(
        [np.eye(3), np.ones((1, 3)), np.zeros((1, 3)), np.random.default_rng(0).random((40, 3))]
    )
    write_ti3(folder / "good.ti3", RGB, display.XYZ_cd_m2(RGB), instrument="fuzz")
    write_ti1(folder / "good.ti1", RGB[:10])
    levels = np.linspace(0, 1, 16)
    write_cal(folder / "good.cal", np.column_stack([levels**0.9] * 3))
    colorants = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    )
    profile = build_display_profile(
        colorants_XYZ=colorants,
        white_XYZ=colorants.sum(axis=1),
        curves=[ParametricCurve(0, (2.2,)), ParametricCurve(0, (2.3,)), ParametricCurve(0, (2.1,))],
        luminance_cd_m2=100.0,
        description="fuzz seed",
    )
    write_profile(profile, folder / "good.icc")
    stopped = run_calib_in_process(
        "calibrate", "-o", "run.icc", "--patches", "8", "--verify", "4", "--settle", "0.1",
        "--sim-stop-after", "12", cwd=folder,
    )  # fmt: skip
    assert stopped.returncode == 1, stopped.stderr
    return {
        "icc": folder / "good.icc",
        "gamut": folder / "good.icc",
        "ti3": folder / "good.ti3",
        "ti1": folder / "good.ti1",
        "cal": folder / "good.cal",
        "journal": folder / "run.journal.ti3",
    }


def _limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE_BYTES, ADDRESS_SPACE_BYTES))


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> list[dict]:
    folder = tmp_path_factory.mktemp("fuzz")
    cases = make_corpus(folder, _seeds(folder), per_kind=PER_KIND, seed=2026)
    (folder / "cases.json").write_text(
        json.dumps([{"kind": c.kind, "argv": list(c.argv)} for c in cases])
    )
    run = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "fuzz" / "run_cases.py"), "cases.json",
         "results.json", str(CASE_SECONDS)],
        cwd=folder, capture_output=True, text=True, timeout=1800, preexec_fn=_limited,
        stdin=subprocess.DEVNULL,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads((folder / "results.json").read_text())


def test_the_corpus_is_a_few_hundred_mutants_of_every_kind(results: list[dict]) -> None:
    assert len(results) == sum(PER_KIND.values())
    assert {r["kind"] for r in results} == set(PER_KIND)
    # Not a corpus of files our readers all refuse: some mutants still read.
    assert any(r["code"] == 0 for r in results) and any(r["code"] == 1 for r in results)


def test_every_mutant_ends_in_one_line_error_or_a_result(results: list[dict]) -> None:
    bad = []
    for result in results:
        lines = [line for line in result["stderr"].splitlines() if line.startswith("calib: error")]
        fine = result["code"] == 0 or (result["code"] in (1, 2) and len(lines) == 1)
        if not fine or "internal error" in result["stderr"] or "Traceback" in result["stderr"]:
            bad.append(
                f"{' '.join(result['argv'])}: exit {result['code']}: {result['stderr'][-300:]}"
            )
    assert not bad, f"{len(bad)} of {len(results)} cases:\n" + "\n".join(bad[:20])


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=600))
def test_the_icc_reader_refuses_arbitrary_bytes_in_one_error(data: bytes) -> None:
    from profiles.icc import read_profile

    try:
        read_profile(data)
    except FileFormatError as exc:
        assert "\n" not in str(exc).strip()


@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.one_of(
            st.sampled_from(
                [
                    "CTI3",
                    "BEGIN_DATA",
                    "END_DATA",
                    "BEGIN_DATA_FORMAT",
                    "END_DATA_FORMAT",
                    "NUMBER_OF_SETS 2",
                    "NUMBER_OF_FIELDS 7",
                    "SAMPLE_ID RGB_R RGB_G RGB_B XYZ_X XYZ_Y XYZ_Z",
                    "1 100 100 100 95 100 108",
                    'KEYWORD "X"',
                    'DEVICE_CLASS "DISPLAY"',
                ]
            ),
            st.text(max_size=40),
        ),
        max_size=25,
    )
)
def test_the_cgats_reader_refuses_arbitrary_text_in_one_error(
    tmp_path_factory, lines: list[str]
) -> None:
    from profiles.argyll import read_ti3
    from profiles.cgats import read_cgats

    path = tmp_path_factory.mktemp("cgats") / "x.ti3"
    path.write_text("\n".join(lines), encoding="utf-8", errors="surrogateescape")
    for reader in (read_cgats, read_ti3):
        try:
            reader(path)
        except FileFormatError as exc:
            assert str(exc).strip()
