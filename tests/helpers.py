"""Helpers shared by the tests (import as ``tests.helpers``)."""

from __future__ import annotations

import contextlib
import io
import json
import os
import resource
import shutil
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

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


def run_calib_in_process(
    *args: str, cwd: str | os.PathLike[str] | None = None
) -> subprocess.CompletedProcess[str]:
    """Run ``calib ARGS`` in this process, as :func:`run_calib` runs it in a child.

    ``calib.cli.main(ARGS)`` in ``cwd``, stdin empty, stdout and stderr captured (none a
    terminal, as for the child), its exit status from ``SystemExit``. For tests of a
    command's behaviour, not of its start: what the interpreter, the entry point and the
    imports do is what the tests that use :func:`run_calib` check. A test of a signal, a
    kill or a resource limit needs the child.
    """
    from calib.cli import main

    stdout, stderr = io.StringIO(), io.StringIO()
    code: int | str | None = 0
    previous, stdin = os.getcwd(), sys.stdin
    try:
        sys.stdin = io.StringIO()  # as stdin=DEVNULL: empty, not a terminal
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                main(list(args))
            except SystemExit as exc:
                code = exc.code
    finally:
        os.chdir(previous)
        sys.stdin = stdin
    if not isinstance(code, int):  # sys.exit(None) is 0, sys.exit("text") prints it and is 1
        if code is not None:
            stderr.write(f"{code}\n")
        code = 0 if code is None else 1
    return subprocess.CompletedProcess(["calib", *args], code, stdout.getvalue(), stderr.getvalue())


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


def modules_imported_by(commands: Sequence[Sequence[str]], cwd: Path) -> set[str]:
    """Run ``calib`` commands one after the other in a fresh interpreter (this checkout on
    its path, no site customisation of ours); return every module it imported.

    Each command must succeed (an assertion otherwise, with its stderr)."""
    code = (
        "import sys\n"
        "from calib.cli import main\n"
        f"for argv in {[list(c) for c in commands]!r}:\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit as exc:\n"
        "        assert not exc.code, (argv, exc.code)\n"
        "print(' '.join(sorted(sys.modules)))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code],
        cwd=cwd,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        timeout=CALIB_TIMEOUT_S,
        stdin=subprocess.DEVNULL,
    )
    assert result.returncode == 0, result.stderr
    imported = set(result.stdout.strip().splitlines()[-1].split())
    assert {"calib", "numpy"} <= imported  # what every command imports: the list is real
    return imported


def packages_imported_by(commands: Sequence[Sequence[str]], cwd: Path) -> set[str]:
    """The top-level packages :func:`modules_imported_by` ``commands`` imports."""
    return {name.split(".")[0] for name in modules_imported_by(commands, cwd)}


def require_tool(name: str) -> str:
    """Return the path of an external referee tool, or fail loudly.

    CI installs ArgyllCMS and LittleCMS; a missing tool is an error, not a skip.
    """
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is not installed (apt-get install argyll liblcms2-utils)")
    return path


def simulated_round_trip_readings(preset: str) -> tuple[Any, Any]:
    """Readings of a simulated display as bench/lookup_round_trip.py takes them: white and
    black twice, the primaries, 9 greys and 256 space-filling patches (RGB, XYZ cd/m²)."""
    import numpy as np

    from calib.patches import make_patch_set
    from calib.sequence import Runner
    from drivers.sim import make_simulation

    RGB = np.vstack(
        [
            np.ones((2, 3)),
            np.zeros((2, 3)),
            make_patch_set("primaries", 6),
            make_patch_set("grey", 9),
            make_patch_set("space-filling", 256, seed=0),
        ]
    )
    display, meter, generator = make_simulation(preset, seed=0)
    runner = Runner(generator, meter, display.clock, settle_time_s=display.settle_time_s())
    XYZ = np.array(
        [p.reading.XYZ_cd_m2 for p in runner.run(RGB, [str(i) for i in range(len(RGB))])]
    )
    return RGB, XYZ
