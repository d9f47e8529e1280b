"""Flight logs that survive and what a report says about them (no processes)."""

from __future__ import annotations

import math
import os
from types import SimpleNamespace

import numpy as np
import pytest

from mission.agent.flightlog import FlightLog, flight_logs, latest_log, open_agent_tlog, read_log
from mission.bus import BusStats
from mission.report.logs import AircraftLogs, completeness, gather
from mission.report.separation import min_separation

RATE = 20.0


def _log(tmp_path, aircraft_id=2, swarm="s", **header) -> FlightLog:
    return FlightLog.create(tmp_path, aircraft_id, {"id": aircraft_id, "swarm": swarm, "rate_hz": RATE, **header})


def _ticks(log: FlightLog, ks, skipped=None):
    for k in ks:
        log.tick({"t": k / RATE, "x": 0.0, "y": 0.0, "skipped": (skipped or {}).get(k, 0)})


def test_each_start_gets_a_new_file_and_never_overwrites(tmp_path):
    first = _log(tmp_path)
    _ticks(first, range(3))
    first.close()
    before = first.path.read_bytes()
    (tmp_path / "agent-2-2.tlog").write_bytes(b"someone else's")  # a taken number is skipped
    second = _log(tmp_path)
    second.close()
    assert [p.name for p in flight_logs(tmp_path, 2)] == ["agent-2-1.jsonl", "agent-2-3.jsonl"]
    assert second.tlog_path.name == "agent-2-3.tlog" and latest_log(tmp_path, 2) == second.path
    assert first.path.read_bytes() == before
    assert read_log(second.path).header["start"] == 3
    with pytest.raises(FileExistsError):
        FlightLog(first.path, {})  # exclusive create, even when asked by name
    with pytest.raises(FileExistsError):
        open_agent_tlog(tmp_path / "agent-2-2.tlog")


def test_lines_are_written_through_and_synced(tmp_path, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    log = _log(tmp_path)
    _ticks(log, range(5))
    # Unbuffered: another reader sees every line at once, before any close.
    assert [r["n"] for r in read_log(log.path).ticks] == [1, 2, 3, 4, 5]
    log.close()
    assert len(synced) >= 2  # at open and at close (and once a second in between)


def test_bus_counters_are_logged_when_they_change_at_most_once_a_second(tmp_path):
    log = _log(tmp_path)
    stats = lambda n, d: BusStats(n, n, 0, d, 0)  # noqa: E731
    for k in range(40):  # 2 s at 20 Hz
        log.bus(k / RATE, stats(k, {"spoofed": k // 10}))
    log.close()
    records = read_log(log.path).bus
    assert 2 <= len(records) <= 3 and records[0]["bus"]["received"] == 0


def test_a_torn_last_line_and_lost_lines_are_reported(tmp_path):
    log = _log(tmp_path)
    _ticks(log, range(10))
    log.close()
    lines = log.path.read_bytes().split(b"\n")
    del lines[4:6]  # two tick lines lost
    log.path.write_bytes(b"\n".join(lines)[:-12])  # and the last one torn
    f = read_log(log.path)
    assert f.torn == 1 and f.torn_last and f.line_gaps == [(4, 5)]
    done = completeness(AircraftLogs(2, [f]), 0.0, 9 / RATE)
    assert not done.complete and done.ticks_missing == 2  # (the torn last tick is within the end tolerance)
    text = " | ".join(done.issues)
    assert "torn" in text and "tick lines 4-5 missing" in text


def test_skipped_ticks_are_not_missing_but_a_killed_agent_is(tmp_path):
    log = _log(tmp_path)
    _ticks(log, [0, 1, 2, 5, 6], skipped={5: 2})  # the agent says it skipped 3 and 4
    log.close()
    f = read_log(log.path)
    assert completeness(AircraftLogs(2, [f]), 0.0, 6 / RATE).ticks_missing == 0
    done = completeness(AircraftLogs(2, [f]), 0.0, 10 / RATE)  # the run went on to tick 10
    assert done.ticks_missing == 4 and any("not logged" in i for i in done.issues)


def test_a_restart_gap_is_said_and_both_starts_are_used(tmp_path):
    a = _log(tmp_path)
    _ticks(a, range(0, 20))
    a.close()  # (killed: no stop record)
    b = _log(tmp_path)
    _ticks(b, range(30, 60))
    b.event(60 / RATE, "stopped")
    b.close()
    _, per = gather([tmp_path])
    done = completeness(per[2], 0.0, 59 / RATE)
    assert done.ticks_missing == 10
    assert any("agent-2-1.jsonl: ends at t 0.95 s without a stop record" in i for i in done.issues)
    assert len(per[2].ticks) == 50


def test_gather_keeps_runs_apart_and_counts_a_copied_file_once(tmp_path):
    (tmp_path / "h1").mkdir()
    (tmp_path / "h2").mkdir()
    one = _log(tmp_path / "h1", 1, swarm="run-a")
    _ticks(one, range(3))
    one.close()
    (tmp_path / "h2" / one.path.name).write_bytes(one.path.read_bytes())
    other = _log(tmp_path / "h2", 2, swarm="run-b")
    other.close()
    with pytest.raises(Exception, match="several runs"):
        gather([tmp_path / "h1", tmp_path / "h2"])
    swarm, per = gather([tmp_path / "h1", tmp_path / "h2"], swarm="run-a")
    assert swarm == "run-a" and set(per) == {1} and len(per[1].files) == 1


def test_min_separation_of_two_crossing_aircraft():
    t = np.linspace(0.0, 10.0, 201)
    a = np.column_stack([10.0 * t - 50.0, np.zeros_like(t), np.full_like(t, 100.0)])
    b = np.column_stack([np.zeros_like(t), 10.0 * t - 52.0, np.full_like(t, 103.0)])
    dist, pair, at = min_separation([4, 7], [t, t + 0.0], [a, b], step=0.01, max_gap=1.0)
    # |(10s - 50, 52 - 10s, -3)| is least at s = 5.1: sqrt(2 * 1^2 + 9)
    assert pair == (4, 7) and dist == pytest.approx(math.sqrt(11.0), abs=1e-3) and at == pytest.approx(5.1, abs=0.01)


def test_min_separation_does_not_invent_positions_across_a_gap():
    t = np.array([0.0, 1.0, 9.0, 10.0])
    a = np.column_stack([[0.0, 10.0, 90.0, 100.0], [0.0] * 4, [0.0] * 4])
    tb = np.linspace(0.0, 10.0, 11)
    b = np.column_stack([10.0 * tb, np.full_like(tb, 30.0), np.zeros_like(tb)])
    b[5, 1] = 0.5  # b dips close to where a would be at t = 5, but a has no samples then
    dist, _, _ = min_separation([1, 2], [t, tb], [a, b], step=0.1, max_gap=2.0)
    assert dist == pytest.approx(30.0, abs=1e-6)


def test_scenario_free_summary_fields_on_empty_input():
    assert completeness(None, None, None).issues == ["no flight log"]
    assert min_separation([1], [np.zeros(3)], [np.zeros((3, 3))], 0.1, 1.0) is None
    assert SimpleNamespace  # (types imported for readability of fixtures above)


def test_logs_are_fsynced_by_the_background_thread_never_in_the_tick(tmp_path, monkeypatch):
    # An fsync on this machine's disk takes up to tens of ms: inline it would cost 20 Hz ticks.
    import threading
    import time

    from mission.agent import flightlog

    syncs = []
    real_fsync = os.fsync
    monkeypatch.setattr(flightlog, "_SYNC", flightlog._PeriodicSync(0.02))
    fds = set()  # only our two files' fsyncs are recorded (logs other tests left open are synced too)
    monkeypatch.setattr(
        flightlog.os,
        "fsync",
        lambda fd: (fd in fds and syncs.append((fd, threading.current_thread().name)), real_fsync(fd)),
    )
    log, tlog = _log(tmp_path), open_agent_tlog(tmp_path / "x.tlog")
    fds |= {log._fh.fileno(), tlog.file.fileno()}
    syncs.clear()  # the header's sync at create is the caller's
    deadline = time.monotonic() + 10.0
    k = 0
    while {fd for fd, who in syncs if who == "log-fsync"} != fds and time.monotonic() < deadline:
        _ticks(log, [k])
        tlog.write(SimpleNamespace(get_msgbuf=lambda: b"\xfd\x00"))
        k += 1
        time.sleep(0.005)
    assert {fd for fd, who in syncs if who == "log-fsync"} == fds, syncs
    assert all(who == "log-fsync" for _, who in syncs)  # none from the writing thread
    log.close()
    tlog.close()  # close syncs once more, on the caller's thread, and the files leave the thread
    assert [who for _, who in syncs[-2:]] == [threading.current_thread().name] * 2
    assert not flightlog._SYNC._files and not flightlog._SYNC._failed
    fds.clear()


def test_a_failing_fsync_is_reported_as_it_happens_and_at_close_and_logging_goes_on(tmp_path, monkeypatch, caplog):
    import errno
    import time

    from mission.agent import flightlog

    monkeypatch.setattr(flightlog, "_SYNC", flightlog._PeriodicSync(0.02))
    log = _log(tmp_path)  # its header synced before the disk "fails"

    def failing(fd):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(flightlog.os, "fsync", failing)
    deadline = time.monotonic() + 10.0
    while not any(str(log.path) in r.message for r in caplog.records) and time.monotonic() < deadline:
        _ticks(log, [1])
        time.sleep(0.01)

    # (only this log's lines: logs other tests left open are synced by the module's own thread)
    def ours(text):
        return [r for r in caplog.records if text in r.message and str(log.path) in r.message]

    warned = ours("fsync failed")
    assert len(warned) == 1 and warned[0].levelname == "WARNING"
    _ticks(log, [2, 3])  # the flight goes on and so does the log
    time.sleep(0.1)
    assert len(ours("fsync failed")) == 1  # once per file
    monkeypatch.setattr(flightlog.os, "fsync", lambda fd: None)  # the close's own fsync sees nothing
    log.close()
    closing = ours("its end may not be on the disk")
    assert len(closing) == 1 and closing[0].levelname == "ERROR"
    assert [t["skipped"] for t in read_log(log.path).ticks][-2:] == [0, 0]


def test_a_datagram_of_frames_goes_into_the_tlog_in_one_write_and_reads_back_with_pymavlink(tmp_path):
    from pymavlink import mavutil

    from vehicles.mavlink_io import new_codec
    from vehicles.mavlink_profile import mavlink as M

    codec = new_codec(7, 1, key=b"k" * 32)
    msgs = [
        M.MAVLink_attitude_message(1000, 0.1, 0.0, 1.5, 0.0, 0.0, 0.05),
        M.MAVLink_global_position_int_message(1000, 473977420, 85455940, 588000, 100000, 300, 0, 0, 9000),
        M.MAVLink_vfr_hud_message(30.0, 30.0, 90, 50, 100.0, 0.0),
    ]
    for m in msgs:
        m.pack(codec)  # what a received message holds: its signed frame (get_msgbuf)
    tlog = open_agent_tlog(tmp_path / "x.tlog")
    writes = []
    real = tlog._file
    tlog._file = SimpleNamespace(write=lambda b: (writes.append(len(b)), real.write(b))[1], fileno=real.fileno)
    tlog.write_many(msgs)
    tlog.write_many([SimpleNamespace(get_msgbuf=lambda: b"")])  # nothing to record: no write at all
    tlog._file = real
    tlog.close()
    assert len(writes) == 1 and tlog.frames == 3
    log = mavutil.mavlink_connection(str(tmp_path / "x.tlog"))
    got = [log.recv_match(blocking=False) for _ in range(4)]
    assert [m.get_type() for m in got[:3]] == ["ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD"] and got[3] is None
    assert got[1].lat == 473977420 and got[0].yaw == pytest.approx(1.5)
