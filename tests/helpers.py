"""Helpers shared by the tests (import as ``tests.helpers``)."""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest

#: Shared tolerances: one place says how close "equal" is for each kind of comparison.
#: Computed values that should agree up to float rounding.
TOLERANCE_FLOAT = 1e-12
#: Smooth curves and interpolation weights compared with their closed forms.
TOLERANCE_ABSOLUTE_TESTS = 1e-7
#: Half a step of an ICC s15Fixed16Number: what encoding a matrix or XYZ may change.
TOLERANCE_S15F16 = 0.5 / 65536

ROOT = Path(__file__).resolve().parents[1]

#: How long one ``calib`` command may take in a test before it counts as hung, s.
CALIB_TIMEOUT_S = 300.0


def run_calib(
    *args: str,
    cwd: str | os.PathLike[str] | None = None,
    timeout_s: float = CALIB_TIMEOUT_S,
    env: dict[str, str] | None = None,
    preexec_fn: Callable[[], object] | None = None,
) -> subprocess.CompletedProcess[str]:
    """Run ``python -m calib ARGS`` as a user would (no terminal, no stdin); capture text.

    ``preexec_fn`` runs in the child before ``calib`` starts (e.g. to set a resource limit).
    """
    return subprocess.run(
        [sys.executable, "-m", "calib", *args],
        capture_output=True,
        text=True,
        errors="surrogateescape",  # a file name that is not UTF-8 comes back as it went in
        timeout=timeout_s,
        cwd=cwd,
        env=env,
        stdin=subprocess.DEVNULL,
        check=False,
        preexec_fn=preexec_fn,
    )


def run_calib_cases(
    folder: Path,
    cases: Sequence[Sequence[str]],
    *,
    case_timeout_s: int,
    address_space_bytes: int,
) -> list[subprocess.CompletedProcess[str]]:
    """Run each ``calib`` command line of ``cases`` in one child process, in ``folder``.

    The child (``tests/fuzz/run_cases.py``) runs ``calib.cli.main(argv)`` for one case after
    another, as the ``calib`` command runs it, each within ``case_timeout_s`` (a case past
    it has returncode -1, one whose exception escaped -2), all under an address-space limit
    of ``address_space_bytes``: the bounds one ``run_calib`` each would set, without paying
    the interpreter's and the imports' start for every case.
    """

    def limited() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (address_space_bytes, address_space_bytes))

    (folder / "cases.json").write_text(json.dumps([{"kind": "", "argv": list(c)} for c in cases]))
    run = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "fuzz" / "run_cases.py"), "cases.json",
         "results.json", str(case_timeout_s)],
        cwd=folder, capture_output=True, text=True, timeout=60 + case_timeout_s * len(cases),
        preexec_fn=limited, stdin=subprocess.DEVNULL, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    results = json.loads((folder / "results.json").read_text())
    return [
        subprocess.CompletedProcess(r["argv"], r["code"], r["stdout"], r["stderr"]) for r in results
    ]


def require_tool(name: str) -> str:
    """Return the path of an external referee tool, or fail loudly.

    CI installs ArgyllCMS and LittleCMS; a missing tool is an error, not a skip.
    """
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is not installed (apt-get install argyll liblcms2-utils)")
    return path
