"""JETI specbos 1211 / 1201 driver (FTDI USB-serial, 8N1, baud rate probed).

Session start: ``*idn?`` at 921600, 115200 and 38400 baud in turn until one answers;
then ``*para:spnum?`` (serial number) and ``*vers?`` (firmware), both optional. Each
reading is ``*init`` (``<ACK>`` when accepted, ``<BEL>`` when done) and ``*fetch:XYZ``.
After a ``<NAK>`` the driver asks ``*stat:err?`` and raises the matching exception;
error 141 (wavelength range) narrows the range to 380-780 nm and measures once more.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from drivers.base import Clock, DriverError, InstrumentTimeout, Reading
from drivers.colorimeters.common import SerialColorimeter
from drivers.colorimeters.errors import (
    CommandRejected,
    GarbledReply,
    MeterError,
    OptionError,
    UnsupportedInstrument,
)
from drivers.colorimeters.jeti import codec
from drivers.transport import SerialPortLike, Transport, TruncatedReply, format_seconds

__all__ = ["Specbos"]

log = logging.getLogger(__name__)

#: ``*idn?`` timeout at each baud rate, s [A2].
PROBE_TIMEOUT_S = 0.5
#: Reply timeout of ordinary commands, s; the ``<ACK>`` of ``*init`` [O1 2 s].
COMMAND_TIMEOUT_S = 2.0
#: Time from ``<ACK>`` to ``<BEL>``, s: Argyll's measurement timeout, maximum integration
#: plus 10 s: 19.6 s for a 1211, 29.6 s for a 1201 [A2].
MEASURE_TIMEOUT_S = {"1211": 19.6, "1201": 29.6}
#: Optional identity queries (serial, firmware) wait this long at most, s.
OPTIONAL_TIMEOUT_S = 0.5

_NAK = "NAK"
_DONE = "done"


class Specbos(SerialColorimeter):
    """A JETI specbos 1211/1201; meets :class:`drivers.base.Colorimeter`.

    Parameters
    ----------
    port
        Device path (``/dev/ttyUSB0``), pyserial URL or open port object.
    timeout_s
        Reply timeout of every command, s (the probe at each baud rate included);
        ``None`` uses the reference values (0.5 s probe, 2 s replies, 19.6 s measuring).
    clock
        Time source for deadlines and timestamps; defaults to :func:`time.monotonic`.
    baudrate
        Use only this baud rate instead of probing 921600, 115200, 38400.
    measure_timeout_s
        Longest wait from ``<ACK>`` to ``<BEL>``, s; ``None`` uses ``timeout_s`` if
        given, else the model's value.

    Raises
    ------
    drivers.base.DriverError
        If the port cannot be opened or no specbos answers at any baud rate.
    """

    device = "specbos"

    def __init__(
        self,
        port: str | SerialPortLike,
        *,
        timeout_s: float | None = None,
        clock: Clock | None = None,
        baudrate: int | None = None,
        measure_timeout_s: float | None = None,
    ) -> None:
        if baudrate is not None and int(baudrate) <= 0:
            raise OptionError(f"baudrate must be > 0, got {baudrate!r}")
        self._bauds = (int(baudrate),) if baudrate is not None else codec.BAUD_RATES
        self._timeout_s = timeout_s
        self._measure_timeout_s = measure_timeout_s
        self._fetch_xyz = True
        self._narrowed = False
        self.model = ""
        self.serial_number: str | None = None
        self.firmware: str | None = None
        self.baudrate: int | None = None
        super().__init__(port, clock=clock, baudrate=self._bauds[0])

    # -- low level --------------------------------------------------------------------------

    def _timeout(self, default_s: float = COMMAND_TIMEOUT_S) -> float:
        return default_s if self._timeout_s is None else self._timeout_s

    def _bel_timeout(self) -> float:
        if self._measure_timeout_s is not None:
            return self._measure_timeout_s
        if self._timeout_s is not None:
            return self._timeout_s
        return MEASURE_TIMEOUT_S.get(self.model, MEASURE_TIMEOUT_S["1211"])

    def _read_line(self, command: str, timeout_s: float) -> bytes:
        """Read one CR-ended line (or a lone ``<NAK>``), ``<ENQ>`` removed."""
        transport = self._transport
        deadline = transport.monotonic() + timeout_s
        what = f" to {command!r}"
        while True:
            line = transport.read_until(
                b"\r" + codec.NAK, max(deadline - transport.monotonic(), 0.0), what=what
            )
            line = codec.strip_enq(line)
            if line.endswith(codec.NAK):
                if line.strip(b"\r\n" + codec.NAK):
                    raise GarbledReply(f"unexpected {line!r}{what}", line)
                return codec.NAK
            if line.strip(b"\r\n"):
                return line
            if transport.monotonic() >= deadline:
                raise transport.no_reply_error(timeout_s, what)

    def _read_control(self, command: str, timeout_s: float, wanted: bytes) -> bytes:
        """Read one control byte among ``wanted`` (``<ENQ>`` skipped)."""
        transport = self._transport
        deadline = transport.monotonic() + timeout_s
        what = f" to {command!r}"
        while True:
            byte = transport.read_byte(max(deadline - transport.monotonic(), 0.0), what=what)
            if byte == codec.ENQ:
                continue
            if byte in wanted:
                return byte
            raise GarbledReply(f"unexpected byte {byte!r}{what} (expected ACK/BEL/NAK)", byte)

    def _query(
        self,
        command: str,
        parse: Callable[[bytes], Any],
        timeout_s: float | None = None,
        *,
        resend: bool = True,
    ) -> Any:
        """Send a query; return ``parse(line)``; a ``<NAK>`` raises the instrument error.

        ``resend=False``: silence is an answer (no second try after a timeout).
        """
        timeout = self._timeout() if timeout_s is None else timeout_s

        def receive() -> Any:
            line = self._read_line(command, timeout)
            return _NAK if line == codec.NAK else parse(line)

        value = self._transact(codec.encode_command(command), receive, label=command, resend=resend)
        if value is _NAK:
            raise self._instrument_error(command)
        return value

    def _fetch_lines(self, command: str, parse: Callable[[bytes], Any], max_lines: int = 3) -> Any:
        """Send ``*fetch:...``; read lines until ``parse`` accepts them (or ``max_lines``)."""
        timeout = self._timeout()

        def receive() -> Any:
            deadline = self._transport.monotonic() + timeout
            data = b""
            for count in range(1, max_lines + 1):
                left = max(deadline - self._transport.monotonic(), 0.0)
                line = self._read_line(command, left)
                if line == codec.NAK and not data:
                    return _NAK
                data += line
                try:
                    return parse(data)
                except GarbledReply:
                    if count == max_lines:
                        raise
            raise AssertionError("unreachable")  # pragma: no cover

        value = self._transact(codec.encode_command(command), receive, label=command)
        if value is _NAK:
            raise self._instrument_error(command)
        return value

    def _set(self, command: str) -> None:
        """Send a set command; ``<ACK>`` is success, ``<NAK>`` raises the instrument error."""
        timeout = self._timeout()

        def receive() -> bytes:
            return self._read_control(command, timeout, codec.ACK + codec.NAK)

        if self._transact(codec.encode_command(command), receive, label=command) == codec.NAK:
            raise self._instrument_error(command)

    def error_code(self) -> int:
        """Measure the pending error: ask ``*stat:err?`` and return the code."""
        return self._query("*stat:err?", codec.decode_error_code)

    def _instrument_error(self, command: str) -> MeterError:
        code = self.error_code()
        return codec.error_for(code, self._transport.device, command)

    # -- session ----------------------------------------------------------------------------

    def _start(self) -> None:
        model = self._probe_baudrate()
        if model not in MEASURE_TIMEOUT_S:
            raise UnsupportedInstrument(
                f"{self._where()} is a JETI {model!r}; this driver supports the specbos 1211 "
                "and 1201"
            )
        self.model = model
        self._transport.device = f"specbos {model}"
        self.serial_number = self._optional("*para:spnum?", codec.decode_serial)
        self.firmware = self._optional("*vers?", codec.decode_text)
        identity = f"JETI specbos {model}"
        if self.serial_number:
            identity += f" S/N {self.serial_number}"
        if self.firmware:
            identity += f" firmware {self.firmware}"
        self._identity = identity

    def _probe_baudrate(self) -> str:
        timeout = self._timeout(PROBE_TIMEOUT_S)
        failures: list[DriverError] = []
        for baud in self._bauds:
            if len(self._bauds) > 1 or getattr(self._transport.port, "baudrate", baud) != baud:
                self._transport.set_baudrate(baud)
            try:
                # Silence at one of several baud rates means "not this rate": no resend.
                model = self._query(
                    "*idn?", codec.decode_idn, timeout, resend=len(self._bauds) == 1
                )
            except (InstrumentTimeout, GarbledReply, TruncatedReply, CommandRejected) as exc:
                log.debug("%s: no specbos at %d baud (%s)", self._where(), baud, exc)
                failures.append(exc)
                continue
            self.baudrate = baud
            return model
        bauds = ", ".join(str(b) for b in self._bauds)
        if all(isinstance(exc, InstrumentTimeout) for exc in failures):
            raise InstrumentTimeout(
                f"no reply from specbos on {self._transport.name} at {bauds} baud within "
                f"{format_seconds(timeout)} s each: check that it is switched on and connected "
                "to this port"
            )
        raise GarbledReply(
            f"no specbos identity from {self._transport.name} at {bauds} baud "
            f"(last: {failures[-1]}): is this the right port and instrument?"
        )

    def _optional(self, command: str, parse: Callable[[bytes], Any]) -> Any:
        try:
            return self._query(
                command, parse, min(self._timeout(), OPTIONAL_TIMEOUT_S), resend=False
            )
        except (InstrumentTimeout, GarbledReply, TruncatedReply, MeterError) as exc:
            log.debug("%s: %s unavailable (%s)", self._where(), command, exc)
            return None

    # -- readings ---------------------------------------------------------------------------

    def _init(self) -> float:
        """Trigger a measurement (``*init``); return the ``<ACK>`` to ``<BEL>`` time, s."""
        ack_timeout = self._timeout()
        bel_timeout = self._bel_timeout()
        command = "*init"

        def receive() -> tuple[str, float]:
            first = self._read_control(command, ack_timeout, codec.ACK + codec.BEL + codec.NAK)
            if first == codec.NAK:
                return _NAK, 0.0
            if first == codec.BEL:
                return _DONE, 0.0
            accepted = self._transport.monotonic()
            try:
                end = self._read_control(command, bel_timeout, codec.BEL + codec.NAK)
            except InstrumentTimeout:
                raise InstrumentTimeout(
                    f"{self._where()} accepted {command!r} but did not finish the measurement "
                    f"within {format_seconds(bel_timeout)} s: switch it off and on, and check "
                    "that the measuring head is connected"
                ) from None
            elapsed = self._transport.monotonic() - accepted
            return (_NAK if end == codec.NAK else _DONE), elapsed

        while True:
            outcome, elapsed = self._transact(codec.encode_command(command), receive, label=command)
            if outcome == _DONE:
                return elapsed
            code = self.error_code()
            if code == 141 and not self._narrowed:
                log.info("%s: error 141, narrowing to 380-780 nm", self._where())
                self._narrowed = True
                self._set("*conf:wran 380 780 1")
                continue
            raise codec.error_for(code, self._transport.device, command)

    def _read_XYZ(self) -> tuple[float, float, float]:
        if self._fetch_xyz:
            try:
                return self._fetch_lines("*fetch:XYZ", codec.decode_xyz)
            except CommandRejected as exc:  # old firmware: luminance and chromaticity
                log.info("%s: *fetch:XYZ rejected (%s); using PHOTOmetric", self._where(), exc)
                self._fetch_xyz = False
        Y = self._fetch_lines("*fetch:PHOTOmetric", codec.decode_luminance, max_lines=1)
        x, y = self._fetch_lines("*fetch:CHROMXY", codec.decode_chromaticity, max_lines=2)
        if not y > 0:
            raise GarbledReply(f"{self._where()}: chromaticity y = {y!r} cannot give XYZ")
        return x * Y / y, Y, (1.0 - x - y) * Y / y

    def measure(self) -> Reading:
        """Measure (``*init``) and read XYZ (``*fetch:XYZ``).

        Returns
        -------
        Reading
            XYZ in cd/m²; the integration time is the ``<ACK>`` to ``<BEL>`` time.

        Raises
        ------
        drivers.base.InstrumentTimeout
            If the instrument does not answer.
        drivers.base.InstrumentError
            For an instrument error (overexposed, underexposed, ...).
        drivers.base.ProtocolError
            If replies stay garbled after one resynchronisation.
        """
        elapsed = self._init()
        timestamp = self._transport.monotonic()
        XYZ = self._read_XYZ()
        return Reading(
            XYZ_cd_m2=XYZ,
            timestamp_s=timestamp,
            integration_time_s=elapsed,
            instrument=self._identity,
            warnings=(),
        )

    # -- discovery --------------------------------------------------------------------------

    @classmethod
    def probe(
        cls,
        port: str | SerialPortLike,
        *,
        timeout_s: float = 0.5,
        clock: Clock | None = None,
    ) -> str | None:
        """Return the identity of a specbos answering ``*idn?`` on ``port``, else ``None``."""
        try:
            with Transport(
                port, device=cls.device, clock=clock, baudrate=codec.BAUD_RATES[0]
            ) as transport:
                for baud in codec.BAUD_RATES:
                    transport.set_baudrate(baud)
                    transport.flush_input()
                    transport.write(codec.encode_command("*idn?"))
                    try:
                        line = transport.read_until(b"\r", timeout_s)
                        return f"JETI specbos {codec.decode_idn(line)}"
                    except DriverError as exc:
                        log.debug("specbos probe on %s at %d: %s", port, baud, exc)
        except DriverError as exc:
            log.debug("specbos probe on %s: %s", port, exc)
        return None
