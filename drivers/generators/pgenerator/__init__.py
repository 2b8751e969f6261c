"""PGenerator's own protocol, host side: this machine is the TCP client of a PGenerator.

PGenerator (a Raspberry Pi pattern generator; dogegen and others emulate it) listens on
TCP port 85. Every command and every reply ends with the two bytes 0x02 0x0D; replies
are ``OK``, ``OK:<data>``, ``ERR`` or ``ALIVE`` [protocols.md §7, G1][G3][G4]. A patch
is ``RGB=RECTANGLE;<w>,<h>;<res>;<r>,<g>,<b>;<br>,<bg>,<bb>;<pos>`` with the size in
pixels and ``-1,-1`` for centred. PGenerators on the network answer a UDP broadcast of
``Who is a PGenerator`` on port 1977 [G1 discovery.pm].

Example exchange (a 10 % window of mid grey on 1920×1080)::

    host -> "CMD:GET_RESOLUTION" 02 0D
    PG   -> "OK:1920x1080" 02 0D
    host -> "RGB=RECTANGLE;607,342;100;128,128,128;0,0,0;-1,-1" 02 0D
    PG   -> "OK" 02 0D

The package holds :mod:`~drivers.generators.pgenerator.codec` (the messages, pure),
:mod:`~drivers.generators.pgenerator.client` (:class:`PGeneratorPatternGenerator`, the TCP
connection) and :mod:`~drivers.generators.pgenerator.discovery` (the UDP broadcast).
"""

from __future__ import annotations

from drivers.generators.pgenerator.client import (
    DEFAULT_PORT,
    REPLY_TIMEOUT_S,
    PGeneratorPatternGenerator,
)
from drivers.generators.pgenerator.codec import (
    END,
    MAX_SCREEN_PX,
    RESOLUTION_FIELD,
    ImplausibleResolution,
    PGeneratorCommandRejected,
    PGeneratorError,
    PGeneratorPatch,
    ReplyReader,
    encode_command,
    parse_rectangle,
    parse_resolution,
    rectangle_command,
    window_size_px,
)
from drivers.generators.pgenerator.discovery import (
    DISCOVERY_PORT,
    DISCOVERY_REQUEST,
    DiscoveredPGenerator,
    discover_pgenerators,
)

__all__ = [
    "DEFAULT_PORT",
    "DISCOVERY_PORT",
    "DISCOVERY_REQUEST",
    "END",
    "MAX_SCREEN_PX",
    "REPLY_TIMEOUT_S",
    "RESOLUTION_FIELD",
    "DiscoveredPGenerator",
    "ImplausibleResolution",
    "PGeneratorCommandRejected",
    "PGeneratorError",
    "PGeneratorPatch",
    "PGeneratorPatternGenerator",
    "ReplyReader",
    "discover_pgenerators",
    "encode_command",
    "parse_rectangle",
    "parse_resolution",
    "rectangle_command",
    "window_size_px",
]
