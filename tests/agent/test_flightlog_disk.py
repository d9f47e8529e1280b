"""Logging never takes an aircraft down (docs/guides/safety.md#logs-and-a-full-disk): a full or
failing disk drops log records (counted, said once, retried after a bounded pause), short writes
are finished, and the log says afterwards what it lost.

The fast tier injects the errors through a file object; the integration test fills a real tmpfs
and flies an AgentRunner on it with the real FlightLog."""

from __future__ import annotations

import errno
import logging
import os
import subprocess
import threading

import pytest

from mission.agent.flightlog import FlightLog, check_free_space, read_log
from mission.agent.runner import AgentRunner
from tests.agent.test_runner import SPEED, FakeBus, _leader_core, _scripted_link, _state
from vehicles.logwrite import RETRY_MAX_S
from vehicles.tlog import TlogWriter


class FlakyFile:
    """A real unbuffered file whose writes can be made to fail (``error``), to cut records
    (``cut_after``: that many bytes of the next write, then ``error``) or to be short (``short``)."""

    def __init__(self, path):
        self.real = open(path, "xb", buffering=0)
        self.error: int | None = None
        self.cut_after: int | None = None
        self.short: int | None = None
        self.attempts = 0

    def write(self, data):
        self.attempts += 1
        if self.cut_after is not None:
            n, self.cut_after = self.cut_after, None
            self.real.write(bytes(data[:n]))
            self.error = self.error or errno.ENOSPC
            return n
        if self.error is not None:
            raise OSError(self.error, os.strerror(self.error))
        return self.real.write(bytes(data[: self.short] if self.short else data))

    def flush(self):
        pass

    def fileno(self):
        return self.real.fileno()

    def close(self):
        self.real.close()


class Clock:
    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


@pytest.fixture
def flaky(tmp_path, monkeypatch):
    """A FlightLog on a FlakyFile, its writer on a hand-driven clock."""
    files = []

    def exclusive(path):
        files.append(FlakyFile(path))
        return files[-1]

    monkeypatch.setattr("mission.agent.flightlog._exclusive", exclusive)
    log = FlightLog(tmp_path / "agent-1-1.jsonl", {"id": 1})
    clock = Clock()
    log._out.clock = clock
    return log, files[0], clock


def _tick(log, k):
    log.tick({"t": k * 0.05, "x": float(k)})


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EIO])
def test_a_failing_disk_drops_lines_says_so_once_and_recovers(flaky, caplog, code):
    log, fh, clock = flaky
    with caplog.at_level(logging.WARNING):
        for k in range(1, 11):
            _tick(log, k)
        fh.error = code  # the disk fills (or fails) mid-flight
        for k in range(11, 211):
            _tick(log, k)
            clock.now += 0.05
        said = [r for r in caplog.records if "write failed" in r.getMessage()]
        assert len(said) == 1 and os.strerror(code) in said[0].getMessage()
        assert log.dropped == 200
        # Retried, but with a pause that doubles: 10 s of ticks is a handful of attempts, not 200.
        assert 2 <= fh.attempts - 11 <= 6, fh.attempts
        fh.error = None  # space again
        clock.now += RETRY_MAX_S
        for k in range(211, 221):
            _tick(log, k)
    log.close()
    back = read_log(log.path)
    assert back.torn == 0
    assert [r["n"] for r in back.ticks] == list(range(1, 11)) + list(range(211, 221))
    assert back.line_gaps == [(11, 210)]
    dropped = [e for e in back.events if e["event"] == "log lines dropped"]
    assert len(dropped) == 1 and dropped[0]["dropped"] == 200 and dropped[0]["why"] == os.strerror(code)
    assert back.trailer == {"lines": 23, "ticks": 220, "dropped": 200, "why": os.strerror(code)}


def test_short_writes_are_finished(flaky):
    log, fh, _ = flaky
    fh.short = 7  # the kernel takes 7 bytes a call
    for k in range(1, 51):
        _tick(log, k)
    log.event(2.5, "a long event text " * 20)
    log.close()
    back = read_log(log.path)
    assert back.torn == 0 and len(back.ticks) == 50 and back.events[-1]["event"].startswith("a long")
    assert back.trailer["dropped"] == 0


def test_a_line_cut_by_the_disk_tears_only_itself(flaky):
    log, fh, clock = flaky
    _tick(log, 1)
    fh.cut_after = 10  # half a line reaches the file, then the disk is full
    _tick(log, 2)
    fh.error = None
    clock.now += RETRY_MAX_S
    _tick(log, 3)
    log.close()
    back = read_log(log.path)
    assert back.torn == 1 and [r["n"] for r in back.ticks] == [1, 3]
    assert back.trailer["dropped"] == 1


def test_a_full_disk_at_close_never_raises(flaky):
    log, fh, _ = flaky
    _tick(log, 1)
    fh.error = errno.ENOSPC
    log.close()  # the trailer cannot be written: the log ends without one, which says "incomplete"
    assert read_log(log.path).trailer is None


def test_tlog_writer_drops_frames_on_a_full_disk(tmp_path, monkeypatch):
    w = TlogWriter(tmp_path / "agent-1-1.tlog", buffered=False)
    flaky = FlakyFile(tmp_path / "shadow")
    w._out.fh = flaky
    w.record(b"\xfd" + bytes(20))
    flaky.error = errno.ENOSPC
    for _ in range(50):
        w.record(b"\xfd" + bytes(20))  # never raises on the link's threads
    assert (w.frames, w.frames_dropped) == (1, 50)
    w.close()


def test_free_space_check_names_the_directory_and_the_minimum(tmp_path):
    assert check_free_space(tmp_path / "not" / "yet") is None  # checked on the folder it will be in
    why = check_free_space(tmp_path, minimum=1 << 62)
    assert why is not None and str(tmp_path) in why and "MiB free" in why


# --- a real full disk ---------------------------------------------------------------------------


@pytest.fixture
def full_tmpfs(tmp_path):
    """A 2 MiB tmpfs, mounted for the test (root) and filled to the last block; unmounted after."""
    mnt = tmp_path / "full"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _fill(folder):
    with open(folder / "filler", "wb", buffering=0) as f:
        block = bytes(64 * 1024)
        while True:
            try:
                f.write(block)
            except OSError as exc:
                assert exc.errno == errno.ENOSPC
                break
        while True:  # the last partial block
            try:
                f.write(b"x")
            except OSError:
                break


@pytest.mark.integration
def test_an_agent_on_a_full_disk_keeps_flying(full_tmpfs):
    log = FlightLog(full_tmpfs / "agent-1-1.jsonl", {"id": 1})  # opened while there was room
    _fill(full_tmpfs)
    samples = [_state(k * 0.05, x=0.5 * k) for k in range(200)]
    stop = threading.Event()
    link = _scripted_link(samples, stop)
    bus = FakeBus()
    runner = AgentRunner(_leader_core(), link, bus, log, SPEED)
    stats = runner.run(stop, max_wall_s=60.0)
    assert stats.ticks == 200 and link.send_bank.call_count == 200 and len(bus.published) == 200
    assert log.dropped > 0
    log.close()  # no exception either
    os.remove(full_tmpfs / "filler")
    assert check_free_space(full_tmpfs) is not None  # and `mission start` would not arm here


def test_the_report_says_which_logs_are_incomplete_and_why(flaky):
    from mission.report.logs import AircraftLogs, completeness

    log, fh, clock = flaky
    for k in range(1, 6):
        _tick(log, k)
    fh.error = errno.ENOSPC
    for k in range(6, 16):
        _tick(log, k)
    fh.error = None
    clock.now += RETRY_MAX_S
    _tick(log, 16)
    log.close()
    issues = completeness(AircraftLogs(1, [read_log(log.path)]), None, None).issues
    assert f"{log.path.name}: 10 lines dropped by the agent (No space left on device)" in issues, issues
    assert f"{log.path.name}: tick lines 6-15 missing" in issues, issues


def test_vehicle_tlogs_are_pruned_oldest_first(tmp_path, monkeypatch):
    from vehicles import tlog

    for n in range(1, 8):
        path = tmp_path / tlog.tlog_name("vehicle", 1, n)
        path.write_bytes(bytes(100 * n))
        os.utime(path, (1000 + n, 1000 + n))
    (tmp_path / "agent-1-1.tlog").write_bytes(b"x")  # an agent's: never pruned
    monkeypatch.setattr(tlog, "KEEP_VEHICLE_TLOGS", 4)
    w = tlog.TlogWriter.numbered(tmp_path, "vehicle", 1)
    w.close()
    left = sorted(p.name for p in tmp_path.glob("*.tlog"))
    assert left == ["agent-1-1.tlog", "vehicle-1-1.tlog", "vehicle-1-5.tlog", "vehicle-1-6.tlog", "vehicle-1-7.tlog"]
    # vehicle-1-1 is the new one (the first free number); by bytes: only the newest that fit stay
    deleted = tlog.prune_tlogs(tmp_path, "vehicle", 10, 1400)
    assert sorted(p.name for p in deleted) == ["vehicle-1-5.tlog"]


@pytest.mark.integration
def test_mission_start_refuses_to_arm_on_a_nearly_full_disk(full_tmpfs):
    import sys

    from tests.agent.stack import SOLO

    scenario = full_tmpfs.parent / "solo.toml"
    scenario.write_text(SOLO)
    r = subprocess.run(
        [sys.executable, "-m", "mission.cli", "start", "--scenario", str(scenario), "--id", "1",
         "--log-dir", str(full_tmpfs / "logs"), "--insecure"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert f"log directory {full_tmpfs / 'logs'}: only" in r.stderr and "MiB free" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
