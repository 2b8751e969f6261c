"""Colorimetry Research driver against literal byte exchanges from the manual."""

from __future__ import annotations

import pytest

from drivers.base import Colorimeter, InstrumentTimeout
from drivers.colorimeters.cr.cr import CR
from drivers.colorimeters.errors import (
    CommandRejected,
    GarbledReply,
    SyncError,
    TooDarkError,
    UnsupportedInstrument,
)
from drivers.testing import ScriptedPort, expected_exchange

START = [
    (b"RC ID\n", b"OK:0:RC ID:A00102\r\n"),
    (b"RC Model\n", b"OK:0:RC Model:CR-100\r\n"),
    (b"RC Firmware\n", b"OK:0:RC Firmware:1.04\r\n"),
]
MEASURE = [
    (b"M\n", b"OK:0:M:No errors\r\n"),
    (b"RM XYZ\n", b"OK:0:RM XYZ:1.737e+00,1.685e+00,1.830e+00\r\n"),
    (b"RM Exposure\n", b"OK:0:RM Exposure:111.622 msec\r\n"),
]


def test_session_and_measurement_from_the_manual() -> None:
    with expected_exchange(CR, [*START, *MEASURE]) as cr:
        assert isinstance(cr, Colorimeter)
        assert cr.identity == "Colorimetry Research CR-100 S/N A00102 firmware 1.04"
        reading = cr.measure()
    assert reading.XYZ_cd_m2 == (1.737, 1.685, 1.830)
    assert reading.integration_time_s == pytest.approx(0.111622)
    assert reading.instrument == cr.identity
    assert reading.warnings == ()
    assert not cr.is_open


@pytest.mark.parametrize("ending", [b"\r", b"\n", b"\r\n", b"\n\r"])
def test_any_line_ending(ending: bytes) -> None:
    script = [(sent, reply.replace(b"\r\n", ending)) for sent, reply in [*START, *MEASURE]]
    with expected_exchange(CR, script) as cr:
        assert cr.measure().XYZ_cd_m2 == (1.737, 1.685, 1.830)


def test_echo_and_prompt_are_skipped() -> None:
    script = [(b"RC ID\n", b"RC ID\r\n> OK:0:RC ID:A00102\r\n"), *START[1:]]
    with expected_exchange(CR, script) as cr:
        assert cr.serial_number == "A00102"


def test_too_dark_error_from_the_manual() -> None:
    script = [*START, (b"M\n", b"ER:-305:M:Light intensity too low or unmeasurable\r\n")]
    with expected_exchange(CR, script) as cr, pytest.raises(TooDarkError) as info:
        cr.measure()
    assert "too dark to measure" in str(info.value)
    assert "Light intensity too low or unmeasurable" in str(info.value)
    assert info.value.code == -305


def test_too_low_for_range() -> None:
    script = [*START, (b"M\n", b"ER:-304:M:Light too low for range\r\n")]
    with expected_exchange(CR, script) as cr, pytest.raises(TooDarkError) as info:
        cr.measure()
    assert str(info.value).startswith(
        "too dark for range: enlarge the patch or lower the ambient light"
    )


def test_sync_warning_is_kept() -> None:
    script = [*START, (b"M\n", b"OK:101:M:Sync warning\r\n"), *MEASURE[1:]]
    with expected_exchange(CR, script) as cr:
        assert cr.measure().warnings == ("instrument warning 101: sync warning",)


def test_old_firmware_without_rm_exposure() -> None:
    script = [
        *START,
        *MEASURE[:2],
        (b"RM Exposure\n", b"ER:-500:RM Exposure:Invalid command\r\n"),
        *MEASURE[:2],  # not asked again
    ]
    with expected_exchange(CR, script) as cr:
        first = cr.measure()
        cr.measure()
    assert first.integration_time_s >= 0.0


def test_wrong_echo_resynchronises_once() -> None:
    script = [
        *START,
        (b"M\n", b"OK:0:M:No errors\r\n"),
        (b"RM XYZ\n", b"OK:0:RM xy:0.3308,0.3208\r\n"),
        MEASURE[1],
        MEASURE[2],
    ]
    with expected_exchange(CR, script) as cr:
        assert cr.measure().XYZ_cd_m2 == (1.737, 1.685, 1.830)


def test_garbage_twice_is_a_clear_error() -> None:
    script = [*START, (b"M\n", b"\xfe\xff\r\n"), (b"M\n", b"#?\x00\r\n")]
    with (
        expected_exchange(CR, script, port_name="/dev/ttyACM0") as cr,
        pytest.raises(GarbledReply, match="again after resynchronising"),
    ):
        cr.measure()


def test_malformed_xyz_value_is_retried() -> None:
    script = [*START, MEASURE[0], (b"RM XYZ\n", b"OK:0:RM XYZ:1.7e+00,1.6\r\n"), *MEASURE[1:]]
    with expected_exchange(CR, script) as cr:
        assert cr.measure().XYZ_cd_m2 == (1.737, 1.685, 1.830)


def test_a_dropped_reply_to_m_is_asked_for_once_more() -> None:
    """Issue 12 item 5: a lost ``M`` reply costs its timeout and one resend."""
    port = ScriptedPort([*START, (b"M\n", None), *MEASURE])
    with CR(port, clock=port.clock) as cr:
        start = port.clock.monotonic()
        assert cr.measure().XYZ_cd_m2 == (1.737, 1.685, 1.830)
        assert port.clock.monotonic() - start == pytest.approx(10.5 + 0.1, abs=0.05)
    assert port.sent.count(b"M\n") == 2
    port.assert_done()


def test_a_dropped_reply_to_rm_xyz_is_asked_for_once_more() -> None:
    script = [*START, MEASURE[0], (b"RM XYZ\n", None), *MEASURE[1:]]
    with expected_exchange(CR, script) as cr:
        assert cr.measure().XYZ_cd_m2 == (1.737, 1.685, 1.830)


def test_a_late_line_is_drained_before_the_resend() -> None:
    port = ScriptedPort([*START, (b"M\n", None), *MEASURE])
    with CR(port, clock=port.clock) as cr:
        port.arrive_at(port.clock.monotonic() + 10.55, b"OK:0:M:No errors\r\n")
        assert cr.measure().XYZ_cd_m2 == (1.737, 1.685, 1.830)
    port.assert_done()


def test_no_reply_to_m_or_its_resend() -> None:
    port = ScriptedPort([*START, (b"M\n", None), (b"M\n", None)], name="/dev/ttyACM0")
    with CR(port, clock=port.clock) as cr, pytest.raises(InstrumentTimeout) as info:
        cr.measure()
    assert str(info.value).startswith("no reply from CR-100 on /dev/ttyACM0 within 10.5 s to 'M'")
    port.assert_done()


def test_no_reply_message() -> None:
    port = ScriptedPort([(b"RC ID\n", None), (b"RC ID\n", None)], name="/dev/ttyACM0")
    with pytest.raises(InstrumentTimeout) as info:
        CR(port, clock=port.clock)
    assert str(info.value).startswith(
        "no reply from CR meter on /dev/ttyACM0 within 1.0 s to 'RC ID'"
    )
    assert not port.is_open


def test_measurement_timeout_is_the_model_s() -> None:
    port = ScriptedPort([*START, (b"M\n", None), (b"M\n", None)])
    with (
        CR(port, clock=port.clock) as cr,
        pytest.raises(InstrumentTimeout, match=r"within 10.5 s to 'M'"),
    ):
        cr.measure()
    spectro = [
        START[0],
        (b"RC Model\n", b"OK:0:RC Model:CR-250\r\n"),
        START[2],
        (b"M\n", None),
        (b"M\n", None),
    ]
    port = ScriptedPort(spectro)
    with CR(port, clock=port.clock) as cr, pytest.raises(InstrumentTimeout, match="21.0 s"):
        cr.measure()


def test_exposure_and_range_modes() -> None:
    script = [
        *START,
        (b"SM ExposureMode 1\n", b"OK:0:SM ExposureMode:No errors\r\n"),
        (b"SM Exposure 250\n", b"OK:0:SM Exposure:No errors\r\n"),
        (b"SM ExposureX 2\n", b"OK:0:SM ExposureX:No errors\r\n"),
        (b"SM RangeMode 1\n", b"OK:0:SM RangeMode:No errors\r\n"),
        (b"SM Range C\n", b"OK:0:SM Range:No errors\r\n"),
    ]
    with expected_exchange(CR, script, exposure_ms=250, exposure_multiplier=2, range_id="C"):
        pass


def test_auto_modes() -> None:
    script = [
        *START,
        (b"SM ExposureMode 0\n", b"OK:0:SM ExposureMode:No errors\r\n"),
        (b"SM MaxAutoExposure 1000\n", b"OK:0:Accessory:No errors\r\n"),
        (b"SM RangeMode 0\n", b"OK:0:SM RangeMode:No errors\r\n"),
    ]
    with expected_exchange(
        CR, script, exposure_ms="auto", max_auto_exposure_ms=1000, range_id="auto"
    ):
        pass


def test_rejected_setting_closes_the_port() -> None:
    port = ScriptedPort(
        [*START, (b"SM MaxAutoExposure 900\n", b"ER:-500:SM MaxAutoExposure:Invalid\r\n")]
    )
    with pytest.raises(CommandRejected, match="firmware too old"):
        CR(port, clock=port.clock, max_auto_exposure_ms=900)
    assert not port.is_open


def test_sync_error() -> None:
    script = [*START, (b"M\n", b"ER:-302:M:Cannot sync\r\n")]
    with expected_exchange(CR, script) as cr, pytest.raises(SyncError):
        cr.measure()


def test_not_a_cr_meter() -> None:
    port = ScriptedPort([START[0], (b"RC Model\n", b"OK:0:RC Model:PR-655\r\n")])
    with pytest.raises(UnsupportedInstrument):
        CR(port, clock=port.clock)


def test_probe() -> None:
    port = ScriptedPort([(b"RC Model\n", b"OK:0:RC Model:CR-250\r\n")])
    assert CR.probe(port, clock=port.clock) == "Colorimetry Research CR-250"
    other = ScriptedPort([(b"RC Model\n", b"P0K-10")])
    assert CR.probe(other, clock=other.clock) is None
