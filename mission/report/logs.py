"""Flight logs gathered from one or several directories (hosts), grouped per aircraft, checked.

An operator copies each host's log directory after a flight; the same aircraft may have several
logs (one per agent start), and a directory reused for several runs holds logs of other swarms
too (told apart by the header's swarm name). Nothing here decides what a run means: this module
reads, groups, orders and says what is missing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from mission.agent.flightlog import LogFile, flight_logs, read_log
from mission.agent.ticks import next_tick
from mission.errors import MissionError

MAX_LISTED_GAPS = 8  # runs of missing ticks listed per aircraft (the count covers all)


class ReportError(MissionError):
    """Flight logs that cannot be turned into a report (none found, mixed runs, no scenario)."""


@dataclass
class AircraftLogs:
    """Every start's log of one aircraft, in start order (by the first tick's clock)."""

    id: int
    files: list[LogFile] = field(default_factory=list)

    @property
    def rate_hz(self) -> float | None:
        for f in self.files:
            if f.header.get("rate_hz"):
                return float(f.header["rate_hz"])
        return None

    @property
    def ticks(self) -> list[dict]:
        """Tick records of all starts, in vehicle-time order."""
        out = [r for f in self.files for r in f.ticks]
        out.sort(key=lambda r: r["t"])
        return out


def gather(log_dirs, swarm: str | None = None) -> tuple[str | None, dict[int, AircraftLogs]]:
    """(swarm name, logs per aircraft id) of the flight logs in ``log_dirs``.

    Logs of one swarm only: ``swarm`` if given, else the only one found (ReportError if the
    directories hold several runs and none was chosen). The same file copied into two
    directories is counted once."""
    files: list[LogFile] = []
    seen: set[tuple] = set()
    for d in log_dirs:
        d = Path(d)
        if not d.is_dir():
            raise ReportError(f"{d}: no such directory")
        for path in flight_logs(d):
            log = read_log(path)
            first = log.ticks[0].get("wall") if log.ticks else None
            key = (log.header.get("swarm"), log.header.get("id"), log.header.get("start"), first, len(log.ticks))
            if key in seen:
                continue
            seen.add(key)
            files.append(log)
    if not files:
        raise ReportError(f"no flight logs (agent-N-K.jsonl) in {', '.join(str(d) for d in log_dirs)}")
    swarms = sorted({str(f.header.get("swarm")) for f in files})
    if swarm is None:
        if len(swarms) > 1:
            raise ReportError(f"logs of several runs (swarms {', '.join(swarms)}): choose one with --swarm")
        swarm = swarms[0]
    elif swarm not in swarms:
        raise ReportError(f"no logs of swarm {swarm!r} (found: {', '.join(swarms)})")
    per: dict[int, AircraftLogs] = {}
    for f in files:
        if str(f.header.get("swarm")) != swarm or not isinstance(f.header.get("id"), int):
            continue
        per.setdefault(f.header["id"], AircraftLogs(f.header["id"])).files.append(f)
    for logs in per.values():
        logs.files.sort(key=lambda f: (f.ticks[0]["t"] if f.ticks else math.inf, f.header.get("start", 0)))
    return swarm, per


def tick_indices(rows: list[dict], rate_hz: float) -> list[int | None]:
    """The control tick each logged tick line of one agent start ran, replaying the agent's own
    rule (:func:`mission.agent.ticks.next_tick`) in log order."""
    out: list[int | None] = []
    previous: int | None = None
    previous_t: float | None = None
    for r in rows:
        k = next_tick(previous, previous_t, r["t"], rate_hz)
        out.append(k)
        if k is not None:
            previous, previous_t = k, r["t"]
    return out


@dataclass
class Completeness:
    """What the logs of one aircraft miss over the flown window."""

    ticks_missing: int
    issues: list[str]

    @property
    def complete(self) -> bool:
        return not self.issues


def completeness(logs: AircraftLogs | None, t_start: float | None, t_end: float | None) -> Completeness:
    """Ticks of ``[t_start, t_end]`` (vehicle time) that no log line holds and that the agent did
    not itself record as skipped (a telemetry gap is reported as ``telemetry_gaps``, not here),
    plus torn lines and gaps in the tick line numbers, each said in one line."""
    if logs is None or not logs.files:
        return Completeness(0, ["no flight log"])
    issues: list[str] = []
    for f in logs.files:
        name = f.path.name
        if f.torn:
            where = "the last line" if f.torn_last and f.torn == 1 else f"{f.torn} lines"
            issues.append(f"{name}: {where} torn (not JSON)")
        for a, b in f.line_gaps:
            issues.append(f"{name}: tick lines {a}-{b} missing")
        if not f.header:
            issues.append(f"{name}: no header line")
    rate = logs.rate_hz
    ticks = logs.ticks
    if rate is None or not ticks or t_start is None or t_end is None:
        return Completeness(0, issues + ([] if ticks else ["no ticks logged"]))
    logged: set[int] = set()
    accounted: set[int] = set()
    for f in logs.files:  # each start replays the rule from its own first sample
        inside = [r for r in f.ticks if r["t"] <= t_end + 1e-6]
        for r, k in zip(inside, tick_indices(inside, rate), strict=True):
            if k is None:
                continue
            logged.add(k)
            accounted.update(range(k - int(r.get("skipped") or 0), k + 1))
    if not logged:
        return Completeness(0, issues + ["no ticks logged"])
    k0 = next_tick(None, None, t_start, rate)
    last_t = ticks[-1]["t"]
    # A log that runs past the window covers it to its last tick inside; one that ends early
    # (agent killed, not restarted) misses every tick to the window's end.
    k1 = max(logged) if last_t >= t_end - 1.0 / rate else next_tick(None, None, t_end, rate)
    missing = sorted(set(range(k0, k1 + 1)) - accounted)
    runs: list[tuple[int, int]] = []
    for k in missing:
        if runs and k == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], k)
        else:
            runs.append((k, k))
    for a, b in runs[:MAX_LISTED_GAPS]:
        n = b - a + 1
        issues.append(f"{n} tick{'s' if n > 1 else ''} not logged, t {a / rate:.2f}-{(b + 1) / rate:.2f} s")
    if len(runs) > MAX_LISTED_GAPS:
        issues.append(f"... and {len(runs) - MAX_LISTED_GAPS} more runs of missing ticks")
    for f in logs.files[:-1]:
        if not f.stopped and f.ticks:
            issues.append(f"{f.path.name}: ends at t {f.ticks[-1]['t']:.2f} s without a stop record (agent killed)")
    if logs.files[-1].ticks and not logs.files[-1].stopped and missing:
        issues.append(f"{logs.files[-1].path.name}: ends at t {last_t:.2f} s without a stop record (agent killed)")
    return Completeness(len(missing), issues)


def bus_counters(logs: AircraftLogs | None) -> dict:
    """The bus counters of an aircraft: each start's last record, summed over its starts."""
    received = 0
    dropped: dict[str, int] = {}
    if logs is not None:
        for f in logs.files:
            last = f.bus[-1]["bus"] if f.bus else {}
            final = [e for e in f.events if e.get("event") == "stopped" and isinstance(e.get("bus_dropped"), dict)]
            drops = dict(last.get("dropped") or {})
            if final:  # the stop record is newer than the last periodic one
                for k, v in final[-1]["bus_dropped"].items():
                    drops[k] = max(drops.get(k, 0), int(v))
            received += int(last.get("received") or 0)
            for k, v in drops.items():
                dropped[k] = dropped.get(k, 0) + int(v)
    return {"bus_received": received, "bus_dropped": dict(sorted(dropped.items()))}
