"""Klein K-10 driver against literal byte exchanges (drivers.testing.expected_exchange)."""

from __future__ import annotations

import logging

import pytest

from drivers.base import Colorimeter, InstrumentTimeout
from drivers.colorimeters.errors import (
    GarbledReply,
    HardwareError,
    MeterError,
    TooBrightError,
    TooDarkError,
    UnsupportedInstrument,
)
from drivers.colorimeters.klein import codec
from drivers.colorimeters.klein.k10 import K10
from drivers.testing import ScriptedPort, expected_exchange

N5_VECTOR = bytes.fromhex("4E355D5A0766AD074D2A07803C303E")
START = [
    (b"P0\r", b"P0K-10-A 123456789<0>"),
    (b"L0\r", b"L0<0>"),
    (b"J8\r", b"J8<0>"),
]


def n5(XYZ: tuple[float, float, float], status: str = "0") -> tuple[bytes, bytes]:
    return (b"N5\r", codec.encode_measurement(XYZ, (2, 1, 1), status))


def test_session_start_and_the_n5_test_vector() -> None:
    with expected_exchange(K10, [*START, (b"N5\r", N5_VECTOR)]) as k10:
        assert isinstance(k10, Colorimeter)
        assert k10.identity == "Klein K-10-A S/N 123456789"
        assert (k10.model, k10.serial_number) == ("K-10-A", "123456789")
        reading = k10.measure()
    assert [round(v, 3) for v in reading.XYZ_cd_m2] == [46.676, 51.338, 38.582]
    assert reading.integration_time_s == pytest.approx(1 / 8)
    assert reading.instrument == "Klein K-10-A S/N 123456789"
    assert reading.warnings == ()
    assert k10.last_ranges == (2, 1, 1)
    assert not k10.is_open


def test_reading_timestamp_comes_from_the_clock() -> None:
    port = ScriptedPort([*START, (b"N5\r", N5_VECTOR)])
    port.clock.advance(100.0)
    with K10(port, clock=port.clock) as k10:
        assert k10.measure().timestamp_s == pytest.approx(100.0)
    port.assert_done()


def test_stale_input_is_flushed_before_the_first_command(caplog: pytest.LogCaptureFixture) -> None:
    port = ScriptedPort([*START], stale=b"D4 junk from an earlier probe")
    with caplog.at_level(logging.DEBUG, logger="drivers.transport"), K10(port, clock=port.clock):
        pass
    port.assert_done()  # a resynchronisation would have sent P0 twice
    assert "discarded stale input b'D4 junk from an earlier probe'" in caplog.text


def test_range_changes_are_read_again() -> None:
    script = [*START, n5((1.0, 1.0, 1.0), "u"), n5((2.0, 2.0, 2.0), "v"), n5((60.0, 61.0, 62.0))]
    with expected_exchange(K10, script) as k10:
        reading = k10.measure()
    assert reading.XYZ_cd_m2 == pytest.approx((60.0, 61.0, 62.0), rel=2**-14)


def test_range_retries_are_bounded() -> None:
    script = [*START] + [n5((1.0, 1.0, 1.0), "u")] * 5  # first try + 4 retries [A1]
    with expected_exchange(K10, script) as k10, pytest.raises(TooDarkError) as info:
        k10.measure()
    assert str(info.value).startswith(
        "too dark for range: enlarge the patch or lower the ambient light"
    )


def test_range_retries_option() -> None:
    script = [*START, n5((1.0, 1.0, 1.0), "v")]
    with (
        expected_exchange(K10, script, range_retries=0) as k10,
        pytest.raises(TooBrightError, match="too bright for range"),
    ):
        k10.measure()


def test_low_light_readings_are_averaged() -> None:
    low = [n5((0.05 + 0.01 * i, 0.1, 0.12)) for i in range(20)]
    with expected_exchange(K10, [*START, *low]) as k10:
        reading = k10.measure()
    expected_X = sum(codec.decode_measurement(reply).XYZ_cd_m2[0] for _, reply in low) / 20
    assert reading.XYZ_cd_m2[0] == pytest.approx(expected_X)
    assert reading.integration_time_s == pytest.approx(20 / 8)
    assert reading.warnings == ("low light: averaged 20 readings",)


def test_averaging_tapers_with_the_level() -> None:
    script = [*START] + [n5((1.0, 1.1, 1.0))] * 15  # 1.1 cd/m²: 15 readings
    with expected_exchange(K10, script) as k10:
        assert k10.measure().integration_time_s == pytest.approx(15 / 8)


def test_averaging_can_be_switched_off() -> None:
    with expected_exchange(K10, [*START, n5((0.01, 0.01, 0.01))], averaging=False) as k10:
        assert k10.measure().warnings == ()


def test_wrong_echo_resynchronises_once() -> None:
    garbled = b"\xfe#" + N5_VECTOR[:13]
    script = [*START, (b"N5\r", garbled + N5_VECTOR[13:]), (b"N5\r", N5_VECTOR)]
    with expected_exchange(K10, script) as k10:
        assert round(k10.measure().XYZ_cd_m2[1], 3) == 51.338


def test_garbage_twice_is_a_clear_error() -> None:
    script = [*START, (b"N5\r", b"N6" + N5_VECTOR[2:]), (b"N5\r", b"N6" + N5_VECTOR[2:])]
    with expected_exchange(K10, script) as k10, pytest.raises(GarbledReply) as info:
        k10.measure()
    message = str(info.value)
    assert "again after resynchronising" in message and "'N5'" in message
    assert "\n" not in message


def test_truncated_reply_is_retried() -> None:
    script = [*START, (b"N5\r", N5_VECTOR[:9]), (b"N5\r", N5_VECTOR)]
    with expected_exchange(K10, script) as k10:
        assert round(k10.measure().XYZ_cd_m2[2], 3) == 38.582


def test_a_dropped_reading_is_asked_for_once_more(caplog: pytest.LogCaptureFixture) -> None:
    """Issue 12 item 5: one lost reply costs a timeout and a resend, not the run."""
    port = ScriptedPort([*START, (b"N5\r", None), (b"N5\r", N5_VECTOR)], name="/dev/ttyUSB0")
    with caplog.at_level(logging.INFO), K10(port, clock=port.clock) as k10:
        start = port.clock.monotonic()
        reading = k10.measure()
        waited = port.clock.monotonic() - start
    port.assert_done()
    assert [round(v, 3) for v in reading.XYZ_cd_m2] == [46.676, 51.338, 38.582]
    assert port.sent[-2:] == [b"N5\r", b"N5\r"]
    # the 2.0 s timeout, then the line must stay quiet for 0.1 s before the resend
    assert waited == pytest.approx(2.1, abs=0.05)
    assert "no reply from K-10-A on /dev/ttyUSB0 within 2.0 s to 'N5'; sending 'N5' once more" in (
        caplog.text
    )


def test_no_reply_to_a_reading_or_its_resend() -> None:
    script = [*START, (b"N5\r", None), (b"N5\r", None)]
    with (
        expected_exchange(K10, script, port_name="/dev/ttyUSB0") as k10,
        pytest.raises(InstrumentTimeout) as info,
    ):
        k10.measure()
    assert str(info.value).startswith("no reply from K-10-A on /dev/ttyUSB0 within 2.0 s to 'N5'")
    assert "\n" not in str(info.value)


def test_a_late_reply_is_drained_before_the_resend() -> None:
    """A reply that comes after the timeout is swallowed, not read as the next answer."""
    late = codec.encode_measurement((1.0, 1.0, 1.0), (2, 1, 1), "0")
    port = ScriptedPort([*START, (b"N5\r", None), (b"N5\r", N5_VECTOR)])
    with K10(port, clock=port.clock, averaging=False) as k10:
        port.arrive_at(port.clock.monotonic() + 2.05, late)
        reading = k10.measure()
    port.assert_done()
    assert round(reading.XYZ_cd_m2[1], 3) == 51.338


def test_garbage_after_a_dropped_reply_is_a_clear_error() -> None:
    garbled = b"N6" + N5_VECTOR[2:]
    script = [*START, (b"N5\r", None), (b"N5\r", garbled)]
    with expected_exchange(K10, script) as k10, pytest.raises(GarbledReply) as info:
        k10.measure()
    assert "after sending it again (the first got no reply)" in str(info.value)


def test_no_reply_after_garbage_is_a_timeout() -> None:
    garbled = b"N6" + N5_VECTOR[2:]
    script = [*START, (b"N5\r", garbled), (b"N5\r", None)]
    with expected_exchange(K10, script) as k10, pytest.raises(InstrumentTimeout, match="'N5'"):
        k10.measure()


def test_no_reply_at_all_closes_the_port() -> None:
    port = ScriptedPort([(b"P0\r", None), (b"P0\r", None)], name="/dev/ttyUSB0")
    with pytest.raises(InstrumentTimeout, match=r"no reply from K-10 on /dev/ttyUSB0 within 1.0 s"):
        K10(port, clock=port.clock)
    assert not port.is_open
    port.assert_done()


def test_timeout_option_applies_to_every_command() -> None:
    port = ScriptedPort([*START, (b"N5\r", None), (b"N5\r", None)])
    with K10(port, clock=port.clock, timeout_s=0.3) as k10:
        start = port.clock.monotonic()
        with pytest.raises(InstrumentTimeout, match=r"within 0.3 s"):
            k10.measure()
        # two timeouts and the quiet 0.1 s between them
        assert port.clock.monotonic() - start == pytest.approx(0.7, abs=0.05)


@pytest.mark.parametrize(
    ("status", "kind", "words"),
    [("w", TooBrightError, "highest range"), ("B", HardwareError, "firmware error")],
)
def test_status_errors_on_readings(status: str, kind: type, words: str) -> None:
    script = [*START, n5((1.0, 1.0, 1.0), status)]
    with expected_exchange(K10, script) as k10, pytest.raises(kind, match=words):
        k10.measure()


def test_aiming_lights_are_switched_off_and_the_reading_repeated() -> None:
    script = [*START, n5((5.0, 5.0, 5.0), "L"), (b"L0\r", b"L0<0>"), n5((60.0, 60.0, 60.0))]
    with expected_exchange(K10, script) as k10:
        assert k10.measure().XYZ_cd_m2[0] == pytest.approx(60.0, rel=1e-4)


def test_aiming_lights_that_stay_on() -> None:
    script = [*START, n5((5.0, 5.0, 5.0), "L"), (b"L0\r", b"L0<0>"), n5((5.0, 5.0, 5.0), "L")]
    with expected_exchange(K10, script) as k10, pytest.raises(MeterError, match="aiming lights"):
        k10.measure()


def test_l0_status_is_ignored() -> None:
    script = [START[0], (b"L0\r", b"L0<B>"), START[2]]  # "may return irrelevant error codes"
    with expected_exchange(K10, script):
        pass


def test_j8_error_status_is_raised() -> None:
    script = [START[0], START[1], (b"J8\r", b"J8<X>")]
    port = ScriptedPort(script)
    with pytest.raises(HardwareError):
        K10(port, clock=port.clock)
    assert not port.is_open
    port.assert_done()


def test_not_a_k10() -> None:
    port = ScriptedPort([(b"P0\r", b"P0Spectro123456789<0>")])
    with pytest.raises(UnsupportedInstrument, match="not a Klein K-10 family model"):
        K10(port, clock=port.clock)
    assert not port.is_open


def test_fixed_range_and_rate() -> None:
    script = [
        *START,
        (b"J7\r", b"J7<0>"),
        (b"J3\r", b"J3<0>"),
        (b"N4\r", codec.encode_measurement((60.0, 60.0, 60.0), (3, 3, 3), command="N4")),
    ]
    with expected_exchange(K10, script, rate_hz=16) as k10:
        k10.set_range(3)
        reading = k10.measure()
    assert reading.integration_time_s == pytest.approx(1 / 16)


def test_lights_on_command() -> None:
    with expected_exchange(K10, [*START, (b"L1\r", b"L1<0>")]) as k10:
        k10.lights_on()


def test_probe_sends_only_p0() -> None:
    port = ScriptedPort([(b"P0\r", b"P0K-10   000001234<0>")])
    assert K10.probe(port, clock=port.clock) == "Klein K-10 S/N 000001234"
    port.assert_done()
    other = ScriptedPort([(b"P0\r", b"OK:0:?\r\n")])
    assert K10.probe(other, clock=other.clock) is None


def test_short_and_missing_replies_to_lights_and_range() -> None:
    """KClmtr waits for one byte of a J reply and none of L0/L1 [K1]: accept both."""
    script = [START[0], (b"L0\r", None), (b"J8\r", b"J")]
    with expected_exchange(K10, script, timeout_s=0.2) as k10:
        assert k10.identity == "Klein K-10-A S/N 123456789"


def test_missing_reply_to_j8_is_an_error() -> None:
    port = ScriptedPort([START[0], START[1], (b"J8\r", None), (b"J8\r", None)])
    with pytest.raises(InstrumentTimeout, match="to 'J8'"):
        K10(port, clock=port.clock)
