"""Transport: pyserial URLs, deadlines, framing reads, logging; the scripted test port."""

from __future__ import annotations

import logging
import socket
import threading
from pathlib import Path

import pytest
import serial

from drivers.base import InstrumentTimeout
from drivers.colorimeters.klein.k10 import K10
from drivers.sim.pty_server import PtyServer
from drivers.sim.wire_k10 import K10Wire
from drivers.testing import FixedSource, ScriptedPort, expected_exchange
from drivers.transport import (
    POLL_S,
    PortError,
    Transport,
    TruncatedReply,
    format_seconds,
    open_port,
)

START = [(b"P0\r", b"P0K-10-A 123456789<0>"), (b"L0\r", b"L0<0>"), (b"J8\r", b"J8<0>")]


def loop_transport() -> Transport:
    return Transport("loop://", device="loopback", baudrate=9600)


def test_loop_url_read_exact_and_until() -> None:
    with loop_transport() as transport:
        transport.write(b"abcdef\rtail")
        assert transport.read_exact(3, 1.0) == b"abc"
        assert transport.read_until(b"\r", 1.0) == b"def\r"
        assert transport.read_exact(4, 1.0) == b"tail"
    assert not transport.is_open


def test_bytes_after_a_terminator_are_kept_for_the_next_read() -> None:
    with loop_transport() as transport:
        transport.write(b"one\ntwo\n")
        assert transport.read_until(b"\n", 1.0) == b"one\n"
        assert transport.read_until(b"\n", 1.0) == b"two\n"


def test_flush_discards_stale_input_and_logs_it(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.DEBUG, logger="drivers.transport"), loop_transport() as t:
        t.write(b"stale\rnext")
        assert t.read_until(b"\r", 1.0) == b"stale\r"
        assert t.flush_input() == b"next"
        t.write(b"x")
        assert t.read_exact(1, 1.0) == b"x"
    assert "discarded stale input b'next'" in caplog.text
    assert "loopback loop:// > b'stale\\rnext'" in caplog.text
    assert "loopback loop:// < b'stale\\r'" in caplog.text


def test_nothing_arrives_within_the_deadline() -> None:
    with loop_transport() as transport, pytest.raises(InstrumentTimeout) as info:
        transport.read_exact(5, 0.1, what=" to 'N5'")
    assert str(info.value).startswith("no reply from loopback on loop:// within 0.1 s to 'N5'")


def test_partial_replies_are_truncated() -> None:
    with loop_transport() as transport:
        transport.write(b"N5\x01")
        with pytest.raises(TruncatedReply) as info:
            transport.read_exact(15, 0.1)
        assert info.value.data == b"N5\x01"
        assert "3 of 15 bytes" in str(info.value)
        transport.write(b"OK:0")
        with pytest.raises(TruncatedReply, match="no b'\\\\r'"):
            transport.read_until(b"\r", 0.1)


def test_skip_drops_only_input_already_there() -> None:
    with loop_transport() as transport:
        transport.write(b"line\r\nnext")
        assert transport.read_until(b"\r\n", 1.0) == b"line\r"
        assert transport.skip(b"\n")
        assert not transport.skip(b"\n")
        assert transport.read_exact(4, 1.0) == b"next"
        assert not transport.skip(b"\n")


def test_drain_swallows_until_quiet() -> None:
    with loop_transport() as transport:
        transport.write(b"rest of a garbled reply")
        assert transport.drain(quiet_s=0.05) == b"rest of a garbled reply"
        assert transport.drain(quiet_s=0.05) == b""


def test_closed_transport_refuses_io() -> None:
    transport = loop_transport()
    transport.close()
    transport.close()  # idempotent
    with pytest.raises(PortError, match="is closed"):
        transport.write(b"x")


def test_an_open_port_object_is_used_as_given() -> None:
    port = serial.serial_for_url("loop://", timeout=None)
    with Transport(port, device="loopback") as transport:
        assert port.timeout == POLL_S  # a blocking port would defeat the deadlines
        transport.write(b"ok")
        assert transport.read_exact(2, 1.0) == b"ok"
    assert not port.is_open


@pytest.mark.parametrize(
    ("url", "words"),
    [
        ("/dev/does-not-exist", "no such device"),
        ("nonsense://x", "protocol 'nonsense' not known"),
        ("socket://", "cannot open socket://"),
    ],
)
def test_open_errors_are_port_errors(url: str, words: str) -> None:
    with pytest.raises(PortError) as info:
        open_port(url)
    assert words in str(info.value)
    assert "\n" not in str(info.value)


def test_spy_url_logs_the_traffic(tmp_path: Path) -> None:
    log_file = tmp_path / "spy.txt"
    source = FixedSource((46.676, 51.338, 38.582))
    with (
        PtyServer(K10Wire(source, lights_on=False), speed=50.0) as server,
        K10(f"spy://{server.path}?file={log_file}", timeout_s=2.0) as k10,
    ):
        assert round(k10.measure().XYZ_cd_m2[0], 3) == 46.676
    assert "N5" in log_file.read_text()


def test_k10_over_a_socket_url() -> None:
    """socket:// reaches a remote instrument (here the simulated K-10 on a TCP port)."""
    wire = K10Wire(FixedSource((46.676, 51.338, 38.582)), lights_on=False)
    listener = socket.create_server(("127.0.0.1", 0))
    listener.settimeout(5.0)
    port_number = listener.getsockname()[1]

    def serve() -> None:
        connection, _ = listener.accept()
        with connection:
            connection.settimeout(5.0)
            while data := connection.recv(1024):
                for request in wire.feed(data):
                    for reply in wire.respond(request):
                        connection.sendall(reply.data)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    with K10(f"socket://127.0.0.1:{port_number}", timeout_s=2.0) as k10:
        assert round(k10.measure().XYZ_cd_m2[1], 3) == 51.338
    thread.join(5.0)
    listener.close()
    assert not thread.is_alive()


def test_format_seconds() -> None:
    assert [format_seconds(v) for v in (2.0, 0.5, 19.6, 0.25, 0.05, 10.5)] == [
        "2.0",
        "0.5",
        "19.6",
        "0.25",
        "0.05",
        "10.5",
    ]


# -- the scripted port ------------------------------------------------------------------------


def test_scripted_port_fails_at_once_on_an_unexpected_write() -> None:
    port = ScriptedPort([(b"P0\r", b"P0...")])
    with pytest.raises(AssertionError, match=r"expected the driver to send b'P0\\r', got b'N5\\r'"):
        port.write(b"N5\r")


def test_scripted_port_fails_on_writes_after_the_script() -> None:
    port = ScriptedPort([])
    with pytest.raises(AssertionError, match="the script is finished"):
        port.write(b"N5\r")


def test_scripted_port_accepts_a_command_in_pieces() -> None:
    port = ScriptedPort([(b"RM XYZ\n", b"OK\r\n")])
    port.write(b"RM ")
    assert port.in_waiting == 0
    port.write(b"XYZ\n")
    assert port.read(10) == b"OK\r\n"
    port.assert_done()


def test_scripted_port_reports_leftovers() -> None:
    port = ScriptedPort([(b"a", b"reply"), (b"b", b"never")])
    port.write(b"a")
    assert port.read(2) == b"re"
    with pytest.raises(AssertionError) as info:
        port.assert_done()
    assert "exchanges not played" in str(info.value)
    assert "reply bytes never read: b'ply'" in str(info.value)


def test_expected_exchange_fails_on_unused_exchanges() -> None:
    with pytest.raises(AssertionError, match="exchanges not played"):  # noqa: SIM117
        with expected_exchange(K10, [*START, (b"N5\r", b"")]):
            pass


def test_expected_exchange_fails_on_unread_reply_bytes() -> None:
    with pytest.raises(AssertionError, match="never read"):  # noqa: SIM117
        with expected_exchange(K10, [START[0], START[1], (b"J8\r", b"J8<0>extra")]):
            pass


def test_scripted_port_time_passes_only_when_waiting() -> None:
    port = ScriptedPort([])
    port.timeout = 0.25
    assert port.read(1) == b""
    assert port.clock.monotonic() == pytest.approx(0.25)
