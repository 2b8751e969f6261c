"""The crash-safe ``.ti3`` journal a measuring run appends its readings to (:class:`Ti3Journal`)."""

from __future__ import annotations

import io
import os
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType

import numpy as np
import numpy.typing as npt

from profiles.argyll.common import (
    TI3_FIELDS,
    _as_array,
    _as_unit_array,
    _check_sample_id,
    _real,
    _white_XYZ,
)
from profiles.argyll.lock import _fsync_directory, _lock, _open_appending, _unlock
from profiles.argyll.ti3 import _ti3_keywords, _ti3_row, read_ti3
from profiles.cgats import (
    CGATSError,
    CGATSTable,
    format_cgats_header,
    format_cgats_row,
    read_cgats,
    write_cgats,
)

__all__ = ["Ti3Journal"]


class Ti3Journal:
    """An append-only ``.ti3`` that keeps every reading through a crash.

    :meth:`create` writes the CGATS header up to ``BEGIN_DATA`` with
    ``NORMALIZED_TO_Y_100 "NO"`` (absolute cd/m², no ``NUMBER_OF_SETS``);
    :meth:`append` writes one data line and flushes and fsyncs it, so an
    interrupted run loses at most the line being written. Read a journal with
    ``read_ti3(path, allow_incomplete=True)``; continue it with
    :meth:`open_existing`. :meth:`finish` completes it as an ordinary absolute
    ``.ti3`` (``LUMINANCE_XYZ_CDM2``, ``NUMBER_OF_SETS``, ``END_DATA``);
    :meth:`close` alone leaves it open-ended, and the context manager only
    closes. Use the class methods; the constructor is internal.

    One writer at a time: a journal holds an advisory lock (``flock``, exclusive) on
    its file from :meth:`create` or :meth:`open_existing` until :meth:`close` or
    :meth:`finish`, and writes its PID to ``<journal>.lock`` beside it (removed on
    close; a stale one after a crash is simply overwritten, since the kernel drops the
    lock with the process). A second open of the same journal, in this process or
    another, raises :class:`~profiles.errors.FileInUseError` (*"run.ti3 is in use by
    PID 4242: ..."*) before it reads or changes anything. Lines are written with
    ``O_APPEND``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.ti3"
    >>> with Ti3Journal.create(path, instrument="sim", description="run") as journal:
    ...     journal.append("1", [1, 1, 1], [95.0, 100.0, 108.9])
    ...     journal.append("2", [0, 0, 0], [0.1, 0.1, 0.1])
    >>> read_ti3(path, allow_incomplete=True).XYZ_cd_m2[:, 1].tolist()
    [100.0, 0.1]
    """

    def __init__(self, path: Path, handle: io.FileIO, count: int) -> None:
        self._path = path
        self._handle: io.FileIO | None = handle
        self._count = count

    @classmethod
    def create(
        cls,
        path: str | os.PathLike[str],
        *,
        instrument: str,
        description: str,
        extra_keywords: Mapping[str, str] | None = None,
    ) -> Ti3Journal:
        """Start a new journal; refuse to overwrite an existing file.

        Parameters
        ----------
        path
            The journal file; must not exist (an interrupted journal is
            continued with :meth:`open_existing`, never overwritten).
        instrument
            The ``TARGET_INSTRUMENT`` keyword.
        description
            The ``DESCRIPTOR`` keyword.
        extra_keywords
            Further keywords, e.g. the plan identity ``{"TRISTIM_PLAN": ...}``.

        Raises
        ------
        FileExistsError
            ``path`` exists.
        FileInUseError
            Another open of it holds its lock (it was created a moment ago).
        ValueError
            Bad keywords.
        """
        path = Path(path)
        keywords = _ti3_keywords(
            description, instrument, extra_keywords, white_XYZ_cd_m2=None, normalized=False
        )
        try:
            header = format_cgats_header(CGATSTable("CTI3", keywords, list(TI3_FIELDS)))
        except CGATSError as error:
            raise ValueError(error.reason) from None
        handle = _open_appending(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL)
        try:
            _lock(handle, path)
        except BaseException:
            handle.close()
            raise
        try:
            cls._write_all(handle, header.encode("utf-8"))
            os.fsync(handle.fileno())
            _fsync_directory(path)
        except BaseException:
            handle.close()
            _unlock(path)
            raise
        return cls(path, handle, 0)

    @classmethod
    def open_existing(cls, path: str | os.PathLike[str]) -> Ti3Journal:
        """Continue an interrupted journal, cutting off a partial last line.

        Raises
        ------
        FileInUseError
            Another open of the journal holds its lock (another run writes it).
        CGATSError
            The file is not an unfinished journal (malformed, normalised, or
            already finished with ``END_DATA``).
        """
        path = Path(path)
        handle = _open_appending(path, os.O_RDWR)
        try:
            _lock(handle, path)
        except BaseException:
            handle.close()
            raise
        try:
            count = cls._prepare_existing(path, handle)
        except BaseException:
            handle.close()
            _unlock(path)
            raise
        return cls(path, handle, count)

    @classmethod
    def _prepare_existing(cls, path: Path, handle: io.FileIO) -> int:
        """Check a locked journal, cut a partial last line; return its reading count."""
        journal = read_ti3(path, allow_incomplete=True)
        tables = read_cgats(path, allow_incomplete=True)
        if journal.normalized:
            raise tables[0].fault(
                'not a journal: NORMALIZED_TO_Y_100 is "YES"; a journal holds cd/m²',
                keyword="NORMALIZED_TO_Y_100",
            )
        if len(tables) != 1 or journal.complete:
            raise tables[-1].fault(
                "not an unfinished journal: the readings already end with END_DATA",
                keyword="BEGIN_DATA",
            )
        raw = path.read_bytes()
        keep = len(raw.rstrip(b"\x00"))
        if journal.dropped_lines or keep < len(raw):
            keep = raw.rfind(b"\n", 0, keep) + 1
            handle.truncate(keep)
        if keep and raw[keep - 1 : keep] not in (b"\n", b"\r"):
            cls._write_all(handle, b"\n")
        os.fsync(handle.fileno())
        return len(journal.sample_ids)

    @staticmethod
    def _write_all(handle: io.FileIO, data: bytes) -> None:
        view = memoryview(data)
        while view:
            written = handle.write(view)
            view = view[written or 0 :]

    @property
    def path(self) -> Path:
        """Get the journal's path."""
        return self._path

    @property
    def closed(self) -> bool:
        """Get whether the journal is closed."""
        return self._handle is None

    def __len__(self) -> int:
        return self._count

    def append(self, sample_id: str, RGB: npt.ArrayLike, XYZ_cd_m2: npt.ArrayLike) -> None:
        """Write one reading and make it durable (flush and fsync) before returning.

        Parameters
        ----------
        sample_id
            One word without quotes, e.g. ``"17"``.
        RGB
            Device RGB, shape (3,), on [0, 1].
        XYZ_cd_m2
            The reading, shape (3,), absolute in cd/m².

        Raises
        ------
        ValueError
            The journal is closed, or bad values.
        """
        if self._handle is None:
            raise ValueError(f"{self._path}: journal is closed")
        rgb = _as_unit_array(np.reshape(np.asarray(RGB, dtype=np.float64), (1, -1)), "RGB")[0]
        xyz = _as_array(np.reshape(np.asarray(XYZ_cd_m2, dtype=np.float64), (1, -1)), "XYZ_cd_m2")
        line = format_cgats_row(TI3_FIELDS, _ti3_row(_check_sample_id(sample_id), rgb, xyz[0]))
        self._write_all(self._handle, line.encode("utf-8"))
        os.fsync(self._handle.fileno())
        self._count += 1

    def finish(self) -> Path:
        """Complete the journal as an ordinary absolute ``.ti3`` and close it.

        The file is replaced atomically by the same header and data lines plus
        ``LUMINANCE_XYZ_CDM2`` (the white reading, see :func:`write_ti3`),
        ``NUMBER_OF_SETS`` and ``END_DATA``; the readings' text is kept as is.

        Raises
        ------
        ValueError
            The journal is closed or holds no readings.
        """
        if self._handle is None:
            raise ValueError(f"{self._path}: journal is closed")
        if self._count == 0:
            raise ValueError(f"{self._path}: journal holds no readings to finish")
        try:  # still holding the lock, so no other run opens the journal meanwhile
            table = read_cgats(self._path, allow_incomplete=True)[0]
            journal = read_ti3(self._path, allow_incomplete=True)
            white = _white_XYZ(journal.RGB, journal.XYZ_cd_m2)
            keywords: dict[str, str] = {}
            for name, value in table.keywords.items():
                if name == "NORMALIZED_TO_Y_100" and white[1] > 0.0:
                    keywords["LUMINANCE_XYZ_CDM2"] = " ".join(_real(v) for v in white)
                keywords[name] = value
            table = CGATSTable(table.file_type, keywords, table.fields, table.rows)
            return write_cgats(self._path, [table])
        finally:
            self.close()

    def close(self) -> None:
        """Close the journal without finishing it (it stays resumable) and release its
        lock; idempotent."""
        if self._handle is not None:
            handle, self._handle = self._handle, None
            handle.close()
            _unlock(self._path)

    def __enter__(self) -> Ti3Journal:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
