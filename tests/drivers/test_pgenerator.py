"""PGenerator protocol: codec, the client against scripted servers and the simulated PGenerator."""

from __future__ import annotations

import contextlib
import re
import socket
import struct
import threading
import time
from collections.abc import Callable

import pytest

from drivers.base import DriverError, PatternGenerator
from drivers.generators.pgenerator import (
    PGeneratorCommandRejected,
    PGeneratorError,
    PGeneratorPatternGenerator,
    ReplyReader,
    discover_pgenerators,
    encode_command,
    parse_rectangle,
    parse_resolution,
    rectangle_command,
    window_size_px,
)
from drivers.generators.registry import (
    GeneratorDisconnected,
    GeneratorOptionError,
    GeneratorTimeout,
    open_generator,
)
from drivers.sim import SimulatedDisplay
from drivers.sim.pgenerator_server import SimulatedPGenerator

LOOPBACK = "127.0.0.1"
DEADLINE_S = 5.0
END = b"\x02\r"


# -- codec -------------------------------------------------------------------------------


def test_the_reference_exchange_as_bytes() -> None:
    assert encode_command("CMD:GET_RESOLUTION") == b"CMD:GET_RESOLUTION\x02\r"
    assert parse_resolution("OK:1920x1080") == (1920, 1080)
    size = window_size_px(10.0, (1920, 1080))
    assert size == (607, 342)  # sqrt(10 %) of each side, as HCFR sizes it
    command = rectangle_command((128, 128, 128), size)
    assert command == "RGB=RECTANGLE;607,342;100;128,128,128;0,0,0;-1,-1"
    assert rectangle_command((1023, 0, 0), (1920, 1080), bits=10).startswith(
        "RGB=RECTANGLE10bit;1920,1080;"
    )
    with pytest.raises(GeneratorOptionError):
        rectangle_command((1, 2, 3), (1, 1), bits=12)


def test_rectangle_round_trips_through_the_parser() -> None:
    patch = parse_rectangle(
        rectangle_command((10, 20, 30), (640, 360), background_codes=(1, 2, 3), bits=10)
    )
    assert patch.RGB_codes == (10, 20, 30) and patch.background_codes == (1, 2, 3)
    assert patch.bits == 10 and patch.size_px == (640, 360) and patch.position == (-1, -1)
    assert patch.window_percent((1280, 720)) == pytest.approx(25.0)
    # HCFR appends offsets and pgen_client a text: both parse
    assert parse_rectangle("RGB=RECTANGLE;5,5;0;1,1,1;0,0,0;-1,-1,10,10;Testo").size_px == (5, 5)
    for bad in (
        "RGB=CIRCLE;5,5;0;1,1,1;0,0,0;-1,-1",
        "RGB=RECTANGLE;5;0;1,1,1;0,0,0;-1,-1",
        "RGB=RECTANGLE;5,5;0;256,1,1;0,0,0;-1,-1",
        "PATTERN",
    ):
        with pytest.raises(PGeneratorCommandRejected):
            parse_rectangle(bad)


def test_reply_reader_takes_either_end_and_split_input() -> None:
    reader = ReplyReader()
    assert reader.feed(b"OK:19") == []
    assert reader.feed(b"20x1080\x02") == []
    assert reader.feed(b"\rALIVE\x02\rOK\x00") == ["OK:1920x1080", "ALIVE", "OK"]
    with pytest.raises(PGeneratorError):
        ReplyReader(max_bytes=8).feed(b"123456789")
    with pytest.raises(PGeneratorError):
        parse_resolution("ERR")


# -- scripted servers ----------------------------------------------------------------------


class ScriptedServer:
    """A TCP server on 127.0.0.1 that answers each command with a scripted reply."""

    def __init__(self, answer: Callable[[bytes], bytes | None]) -> None:
        self.listener = socket.create_server((LOOPBACK, 0))
        self.port = self.listener.getsockname()[1]
        self.received: list[bytes] = []
        self.answer = answer
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self) -> None:
        self.listener.settimeout(DEADLINE_S)
        try:
            conn, _ = self.listener.accept()
        except OSError:
            return
        buffer = b""
        with conn:
            conn.settimeout(DEADLINE_S)
            while True:
                try:
                    data = conn.recv(4096)
                except OSError:
                    return
                if not data:
                    return
                buffer += data
                while END in buffer:
                    command, buffer = buffer.split(END, 1)
                    self.received.append(command)
                    reply = self.answer(command)
                    if reply is not None:
                        conn.sendall(reply + END)

    def close(self) -> None:
        self.listener.close()
        self.thread.join(DEADLINE_S)


def pgenerator_answers(command: bytes) -> bytes | None:
    if command == b"IS_ALIVE":
        return b"ALIVE"
    if command == b"CMD:GET_RESOLUTION":
        return b"OK:1280x720"
    if command.startswith(b"RGB="):
        return b"OK"
    return None if command == b"QUIT" else b"ERR"


def test_session_and_patches_byte_for_byte() -> None:
    server = ScriptedServer(pgenerator_answers)
    try:
        with PGeneratorPatternGenerator(f"{LOOPBACK}:{server.port}") as generator:
            assert isinstance(generator, PatternGenerator)
            assert generator.resolution == (1280, 720)
            generator.show((1.0, 0.5, 0.0), window_percent=25.0, background=(0.0, 0.0, 0.0))
            generator.show((0.5, 0.5, 0.5), bit_depth=10)
        server.thread.join(DEADLINE_S)
        assert server.received == [
            b"IS_ALIVE",
            b"CMD:GET_RESOLUTION",
            b"RGB=RECTANGLE;640,360;100;255,128,0;0,0,0;-1,-1",
            b"RGB=RECTANGLE10bit;1280,720;100;512,512,512;0,0,0;-1,-1",
            b"QUIT",
        ]
    finally:
        server.close()


def test_err_is_a_rejected_command() -> None:
    server = ScriptedServer(lambda c: b"ERR" if c.startswith(b"RGB=") else pgenerator_answers(c))
    try:
        with (
            PGeneratorPatternGenerator((LOOPBACK, server.port)) as generator,
            pytest.raises(PGeneratorCommandRejected, match="answered 'ERR'.*--bit-depth 8"),
        ):
            generator.show((0.1, 0.1, 0.1), bit_depth=10)
    finally:
        server.close()


def test_silence_is_a_timeout_within_the_deadline() -> None:
    server = ScriptedServer(lambda c: None)
    try:
        start = time.monotonic()
        with pytest.raises(GeneratorTimeout, match="did not answer 'IS_ALIVE' within 0.2 s"):
            PGeneratorPatternGenerator((LOOPBACK, server.port), timeout_s=0.2)
        assert time.monotonic() - start < DEADLINE_S
    finally:
        server.close()


def test_something_else_on_the_port_is_not_a_pgenerator() -> None:
    server = ScriptedServer(lambda c: b"HELLO")
    try:
        with pytest.raises(PGeneratorError, match="is that a PGenerator"):
            PGeneratorPatternGenerator((LOOPBACK, server.port))
    finally:
        server.close()


def test_a_refused_connection_says_what_to_check() -> None:
    with socket.socket() as sock:
        sock.bind((LOOPBACK, 0))
        port = sock.getsockname()[1]
    with pytest.raises(
        PGeneratorError,
        match=f"cannot connect to a PGenerator at 127.0.0.1:{port}: "
        "connection refused .is PGenerator running",
    ):
        open_generator("pgenerator", host=f"{LOOPBACK}:{port}")


def test_an_unknown_resolution_reply_falls_back_to_1080p() -> None:
    server = ScriptedServer(
        lambda c: b"ERR" if c == b"CMD:GET_RESOLUTION" else pgenerator_answers(c)
    )
    try:
        with PGeneratorPatternGenerator((LOOPBACK, server.port)) as generator:
            assert generator.resolution == (1920, 1080)
    finally:
        server.close()


# -- against the simulated PGenerator ------------------------------------------------------


def test_patches_reach_the_simulated_display_and_close_restores_it() -> None:
    display = SimulatedDisplay("ips", initial_RGB=(0.2, 0.2, 0.2))
    before = display.current_patch
    with SimulatedPGenerator(display, f"{LOOPBACK}:0", resolution=(1920, 1080)) as server:
        generator = open_generator("pgenerator", host=server.where)
        generator.show((1.0, 0.0, 0.0), window_percent=10.0, background=(0.1, 0.1, 0.1))
        shown = display.current_patch
        assert shown.RGB == (1.0, 0.0, 0.0)
        assert shown.window_percent == pytest.approx(10.0, abs=0.05)
        assert shown.background == pytest.approx((26 / 255,) * 3)
        generator.close()
        assert server.wait_until(lambda: server.sessions_ended == 1, DEADLINE_S)
        assert display.current_patch == before
        assert server.commands[-1] == "QUIT"


def test_a_dropped_connection_is_made_again_and_the_patch_sent_again() -> None:
    display = SimulatedDisplay("ips")
    with SimulatedPGenerator(display, f"{LOOPBACK}:0", drop_after=2) as server:
        with open_generator("pgenerator", host=server.where) as generator:
            levels = [0.1, 0.2, 0.3, 0.4, 0.5]
            for level in levels:
                generator.show((level, level, level))
                assert display.current_patch.RGB == pytest.approx((level,) * 3, abs=0.002)
        assert server.drops == 2 and server.connections == 3
        assert [p.RGB_codes[0] for p in server.patches] == [round(v * 255) for v in levels]


def test_a_pgenerator_that_does_not_come_back_ends_the_run() -> None:
    display = SimulatedDisplay("ips")
    server = SimulatedPGenerator(display, f"{LOOPBACK}:0", drop_after=1).start()
    generator = PGeneratorPatternGenerator(server.where, reconnect_timeout_s=0.3)
    try:
        generator.show((0.5, 0.5, 0.5))
        server.close()
        start = time.monotonic()
        with pytest.raises(DriverError, match="could not connect again within 0.3 s"):
            generator.show((0.6, 0.6, 0.6))
        assert time.monotonic() - start < DEADLINE_S
    finally:
        generator.close()
        server.close()


def test_discovery_on_loopback() -> None:
    display = SimulatedDisplay("ips")
    with SimulatedPGenerator(
        display, f"{LOOPBACK}:0", discovery=f"{LOOPBACK}:0", name="lab-pi"
    ) as server:
        assert server.discovery_address is not None
        found = discover_pgenerators(
            address=LOOPBACK, port=server.discovery_address[1], timeout_s=0.2
        )
    assert [(f.host, f.reply) for f in found] == [(LOOPBACK, "I am a PGenerator lab-pi")]


def test_unknown_commands_get_err_from_the_simulator() -> None:
    display = SimulatedDisplay("ips")
    with (
        SimulatedPGenerator(display, f"{LOOPBACK}:0") as server,
        socket.create_connection(server.address, timeout=DEADLINE_S) as sock,
    ):
        sock.sendall(b"CMD:GET_GPU_MEMORY\x02\rBOGUS\x02\rGETSTATUS\x02\r")
        reader, replies = ReplyReader(), []
        while len(replies) < 3:
            replies += reader.feed(sock.recv(4096))
    assert replies == ["OK:192", "ERR", "OK:Alive"]


# -- rough edges (issue 12 item 14) ----------------------------------------------------------


class ClosingServer:
    """Accepts connections on 127.0.0.1; ``handle(conn, index)`` serves each, then it closes.

    ``reset=True`` closes with a TCP reset (SO_LINGER 0) instead of a FIN.
    """

    def __init__(
        self, handle: Callable[[socket.socket, int], None], *, reset: bool = False
    ) -> None:
        self.listener = socket.create_server((LOOPBACK, 0))
        self.port = self.listener.getsockname()[1]
        self.handle = handle
        self.reset = reset
        self.accepted = 0
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self) -> None:
        self.listener.settimeout(DEADLINE_S)
        while True:
            try:
                conn, _ = self.listener.accept()
            except OSError:
                return
            self.accepted += 1
            with conn:
                conn.settimeout(DEADLINE_S)
                with contextlib.suppress(OSError):
                    self.handle(conn, self.accepted)
                if self.reset:
                    conn.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self.listener.shutdown(socket.SHUT_RDWR)  # wakes the blocked accept (Linux)
        self.listener.close()
        self.thread.join(DEADLINE_S)


def nothing(conn: socket.socket, index: int) -> None:
    """Accept and close at once (what a busy or foreign server may do)."""


def one_line_without_errno(exc: BaseException) -> str:
    message = str(exc)
    assert "\n" not in message and "Errno" not in message
    return message


def session_start_error(server: ClosingServer) -> str:
    """Return the one-line error of starting a session with ``server`` (then closed)."""
    try:
        with pytest.raises(PGeneratorError) as info:
            PGeneratorPatternGenerator((LOOPBACK, server.port), timeout_s=DEADLINE_S)
    finally:
        server.close()
    return one_line_without_errno(info.value)


@pytest.mark.parametrize("reset", [False, True], ids=["close", "reset"])
def test_a_server_that_accepts_and_closes_is_named(reset: bool) -> None:
    """Whether the client sees it while connecting or at its first command, the error
    names the host and says what happened."""
    server = ClosingServer(nothing, reset=reset)
    message = session_start_error(server)
    where = f"127.0.0.1:{server.port}"
    assert re.fullmatch(
        rf"(the PGenerator at {where} (closed|reset) the connection before answering "
        rf"'IS_ALIVE'|cannot connect to a PGenerator at {where}: it accepted the connection "
        r"and (closed|reset) the connection at once): is a PGenerator listening there, and "
        r"no other program connected to it\?",
        message,
    ), message


def answer_then_close_at(close_at: bytes) -> Callable[[socket.socket, int], None]:
    """Serve a PGenerator session on the first connection until ``close_at``; accept and
    close every later connection at once."""

    def handle(conn: socket.socket, index: int) -> None:
        if index > 1:
            return
        buffer = b""
        while True:
            data = conn.recv(4096)
            if not data:
                return
            buffer += data
            while END in buffer:
                command, buffer = buffer.split(END, 1)
                if command.startswith(close_at):
                    return
                reply = pgenerator_answers(command)
                if reply is not None:
                    conn.sendall(reply + END)

    return handle


def test_a_server_that_closes_at_the_resolution_is_named() -> None:
    server = ClosingServer(answer_then_close_at(b"CMD:GET_RESOLUTION"))
    message = session_start_error(server)
    assert f"127.0.0.1:{server.port}" in message
    assert "the connection before answering 'CMD:GET_RESOLUTION'" in message


def test_a_server_that_closes_mid_run_and_on_reconnect_is_named() -> None:
    server = ClosingServer(answer_then_close_at(b"RGB="))
    try:
        with PGeneratorPatternGenerator(
            (LOOPBACK, server.port), timeout_s=DEADLINE_S, reconnect_timeout_s=DEADLINE_S
        ) as generator:
            with pytest.raises(GeneratorDisconnected) as info:
                generator.show((0.5, 0.5, 0.5))
            assert server.accepted == 2  # it did connect again once
    finally:
        server.close()
    message = one_line_without_errno(info.value)
    assert message.startswith(f"the PGenerator at 127.0.0.1:{server.port} ")
    assert "the connection again right after connecting again" in message


@pytest.mark.parametrize(
    "reply",
    [b"OK:99999999999x99999999999", b"OK:0x0", b"OK:16385x1080", b"OK:1920x" + b"9" * 40],
)
def test_an_absurd_resolution_is_refused_naming_the_host_and_the_reply(reply: bytes) -> None:
    server = ScriptedServer(
        lambda c: reply if c == b"CMD:GET_RESOLUTION" else pgenerator_answers(c)
    )
    try:
        with pytest.raises(PGeneratorError) as info:
            PGeneratorPatternGenerator((LOOPBACK, server.port), timeout_s=DEADLINE_S)
    finally:
        server.close()
    message = one_line_without_errno(info.value)
    assert message.startswith(
        f"the PGenerator at 127.0.0.1:{server.port} answered {reply.decode()!r} to "
        "CMD:GET_RESOLUTION, which is not a real screen size: each side must be 1..16384"
    )


def test_a_reply_of_thousands_of_digits_is_refused_too() -> None:
    with pytest.raises(PGeneratorError, match=r"not a real screen size") as info:
        parse_resolution("OK:" + "9" * 5000 + "x1080")
    assert len(str(info.value)) < 300


def test_a_16k_screen_is_a_real_one() -> None:
    assert parse_resolution("OK:15360x8640") == (15360, 8640)
    with pytest.raises(PGeneratorError, match="not a real screen size"):
        parse_resolution("OK:99999999999x99999999999")


def test_the_resolution_option_is_checked() -> None:
    with pytest.raises(GeneratorOptionError, match=r"each 1..16384 pixels"):
        PGeneratorPatternGenerator((LOOPBACK, 9), resolution=(99999999999, 1080))
