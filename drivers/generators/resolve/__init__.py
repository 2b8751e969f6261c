"""The DaVinci Resolve calibration protocol, calibration-software side (a TCP server).

The pattern generator (DaVinci Resolve, PGenerator's Resolve mode, dogegen, pgen_client)
connects to this machine, by default on port 20002, and shows each patch it is sent. A
message is a 4-byte big-endian length and that many bytes of UTF-8 XML, one per patch;
the generator sends nothing back [protocols.md §6, D1][G1][G2][G3]. The package holds
three layers: :mod:`~drivers.generators.resolve.codec` (the messages, pure functions both
ways; the simulator uses the decoder), :mod:`~drivers.generators.resolve.listener` (the
TCP server that keeps its first client and refuses later ones) and
:mod:`~drivers.generators.resolve.generator` (:class:`ResolvePatternGenerator`, the
session).

Example of a message (the CalMAN form DisplayCAL sends, on one line)::

    <?xml version="1.0" encoding="utf-8"?><calibration>
    <color red="512" green="512" blue="512" bits="10"/>
    <background red="0" green="0" blue="0" bits="10"/>
    <geometry x="0.4500" y="0.4500" cx="0.1000" cy="0.1000"/></calibration>

``geometry`` is the top-left corner and the size as fractions of the screen. The window
size of :meth:`ResolvePatternGenerator.show` is an *area* percentage, so a 10 % window is
``cx = cy = sqrt(0.1) = 0.3162``.
"""

from __future__ import annotations

from drivers.generators.resolve.codec import (
    FULL_FIELD_FRACTION,
    MAX_MESSAGE_BYTES,
    MessageReader,
    ResolveError,
    ResolvePatch,
    code_values,
    decode_message,
    encode_message,
    frame,
    geometry_for,
)
from drivers.generators.resolve.generator import ResolvePatternGenerator
from drivers.generators.resolve.listener import DEFAULT_PORT, NoClientError, ResolveListener

__all__ = [
    "DEFAULT_PORT",
    "FULL_FIELD_FRACTION",
    "MAX_MESSAGE_BYTES",
    "MessageReader",
    "NoClientError",
    "ResolveError",
    "ResolveListener",
    "ResolvePatch",
    "ResolvePatternGenerator",
    "code_values",
    "decode_message",
    "encode_message",
    "frame",
    "geometry_for",
]
