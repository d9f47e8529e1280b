"""Per-aircraft logs that survive: one pair of files per agent start, never overwritten.

- ``<dir>/agent-<id>-<n>.jsonl``: JSON lines. ``n`` = 1, 2, ... is the agent start: each start
  takes the next free number with an exclusive create (``open(..., "x")``), so a restarted (or a
  second) agent can never wipe an earlier log. The first line is a header (``{"header": {...}}``,
  with the scenario file's text, so logs gathered from hosts are enough for ``mission report``);
  then one ``{"t": ..., "n": ...}`` record per control tick (``n`` counts tick lines 1, 2, ... so a
  lost line shows as a gap), ``{"t": ..., "event": "..."}`` lines for every 'why', and
  ``{"t": ..., "bus": {...}}`` lines with the bus counters (about once a second when they change).
  A log that ends with the ``stopped`` event was closed by its agent; one that does not, was not.
- ``<dir>/agent-<id>-<n>.tlog`` (same ``n``): the agent's side of its MAVLink link in the usual
  ground-station form, stamped on the vehicle's clock (``vehicles.tlog``, whose naming scheme
  ``<role>-<id>-<n>.tlog`` every .tlog of the stack follows), readable by pymavlink's
  ``mavutil.mavlink_connection(path)`` and its tools (mavlogdump.py, MAVExplorer).

Durability: every line is one unbuffered ``write()`` (in the kernel at once: a ``kill -9`` loses
nothing written), and the file is ``fsync``-ed at least once a second (by a background thread,
never the control loop's) and at close: a power loss loses at most the last second. A reader
skips a torn last line and counts it.

A full or failing disk never stops the agent (``vehicles.logwrite``): writes that fail are
dropped and counted, retried after a bounded pause, and said in the log itself once it is
writable again (a ``log lines dropped`` event) and in its last line, the trailer
``{"trailer": {"lines": ..., "dropped": ..., "why": ...}}``. A log without a trailer was not
closed by its agent, or its disk was still full at the end. ``mission start`` refuses to arm
with less than ``MIN_FREE_BYTES`` free in the log directory (:func:`check_free_space`).
"""

from __future__ import annotations

import dataclasses
import logging
import os
import re
import shutil
import struct
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import msgspec

from vehicles.logwrite import GuardedWriter
from vehicles.tlog import TlogWriter, VehicleClock, tlog_name

# Every field of a tick record, as written (mission.agent.runner.tick_record, plus the line number
# "n"); docs/guides/monitor-and-reports.md#tick-records lists the same (tests/docs/).
TICK_FIELDS = (
    "t", "n", "wall", "sent", "utc", "x", "y", "z", "gamma", "speed", "u", "u_cmd", "u_dem", "bank", "sat",
    "out", "hops", "root", "nbr_t", "nbr_seq", "phase", "ce", "late", "skipped", "override",
)  # fmt: skip
FSYNC_PERIOD_S = 1.0  # wall seconds between fsyncs of a log being written
BUS_RECORD_PERIOD_S = 1.0  # vehicle seconds between bus-counter lines (when they changed)
_LOG_NAME = re.compile(r"^agent-(\d+)-(\d+)\.jsonl$")
_MAX_STARTS = 100_000
# Below this, `mission start` does not arm: an hour of one agent's logs at 20 Hz is ~30 MB.
MIN_FREE_BYTES = 64 * 1024 * 1024

_encoder = msgspec.json.Encoder()
_TLOG_STAMP = struct.Struct(">Q")  # a .tlog record's prefix: microseconds since the Unix epoch


class _PeriodicSync:
    """fsync of every open log once a period, from one daemon thread. Inline in the tick it cost
    the control loop whole ticks: an fsync of a second's lines on this machine's disk took 1.7 ms
    median, 27 ms p90 and 82 ms at worst (measured), against a 50 ms period at 20 Hz.

    A failed fsync (a full or failing disk) never stops the flight, and is never silent: it is
    logged as it happens (once per file) and again when the file is closed (``remove``). Linux
    reports a write-back error to one fsync only, so the close's own fsync may not see it."""

    def __init__(self, period_s: float):
        self.period_s = period_s
        self._files: dict = {}  # file -> its path (for the messages)
        self._failed: dict = {}  # file -> the first OSError its fsync gave
        self._lock = threading.Lock()  # held while syncing: a file is never closed mid-fsync
        self._thread: threading.Thread | None = None

    def add(self, fh, path) -> None:
        with self._lock:
            self._files[fh] = path
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="log-fsync", daemon=True)
                self._thread.start()

    def remove(self, fh) -> None:
        """Stop syncing ``fh`` (waits for an fsync under way); the caller syncs and closes it."""
        with self._lock:
            path = self._files.pop(fh, None)
            err = self._failed.pop(fh, None)
        if err is not None:
            _log.error("log %s: an fsync failed while it was written (%s): its end may not be on the disk", path, err)

    def _run(self) -> None:
        while True:
            time.sleep(self.period_s)
            with self._lock:
                for fh, path in self._files.items():
                    try:
                        os.fsync(fh.fileno())
                    except (OSError, ValueError) as exc:
                        if fh not in self._failed:
                            self._failed[fh] = exc
                            _log.warning("log %s: fsync failed (%s); flying on, writing on", path, exc)


_log = logging.getLogger("mission.agent")
_SYNC = _PeriodicSync(FSYNC_PERIOD_S)


def log_stem(aircraft_id: int, start: int) -> str:
    """``agent-<id>-<n>``: the stack's one naming scheme for logs, ``<role>-<id>-<n>`` (``vehicles.tlog``)."""
    return f"agent-{aircraft_id}-{start}"


def flight_logs(log_dir: Path, aircraft_id: int | None = None) -> list[Path]:
    """The flight logs (``.jsonl``) in ``log_dir``, of one aircraft or all, by (id, start)."""
    found = []
    for path in Path(log_dir).glob("agent-*-*.jsonl"):
        m = _LOG_NAME.match(path.name)
        if m and (aircraft_id is None or int(m.group(1)) == aircraft_id):
            found.append((int(m.group(1)), int(m.group(2)), path))
    return [p for _, _, p in sorted(found)]


def latest_log(log_dir: Path, aircraft_id: int) -> Path:
    """The newest start's flight log of ``aircraft_id`` (FileNotFoundError if there is none)."""
    logs = flight_logs(log_dir, aircraft_id)
    if not logs:
        raise FileNotFoundError(f"no flight log of aircraft {aircraft_id} in {log_dir}")
    return logs[-1]


def _exclusive(path: Path):
    return open(path, "xb", buffering=0)


class FlightLog:
    """JSON-lines flight log of one agent start. :meth:`create` picks the file name."""

    def __init__(self, path: Path, header: dict, tlog_path: Path | None = None):
        self.path = Path(path)
        self.tlog_path = tlog_path
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = _exclusive(self.path)  # never overwrite: FileExistsError if it is there
        self._out = GuardedWriter(self._fh, self.path, lines=True, on_recovered=self._said_dropped)
        self._lines = 0
        self._ticks = 0
        self._t = 0.0  # the latest record's time, for the lines the log writes about itself
        self._bus_at: float | None = None
        self._bus_last: dict | None = None
        self._write({"header": header})
        self.sync()
        _SYNC.add(self._fh, self.path)

    @property
    def dropped(self) -> int:
        """Lines lost to a full or failing disk so far."""
        return self._out.dropped

    def _said_dropped(self, lost: int, why: str) -> None:
        self._write({"t": self._t, "event": "log lines dropped", "dropped": lost, "why": why})

    @classmethod
    def create(cls, log_dir: Path, aircraft_id: int, header: dict) -> FlightLog:
        """The log of a new agent start: ``agent-<id>-<n>.jsonl`` with the first ``n`` whose
        ``.jsonl`` and ``.tlog`` are both free (taken by exclusive create, so two agents starting
        at once get different numbers). ``.tlog_path`` is the matching, still free, tlog name."""
        log_dir = Path(log_dir)
        log_dir.mkdir(parents=True, exist_ok=True)
        for start in range(1, _MAX_STARTS):
            stem = log_stem(aircraft_id, start)
            tlog = log_dir / tlog_name("agent", aircraft_id, start)
            if tlog.exists():
                continue
            try:
                return cls(log_dir / f"{stem}.jsonl", {**header, "start": start}, tlog)
            except FileExistsError:
                continue
        raise FileExistsError(f"{log_dir}: {_MAX_STARTS} logs of aircraft {aircraft_id} already")

    def _write(self, obj, force: bool = False) -> None:
        if self._fh is None:
            return
        # One write() (the whole line reaches the kernel), guarded: a full disk drops it, counted.
        if self._out.write(_encoder.encode(obj) + b"\n", force=force):
            self._lines += 1

    def sync(self) -> None:
        """Force what was written to the disk now (the background thread does it once a second)."""
        if self._fh is not None:
            self._out.sync()

    def tick(self, record: dict) -> None:
        self._ticks += 1
        self._t = record.get("t", self._t)
        self._write({**record, "n": self._ticks})

    def event(self, t: float, text: str, **extra) -> None:
        self._t = t
        self._write({"t": t, "event": text, **extra})

    def bus(self, t: float, stats) -> None:
        """Log the bus counters (a ``BusStats``) if they changed and a second has passed."""
        # Called every tick: the clock first (cheap), the counters (a deep copy) only once it is due.
        if self._bus_at is not None and t - self._bus_at < BUS_RECORD_PERIOD_S:
            return
        counters = dataclasses.asdict(stats)
        if counters == self._bus_last:
            return
        self._bus_at, self._bus_last = t, counters
        self._write({"t": t, "bus": counters})

    def close(self) -> None:
        fh = self._fh
        if fh is not None:
            _SYNC.remove(fh)
            out = self._out
            trailer: dict[str, int | str | None] = {
                "lines": self._lines + 1,
                "ticks": self._ticks,
                "dropped": out.dropped,
            }
            if out.dropped:
                trailer["why"] = out.first_error
            self._write({"trailer": trailer}, force=True)  # tried even while the disk is failing
            self._fh = None
            out.close()


def check_free_space(log_dir: Path, minimum: int = MIN_FREE_BYTES) -> str | None:
    """Why an agent should not arm with its logs in ``log_dir`` (too little free space), or None."""
    probe = Path(log_dir).absolute()
    while not probe.exists() and probe != probe.parent:  # the nearest existing folder it will be in
        probe = probe.parent
    try:
        free = shutil.disk_usage(probe).free
    except OSError as exc:
        return f"log directory {log_dir}: cannot tell its free space ({exc.strerror or exc})"
    if free < minimum:
        return (
            f"log directory {log_dir}: only {free / 2**20:.1f} MiB free, at least {minimum / 2**20:.0f} MiB "
            "needed for this flight's logs (free some space or give --log-dir elsewhere)"
        )
    return None


def open_agent_tlog(path: Path, clock: VehicleClock | None = None) -> TlogWriter:
    """The agent's .tlog at ``path`` (``FlightLog.tlog_path``): the one ``vehicles.tlog`` writer,
    unbuffered (every datagram one ``write()``) and fsync-ed once a second like the flight log."""
    writer = TlogWriter(path, clock, buffered=False, before_close=lambda w: _SYNC.remove(w.file))
    _SYNC.add(writer.file, writer.path)
    return writer


# -- reading ------------------------------------------------------------------------------------


@dataclass
class LogFile:
    """One flight log as read back. ``torn``: lines that are not JSON objects (a line being
    written when the agent died, or damage); ``stopped``: the agent closed it (its last event)."""

    path: Path
    header: dict = field(default_factory=dict)
    ticks: list[dict] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    bus: list[dict] = field(default_factory=list)
    torn: int = 0
    torn_last: bool = False
    trailer: dict | None = None  # the agent's last line: lines written and dropped (None: not closed)

    @property
    def stopped(self) -> bool:
        return any(e.get("event") == "stopped" for e in self.events)

    @property
    def line_gaps(self) -> list[tuple[int, int]]:
        """(first missing, last missing) runs of tick line numbers ``n``."""
        gaps, prev = [], 0
        for r in self.ticks:
            n = r.get("n")
            if not isinstance(n, int):
                continue
            if n > prev + 1:
                gaps.append((prev + 1, n - 1))
            prev = max(prev, n)
        return gaps


def read_log(path: Path) -> LogFile:
    log = LogFile(Path(path))
    with open(path, "rb") as fh:
        lines = fh.read().split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()
    for k, line in enumerate(lines):
        try:
            obj = msgspec.json.decode(line)
        except msgspec.DecodeError:
            obj = None
        if not isinstance(obj, dict):
            log.torn += 1
            log.torn_last = k == len(lines) - 1
            continue
        if "header" in obj:
            log.header = obj["header"]
        elif "trailer" in obj:
            log.trailer = obj["trailer"] if isinstance(obj["trailer"], dict) else {}
        elif "event" in obj:
            log.events.append(obj)
        elif "bus" in obj:
            log.bus.append(obj)
        elif "t" in obj:
            log.ticks.append(obj)
        else:
            log.torn += 1
    return log


def read_flight_log(path: Path) -> tuple[dict, list[dict], list[dict]]:
    """(header, tick records, event records) of a flight log; torn lines are skipped."""
    log = read_log(path)
    return log.header, log.ticks, log.events
