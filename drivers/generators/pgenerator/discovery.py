"""PGenerator discovery: PGenerators on the network answer a UDP broadcast of
``Who is a PGenerator`` on port 1977 [G1 discovery.pm]."""

from __future__ import annotations

import contextlib
import select
import socket
import time
from dataclasses import dataclass

from drivers.generators.pgenerator.codec import PGeneratorError

__all__ = ["DISCOVERY_PORT", "DISCOVERY_REQUEST", "DiscoveredPGenerator", "discover_pgenerators"]

#: UDP port of discovery [G1 discovery.pm].
DISCOVERY_PORT = 1977
#: The discovery datagram [G1].
DISCOVERY_REQUEST = b"Who is a PGenerator"


@dataclass(frozen=True)
class DiscoveredPGenerator:
    """A PGenerator that answered discovery: its address and what it said."""

    host: str
    reply: str


def discover_pgenerators(
    *,
    timeout_s: float = 1.0,
    address: str = "255.255.255.255",
    port: int = DISCOVERY_PORT,
) -> list[DiscoveredPGenerator]:
    """Broadcast ``Who is a PGenerator`` and collect the answers for ``timeout_s``.

    Any reply counts: emulators answer with free text [G2]. ``address`` may be a unicast
    address (the tests use 127.0.0.1).

    Returns
    -------
    list of DiscoveredPGenerator
        One per answering host, in the order they answered.
    """
    found: dict[str, DiscoveredPGenerator] = {}
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        try:
            sock.sendto(DISCOVERY_REQUEST, (address, port))
        except OSError as exc:
            raise PGeneratorError(
                f"cannot send PGenerator discovery to {address}:{port}: {exc.strerror or exc}"
            ) from None
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            ready, _, _ = select.select([sock], [], [], remaining)
            if not ready:
                break
            with contextlib.suppress(OSError):
                data, peer = sock.recvfrom(1024)
                host = str(peer[0])
                if host not in found:
                    reply = data.decode("latin-1").strip("\x00\x02\r\n ")
                    found[host] = DiscoveredPGenerator(host, reply)
    return list(found.values())
