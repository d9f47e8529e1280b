"""Every .tlog is stamped on the vehicle's clock and named ``<role>-<id>-<n>.tlog``.

Read back with pymavlink's ``mavutil`` (what mavlogdump.py and mavsummarize.py use): at a time
scale != 1 the stamps span the vehicle time flown, as the frames' own ``time_boot_ms`` do, not
the wall time it took.
"""

import time

import pytest
from pymavlink import mavutil

from mission.agent.flightlog import FlightLog
from mission.agent.tlog_link import LinkClock, agent_tlog
from tests.link.raw_station import RawStation
from vehicles.mavlink_io import new_codec
from vehicles.mavlink_profile import mavlink as M
from vehicles.tlog import TlogWriter, VehicleClock, parse_tlog_name, tlog_name

from .vehicle_process import vehicle_process


def _read(path):
    """[(stamp s, message)] of a .tlog, as mavutil reads it."""
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    out = []
    while (msg := log.recv_match()) is not None:
        out.append((msg._timestamp, msg))
    return out


def test_one_naming_scheme():
    assert tlog_name("vehicle", 2, 1) == "vehicle-2-1.tlog" and tlog_name("agent", 17, 3) == "agent-17-3.tlog"
    assert parse_tlog_name("agent-17-3.tlog") == ("agent", 17, 3) and parse_tlog_name("vehicle2-0001.tlog") is None
    with pytest.raises(ValueError):
        tlog_name("aircraft", 1, 1)


def test_numbered_logs_take_the_next_free_number(tmp_path):
    (tmp_path / "vehicle-3-1.tlog").write_bytes(b"")
    first = TlogWriter.numbered(tmp_path, "vehicle", 3)
    second = TlogWriter.numbered(tmp_path, "vehicle", 3)
    assert (first.path.name, second.path.name) == ("vehicle-3-2.tlog", "vehicle-3-3.tlog")
    first.close()
    second.close()


def test_stamps_are_epoch_plus_vehicle_time(tmp_path):
    vehicle_s = [0.0]
    writer = TlogWriter(tmp_path / "vehicle-1-1.tlog", VehicleClock(lambda: vehicle_s[0], epoch_s=1_700_000_000.0))
    codec = new_codec(1, 1)
    for t in (0.0, 60.0, 120.0):  # two simulated minutes, written within milliseconds of wall time
        vehicle_s[0] = t
        msg = M.MAVLink_attitude_message(int(t * 1000), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        writer.record(msg.pack(codec))
    writer.close()
    stamps = [s for s, _ in _read(writer.path)]
    assert stamps == pytest.approx([1_700_000_000.0, 1_700_000_060.0, 1_700_000_120.0], abs=1e-6)


def test_agent_tlog_runs_on_the_clock_the_vehicle_reports(tmp_path):
    """The agent's side: time_boot_ms sets the vehicle time, SYSTEM_TIME the epoch."""
    log = FlightLog.create(tmp_path, 4, {"id": 4})
    assert log.tlog_path.name == "agent-4-1.tlog"
    writer = agent_tlog(log.tlog_path, 4)
    clock = writer.clock
    assert isinstance(clock, LinkClock)
    codec = new_codec(4, 1)
    boot_unix = 1_600_000_000.0
    for boot_ms in range(0, 121_000, 10_000):  # 120 s of vehicle time, fed as fast as it goes
        msgs = [M.MAVLink_attitude_message(boot_ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)]
        if boot_ms % 20_000 == 0:
            msgs.append(M.MAVLink_system_time_message(int((boot_unix + boot_ms / 1000) * 1e6), boot_ms))
        for m in msgs:
            m.pack(codec)
            clock.heard(m)
        writer.write_many(msgs)
    writer.close()
    log.close()
    got = _read(log.tlog_path)
    stamps = [s for s, m in got if m.get_type() == "ATTITUDE"]
    boot = [m.time_boot_ms / 1000 for s, m in got if m.get_type() == "ATTITUDE"]
    assert stamps[-1] - stamps[0] == pytest.approx(boot[-1] - boot[0], abs=1e-3) == 120.0
    assert stamps[-1] == pytest.approx(boot_unix + 120.0, abs=1e-3)  # on the vehicle's own epoch


@pytest.mark.integration
def test_vehicle_tlog_spans_the_vehicle_time_at_time_scale_4(tmp_path):
    scale = 4.0
    logs = tmp_path / "tlogs"
    with vehicle_process("--time-scale", f"{scale:g}", "--tlog-dir", str(logs)) as (proc, port, line):
        s = RawStation(port)
        s.hello()
        first = s.wait_for(lambda m: m.get_type() == "ATTITUDE").time_boot_ms
        wall0 = time.monotonic()
        # Until the vehicle has flown 12 s of its own time (3 s of wall at 4x).
        s.wait_for(lambda m: m.get_type() == "ATTITUDE" and m.time_boot_ms >= first + 12_000, timeout_s=30.0)
        wall = time.monotonic() - wall0
        s.close()
    (path,) = logs.iterdir()
    assert path.name == "vehicle-2-1.tlog"
    att = [(stamp, m.time_boot_ms / 1000) for stamp, m in _read(path) if m.get_type() == "ATTITUDE"]
    assert len(att) > 10
    span_stamps = att[-1][0] - att[0][0]
    span_vehicle = att[-1][1] - att[0][1]
    assert span_vehicle >= 12.0 and span_vehicle > 2.0 * wall  # it did fly faster than the wall
    assert span_stamps == pytest.approx(span_vehicle, abs=0.05)  # stamped on the vehicle's clock
    # and every stamp is the vehicle's SYSTEM_TIME clock: epoch + time_boot_ms
    offsets = [stamp - boot for stamp, boot in att]
    assert max(offsets) - min(offsets) < 0.05
