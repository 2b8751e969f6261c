"""Issue 12 item 3: written files keep the umask's mode, and a failed write leaves nothing.

Atomic writes used to go through :func:`tempfile.mkstemp`, whose 0600 survived the rename:
under umask 022 every ``.icc``, ``.ti3`` and finished journal came out owner-only, and
overwriting a 0644 profile made it 0600.
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from profiles.argyll import Ti3Journal, read_ti3, write_ti3
from profiles.atomic import write_atomic
from profiles.icc import ParametricCurve, build_display_profile, write_profile
from profiles.icc.profile import read_profile

COLORANTS = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
RGB = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
XYZ = np.array([[95.0, 100.0, 108.9], [0.1, 0.1, 0.1], [41.0, 21.0, 2.0]])


@pytest.fixture
def umask_022() -> Iterator[None]:
    old = os.umask(0o022)
    try:
        yield
    finally:
        os.umask(old)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


def profile_bytes_written(path: Path) -> Path:
    profile = build_display_profile(
        colorants_XYZ=COLORANTS,
        white_XYZ=COLORANTS.sum(axis=1),
        curves=[ParametricCurve(0, (2.2,))] * 3,
        luminance_cd_m2=120.0,
        description="mode test",
    )
    return write_profile(profile, path)


def test_icc_profile_is_0644_under_umask_022(tmp_path: Path, umask_022: None) -> None:
    path = profile_bytes_written(tmp_path / "display.icc")
    assert mode(path) == 0o644
    assert read_profile(path).description == "mode test"
    assert leftovers(tmp_path) == []


def test_ti3_is_0644_under_umask_022(tmp_path: Path, umask_022: None) -> None:
    path = write_ti3(tmp_path / "run.ti3", RGB, XYZ)
    assert mode(path) == 0o644
    assert read_ti3(path).XYZ_cd_m2.shape == (3, 3)


def test_finished_journal_is_0644_under_umask_022(tmp_path: Path, umask_022: None) -> None:
    path = tmp_path / "run.journal.ti3"
    journal = Ti3Journal.create(path, instrument="sim", description="run")
    for index, (rgb, xyz) in enumerate(zip(RGB, XYZ), start=1):
        journal.append(str(index), rgb, xyz)
    assert mode(path) == 0o644  # while it is written
    journal.finish()
    assert mode(path) == 0o644
    assert read_ti3(path).complete
    assert leftovers(tmp_path) == []


def test_a_stricter_umask_is_honoured(tmp_path: Path) -> None:
    old = os.umask(0o077)
    try:
        path = write_atomic(tmp_path / "private.icc", b"x")
    finally:
        os.umask(old)
    assert mode(path) == 0o600


@pytest.mark.parametrize("existing_mode", [0o644, 0o640, 0o664])
def test_overwriting_keeps_the_existing_file_s_mode(tmp_path: Path, existing_mode: int) -> None:
    path = tmp_path / "display.icc"
    path.write_bytes(b"old")
    path.chmod(existing_mode)
    old = os.umask(0o077)  # the replaced file's mode wins over the umask
    try:
        profile_bytes_written(path)
    finally:
        os.umask(old)
    assert mode(path) == existing_mode
    assert path.read_bytes() != b"old"
    assert leftovers(tmp_path) == []


def test_a_failed_rename_removes_the_temporary_file(tmp_path: Path) -> None:
    target = tmp_path / "taken"
    target.mkdir()
    (target / "inside").write_text("keeps the directory non-empty")
    with pytest.raises(OSError) as info:
        write_atomic(target, b"data")
    assert str(target) in str(info.value)
    assert ".tmp" not in str(info.value)
    assert leftovers(tmp_path) == []


def test_a_full_disk_removes_the_temporary_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_space(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", no_space)
    path = tmp_path / "display.icc"
    with pytest.raises(OSError, match="No space left on device") as info:
        write_atomic(path, b"data")
    assert info.value.errno == errno.ENOSPC
    assert info.value.filename == str(path)
    monkeypatch.undo()
    assert leftovers(tmp_path) == []
    assert not path.exists()


def test_an_interrupted_write_removes_the_temporary_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(fd: int) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", interrupted)
    path = tmp_path / "display.icc"
    path.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, b"new")
    monkeypatch.undo()
    assert leftovers(tmp_path) == []
    assert path.read_bytes() == b"old"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_a_read_only_directory_names_the_target(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(PermissionError) as info:
            write_ti3(folder / "run.ti3", RGB, XYZ)
        assert info.value.filename == str(folder / "run.ti3")
        assert list(folder.iterdir()) == []
    finally:
        folder.chmod(0o755)


def test_a_serialiser_that_raises_writes_nothing(tmp_path: Path) -> None:
    path = tmp_path / "run.ti3"
    with pytest.raises(ValueError):
        write_ti3(path, RGB, XYZ[:, :2])  # readings of the wrong shape
    assert list(tmp_path.iterdir()) == []


def test_a_missing_directory_names_the_target(tmp_path: Path) -> None:
    path = tmp_path / "no such folder" / "display.icc"
    with pytest.raises(FileNotFoundError) as info:
        write_atomic(path, b"data")
    assert info.value.filename == str(path)
    assert list(tmp_path.iterdir()) == []
