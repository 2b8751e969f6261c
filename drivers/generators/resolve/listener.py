"""The Resolve protocol's transport: the TCP server a Resolve client connects to.

:class:`ResolveListener` listens, takes the first client as the generator, refuses every
other connection while it is there, and after it drops takes only a connection from its
host as its reconnect.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import select
import socket
import time
from typing import Any

from drivers.generators.registry import GeneratorTimeout, format_address
from drivers.generators.resolve.codec import ResolveError

__all__ = ["DEFAULT_PORT", "NoClientError", "ResolveListener"]

log = logging.getLogger(__name__)

#: Port the calibration software listens on [D1 config.py][G1][G2].
DEFAULT_PORT = 20002

_HINT = (
    "start PGenerator's Resolve mode (or Resolve's Monitor calibration > CalMAN, or dogegen) "
    "and point it at this machine"
)


class NoClientError(ResolveError, GeneratorTimeout):
    """No Resolve client connected (or came back) within the timeout."""


class ResolveListener:
    """Listen on ``(host, port)`` and keep one client: the generator.

    ``host, port`` is where to listen (port 0 picks a free one); ``send_timeout_s`` is
    the client's socket timeout, s, after which :meth:`send` raises ``TimeoutError``.
    :attr:`address`, :attr:`client_address`, :attr:`connections` and :attr:`refused` are
    what :class:`~drivers.generators.resolve.generator.ResolvePatternGenerator` reports.
    Making one raises :class:`ResolveError` if the address cannot be listened on.
    """

    def __init__(self, host: str, port: int, *, send_timeout_s: float) -> None:
        self.send_timeout_s = send_timeout_s
        self.client_address: tuple[str, int] | None = None
        self.connections = 0
        self.refused = 0
        self._generator_host: str | None = None  # the first client's IP: its reconnects
        self._refused_hosts: set[str] = set()
        self._client: socket.socket | None = None
        self._socket = _listen(host, port)
        self.address: tuple[str, int] = self._socket.getsockname()[:2]

    def wait_for_client(self, timeout_s: float, *, first: bool) -> None:
        """Wait up to ``timeout_s`` for the first client (``first``) or its reconnect.

        Raises
        ------
        NoClientError
            If none connects in time; the message says where to point the generator.
        """
        where = format_address(self.address)
        if first:
            log.info("waiting up to %g s for a Resolve client on %s: %s", timeout_s, where, _HINT)
        else:
            log.info("waiting up to %g s for the Resolve client to return to %s", timeout_s, where)
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise NoClientError(self._no_client_message(timeout_s, first))
            ready, _, _ = select.select([self._socket], [], [], min(remaining, 0.5))
            if ready and self._accept(first=first):
                return

    def _no_client_message(self, timeout_s: float, first: bool) -> str:
        where = format_address(self.address)
        if first:
            text = f"no Resolve client connected to {where} within {timeout_s:g} s: {_HINT}"
        else:
            text = (
                f"the Resolve client dropped and did not come back to {where} within "
                f"{timeout_s:g} s: restart the generator's Resolve mode"
            )
        if self.address[0] in ("127.0.0.1", "::1", "localhost"):
            text += (
                " (listening on this machine only: a generator elsewhere needs "
                f"--listen 0.0.0.0:{self.address[1]})"
            )
        return text

    def _accept(self, *, first: bool) -> bool:
        """Take a waiting connection as the client; return whether one was taken.

        The first client may come from anywhere; after it, only its host reconnects.
        """
        try:
            client, peer = self._socket.accept()
        except (BlockingIOError, InterruptedError):
            return False
        host = _host_of(peer)
        if not first and self._generator_host is not None and host != self._generator_host:
            self._refuse(
                client,
                peer,
                f"the generator {self._generator_host} dropped and only it may reconnect",
            )
            return False
        self.drop_client()
        if first:
            self._generator_host = host
        client.setblocking(True)
        client.settimeout(self.send_timeout_s)
        with contextlib.suppress(OSError):
            client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._client = client
        self.client_address = (str(peer[0]), int(peer[1]))
        self.connections += 1
        log.info("Resolve client %s connected", format_address(self.client_address))
        return True

    def drop_client(self) -> None:
        """Close the client's connection, if there is one."""
        if self._client is not None:
            with contextlib.suppress(OSError):
                self._client.close()
        self._client = None
        self.client_address = None

    def client_alive(self) -> bool:
        """Return whether the client is still there (reading whatever it sent, if anything)."""
        client = self._client
        if client is None:
            return False
        while True:
            try:
                readable, _, _ = select.select([client], [], [], 0)
            except (OSError, ValueError):
                return False
            if not readable:
                return True
            try:
                data = client.recv(4096)
            except (BlockingIOError, InterruptedError):
                return True
            except OSError:  # reset
                return False
            if not data:
                return False
            log.debug("Resolve client sent %r (ignored)", data[:80])

    def still_there(self, timeout_s: float) -> bool:
        """Return whether the client is still connected ``timeout_s`` after a send."""
        client = self._client
        if client is None:
            return False
        try:
            readable, _, _ = select.select([client], [], [], timeout_s)
        except (OSError, ValueError):
            return False
        return not readable or self.client_alive()

    def _refuse(self, connection: socket.socket, peer: tuple[Any, ...], why: str) -> None:
        """Close a connection that is not the generator's at once, and say so."""
        with contextlib.suppress(OSError):
            connection.close()
        self.refused += 1
        host = _host_of(peer)
        where = format_address((host, int(peer[1])))
        if host in self._refused_hosts:  # a client that keeps connecting: say it once
            log.debug("refused another Resolve connection from %s (%d so far)", where, self.refused)
            return
        self._refused_hosts.add(host)
        log.warning(
            "refused a Resolve connection from %s: %s (one generator per run; "
            "further connections from %s are refused quietly)",
            where,
            why,
            host,
        )

    def refuse_newcomers(self) -> None:
        """Refuse every connection waiting while the client is connected."""
        current = format_address(self.client_address or ("?", 0))
        while True:
            readable, _, _ = select.select([self._socket], [], [], 0)
            if not readable:
                return
            try:
                connection, peer = self._socket.accept()
            except (BlockingIOError, InterruptedError):
                return
            self._refuse(connection, peer, f"the generator {current} is connected")

    def send(self, message: bytes) -> None:
        """Send ``message`` to the client; its ``TimeoutError`` or ``OSError`` passes through."""
        assert self._client is not None
        self._client.sendall(message)

    def close(self) -> None:
        """Disconnect the client and stop listening."""
        self.drop_client()
        with contextlib.suppress(OSError):
            self._socket.close()


def _host_of(peer: tuple[Any, ...]) -> str:
    """Return a peer's IP address, an IPv4-mapped IPv6 one as plain IPv4."""
    host = str(peer[0])
    return host[7:] if host.lower().startswith("::ffff:") and "." in host else host


def _listen(host: str, port: int) -> socket.socket:
    where = format_address((host, port))
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        raise ResolveError(f"cannot listen on {where}: unknown host ({exc.strerror})") from None
    family, kind, proto, _, sockaddr = infos[0]
    listener = socket.socket(family, kind, proto)
    try:
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind(sockaddr)
        listener.listen(4)
        listener.setblocking(False)
    except OSError as exc:
        listener.close()
        raise ResolveError(f"cannot listen on {where}: {_bind_reason(exc, port)}") from None
    return listener


def _bind_reason(exc: OSError, port: int) -> str:
    if exc.errno == errno.EADDRINUSE:
        return (
            "the port is in use (is another calibration program running?); "
            "choose another with --listen HOST:PORT and point the generator at it"
        )
    if exc.errno in (errno.EACCES, errno.EPERM):
        return f"permission denied (ports below 1024 need privileges; {port} is one)"
    if exc.errno == errno.EADDRNOTAVAIL:
        return "that is not an address of this machine (use 0.0.0.0 for all of them)"
    return exc.strerror or str(exc)
