"""Byte transport for serial instruments: any pyserial URL, reads with deadlines, one log.

The transport moves bytes and knows nothing of what they mean. It opens a device path or
any :func:`serial.serial_for_url` URL (``/dev/ttyUSB0``, ``COM3``, ``socket://host:port``,
``rfc2217://host:port``, ``loop://``, ``spy:///dev/ttyUSB0``), or takes an open port object,
and offers the few operations a request/reply protocol needs: flush stale input, write,
read an exact byte count, read up to a terminator, and drain until the line is quiet.
Every deadline is measured on a monotonic clock (:func:`time.monotonic` unless a
:class:`drivers.base.Clock` is injected), and every byte sent or received is logged at
DEBUG by this module's logger, the single choke point for wire traffic.
"""

from __future__ import annotations

import errno
import logging
import time
from typing import Any, Protocol

import serial

from drivers.base import Clock, Closing, DriverError, InstrumentTimeout, ProtocolError

__all__ = [
    "POLL_S",
    "NoReply",
    "PortDisconnected",
    "PortError",
    "SerialPortLike",
    "Transport",
    "TruncatedReply",
    "format_seconds",
    "open_port",
]

log = logging.getLogger(__name__)

#: Read timeout given to the port, s: reads return at least this often so that deadlines
#: are checked on our clock (changing a pyserial timeout reconfigures the port, so it is
#: set once and the deadline loop lives here).
POLL_S = 0.02


class PortError(DriverError):
    """The port cannot be opened, or failed while in use."""


class PortDisconnected(PortError):
    """The port went away while in use (USB unplugged, pseudo-terminal closed)."""


class TruncatedReply(ProtocolError):
    """The device started a reply but did not finish it before the deadline.

    Attributes
    ----------
    data
        The bytes that did arrive.
    """

    def __init__(self, message: str, data: bytes) -> None:
        super().__init__(message)
        self.data = data


class NoReply(InstrumentTimeout):
    """Nothing at all arrived before the deadline (the reply may have been lost).

    Drivers send the command once more after this (see
    :meth:`drivers.colorimeters.common.SerialColorimeter._transact`); a reply that started
    but did not finish is a :class:`TruncatedReply` instead.
    """


class SerialPortLike(Protocol):
    """The part of :class:`serial.SerialBase` a :class:`Transport` uses."""

    timeout: float | None
    baudrate: int

    @property
    def port(self) -> str | None: ...

    @property
    def is_open(self) -> bool: ...

    @property
    def in_waiting(self) -> int: ...

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes) -> int | None: ...

    def reset_input_buffer(self) -> None: ...

    def close(self) -> None: ...


class _MonotonicClock:
    """The default clock: :func:`time.monotonic`."""

    def monotonic(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:  # pragma: no cover - never used for waiting
        if seconds > 0:
            time.sleep(seconds)


def format_seconds(seconds: float) -> str:
    """Return a duration as people write it in messages: ``2.0``, ``0.5``, ``0.25``."""
    if seconds >= 0.1 and abs(round(seconds, 1) - seconds) < 1e-9:
        return f"{seconds:.1f}"
    return f"{seconds:.3g}"


def open_port(
    port: str,
    *,
    baudrate: int = 9600,
    bytesize: int = serial.EIGHTBITS,
    parity: str = serial.PARITY_NONE,
    stopbits: float = serial.STOPBITS_ONE,
    rtscts: bool = False,
    xonxoff: bool = False,
    write_timeout_s: float = 2.0,
) -> serial.SerialBase:
    """Open a serial port or pyserial URL with the given settings.

    Parameters
    ----------
    port
        Device path (``/dev/ttyUSB0``, ``COM3``) or a pyserial URL (``socket://host:port``,
        ``rfc2217://host:port``, ``loop://``, ``spy://PORT``).
    baudrate, bytesize, parity, stopbits, rtscts, xonxoff
        Line settings (pyserial names and constants).
    write_timeout_s
        Longest a write may block, s.

    Returns
    -------
    serial.SerialBase
        The open port, its read timeout set to :data:`POLL_S`.

    Raises
    ------
    PortError
        If the URL is malformed or the port cannot be opened; the message names the port
        and the reason.
    """
    try:
        handle = serial.serial_for_url(port, do_not_open=True)
        handle.baudrate = baudrate
        handle.bytesize = bytesize
        handle.parity = parity
        handle.stopbits = stopbits
        handle.rtscts = rtscts
        handle.xonxoff = xonxoff
        handle.timeout = POLL_S
        handle.write_timeout = write_timeout_s
        handle.open()
    except (serial.SerialException, ValueError, OSError) as exc:
        raise PortError(f"cannot open {port}: {_open_reason(exc)}") from exc
    return handle


_OPEN_HINTS = {
    errno.ENOENT: "no such device (is the instrument plugged in? `calib devices` lists ports)",
    errno.ENODEV: "no such device (is the instrument plugged in? `calib devices` lists ports)",
    errno.EACCES: "permission denied (on Linux, add yourself to the dialout group)",
    errno.EBUSY: "the port is busy (another program is using it)",
}


def _open_reason(exc: BaseException) -> str:
    code = getattr(exc, "errno", None)
    if code in _OPEN_HINTS:
        return _OPEN_HINTS[code]
    return _reason(exc)


def _reason(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


class Transport(Closing):
    """Bytes to and from one instrument, with deadlines and DEBUG logging.

    Parameters
    ----------
    port
        A device path or pyserial URL (opened with ``settings``), or an open port object
        (used as is, except that its read timeout is set to :data:`POLL_S`). The transport
        owns the port from then on and closes it in :meth:`close`.
    device
        What is on the port, for messages (``"K-10"``).
    clock
        Time source for deadlines; defaults to :func:`time.monotonic`.
    **settings
        Line settings for :func:`open_port` when ``port`` is a string.

    Raises
    ------
    PortError
        If the port cannot be opened.
    """

    def __init__(
        self,
        port: str | SerialPortLike,
        *,
        device: str,
        clock: Clock | None = None,
        **settings: Any,
    ) -> None:
        self.device = device
        self._clock: Clock = clock if clock is not None else _MonotonicClock()
        if isinstance(port, str):
            self._port: SerialPortLike = open_port(port, **settings)
            self.name = port
        else:
            self._port = port
            self.name = str(getattr(port, "port", None) or getattr(port, "name", None) or port)
            if port.timeout != POLL_S:
                port.timeout = POLL_S
        self._pending = b""
        self._closed = False

    # -- context manager -------------------------------------------------------------------

    def __repr__(self) -> str:
        state = "open" if self.is_open else "closed"
        return f"Transport({self.device!r} on {self.name!r}, {state})"

    # -- state ----------------------------------------------------------------------------

    @property
    def is_open(self) -> bool:
        """Get whether the port is open."""
        return not self._closed and bool(self._port.is_open)

    @property
    def port(self) -> SerialPortLike:
        """Get the underlying port object."""
        return self._port

    @property
    def clock(self) -> Clock:
        """Get the clock deadlines are measured on."""
        return self._clock

    def monotonic(self) -> float:
        """Return the current time on the transport's clock, s."""
        return self._clock.monotonic()

    def set_baudrate(self, baudrate: int) -> None:
        """Set the baud rate of the open port (used when probing)."""
        try:
            self._port.baudrate = baudrate
        except (serial.SerialException, ValueError, OSError) as exc:
            raise PortError(f"cannot set {self.name} to {baudrate} baud: {_reason(exc)}") from exc
        log.debug("%s %s: %d baud", self.device, self.name, baudrate)

    def close(self) -> None:
        """Close the port (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._port.close()
        except (serial.SerialException, OSError) as exc:  # already gone: nothing to release
            log.debug("%s %s: close failed: %s", self.device, self.name, exc)
        log.debug("%s %s: closed", self.device, self.name)

    # -- I/O ------------------------------------------------------------------------------

    def _disconnected(self, exc: BaseException) -> PortDisconnected:
        return PortDisconnected(
            f"lost the connection to {self.device} on {self.name} ({_reason(exc)}): "
            "check the cable and that no other program uses the port"
        )

    def _check_open(self) -> None:
        if self._closed:
            raise PortError(f"{self.device} on {self.name} is closed")

    def flush_input(self) -> bytes:
        """Discard stale input (logged); return what was discarded, where it can be seen."""
        self._check_open()
        stale = self._pending
        self._pending = b""
        try:
            waiting = self._port.in_waiting
            if waiting:
                stale += self._port.read(waiting)
            self._port.reset_input_buffer()
        except (serial.SerialException, OSError) as exc:
            raise self._disconnected(exc) from exc
        if stale:
            log.debug("%s %s: discarded stale input %r", self.device, self.name, stale)
        return stale

    def write(self, data: bytes) -> None:
        """Send ``data``.

        Raises
        ------
        InstrumentTimeout
            If the port would not take the bytes within its write timeout.
        PortDisconnected
            If the port failed.
        """
        self._check_open()
        log.debug("%s %s > %r", self.device, self.name, data)
        try:
            self._port.write(data)  # no flush(): tcdrain can block forever on a dead UART
        except serial.SerialTimeoutException as exc:
            raise InstrumentTimeout(
                f"{self.device} on {self.name} did not accept {data!r} (write timed out): "
                "check the cable and flow control"
            ) from exc
        except (serial.SerialException, OSError) as exc:
            raise self._disconnected(exc) from exc

    def _read_some(self, size: int | None = None) -> bytes:
        """Return up to ``size`` bytes (``None``: what is there, at least one byte).

        Buffered bytes come first; otherwise one port read, which may come back empty
        after :data:`POLL_S`.
        """
        if self._pending:
            if size is None:
                chunk, self._pending = self._pending, b""
            else:
                chunk, self._pending = self._pending[:size], self._pending[size:]
            return chunk
        try:
            if size is None:
                size = max(1, int(self._port.in_waiting))
            return self._port.read(size)
        except (serial.SerialException, OSError) as exc:
            raise self._disconnected(exc) from exc

    def _unread(self, data: bytes) -> None:
        self._pending = data + self._pending

    def no_reply_error(self, timeout_s: float, what: str = "") -> NoReply:
        """Return the error for "nothing arrived within ``timeout_s``" (``what``: context)."""
        return NoReply(
            f"no reply from {self.device} on {self.name} within {format_seconds(timeout_s)} s"
            f"{what}: check that it is switched on and connected to this port"
        )

    def _truncated(self, data: bytes, timeout_s: float, what: str, expected: str) -> TruncatedReply:
        return TruncatedReply(
            f"incomplete reply from {self.device} on {self.name}{what}: got {data!r}, "
            f"{expected}, within {format_seconds(timeout_s)} s",
            data,
        )

    def read_exact(self, size: int, timeout_s: float, *, what: str = "") -> bytes:
        """Read exactly ``size`` bytes within ``timeout_s``.

        Parameters
        ----------
        size
            Byte count.
        timeout_s
            Deadline from now, s.
        what
            Context for messages (e.g. ``" to 'N5'"``).

        Raises
        ------
        InstrumentTimeout
            If nothing arrived.
        TruncatedReply
            If fewer than ``size`` bytes arrived.
        """
        self._check_open()
        deadline = self._clock.monotonic() + timeout_s
        data = b""
        while len(data) < size:
            chunk = self._read_some(size - len(data))
            if chunk:
                data += chunk
                continue
            if self._clock.monotonic() >= deadline:
                break
        self._log_rx(data)
        if not data:
            raise self.no_reply_error(timeout_s, what)
        if len(data) < size:
            raise self._truncated(data, timeout_s, what, f"{len(data)} of {size} bytes")
        return data

    def read_until(
        self,
        terminators: bytes,
        timeout_s: float,
        *,
        what: str = "",
        max_size: int = 65536,
    ) -> bytes:
        """Read up to and including the first byte in ``terminators``, within ``timeout_s``.

        Bytes after the terminator stay buffered for the next read.

        Raises
        ------
        InstrumentTimeout
            If nothing arrived.
        TruncatedReply
            If bytes arrived but no terminator (or more than ``max_size`` bytes).
        """
        self._check_open()
        deadline = self._clock.monotonic() + timeout_s
        data = b""
        while True:
            chunk = self._read_some()
            if chunk:
                for index, byte in enumerate(chunk):
                    if byte in terminators:
                        self._unread(chunk[index + 1 :])
                        data += chunk[: index + 1]
                        self._log_rx(data)
                        return data
                data += chunk
                if len(data) > max_size:
                    break
                continue
            if self._clock.monotonic() >= deadline:
                break
        self._log_rx(data)
        if not data:
            raise self.no_reply_error(timeout_s, what)
        names = " or ".join(repr(bytes([t])) for t in terminators)
        raise self._truncated(data, timeout_s, what, f"no {names} at the end")

    def skip(self, data: bytes) -> bool:
        """Drop ``data`` if it is the next input already received (no waiting).

        Used to swallow the LF of a CR LF line end, so it is not flushed as stale input.
        """
        self._check_open()
        if len(self._pending) < len(data):
            try:
                waiting = int(self._port.in_waiting)
                if waiting:
                    self._pending += self._port.read(waiting)
            except (serial.SerialException, OSError) as exc:
                raise self._disconnected(exc) from exc
        if self._pending.startswith(data):
            self._pending = self._pending[len(data) :]
            return True
        return False

    def read_byte(self, timeout_s: float, *, what: str = "") -> bytes:
        """Read one byte within ``timeout_s``.

        Raises
        ------
        InstrumentTimeout
            If nothing arrived.
        """
        return self.read_exact(1, timeout_s, what=what)

    def drain(self, quiet_s: float = 0.1, max_s: float = 2.0) -> bytes:
        """Read and discard input until none arrives for ``quiet_s`` (at most ``max_s``).

        Used to resynchronise after a garbled reply: the rest of it, or anything late,
        is swallowed before the command is sent again.
        """
        self._check_open()
        start = self._clock.monotonic()
        last = start
        data = b""
        while True:
            now = self._clock.monotonic()
            if now - last >= quiet_s or now - start >= max_s:
                break
            chunk = self._read_some()
            if chunk:
                data += chunk
                last = self._clock.monotonic()
        if data:
            log.debug("%s %s: drained %r", self.device, self.name, data)
        return data

    def _log_rx(self, data: bytes) -> None:
        if data:
            log.debug("%s %s < %r", self.device, self.name, data)
