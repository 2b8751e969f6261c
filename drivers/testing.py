"""Byte-exact driver tests: a scripted port that plays (sent, reply) pairs, strictly.

:class:`ScriptedPort` stands in for a serial port. Each write must match the next
``sent`` bytes of the script exactly (else :class:`AssertionError` at once, showing
expected and received); the matching ``reply`` then becomes readable. A reply of ``None``
means the instrument stays silent. Reads never wait: when nothing is readable the port's
own :class:`~drivers.clock.SimulatedClock` advances by the read timeout, so a driver given
``clock=port.clock`` sees its deadlines expire instantly. :meth:`ScriptedPort.assert_done`
fails if a pair was not used or reply bytes were left unread.

Examples
--------
>>> from drivers.colorimeters.klein.k10 import K10
>>> script = [
...     (b"P0\\r", b"P0K-10-A  12345678<0>"),
...     (b"L0\\r", b"L0<0>"),
...     (b"J8\\r", b"J8<0>"),
...     (b"N5\\r", bytes.fromhex("4E355D5A0766AD074D2A07803C303E")),
... ]
>>> with expected_exchange(K10, script, averaging=False) as k10:
...     [round(v, 3) for v in k10.measure().XYZ_cd_m2]
[46.676, 51.338, 38.582]
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

import serial

from drivers.base import Reading
from drivers.clock import SimulatedClock

__all__ = ["Exchange", "FixedSource", "ScriptedPort", "expected_exchange", "open_fd_count"]

#: One step of a script: the exact bytes the driver must send, and the reply (or None).
Exchange = tuple[bytes, bytes | None]

D = TypeVar("D")


class ScriptedPort:
    """A fake serial port that plays a script of (sent, reply) pairs and nothing else.

    Parameters
    ----------
    exchanges
        The script, in order.
    name
        The port name drivers put in their messages.
    stale
        Bytes already waiting before the first write (to test flushing).

    Attributes
    ----------
    clock
        The port's simulated clock; pass it to the driver as ``clock``.
    sent
        Every byte string written, in order.
    discarded
        Bytes thrown away by :meth:`reset_input_buffer`.
    baudrates
        The baud rate after each change (the first entry is the initial one).
    """

    def __init__(
        self,
        exchanges: Iterable[Exchange],
        *,
        name: str = "scripted://",
        stale: bytes = b"",
    ) -> None:
        self._script: deque[Exchange] = deque()
        for pair in exchanges:
            sent, reply = pair
            if not isinstance(sent, bytes) or not (reply is None or isinstance(reply, bytes)):
                raise TypeError(f"an exchange is (bytes, bytes | None), got {pair!r}")
            self._script.append((sent, reply))
        self.port = name
        self.name = name
        self.clock = SimulatedClock()
        self.timeout: float | None = None
        self.write_timeout: float | None = None
        self._baudrate = 9600
        self.baudrates: list[int] = [self._baudrate]
        self._rx = bytearray(stale)
        self._unmatched = b""
        self.sent: list[bytes] = []
        self.discarded = b""
        self._open = True
        self._late: list[tuple[float, bytes]] = []

    # -- the pyserial surface a Transport uses ----------------------------------------------

    @property
    def is_open(self) -> bool:
        """Get whether the port is open."""
        return self._open

    @property
    def baudrate(self) -> int:
        """Get or set the baud rate (recorded in :attr:`baudrates`)."""
        return self._baudrate

    @baudrate.setter
    def baudrate(self, value: int) -> None:
        self._baudrate = int(value)
        self.baudrates.append(self._baudrate)

    @property
    def in_waiting(self) -> int:
        """Get the number of reply bytes readable now."""
        self._check_open()
        self._deliver_late()
        return len(self._rx)

    def arrive_at(self, time_s: float, data: bytes) -> None:
        """Make ``data`` readable once the clock reaches ``time_s`` (a late reply)."""
        self._late.append((float(time_s), bytes(data)))
        self._late.sort(key=lambda item: item[0])

    def _deliver_late(self) -> None:
        while self._late and self._late[0][0] <= self.clock.monotonic():
            self._rx += self._late.pop(0)[1]

    def _check_open(self) -> None:
        if not self._open:
            raise serial.PortNotOpenError()

    def write(self, data: bytes) -> int:
        """Take bytes from the driver; they must continue the script exactly."""
        self._check_open()
        data = bytes(data)
        self.sent.append(data)
        self._unmatched += data
        while self._unmatched:
            if not self._script:
                raise AssertionError(
                    f"unexpected write {self._unmatched!r}: the script is finished"
                )
            expected, reply = self._script[0]
            if len(self._unmatched) < len(expected):
                if expected.startswith(self._unmatched):
                    break  # the rest of the command is still to come
                raise AssertionError(f"expected the driver to send {expected!r}, got {data!r}")
            if not self._unmatched.startswith(expected):
                raise AssertionError(
                    f"expected the driver to send {expected!r}, got {self._unmatched!r}"
                )
            self._script.popleft()
            self._unmatched = self._unmatched[len(expected) :]
            if reply:
                self._rx += reply
        return len(data)

    def flush(self) -> None:
        """Do nothing (writes are delivered at once)."""

    def read(self, size: int = 1) -> bytes:
        """Return up to ``size`` readable bytes; with none, advance the clock a timeout."""
        self._check_open()
        self._deliver_late()
        if self._rx:
            chunk = bytes(self._rx[:size])
            del self._rx[:size]
            return chunk
        self.clock.advance(self.timeout if self.timeout else 0.01)
        return b""

    def reset_input_buffer(self) -> None:
        """Discard readable bytes (recorded in :attr:`discarded`)."""
        self._check_open()
        self.discarded += bytes(self._rx)
        self._rx.clear()

    def close(self) -> None:
        """Close the port."""
        self._open = False

    # -- checks -----------------------------------------------------------------------------

    @property
    def remaining(self) -> Sequence[Exchange]:
        """Get the exchanges not yet played."""
        return tuple(self._script)

    def assert_done(self) -> None:
        """Fail unless every exchange was played and every reply byte read."""
        problems = []
        if self._script:
            problems.append(f"exchanges not played: {list(self._script)!r}")
        if self._unmatched:
            problems.append(f"incomplete command sent: {self._unmatched!r}")
        if self._rx or self._late:
            unread = bytes(self._rx) + b"".join(data for _, data in self._late)
            problems.append(f"reply bytes never read: {unread!r}")
        if problems:
            raise AssertionError("; ".join(problems))


@contextmanager
def expected_exchange(
    driver_cls: Callable[..., D],
    exchanges: Iterable[Exchange],
    *,
    port_name: str = "scripted://",
    stale: bytes = b"",
    **options: Any,
) -> Iterator[D]:
    """Open ``driver_cls`` on a :class:`ScriptedPort`; on exit check the script was used up.

    Parameters
    ----------
    driver_cls
        A driver class (or factory) taking ``(port, *, clock=..., **options)``.
    exchanges
        The (sent, reply) script, including the session start.
    port_name
        Name of the scripted port, as it appears in messages.
    stale
        Bytes waiting before the first write.
    **options
        Further driver options.

    Yields
    ------
    object
        The open driver; it is closed on exit.

    Raises
    ------
    AssertionError
        On a write that departs from the script (at once), or on exit if exchanges or
        reply bytes are left over. Left-overs are not checked when the body raised.
    """
    port = ScriptedPort(exchanges, name=port_name, stale=stale)
    driver = driver_cls(port, clock=port.clock, **options)
    try:
        yield driver
    finally:
        close = getattr(driver, "close", None)
        if close is not None:
            close()
    port.assert_done()


class FixedSource:
    """A reading source for the simulated wire servers that returns set values.

    Parameters
    ----------
    XYZ_cd_m2
        What :meth:`measure` returns until changed, cd/m².
    integration_time_s
        The integration time it reports, s.

    Attributes
    ----------
    count
        Readings taken.
    """

    def __init__(
        self,
        XYZ_cd_m2: tuple[float, float, float] = (46.676, 51.338, 38.582),
        integration_time_s: float = 0.2,
    ) -> None:
        self.XYZ_cd_m2 = XYZ_cd_m2
        self.integration_time_s = integration_time_s
        self.count = 0

    def measure(self) -> Reading:
        """Return a reading of the set values."""
        self.count += 1
        X, Y, Z = self.XYZ_cd_m2
        return Reading(
            XYZ_cd_m2=(float(X), float(Y), float(Z)),
            timestamp_s=float(self.count),
            integration_time_s=self.integration_time_s,
            instrument="fixed source",
        )


def open_fd_count(path: str) -> int:
    """Return how many file descriptors of this process are open on ``path`` (Linux).

    Lets a test prove a driver closed its port, even after an error.
    """
    real = os.path.realpath(path)
    count = 0
    for name in os.listdir("/proc/self/fd"):
        try:
            if os.readlink(f"/proc/self/fd/{name}") == real:
                count += 1
        except OSError:
            continue
    return count
