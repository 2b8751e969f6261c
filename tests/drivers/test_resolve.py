"""Resolve protocol: codec golden bytes, tolerant decoding, and the server against raw clients."""

from __future__ import annotations

import logging
import socket
import struct
import threading
import time

import pytest

from drivers.base import DriverError, PatternGenerator
from drivers.generators.registry import (
    GENERATORS,
    GeneratorOptionError,
    UnknownGenerator,
    open_generator,
    parse_address,
)
from drivers.generators.resolve import (
    MessageReader,
    NoClientError,
    ResolveError,
    ResolvePatternGenerator,
    code_values,
    decode_message,
    encode_message,
    geometry_for,
)

LOOPBACK = "127.0.0.1"
DEADLINE_S = 5.0

# protocols.md §6: DisplayCAL's CalMAN form, one line.
CALMAN_EXAMPLE = (
    b'<?xml version="1.0" encoding="utf-8"?><calibration>'
    b'<color red="512" green="512" blue="512" bits="10"/>'
    b'<background red="0" green="0" blue="0" bits="10"/>'
    b'<geometry x="0.4500" y="0.4500" cx="0.1000" cy="0.1000"/></calibration>'
)


# -- codec -------------------------------------------------------------------------------


def test_encoder_writes_the_reference_example_byte_for_byte() -> None:
    message = encode_message(
        (512, 512, 512), bits=10, background_codes=(0, 0, 0), geometry=(0.45, 0.45, 0.1, 0.1)
    )
    assert message[:4] == b"\x00\x00\x00\xdf"  # 223, derived in protocols.md
    assert message[4:] == CALMAN_EXAMPLE


def test_code_values_round_at_the_stated_depth() -> None:
    assert code_values((1.0, 0.5, 0.0), 8) == (255, 128, 0)
    assert code_values((1.0, 0.5, 0.0), 10) == (1023, 512, 0)
    for bad in [(1.1, 0, 0), (float("nan"), 0, 0), (0.5, 0.5)]:
        with pytest.raises(GeneratorOptionError):
            code_values(bad, 8)
    with pytest.raises(GeneratorOptionError):
        code_values((0, 0, 0), 0)


def test_geometry_is_a_centred_window_of_the_given_area() -> None:
    assert geometry_for(100.0) == (0.0, 0.0, 1.0, 1.0)
    x, y, cx, cy = geometry_for(10.0)
    assert cx * cy == pytest.approx(0.10)
    assert x + cx / 2 == pytest.approx(0.5) and y + cy / 2 == pytest.approx(0.5)
    for bad in (0.0, -5.0, 101.0, float("inf")):
        with pytest.raises(GeneratorOptionError):
            geometry_for(bad)


def test_decoder_reads_the_example_and_round_trips_the_encoder() -> None:
    patch = decode_message(CALMAN_EXAMPLE)
    assert patch.RGB_codes == (512, 512, 512) and patch.bits == 10
    assert patch.geometry == (0.45, 0.45, 0.1, 0.1)
    assert patch.window_percent == pytest.approx(1.0)  # 0.1 × 0.1 of the screen
    message = encode_message(
        (255, 10, 0), bits=8, background_codes=(16, 16, 16), geometry=geometry_for(25.0)
    )
    back = decode_message(message[4:])
    assert back.RGB_codes == (255, 10, 0) and back.background_codes == (16, 16, 16)
    assert back.RGB == (1.0, 10 / 255, 0.0)
    assert back.window_percent == pytest.approx(25.0, abs=0.01)


@pytest.mark.parametrize(
    ("xml", "codes", "bits", "window"),
    [
        # attribute order, spaces before />, no bits (8 [G1])
        (
            b'<calibration><color blue="3" green="2" red="1" /><geometry cx="1" cy="1" '
            b'x="0" y="0" /></calibration>',
            (1, 2, 3),
            8,
            100.0,
        ),
        # decimal commas
        (
            b'<calibration><color red="100" green="100" blue="100" bits="10"/>'
            b'<geometry x="0,25" y="0,25" cx="0,5" cy="0,5"/></calibration>',
            (100, 100, 100),
            10,
            25.0,
        ),
        # pixels (pgen_client's test), full field
        (
            b'<calibration><color red="9" green="8" blue="7" bits="8"/>'
            b'<geometry x="0" y="0" cx="1920.0000" cy="1080.0000"/></calibration>',
            (9, 8, 7),
            8,
            100.0,
        ),
        # LightSpace form: the first rectangle is the background, the second the patch
        (
            b'<?xml version="1.0" encoding="UTF-8" ?><calibration><shapes>'
            b'<rectangle><color red="5" green="5" blue="5" /></rectangle>'
            b'<rectangle><color red="128" green="64" blue="32" />'
            b'<geometry x="0.4500" y="0.4500" cx="0.1000" cy="0.1000" /></rectangle>'
            b"</shapes></calibration>",
            (128, 64, 32),
            8,
            1.0,
        ),
        # no geometry: full field
        (b'<calibration><color red="0" green="0" blue="0"/></calibration>', (0, 0, 0), 8, 100.0),
    ],
)
def test_decoder_is_tolerant(xml: bytes, codes: tuple[int, ...], bits: int, window: float) -> None:
    patch = decode_message(xml)
    assert patch.RGB_codes == codes
    assert patch.bits == bits
    assert patch.window_percent == pytest.approx(window, abs=0.01)


def test_lightspace_background_rectangle_is_the_surround() -> None:
    patch = decode_message(
        b"<calibration><shapes><rectangle><color red='5' green='6' blue='7'/></rectangle>"
        b"<rectangle><color red='1' green='1' blue='1'/></rectangle></shapes></calibration>"
    )
    assert patch.background_codes == (5, 6, 7)


@pytest.mark.parametrize(
    "xml",
    [
        b"not xml",
        b"<other/>",
        b"<calibration><geometry x='0' y='0' cx='1' cy='1'/></calibration>",
        b"<calibration><color red='x' green='0' blue='0'/></calibration>",
        b"<calibration><color green='0' blue='0'/></calibration>",
        b"\xff\xfe<calibration/>",
    ],
)
def test_decoder_rejects_what_is_not_a_patch(xml: bytes) -> None:
    with pytest.raises(ResolveError):
        decode_message(xml)


def test_message_reader_reassembles_split_and_joined_messages() -> None:
    one = encode_message((1, 2, 3))
    two = encode_message((4, 5, 6), bits=10)
    reader = MessageReader()
    stream = one + two
    payloads = []
    for index in range(0, len(stream), 7):
        payloads += reader.feed(stream[index : index + 7])
    assert [decode_message(p).RGB_codes for p in payloads] == [(1, 2, 3), (4, 5, 6)]


@pytest.mark.parametrize("length", [0, 65537])
def test_message_reader_rejects_bad_lengths(length: int) -> None:
    with pytest.raises(ResolveError, match="length"):
        MessageReader().feed(struct.pack(">I", length) + b"x")


def test_addresses() -> None:
    assert parse_address("0.0.0.0:20002", default_port=1) == ("0.0.0.0", 20002)
    assert parse_address(":5", default_port=1) == ("127.0.0.1", 5)
    assert parse_address("host", default_port=85) == ("host", 85)
    assert parse_address("[::1]:9", default_port=85) == ("::1", 9)
    for bad in ("host:port", "host:70000", "[::1", "[::1]x"):
        with pytest.raises(GeneratorOptionError):
            parse_address(bad, default_port=85)


def test_registry_names_and_options() -> None:
    assert set(GENERATORS) == {"manual", "pgenerator", "resolve", "sim", "window"}
    with pytest.raises(UnknownGenerator, match="choose one of manual, pgenerator, resolve"):
        open_generator("madvr")
    with pytest.raises(GeneratorOptionError, match="unknown option port for the resolve"):
        open_generator("resolve", port=5)
    assert issubclass(UnknownGenerator, DriverError)


# -- the server against raw clients --------------------------------------------------------


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind((LOOPBACK, 0))
        return sock.getsockname()[1]


class RawClient:
    """A minimal Resolve client written here from the protocol, not from our codec."""

    def __init__(self, port: int, *, source: str | None = None) -> None:
        self.sock = socket.create_connection(
            (LOOPBACK, port),
            timeout=DEADLINE_S,
            source_address=None if source is None else (source, 0),
        )
        self.buffer = b""

    def closed_by_server(self) -> bool:
        """Return whether the server closed this connection (EOF or reset), waiting for it."""
        try:
            return self.sock.recv(4096) == b""
        except ConnectionResetError:
            return True

    def read_message(self) -> bytes:
        while len(self.buffer) < 4 or len(self.buffer) < 4 + int.from_bytes(self.buffer[:4]):
            chunk = self.sock.recv(4096)
            if not chunk:
                raise EOFError
            self.buffer += chunk
        length = int.from_bytes(self.buffer[:4], "big")
        payload, self.buffer = self.buffer[4 : 4 + length], self.buffer[4 + length :]
        return payload

    def reset(self) -> None:
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        self.sock.close()


def test_no_client_is_a_clear_timeout() -> None:
    port = free_port()
    start = time.monotonic()
    with pytest.raises(NoClientError) as caught:
        ResolvePatternGenerator(f"{LOOPBACK}:{port}", wait_timeout_s=0.3)
    assert time.monotonic() - start < DEADLINE_S
    text = str(caught.value)
    assert f"no Resolve client connected to 127.0.0.1:{port} within 0.3 s" in text
    assert "start PGenerator's Resolve mode" in text and "--listen 0.0.0.0" in text
    with socket.socket() as again:  # the port was released
        again.bind((LOOPBACK, port))


def test_a_port_in_use_says_so() -> None:
    with socket.socket() as busy:
        busy.bind((LOOPBACK, 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        with pytest.raises(ResolveError, match="in use.*--listen HOST:PORT"):
            ResolvePatternGenerator(f"{LOOPBACK}:{port}", wait_timeout_s=0.2)


def connected_pair(port: int, **options) -> tuple[ResolvePatternGenerator, RawClient]:
    """Start the server with a client already queued in its backlog."""
    box: dict[str, object] = {}

    def serve() -> None:
        try:
            box["g"] = ResolvePatternGenerator(f"{LOOPBACK}:{port}", **options)
        except BaseException as exc:
            box["e"] = exc

    thread = threading.Thread(target=serve)
    thread.start()
    deadline = time.monotonic() + DEADLINE_S
    client = None
    while client is None and time.monotonic() < deadline:
        try:
            client = RawClient(port)
        except ConnectionRefusedError:
            thread.join(0.01)  # the server is not listening yet
    thread.join(DEADLINE_S)
    assert client is not None and "g" in box, box.get("e")
    return box["g"], client  # type: ignore[return-value]


def test_each_patch_is_one_message_and_meets_the_contract() -> None:
    generator, client = connected_pair(free_port(), wait_timeout_s=DEADLINE_S)
    with generator:
        assert isinstance(generator, PatternGenerator)
        assert generator.connections == 1 and "Resolve client 127.0.0.1:" in generator.identity
        generator.show((1.0, 0.5, 0.0), bit_depth=8)
        generator.show((0.5, 0.5, 0.5), bit_depth=10, window_percent=1.0, background=(0, 0, 0))
        first = decode_message(client.read_message())
        assert first.RGB_codes == (255, 128, 0) and first.bits == 8
        assert first.window_percent == 100.0
        assert client.read_message() == CALMAN_EXAMPLE
        assert generator.sent == 2
    with pytest.raises(EOFError):  # close disconnects
        client.read_message()


def test_forced_bits_override_the_runner_depth() -> None:
    generator, client = connected_pair(free_port(), wait_timeout_s=DEADLINE_S, bits=10)
    with generator:
        generator.show((1.0, 1.0, 1.0), bit_depth=8)
        assert decode_message(client.read_message()).RGB_codes == (1023, 1023, 1023)


@pytest.mark.parametrize("how", ["close", "reset"])
def test_a_dropped_client_is_noticed_on_the_next_send_and_awaited(how: str) -> None:
    port = free_port()
    generator, client = connected_pair(port, wait_timeout_s=DEADLINE_S)
    with generator:
        generator.show((0.1, 0.1, 0.1))
        client.read_message()
        client.reset() if how == "reset" else client.sock.close()
        back = RawClient(port)  # comes back before the next patch
        generator.show((0.2, 0.2, 0.2))
        assert decode_message(back.read_message()).RGB_codes == (51, 51, 51)
        assert generator.connections == 2


def test_a_client_that_does_not_come_back_ends_the_run() -> None:
    generator, client = connected_pair(
        free_port(), wait_timeout_s=DEADLINE_S, reconnect_timeout_s=0.3
    )
    with generator:
        client.sock.close()
        start = time.monotonic()
        with pytest.raises(NoClientError, match="dropped and did not come back"):
            generator.show((0.5, 0.5, 0.5))
        assert time.monotonic() - start < DEADLINE_S


def test_a_second_client_is_refused_and_the_first_keeps_the_patches(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """Issue 12 item 1: a second connection (a port scan, another generator) is closed at
    once and logged; it cannot take the run over."""
    port = free_port()
    generator, first = connected_pair(port, wait_timeout_s=DEADLINE_S)
    with generator, caplog.at_level(logging.INFO, logger="drivers.generators.resolve"):
        generator.show((0.1, 0.1, 0.1))
        assert decode_message(first.read_message()).RGB_codes == (26, 26, 26)
        intruder = RawClient(port)
        intruder_address = intruder.sock.getsockname()
        generator.show((1.0, 0.0, 0.0))
        assert decode_message(first.read_message()).RGB_codes == (255, 0, 0)
        assert intruder.closed_by_server()
        generator.show((0.0, 1.0, 0.0))
        assert decode_message(first.read_message()).RGB_codes == (0, 255, 0)
        assert (generator.connections, generator.refused) == (1, 1)
        assert generator.client_address == first.sock.getsockname()
    (warning,) = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert (
        f"refused a Resolve connection from 127.0.0.1:{intruder_address[1]}: the generator "
        f"127.0.0.1:{first.sock.getsockname()[1]} is connected"
    ) in warning.getMessage()


def test_a_client_that_keeps_connecting_never_takes_over(
    caplog: pytest.LogCaptureFixture,
) -> None:
    port = free_port()
    generator, first = connected_pair(port, wait_timeout_s=DEADLINE_S)
    stop = threading.Event()
    attempts: list[bool] = []

    def keep_connecting() -> None:
        while not stop.is_set():
            try:
                intruder = RawClient(port)
            except OSError:
                continue
            with intruder.sock:
                attempts.append(intruder.closed_by_server())

    thread = threading.Thread(target=keep_connecting)
    shown = 0

    def show_and_check(RGB: tuple[float, float, float]) -> None:
        nonlocal shown
        generator.show(RGB)
        expected = tuple(round(v * 255) for v in RGB)
        assert decode_message(first.read_message()).RGB_codes == expected
        shown += 1

    with generator, caplog.at_level(logging.INFO, logger="drivers.generators.resolve"):
        thread.start()
        deadline = time.monotonic() + DEADLINE_S
        try:
            while len(attempts) < 5 and time.monotonic() < deadline:
                show_and_check(((shown % 256) / 255, 0.0, 0.5))
        finally:
            stop.set()
            while thread.is_alive() and time.monotonic() < deadline + DEADLINE_S:
                show_and_check((0.0, 0.0, 1.0))  # refuses the one still waiting, if any
                thread.join(0.01)
        assert len(attempts) >= 5
        assert generator.connections == 1
        assert generator.refused >= len(attempts)
    assert all(attempts)  # every intruder was closed by the server
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1  # said once, not once per connect


def test_after_a_drop_only_the_generator_s_host_may_reconnect(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """While the generator (127.0.0.1) is away, a connection from another host
    (127.0.0.2, also this machine's loopback) is refused; the generator's return is taken."""
    port = free_port()
    generator, first = connected_pair(port, wait_timeout_s=DEADLINE_S)
    with generator, caplog.at_level(logging.INFO, logger="drivers.generators.resolve"):
        generator.show((0.1, 0.1, 0.1))
        first.read_message()
        first.sock.close()
        stranger = RawClient(port, source="127.0.0.2")
        back = RawClient(port)  # the same host: the generator reconnecting
        generator.show((0.2, 0.2, 0.2))
        assert decode_message(back.read_message()).RGB_codes == (51, 51, 51)
        assert stranger.closed_by_server()
        assert (generator.connections, generator.refused) == (2, 1)
    assert "refused a Resolve connection from 127.0.0.2:" in caplog.text
    assert "the generator 127.0.0.1 dropped and only it may reconnect" in caplog.text


def test_a_stranger_alone_does_not_end_the_wait_for_the_generator() -> None:
    port = free_port()
    generator, first = connected_pair(port, wait_timeout_s=DEADLINE_S, reconnect_timeout_s=0.5)
    with generator:
        first.sock.close()
        stranger = RawClient(port, source="127.0.0.2")
        with pytest.raises(NoClientError, match="dropped and did not come back"):
            generator.show((0.5, 0.5, 0.5))
        assert stranger.closed_by_server()
        assert generator.connections == 1


def test_what_a_client_sends_is_ignored() -> None:
    generator, client = connected_pair(free_port(), wait_timeout_s=DEADLINE_S)
    with generator:
        client.sock.sendall(b"Command:IsAlive")
        generator.show((0.0, 1.0, 0.0))
        assert decode_message(client.read_message()).RGB_codes == (0, 255, 0)
        assert generator.connections == 1


def test_show_after_close_and_bad_values_raise_driver_errors() -> None:
    generator, _client = connected_pair(free_port(), wait_timeout_s=DEADLINE_S)
    with generator, pytest.raises(GeneratorOptionError):
        generator.show((2.0, 0.0, 0.0))
    with pytest.raises(DriverError, match="closed"):
        generator.show((0.0, 0.0, 0.0))
