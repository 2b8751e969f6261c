"""Run ``calib`` command lines one after another in this process, each under a time bound.

    python tests/fuzz/run_cases.py CASES.json RESULTS.json SECONDS

The tests start this under an address-space limit, so a case that allocates without bound
fails with MemoryError (an internal error) instead of taking the machine. Each case is
``calib.cli.main(argv)`` as the ``calib`` command runs it; what it printed on stdout and
stderr and its exit status are recorded. ``_read_cal FILE`` reads a ``.cal`` file with our
reader (no command reads one yet). Besides the fuzz corpus, the hostile-profile and
bad-chart tests (tests/calib/test_gamut_hostile.py, test_fit_bounds.py) run their cases
through this, one process for all instead of one per case.
"""

from __future__ import annotations

import contextlib
import io
import json
import signal
import sys
import time


class CaseTimeout(Exception):
    pass


def _on_alarm(signum: int, frame: object) -> None:
    raise CaseTimeout


def run_one(argv: list[str], seconds: int) -> dict[str, object]:
    from calib.cli import main

    stderr, stdout = io.StringIO(), io.StringIO()
    start = time.monotonic()
    signal.alarm(seconds)
    try:
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(stdout):
            if argv[0] == "_read_cal":
                _read_cal(argv[1])
                code = 0
            else:
                main(argv)
                code = 0
    except SystemExit as exc:
        code = int(exc.code or 0) if not isinstance(exc.code, str) else 1
    except CaseTimeout:
        code, stderr = -1, io.StringIO(f"timed out after {seconds} s")
    except BaseException as exc:  # noqa: BLE001 - the very thing this looks for
        code = -2
        stderr.write(f"escaped: {type(exc).__name__}: {exc}")
    finally:
        signal.alarm(0)
    return {
        "argv": argv,
        "code": code,
        "stdout": stdout.getvalue(),
        "stderr": stderr.getvalue(),
        "s": time.monotonic() - start,
    }


def _read_cal(path: str) -> None:
    from profiles.argyll import read_cal
    from profiles.errors import FileFormatError

    try:
        read_cal(path)
    except FileFormatError as exc:
        print(f"calib: error: {' '.join(str(exc).split())}", file=sys.stderr)
        raise SystemExit(1) from None


def main() -> None:
    cases_path, results_path, seconds = sys.argv[1], sys.argv[2], int(sys.argv[3])
    signal.signal(signal.SIGALRM, _on_alarm)
    with open(cases_path, encoding="utf-8") as file:
        cases = json.load(file)
    results = [{"kind": case["kind"], **run_one(case["argv"], seconds)} for case in cases]
    with open(results_path, "w", encoding="utf-8") as file:
        json.dump(results, file)


if __name__ == "__main__":
    main()
