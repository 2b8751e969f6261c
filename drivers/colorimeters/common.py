"""What every serial colorimeter driver shares: ownership of the port, the context
manager, and the one-retry-then-fail rule for garbled, truncated and lost replies."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any, TypeVar

from drivers.base import Clock, Closing, Reading
from drivers.colorimeters.errors import GarbledReply
from drivers.transport import NoReply, SerialPortLike, Transport, TruncatedReply

__all__ = ["SerialColorimeter"]

log = logging.getLogger(__name__)

T = TypeVar("T")


class SerialColorimeter(Closing):
    """Base of the serial drivers: owns a :class:`~drivers.transport.Transport`.

    Subclasses set :attr:`device` and the line settings, implement :meth:`_start` (the
    session start, which sets :attr:`_identity`) and :meth:`measure`.

    Parameters
    ----------
    port
        Device path, pyserial URL or open port object.
    clock
        Time source for deadlines and reading timestamps; defaults to
        :func:`time.monotonic`.
    **settings
        Line settings passed to :func:`drivers.transport.open_port`.

    Raises
    ------
    drivers.base.DriverError
        If the port cannot be opened or the instrument does not identify itself; the port
        is closed again before the error propagates.
    """

    #: Instrument name for messages, until the instrument names itself.
    device = "instrument"
    #: Silence that ends a resynchronisation drain, s.
    resync_quiet_s = 0.1

    def __init__(self, port: str | SerialPortLike, *, clock: Clock | None = None, **settings: Any):
        self._identity = self.device
        self._transport = Transport(port, device=self.device, clock=clock, **settings)
        try:
            self._start()
        except BaseException:
            self._transport.close()
            raise

    def _start(self) -> None:
        raise NotImplementedError

    def measure(self) -> Reading:
        """Take one reading of the current patch."""
        raise NotImplementedError

    # -- contract ---------------------------------------------------------------------------

    @property
    def identity(self) -> str:
        """Get the instrument identity (make, model, serial number, firmware where known)."""
        return self._identity

    @property
    def port_name(self) -> str:
        """Get the name of the port the instrument is on."""
        return self._transport.name

    @property
    def is_open(self) -> bool:
        """Get whether the port is still open."""
        return self._transport.is_open

    @property
    def transport(self) -> Transport:
        """Get the transport (for diagnostics; the driver owns it)."""
        return self._transport

    def close(self) -> None:
        """Release the instrument: close the port (idempotent)."""
        self._transport.close()

    def __repr__(self) -> str:
        state = "open" if self.is_open else "closed"
        return f"{type(self).__name__}({self._identity!r} on {self.port_name!r}, {state})"

    # -- sequencing -------------------------------------------------------------------------

    def _where(self) -> str:
        return f"{self._transport.device} on {self._transport.name}"

    def _transact(
        self,
        command: bytes,
        receive: Callable[[], T],
        *,
        label: str,
        resend: bool = True,
    ) -> T:
        """Flush stale input, send ``command``, and return ``receive()``.

        One failed attempt is repaired by sending ``command`` once more:

        * a garbled or truncated reply (:class:`GarbledReply`, :class:`TruncatedReply`)
          triggers one resynchronisation (drain until quiet, send again);
        * no reply at all (:class:`~drivers.transport.NoReply`, a reply lost on the way)
          drains the line the same way (a late reply is swallowed, not taken for the
          answer to the next command) and sends the command again, unless ``resend`` is
          false (where silence is an ordinary answer, as while probing baud rates).

        A second failure of either kind raises: :class:`GarbledReply` naming both, or the
        second :class:`~drivers.transport.NoReply` unchanged ("no reply from ... within
        ... s"). Instrument errors and other timeouts (an ``<ACK>`` without its ``<BEL>``)
        pass through at once.
        """
        first: Exception | None = None
        for _attempt in range(2):
            self._transport.flush_input()
            self._transport.write(command)
            try:
                return receive()
            except (GarbledReply, TruncatedReply) as exc:
                if first is not None:
                    raw = bytes(getattr(exc, "raw", None) or getattr(exc, "data", b"") or b"")
                    again = (
                        "after sending it again (the first got no reply)"
                        if isinstance(first, NoReply)
                        else "again after resynchronising"
                    )
                    raise GarbledReply(
                        f"{self._where()} sent a garbled reply to {label!r} {again} "
                        f"({exc}); check the cable, the port and that no other program uses it",
                        raw,
                    ) from exc
                first = exc
                log.info("%s: %s; resynchronising and retrying %r", self._where(), exc, label)
            except NoReply as exc:
                if first is not None or not resend:
                    raise
                first = exc
                reason = str(exc).partition(": check")[0]
                log.info("%s; sending %r once more", reason, label)
            self._transport.drain(self.resync_quiet_s)
        raise AssertionError("unreachable")  # pragma: no cover
