"""Serial URL forms, opening errors (one clear line each) and the link budget."""

import os
import subprocess
import sys

import pytest

from mission.link import MavlinkVehicleLink
from tests.conftest import CONFIG, ROOT
from tests.link.conftest import ORIGIN
from vehicles.mavlink_io import Channel, LinkUrl, LinkUrlError, new_codec, parse_url
from vehicles.mavlink_profile import DEFAULT_STREAM_HZ
from vehicles.mavlink_profile import mavlink as M
from vehicles.transport.budget import (
    ESSENTIAL,
    HEADROOM,
    agent_stream_rates,
    budget,
    capacity_bytes_per_s,
    frame_bytes,
    plan_streams,
)
from vehicles.transport.serial_port import SerialChannel, SerialUrl


@pytest.mark.parametrize(
    "url, device, baud",
    [
        ("serial:/dev/ttyUSB0:57600", "/dev/ttyUSB0", 57600),
        ("/dev/ttyAMA0,921600", "/dev/ttyAMA0", 921600),
        # /dev/serial/by-path names contain ':'; the baud is what follows the last one
        ("serial:/dev/serial/by-path/pci-0000:00:14.0-usb-0:1:1.0-port0:115200", None, 115200),
        ("./ttyS1,57600", "./ttyS1", 57600),
        ("/dev/ttyAMA0", "/dev/ttyAMA0", 115200),  # pymavlink's default baud
    ],
)
def test_both_serial_forms_parse(url, device, baud):
    parsed = parse_url(url)
    assert isinstance(parsed, SerialUrl)
    assert parsed.baud == baud
    if device:
        assert parsed.device == device
    assert parse_url(str(parsed)) == parsed  # round trip through the canonical form


def test_socket_urls_are_not_taken_for_serial():
    assert parse_url("udpout:127.0.0.1:14550") == LinkUrl("udpout", "127.0.0.1", 14550)
    assert parse_url("tcp:localhost:5760").kind == "tcp"


@pytest.mark.parametrize(
    "url, says",
    [
        ("serial:/dev/ttyUSB0:57601", "not a standard baud rate"),
        ("/dev/ttyUSB0,fast", "is not a number"),
        ("serial:/dev/ttyUSB0", "must look like serial:DEVICE:BAUD"),
        ("serial::57600", "must look like serial:DEVICE:BAUD"),
    ],
)
def test_bad_serial_urls_are_one_clear_error(url, says):
    with pytest.raises(LinkUrlError, match=says):
        parse_url(url)


def test_missing_device_is_refused_with_its_name():
    with pytest.raises(LinkUrlError, match=r"cannot open serial device /dev/ttyNOPE9 at 57600 baud: no such device"):
        Channel("/dev/ttyNOPE9,57600", new_codec(255, 190))


def test_a_file_that_is_not_a_tty_is_refused(tmp_path):
    plain = tmp_path / "not-a-tty"
    plain.write_bytes(b"")
    with pytest.raises(LinkUrlError, match="not a serial port"):
        Channel(f"serial:{plain}:57600", new_codec(255, 190))


def test_a_device_in_use_is_refused():
    master, slave = os.openpty()
    try:
        first = Channel(f"{os.ttyname(slave)},57600", new_codec(255, 190))
        assert isinstance(first, SerialChannel)
        with pytest.raises(LinkUrlError, match="in use by another program that locked it"):
            Channel(f"{os.ttyname(slave)},57600", new_codec(255, 190))
        first.close()
    finally:
        os.close(master)
        os.close(slave)


def test_agent_link_refuses_a_missing_device_before_anything_else():
    link = MavlinkVehicleLink("/dev/ttyNOPE9,57600", 3, ORIGIN)
    with pytest.raises(LinkUrlError, match="no such device"):
        link.open()


@pytest.mark.integration
@pytest.mark.parametrize(
    "url, says",
    [
        ("/dev/ttyNOPE9,57600", "cannot open serial device /dev/ttyNOPE9 at 57600 baud: no such device"),
        ("serial:/dev/ttyNOPE9:12345", "12345 is not a standard baud rate"),
    ],
)
def test_mission_vehicle_says_one_line_for_a_bad_serial_device(url, says):
    proc = subprocess.run(
        [sys.executable, "-m", "mission.cli.vehicle", "--scenario", str(CONFIG / "case1.toml"), "--id", "2"]
        + ["--mavlink", url],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0], proc.stderr


# --- budget -------------------------------------------------------------------------------
def test_frame_sizes_are_mavlink2_upper_bounds():
    assert frame_bytes(M.MAVLINK_MSG_ID_HEARTBEAT, signed=False) == 10 + 9 + 2
    assert frame_bytes(M.MAVLINK_MSG_ID_HEARTBEAT, signed=True) == 10 + 9 + 2 + 13
    codec = new_codec(1, 1)
    packed = M.MAVLink_attitude_message(1, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).pack(codec)
    assert len(packed) <= frame_bytes(M.MAVLINK_MSG_ID_ATTITUDE, signed=False)


def test_the_agents_streams_fit_a_57600_radio_and_a_narrower_link_slows_the_optional_ones():
    sys_status_1hz = {M.MAVLINK_MSG_ID_SYS_STATUS: 1.0}  # as `mission start` asks
    rates, b = agent_stream_rates("/dev/ttyUSB0,57600", 20.0, signed=True, fixed=sys_status_1hz)
    assert all(rates[m] == 20.0 for m in ESSENTIAL)  # the control loop's inputs keep the control rate
    assert b.downlink_Bps <= HEADROOM * capacity_bytes_per_s(57600)
    assert b.uplink_Bps <= HEADROOM * capacity_bytes_per_s(57600)
    # 38 400 baud: the same streams would take more than the planned share: the optional ones slow
    narrow, nb = agent_stream_rates("/dev/ttyUSB0,38400", 20.0, signed=True, fixed=sys_status_1hz)
    assert budget(rates, 20.0, 38400).downlink_Bps > HEADROOM * capacity_bytes_per_s(38400)
    assert all(narrow[m] == 20.0 for m in ESSENTIAL) and narrow[M.MAVLINK_MSG_ID_SYS_STATUS] == 1.0
    assert narrow[M.MAVLINK_MSG_ID_VFR_HUD] < DEFAULT_STREAM_HZ[M.MAVLINK_MSG_ID_VFR_HUD]
    # the 20 Hz inputs alone take more than half of 38 400 baud; slowed, the rest still fits the line
    assert nb.downlink_Bps < budget(rates, 20.0, 38400).downlink_Bps and nb.worst_share < 1.0
    # without SYS_STATUS at 1 Hz, 57 600 baud already needs the optional streams slowed
    full = plan_streams(20.0, 57600)
    assert full[M.MAVLINK_MSG_ID_VFR_HUD] < DEFAULT_STREAM_HZ[M.MAVLINK_MSG_ID_VFR_HUD]


def test_socket_links_get_only_the_control_inputs_and_no_budget():
    rates, b = agent_stream_rates(
        "udpout:127.0.0.1:14551", 20.0, signed=False, fixed={M.MAVLINK_MSG_ID_SYS_STATUS: 1.0}
    )
    assert rates == {**{m: 20.0 for m in ESSENTIAL}, M.MAVLINK_MSG_ID_SYS_STATUS: 1.0} and b is None


def test_a_wide_link_keeps_every_stream_and_a_too_narrow_one_says_so():
    assert plan_streams(20.0, 921600) == {m: (20.0 if m in ESSENTIAL else hz) for m, hz in DEFAULT_STREAM_HZ.items()}
    assert plan_streams(20.0, None) == plan_streams(20.0, 921600)
    narrow = budget(plan_streams(20.0, 9600), 20.0, 9600)
    assert narrow.worst_share > 1.0  # 20 Hz control does not fit 9600 baud whatever is slowed
    assert "% of the busier direction" in narrow.describe()


def test_the_wind_estimate_is_planned_and_a_signed_57600_link_still_carries_everything():
    """WIND (168) streams by default (SRn_EXTRA3, 1 Hz): it is in the agent's plan and the
    signed 57 600 baud mix still fits half the line without slowing anything."""
    fixed = {M.MAVLINK_MSG_ID_SYS_STATUS: 1.0}
    rates = plan_streams(20.0, 57600, True, fixed)
    assert rates[M.MAVLINK_MSG_ID_WIND] == DEFAULT_STREAM_HZ[M.MAVLINK_MSG_ID_WIND] == 1.0
    assert rates == {**{m: (20.0 if m in ESSENTIAL else hz) for m, hz in DEFAULT_STREAM_HZ.items()}, **fixed}
    assert budget(rates, 20.0, 57600).downlink_Bps <= HEADROOM * capacity_bytes_per_s(57600)
    assert plan_streams(20.0, 38400, True, fixed)[M.MAVLINK_MSG_ID_WIND] == 0.5  # slowed, never off
