"""The Resolve-protocol pattern generator: one session of patches sent to one client.

:class:`ResolvePatternGenerator` meets :class:`drivers.base.PatternGenerator`: it encodes
each patch (:mod:`drivers.generators.resolve.codec`) and sends it over the connection
:class:`~drivers.generators.resolve.listener.ResolveListener` keeps, resending a patch to
a client that dropped on receiving it. The window size of
:meth:`ResolvePatternGenerator.show` is an *area* percentage, so a 10 % window is
``cx = cy = sqrt(0.1) = 0.3162``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

from drivers.base import Closing
from drivers.generators.registry import (
    GeneratorDisconnected,
    GeneratorOptionError,
    format_address,
    parse_address,
)
from drivers.generators.resolve.codec import code_values, encode_message, geometry_for
from drivers.generators.resolve.listener import DEFAULT_PORT, ResolveListener

__all__ = ["ResolvePatternGenerator"]

log = logging.getLogger(__name__)


class ResolvePatternGenerator(Closing):
    """Show patches through a Resolve client; meets :class:`drivers.base.PatternGenerator`.

    Construction listens on ``listen`` and waits for the first client. :meth:`show` sends
    one message; before each it checks the connection, and a client that has gone (closed,
    reset) is noticed there: the generator waits up to ``reconnect_timeout_s`` for it to
    come back and sends the patch to it.

    **One generator per session.** While a client is connected, every other connection is
    accepted and closed at once, and logged at WARNING naming the peer: a port scan, a
    second generator or a stray connect cannot take the run over. After the client
    drops, only a connection from the same host (its IP address) is taken as its
    reconnect; others are refused the same way while the generator keeps waiting.

    Parameters
    ----------
    listen
        ``HOST:PORT`` or ``(host, port)`` to listen on; 127.0.0.1 (this machine only) unless
        told otherwise, port :data:`DEFAULT_PORT`; port 0 picks a free one
        (:attr:`address`).
    wait_timeout_s
        How long to wait for the first client, s.
    reconnect_timeout_s
        How long to wait for a dropped client to come back, s (default: ``wait_timeout_s``).
    send_timeout_s
        A client that stops reading for this long is an error, s.
    drop_check_s
        After each send, watch the connection this long, s: a client that drops on
        receiving the patch (so may not have shown it) gets it again when it is back.
    bits
        Code value depth to send; ``None`` sends each patch at the depth :meth:`show` is
        given (dogegen shows only 10-bit messages).

    Attributes
    ----------
    address
        The ``(host, port)`` listened on.
    client_address
        The connected client's ``(host, port)``, or ``None``.
    connections
        How many clients have connected so far (the first and its reconnects).
    refused
        How many other connections were refused.
    sent
        Messages sent so far.

    Raises
    ------
    ResolveError
        If the address cannot be listened on (in use, not this machine's, privileged).
    NoClientError
        If no client connects within ``wait_timeout_s``.

    Notes
    -----
    Progress for people ("waiting for a Resolve client on ...", "client connected",
    "client dropped") goes to the ``drivers.generators.resolve`` loggers at INFO; the CLI
    shows it.
    """

    def __init__(
        self,
        listen: str | tuple[str, int] = ("127.0.0.1", DEFAULT_PORT),
        *,
        wait_timeout_s: float = 30.0,
        reconnect_timeout_s: float | None = None,
        send_timeout_s: float = 5.0,
        drop_check_s: float = 0.01,
        bits: int | None = None,
    ) -> None:
        for name, value in (("wait_timeout_s", wait_timeout_s), ("send_timeout_s", send_timeout_s)):
            if not (math.isfinite(value) and value > 0):
                raise GeneratorOptionError(f"{name} must be > 0, got {value!r}")
        if reconnect_timeout_s is not None and not reconnect_timeout_s > 0:
            raise GeneratorOptionError(
                f"reconnect_timeout_s must be > 0, got {reconnect_timeout_s!r}"
            )
        if bits is not None:
            code_values((0.0, 0.0, 0.0), bits)  # validates
        self.wait_timeout_s = float(wait_timeout_s)
        self.reconnect_timeout_s = float(
            wait_timeout_s if reconnect_timeout_s is None else reconnect_timeout_s
        )
        self.send_timeout_s = float(send_timeout_s)
        if not (math.isfinite(drop_check_s) and drop_check_s >= 0):
            raise GeneratorOptionError(f"drop_check_s must be >= 0, got {drop_check_s!r}")
        self.drop_check_s = float(drop_check_s)
        self.bits = bits
        self.sent = 0
        self._closed = False
        host, port = parse_address(listen, default_port=DEFAULT_PORT)
        self._link = ResolveListener(host, port, send_timeout_s=self.send_timeout_s)
        self.address: tuple[str, int] = self._link.address
        try:
            self._link.wait_for_client(self.wait_timeout_s, first=True)
        except BaseException:
            self.close()
            raise

    def __repr__(self) -> str:
        client = "no client" if self.client_address is None else format_address(self.client_address)
        return f"ResolvePatternGenerator({format_address(self.address)}, {client})"

    @property
    def identity(self) -> str:
        """Get a description of the link: ``Resolve client HOST:PORT on HOST:PORT``."""
        client = "none" if self.client_address is None else format_address(self.client_address)
        return f"Resolve client {client} on {format_address(self.address)}"

    @property
    def client_address(self) -> tuple[str, int] | None:
        """Get the connected client's ``(host, port)``, or ``None``."""
        return self._link.client_address

    @property
    def connections(self) -> int:
        """Get how many clients have connected so far (the first and its reconnects)."""
        return self._link.connections

    @property
    def refused(self) -> int:
        """Get how many other connections were refused."""
        return self._link.refused

    # -- the contract ----------------------------------------------------------------------

    def show(
        self,
        RGB: Sequence[float],
        *,
        bit_depth: int = 8,
        window_percent: float = 100.0,
        background: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Send one patch to the client (waiting for it to come back if it dropped).

        Parameters
        ----------
        RGB, background
            Normalised code values ``(3,)`` in [0, 1] of the patch and of its surround.
        bit_depth
            Depth of the code values sent (unless the generator was given ``bits``).
        window_percent
            Patch area, percent of the screen (100 = full field).

        Raises
        ------
        GeneratorOptionError
            For values outside [0, 1], a bad bit depth or window size.
        NoClientError
            If a dropped client does not come back within ``reconnect_timeout_s``.
        GeneratorDisconnected
            If the client stops reading, or the generator was closed.
        """
        if self._closed:
            raise GeneratorDisconnected("the Resolve pattern generator is closed")
        bits = bit_depth if self.bits is None else self.bits
        message = encode_message(
            code_values(RGB, bits),
            bits=bits,
            background_codes=code_values(background, bits),
            geometry=geometry_for(window_percent),
        )
        for _attempt in range(8):
            if not self._link.client_alive():
                if self.client_address is not None:
                    log.info("the Resolve client %s dropped", format_address(self.client_address))
                self._link.drop_client()
                self._link.wait_for_client(self.reconnect_timeout_s, first=False)
            self._link.refuse_newcomers()
            try:
                self._link.send(message)
            except TimeoutError:
                where = format_address(self.client_address or ("?", 0))
                self._link.drop_client()
                raise GeneratorDisconnected(
                    f"the Resolve client {where} stopped reading patches for "
                    f"{self.send_timeout_s:g} s: restart it"
                ) from None
            except OSError as exc:
                log.info("sending to the Resolve client failed (%s)", exc.strerror or exc)
                self._link.drop_client()
                continue
            self.sent += 1
            log.debug("Resolve > %r", message)
            if self.drop_check_s > 0 and not self._link.still_there(self.drop_check_s):
                log.info("the Resolve client dropped on receiving the patch; resending it")
                self._link.drop_client()
                continue
            return
        raise GeneratorDisconnected(
            f"the Resolve client on {format_address(self.address)} keeps dropping the "
            "connection: check the generator and the network"
        )

    def close(self) -> None:
        """Disconnect the client and stop listening.

        The generator (Resolve, PGenerator) leaves calibration mode when the connection
        closes and shows what it showed before; nothing is sent.
        """
        self._closed = True
        link = getattr(self, "_link", None)
        if link is not None:
            link.close()
