"""JETI specbos driver against literal byte exchanges."""

from __future__ import annotations

import pytest

from drivers.base import Colorimeter, InstrumentTimeout
from drivers.colorimeters.errors import (
    CalibrationDataError,
    CommandRejected,
    GarbledReply,
    TooBrightError,
    TooDarkError,
    UnsupportedInstrument,
)
from drivers.colorimeters.jeti.specbos import Specbos
from drivers.testing import ScriptedPort, expected_exchange

ACK, BEL, NAK, ENQ = b"\x06", b"\x07", b"\x15", b"\x05"
IDN = (b"*idn?\r", b"JETI_SB1211\r")
START = [IDN, (b"*para:spnum?\r", b"spectrometer number: 62100\r"), (b"*vers?\r", b"3.06\r")]
INIT = (b"*init\r", ACK + BEL)
FETCH = (b"*fetch:XYZ\r", b"X: 46.676\rY: 51.338\rZ: 38.582\r")


def test_session_and_measurement() -> None:
    port = ScriptedPort([*START, INIT, FETCH])
    with Specbos(port, clock=port.clock) as specbos:
        assert isinstance(specbos, Colorimeter)
        assert specbos.identity == "JETI specbos 1211 S/N 62100 firmware 3.06"
        assert specbos.baudrate == 921600
        reading = specbos.measure()
    assert reading.XYZ_cd_m2 == (46.676, 51.338, 38.582)
    assert reading.instrument == "JETI specbos 1211 S/N 62100 firmware 3.06"
    assert port.baudrates[1:] == [921600]
    assert not port.is_open
    port.assert_done()


def test_baud_rate_probing() -> None:
    port = ScriptedPort([(b"*idn?\r", None), (b"*idn?\r", None), *START])
    with Specbos(port, clock=port.clock) as specbos:
        assert specbos.baudrate == 38400
    assert port.baudrates[1:] == [921600, 115200, 38400]
    port.assert_done()


def test_no_answer_at_any_baud_rate() -> None:
    port = ScriptedPort([(b"*idn?\r", None)] * 3, name="/dev/ttyUSB0")
    with pytest.raises(InstrumentTimeout) as info:
        Specbos(port, clock=port.clock)
    assert str(info.value).startswith(
        "no reply from specbos on /dev/ttyUSB0 at 921600, 115200, 38400 baud within 0.5 s each"
    )
    assert not port.is_open


def test_given_baud_rate_resends_a_dropped_idn() -> None:
    """Probing several rates takes silence as "not this rate"; at one rate it is a loss."""
    port = ScriptedPort([(b"*idn?\r", None), *START])
    with Specbos(port, clock=port.clock, baudrate=115200) as specbos:
        assert specbos.model == "1211"
    port.assert_done()


def test_given_baud_rate_is_the_only_one_tried() -> None:
    port = ScriptedPort([*START])
    with Specbos(port, clock=port.clock, baudrate=115200):
        pass
    assert port.baudrates[1:] == [115200]


def test_enq_is_discarded() -> None:
    script = [
        (b"*idn?\r", ENQ + b"JETI_SB1211\r"),
        START[1],
        START[2],
        (b"*init\r", ENQ + ACK + ENQ + BEL),
        (b"*fetch:XYZ\r", b"X: 46.676\r" + ENQ + b"Y: 51.338\rZ: 38.582\r"),
    ]
    with expected_exchange(Specbos, script) as specbos:
        assert specbos.measure().XYZ_cd_m2 == (46.676, 51.338, 38.582)


def test_nak_after_init_asks_for_the_error() -> None:
    script = [*START, (b"*init\r", ACK + NAK), (b"*stat:err?\r", b"Error Code: 121\r")]
    with expected_exchange(Specbos, script) as specbos, pytest.raises(TooDarkError) as info:
        specbos.measure()
    assert info.value.code == 121
    assert "underexposed" in str(info.value)


def test_nak_instead_of_ack() -> None:
    script = [*START, (b"*init\r", NAK), (b"*stat:err?\r", b"Error Code: 120\r")]
    with expected_exchange(Specbos, script) as specbos, pytest.raises(TooBrightError):
        specbos.measure()


def test_error_141_narrows_the_wavelength_range_once() -> None:
    script = [
        *START,
        (b"*init\r", ACK + NAK),
        (b"*stat:err?\r", b"Error Code: 141\r"),
        (b"*conf:wran 380 780 1\r", ACK),
        INIT,
        FETCH,
    ]
    with expected_exchange(Specbos, script) as specbos:
        assert specbos.measure().XYZ_cd_m2[1] == 51.338
    again = [
        *START,
        (b"*init\r", ACK + NAK),
        (b"*stat:err?\r", b"Error Code: 141\r"),
        (b"*conf:wran 380 780 1\r", ACK),
        (b"*init\r", ACK + NAK),
        (b"*stat:err?\r", b"Error Code: 141\r"),
    ]
    with expected_exchange(Specbos, again) as specbos, pytest.raises(CalibrationDataError):
        specbos.measure()


def test_fetch_xyz_rejected_falls_back_to_photometric() -> None:
    script = [
        *START,
        INIT,
        (b"*fetch:XYZ\r", NAK),
        (b"*stat:err?\r", b"Error Code: 4\r"),
        (b"*fetch:PHOTOmetric\r", b"Luminance[cd/m^2]: 50.0\r"),
        (b"*fetch:CHROMXY\r", b"Chrom_x: 0.3125 Chrom_y: 0.3125\r"),
        INIT,
        (b"*fetch:PHOTOmetric\r", b"Luminance[cd/m^2]: 50.0\r"),
        (b"*fetch:CHROMXY\r", b"Chrom_x: 0.3125 Chrom_y: 0.3125\r"),
    ]
    with expected_exchange(Specbos, script) as specbos:
        assert specbos.measure().XYZ_cd_m2 == pytest.approx((50.0, 50.0, 60.0))
        specbos.measure()


def test_optional_identity_queries_may_fail() -> None:
    script = [
        IDN,
        (b"*para:spnum?\r", NAK),
        (b"*stat:err?\r", b"Error Code: 4\r"),
        (b"*vers?\r", None),
    ]
    with expected_exchange(Specbos, script) as specbos:
        assert specbos.identity == "JETI specbos 1211"


def test_garbage_instead_of_ack_resynchronises() -> None:
    script = [*START, (b"*init\r", b"\xfe#?"), INIT, FETCH]
    with expected_exchange(Specbos, script) as specbos:
        assert specbos.measure().XYZ_cd_m2[0] == 46.676


def test_truncated_fetch_is_retried_then_fails() -> None:
    short = (b"*fetch:XYZ\r", b"X: 46.676\rY: 51")
    with expected_exchange(Specbos, [*START, INIT, short, FETCH]) as specbos:
        assert specbos.measure().XYZ_cd_m2[2] == 38.582
    with (
        expected_exchange(Specbos, [*START, INIT, short, short]) as specbos,
        pytest.raises(GarbledReply, match="again after resynchronising"),
    ):
        specbos.measure()


def test_missing_bel_is_a_measurement_timeout() -> None:
    script = [*START, (b"*init\r", ACK)]
    with (
        expected_exchange(Specbos, script, port_name="/dev/ttyUSB0") as specbos,
        pytest.raises(InstrumentTimeout) as info,
    ):
        specbos.measure()
    assert "accepted '*init' but did not finish the measurement within 19.6 s" in str(info.value)


def test_a_dropped_init_is_sent_once_more() -> None:
    """Issue 12 item 5: neither ``<ACK>`` nor ``<BEL>`` came: one resend of ``*init``."""
    port = ScriptedPort([*START, (b"*init\r", None), INIT, FETCH])
    with Specbos(port, clock=port.clock) as specbos:
        start = port.clock.monotonic()
        assert specbos.measure().XYZ_cd_m2 == (46.676, 51.338, 38.582)
        assert port.clock.monotonic() - start == pytest.approx(2.0 + 0.1, abs=0.05)
    assert port.sent.count(b"*init\r") == 2
    port.assert_done()


def test_a_late_bel_is_drained_before_the_resend() -> None:
    """A ``<BEL>`` of the lost exchange that arrives after the timeout is swallowed, so
    it cannot end the resent ``*init`` early."""
    port = ScriptedPort([*START, (b"*init\r", None), INIT, FETCH])
    with Specbos(port, clock=port.clock) as specbos:
        port.arrive_at(port.clock.monotonic() + 2.05, ACK + BEL)
        assert specbos.measure().XYZ_cd_m2 == (46.676, 51.338, 38.582)
    port.assert_done()


def test_a_dropped_fetch_is_sent_once_more() -> None:
    script = [*START, INIT, (b"*fetch:XYZ\r", None), FETCH]
    with expected_exchange(Specbos, script) as specbos:
        assert specbos.measure().XYZ_cd_m2 == (46.676, 51.338, 38.582)


def test_missing_bel_is_not_resent() -> None:
    """``<ACK>`` came, so the command arrived: no resend (the script allows none)."""
    with (
        expected_exchange(Specbos, [*START, (b"*init\r", ACK)]) as specbos,
        pytest.raises(InstrumentTimeout, match="accepted"),
    ):
        specbos.measure()


def test_missing_ack_is_no_reply() -> None:
    script = [*START, (b"*init\r", None), (b"*init\r", None)]
    with (
        expected_exchange(Specbos, script, port_name="/dev/ttyUSB0") as specbos,
        pytest.raises(InstrumentTimeout, match=r"no reply from specbos 1211 on /dev/ttyUSB0"),
    ):
        specbos.measure()


def test_1201_waits_longer() -> None:
    script = [(b"*idn?\r", b"SB05 1201\r"), *START[1:], (b"*init\r", ACK)]
    with expected_exchange(Specbos, script) as specbos:
        with pytest.raises(InstrumentTimeout, match="29.6 s"):
            specbos.measure()
        assert specbos.model == "1201"


@pytest.mark.parametrize("idn", [b"JETI_SB1511\r", b"JETI_SDCM3 2.1\r"])
def test_unsupported_jeti_model(idn: bytes) -> None:
    port = ScriptedPort([(b"*idn?\r", idn)])
    with pytest.raises(UnsupportedInstrument, match="1211 and 1201"):
        Specbos(port, clock=port.clock)
    assert not port.is_open


def test_rejected_set_command() -> None:
    script = [*START, (b"*conf:wran 380 780 1\r", NAK), (b"*stat:err?\r", b"Error Code: 4\r")]
    with expected_exchange(Specbos, script) as specbos, pytest.raises(CommandRejected):
        specbos._set("*conf:wran 380 780 1")


def test_probe_tries_each_baud_rate() -> None:
    port = ScriptedPort([(b"*idn?\r", None), IDN])
    assert Specbos.probe(port, clock=port.clock) == "JETI specbos 1211"
    port.assert_done()
