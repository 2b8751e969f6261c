"""JETI specbos 1211/1201 wire format: pure functions between bytes and values.

Facts from the protocol reference (``protocols.md`` section 2): ASCII commands ended by
CR; set commands answer ``<ACK>`` or ``<NAK>``; queries and ``*fetch`` answer CR-ended
lines; ``*init`` answers ``<ACK>`` when accepted and ``<BEL>`` when the measurement is done
(``<NAK>`` on error); ``<ENQ>`` may appear anywhere and is discarded; after a ``<NAK>``,
``*stat:err?`` names the error (``Error Code: <n>``).
"""

from __future__ import annotations

import math
import re

from drivers.colorimeters.errors import (
    CalibrationDataError,
    CommandRejected,
    GarbledReply,
    MeterError,
    SyncError,
    TooBrightError,
    TooDarkError,
    UnstableLightError,
)

__all__ = [
    "ACK",
    "BAUD_RATES",
    "BEL",
    "ENQ",
    "ERROR_TEXTS",
    "NAK",
    "decode_chromaticity",
    "decode_error_code",
    "decode_idn",
    "decode_luminance",
    "decode_serial",
    "decode_text",
    "decode_xyz",
    "encode_command",
    "encode_xyz",
    "error_for",
    "strip_enq",
]

ACK = b"\x06"
BEL = b"\x07"
NAK = b"\x15"
ENQ = b"\x05"

#: Baud rates tried in turn when probing [A2].
BAUD_RATES = (921600, 115200, 38400)

#: Error code -> meaning [A2] (the codes the reference lists).
ERROR_TEXTS: dict[int, str] = {
    4: "command error",
    120: "overexposed",
    121: "underexposed",
    123: "cannot adapt the integration time",
    141: "spectrum exceeds the calibrated wavelength range",
    160: "timeout in cycle/trigger",
}

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_VALUE = {key: re.compile(rf"(?<![A-Za-z_]){key}\s*:\s*({_NUMBER})") for key in "XYZ"}
_ERROR = re.compile(rf"^(?:error\s*code\s*:)?\s*({_NUMBER})\s*$", re.IGNORECASE)
_LUMINANCE = re.compile(rf"luminance[^:]*:\s*({_NUMBER})", re.IGNORECASE)
_CHROM = {key: re.compile(rf"chrom_{key}\s*:\s*({_NUMBER})", re.IGNORECASE) for key in "xy"}


def encode_command(command: str) -> bytes:
    """Return the bytes of a command: ``"*init"`` -> ``b"*init\\r"``."""
    if not command or not command.isascii() or not command.isprintable():
        raise ValueError(f"a specbos command is printable ASCII, got {command!r}")
    return command.encode("ascii") + b"\r"


def strip_enq(data: bytes) -> bytes:
    """Remove the ``<ENQ>`` bytes the instrument may interleave [A2]."""
    return data.replace(ENQ, b"")


def decode_text(line: bytes) -> str:
    """Return a reply line as text, ``<ENQ>`` and surrounding whitespace removed."""
    try:
        return strip_enq(line).decode("ascii").strip()
    except UnicodeDecodeError:
        raise GarbledReply(f"reply is not ASCII: {line!r}", line) from None


def decode_idn(line: bytes) -> str:
    """Decode the ``*idn?`` reply into the model number (``"1211"``, ``"1201"``).

    ``JETI_SB1211`` names the model after ``JETI_SB``; a 1201 answers ``SB05...`` [A2].

    Raises
    ------
    GarbledReply
        If the reply is not a specbos identity.

    Examples
    --------
    >>> decode_idn(b"JETI_SB1211\\r")
    '1211'
    """
    text = decode_text(line)
    match = re.fullmatch(r"JETI_SB(\w+)", text.split()[0] if text else "")
    if match:
        return match.group(1)
    if text.startswith("SB05"):
        return "1201"
    if any(name in text for name in ("SDCM3", "DCM3_JETI", "SPECFIRM_JETI_1501")):
        return "spectraval"  # the 1501/1511, with another measurement flow [A2]
    raise GarbledReply(f"*idn? reply is not a JETI specbos identity: {line!r}", line)


def decode_serial(line: bytes) -> str:
    """Decode ``*para:spnum?``: ``spectrometer number: <n>`` or a bare ``<n>`` [A2]."""
    text = decode_text(line)
    value = text.split(":", 1)[1] if ":" in text else text
    value = value.strip()
    if not value or not value.isprintable():
        raise GarbledReply(f"*para:spnum? reply has no serial number: {line!r}", line)
    return value


def decode_error_code(line: bytes) -> int:
    """Decode ``*stat:err?``: ``Error Code: <n>`` (1201/1211) or ``<n>`` (15x1) [A2].

    Raises
    ------
    GarbledReply
        If no code can be read.
    """
    match = _ERROR.match(decode_text(line))
    if match is None:
        raise GarbledReply(f"*stat:err? reply has no error code: {line!r}", line)
    return int(float(match.group(1)))


def decode_xyz(lines: bytes) -> tuple[float, float, float]:
    """Decode a ``*fetch:XYZ`` reply: ``X: <v>``, ``Y: <v>``, ``Z: <v>`` lines [A2][O1].

    Raises
    ------
    GarbledReply
        Unless each of X, Y, Z appears once with a finite number.

    Examples
    --------
    >>> decode_xyz(b"X: 46.676\\rY: 51.338\\rZ: 38.582\\r")
    (46.676, 51.338, 38.582)
    """
    text = decode_text(lines)
    values = []
    for key in "XYZ":
        found = _VALUE[key].findall(text)
        if len(found) != 1:
            raise GarbledReply(f"*fetch:XYZ reply lacks one {key!r} value: {lines!r}", lines)
        values.append(float(found[0]))
    if not all(math.isfinite(v) for v in values):
        raise GarbledReply(f"*fetch:XYZ reply is not finite: {lines!r}", lines)
    return values[0], values[1], values[2]


def encode_xyz(XYZ_cd_m2: tuple[float, float, float]) -> bytes:
    """Return a ``*fetch:XYZ`` reply (server side), one CR-ended line per value."""
    return b"".join(f"{key}: {float(v):.6g}\r".encode("ascii") for key, v in zip("XYZ", XYZ_cd_m2))


def decode_luminance(line: bytes) -> float:
    """Decode ``*fetch:PHOTOmetric``: ``Luminance[cd/m^2]: <Y>`` [A2]."""
    match = _LUMINANCE.search(decode_text(line))
    if match is None:
        raise GarbledReply(f"*fetch:PHOTOmetric reply has no luminance: {line!r}", line)
    return float(match.group(1))


def decode_chromaticity(lines: bytes) -> tuple[float, float]:
    """Decode ``*fetch:CHROMXY``: ``Chrom_x: <x> Chrom_y: <y>`` [A2]."""
    text = decode_text(lines)
    values = []
    for key in "xy":
        match = _CHROM[key].search(text)
        if match is None:
            raise GarbledReply(f"*fetch:CHROMXY reply has no {key!r}: {lines!r}", lines)
        values.append(float(match.group(1)))
    return values[0], values[1]


def error_for(code: int, device: str = "specbos", command: str = "*init") -> MeterError:
    """Return the exception for a specbos error code, with a message a user can act on."""
    said = f"{device} error {code} ({ERROR_TEXTS.get(code, 'unknown error')}) on {command!r}"
    if code == 120:
        return TooBrightError(
            f"too bright: {said}; lower the display brightness or the patch level", code
        )
    if code == 121:
        return TooDarkError(
            f"too dark: {said}; raise the patch level, enlarge the patch or bring the meter closer",
            code,
        )
    if code == 123:
        return UnstableLightError(
            f"the light changed during the measurement: {said}; keep the meter still and "
            "measure a steady patch",
            code,
        )
    if code == 141:
        return CalibrationDataError(
            f"{said}: the calibration does not cover the wavelength range; the range was "
            "narrowed to 380-780 nm and it still failed",
            code,
        )
    if code == 160:
        return SyncError(
            f"{said}: the measurement cycle or trigger timed out; switch sync mode off", code
        )
    if code == 4:
        return CommandRejected(f"{said}: the instrument rejected the command", code)
    return MeterError(said, code)
