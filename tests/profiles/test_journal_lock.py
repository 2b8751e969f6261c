"""Issue 12 item 2: one writer per journal (an advisory lock), lines appended with O_APPEND.

Two ``calibrate --resume J`` at once used to interleave rows until neither could read the
journal. ``flock`` locks belong to an open file description, so two :class:`Ti3Journal`
objects in one process conflict exactly as two processes do.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from profiles.argyll import Ti3Journal, lock_path, read_ti3
from profiles.errors import FileInUseError

WHITE = ([1.0, 1.0, 1.0], [95.0, 100.0, 108.9])
BLACK = ([0.0, 0.0, 0.0], [0.1, 0.1, 0.1])
HOLDER = textwrap.dedent(
    """
    import sys
    from profiles.argyll import Ti3Journal
    journal = Ti3Journal.open_existing(sys.argv[1])
    print("locked", flush=True)
    sys.stdin.readline()
    journal.append("2", [0, 0, 0], [0.1, 0.1, 0.1])
    journal.close()
    print("closed", flush=True)
    """
)


def started(path: Path) -> Ti3Journal:
    journal = Ti3Journal.create(path, instrument="sim", description="d")
    journal.append("1", *WHITE)
    return journal


def test_a_second_open_in_this_process_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "run.ti3"
    first = started(path)
    before = path.read_bytes()
    with pytest.raises(FileInUseError) as info:
        Ti3Journal.open_existing(path)
    message = str(info.value)
    assert message.startswith(f"{path} is in use by PID {os.getpid()}")
    assert "\n" not in message
    assert isinstance(info.value, OSError)  # the CLI prints OSErrors as one line
    assert path.read_bytes() == before
    first.append("2", *BLACK)  # the holder is not disturbed
    first.close()
    with Ti3Journal.open_existing(path) as again:  # free once closed
        assert len(again) == 2
    assert read_ti3(path, allow_incomplete=True).sample_ids == ["1", "2"]


def test_the_refused_open_changes_nothing(tmp_path: Path) -> None:
    """A partial last line (the holder is writing it) is not cut by the refused open."""
    path = tmp_path / "run.ti3"
    first = started(path)
    with path.open("ab") as raw:
        raw.write(b"2 0.0 0.0")  # what the holder had written so far
    before = path.read_bytes()
    with pytest.raises(FileInUseError):
        Ti3Journal.open_existing(path)
    assert path.read_bytes() == before
    first.close()


def test_the_pid_file_lives_as_long_as_the_journal(tmp_path: Path) -> None:
    path = tmp_path / "run.ti3"
    journal = started(path)
    assert lock_path(path) == tmp_path / "run.ti3.lock"
    assert lock_path(path).read_text().strip() == str(os.getpid())
    journal.close()
    assert not lock_path(path).exists()
    journal = Ti3Journal.open_existing(path)
    assert lock_path(path).exists()
    journal.finish()
    assert not lock_path(path).exists()
    assert read_ti3(path).complete
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.ti3"]


def test_a_failed_open_releases_the_lock(tmp_path: Path) -> None:
    path = tmp_path / "run.ti3"
    started(path).finish()
    with pytest.raises(ValueError, match="already end with END_DATA"):
        Ti3Journal.open_existing(path)
    assert not lock_path(path).exists()


def test_lines_are_appended_at_the_end_whoever_wrote_last(tmp_path: Path) -> None:
    """O_APPEND: a line written behind the journal's back is not overwritten."""
    path = tmp_path / "run.ti3"
    journal = started(path)
    with path.open("ab") as raw:
        raw.write(b"2 0.0 0.0 0.0 0.1 0.1 0.1\n")
    journal.append("3", *BLACK)
    journal.close()
    assert read_ti3(path, allow_incomplete=True).sample_ids == ["1", "2", "3"]


def holder(path: Path) -> subprocess.Popen[str]:
    process = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(path)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert process.stdout is not None
    assert process.stdout.readline().strip() == "locked"
    return process


def test_another_process_holding_the_journal(tmp_path: Path) -> None:
    path = tmp_path / "run.ti3"
    started(path).close()
    process = holder(path)
    try:
        with pytest.raises(FileInUseError, match=rf"is in use by PID {process.pid}:"):
            Ti3Journal.open_existing(path)
        output, _ = process.communicate("\n", timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=30)
    assert output.strip() == "closed"
    assert process.returncode == 0
    with Ti3Journal.open_existing(path) as journal:
        journal.append("3", *BLACK)
    assert read_ti3(path, allow_incomplete=True).sample_ids == ["1", "2", "3"]


def test_a_killed_holder_leaves_a_stale_pid_file_that_does_not_block(tmp_path: Path) -> None:
    path = tmp_path / "run.ti3"
    started(path).close()
    process = holder(path)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    assert lock_path(path).read_text().strip() == str(process.pid)  # stale
    with Ti3Journal.open_existing(path) as journal:  # the kernel dropped the lock
        assert lock_path(path).read_text().strip() == str(os.getpid())
        journal.append("2", *BLACK)
    assert not lock_path(path).exists()
