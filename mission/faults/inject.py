"""Carry out a fault schedule on a running swarm, on the aircraft's clock.

The orchestrator calls :meth:`FaultInjector.step` from its run loop with the swarm's vehicle
time. Each fault is injected by pid (SIGKILL/SIGSTOP/SIGCONT) or through the link emulator
(partition) or the vehicle process's control lines (rc-loss), and what was done, when, on which clock, goes to ``faults.jsonl`` in the log
directory so that the summary (and `mission report`) can measure what followed.
"""

from __future__ import annotations

import json
import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from mission.faults.schedule import PERMANENT, Fault
from mission.faults.vehicle_control import rc_line
from mission.faults.watch import StatusWatch
from vehicles.signing import read_key_file

if TYPE_CHECKING:
    from mission.swarm.run import Swarm

FAULTS_FILE = "faults.jsonl"


@dataclass
class FaultRecord:
    fault: Fault
    injected_at_s: float | None = None  # swarm clock (vehicle s) when the fault was carried out
    ended_at_s: float | None = None  # swarm clock when it was over (SIGCONT, heal, router back)
    # The same two moments on the shared monotonic clock (CLOCK_MONOTONIC is one clock for every
    # process here, as the logs' "wall" field): vehicle clocks slip apart on a starved machine,
    # so each aircraft's own time of a fault is read off its own log through these.
    injected_wall: float | None = None
    ended_wall: float | None = None
    watch: StatusWatch | None = None
    presence_lost_wall: float | None = None  # when the orchestrator saw the aircraft's presence end
    note: str = ""

    def as_dict(self) -> dict:
        f = self.fault
        loiter = None
        if self.watch is not None and self.injected_at_s is not None:
            loiter = self.watch.first("loiter", self.injected_at_s)
        return {
            "at": f.at_s,
            "action": f.action,
            "id": f.id,
            "duration": f.duration_s,
            "injected_at": self.injected_at_s,
            "ended_at": self.ended_at_s,
            "injected_wall": self.injected_wall,
            "ended_wall": self.ended_wall,
            "vehicle_loiter_at": loiter,
            # Presence is zenoh's lease, wall time: the same figure as at time scale 1.
            "presence_ended_after_wall_s": (
                None
                if self.presence_lost_wall is None or self.injected_wall is None
                else round(self.presence_lost_wall - self.injected_wall, 3)
            ),
            "note": self.note,
        }


@dataclass
class FaultInjector:
    """``swarm`` provides: agents/vehicles/routers (Child by id), restart_router(id), restart_agent(id),
    relay_command(text), vehicle_control(id, line), ignored (set of ids left out of the flown-time clock), vehicle_port(id),
    hosts."""

    swarm: Swarm
    faults: list[Fault]
    log_dir: Path
    records: list[FaultRecord] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.records = [FaultRecord(f) for f in sorted(self.faults, key=lambda f: f.at_s)]

    def step(self, now_s: float, alive: frozenset[int] = frozenset()) -> None:
        """Carry out what is due at swarm time ``now_s``; ``alive``: ids present on the bus now."""
        for rec in self.records:
            f = rec.fault
            if rec.injected_wall is not None and rec.presence_lost_wall is None and rec.ended_wall is None:
                if f.id not in alive:
                    rec.presence_lost_wall = time.monotonic()
            if rec.injected_at_s is None and now_s >= f.at_s:
                self._inject(rec, now_s)
                self._save()
            elif rec.injected_at_s is not None and rec.ended_at_s is None and f.ends_s is not None:
                if now_s >= rec.injected_at_s + (f.duration_s or 0.0):
                    self._end(rec, now_s)
                    self._save()

    def _signal(self, child, sig) -> None:
        if child is not None and child.alive():
            os.kill(child.pid, sig)

    def _inject(self, rec: FaultRecord, now_s: float) -> None:
        s, f = self.swarm, rec.fault
        rec.injected_at_s = now_s
        rec.injected_wall = time.monotonic()
        if f.action in ("kill-agent", "stop-agent", "restart-agent"):
            host, port = s.vehicle_port(f.id)
            key = None if s.signing_key_file is None else read_key_file(s.signing_key_file)
            rec.watch = StatusWatch(host, port, s.hosts.ground_address, key).start()
        if f.action in PERMANENT or f.action in ("stop-agent", "restart-agent", "partition", "restart-router"):
            s.ignored.add(f.id)  # its clock stops advancing for the orchestrator meanwhile
        if f.action in ("kill-agent", "restart-agent"):
            self._signal(s.agents.get(f.id), signal.SIGKILL)
        elif f.action == "stop-agent":
            self._signal(s.agents.get(f.id), signal.SIGSTOP)
        elif f.action == "kill-vehicle":
            self._signal(s.vehicles.get(f.id), signal.SIGKILL)
        elif f.action == "kill-router":
            self._signal(s.routers.get(f.id), signal.SIGKILL)
        elif f.action == "restart-router":
            self._signal(s.routers.get(f.id), signal.SIGKILL)
            s.routers[f.id].proc.wait(5)
            if not f.duration_s:
                ready = s.restart_router(f.id)
                self._end(rec, s.clock_s(), restarted=True, ready_wall=ready)
        elif f.action == "partition":
            s.relay_command(f"cut {f.id}")
        elif f.action == "rc-loss":
            s.vehicle_control(f.id, rc_line(f.id, ok=False))

    def _end(self, rec: FaultRecord, now_s: float, restarted: bool = False, ready_wall: float | None = None) -> None:
        s, f = self.swarm, rec.fault
        if f.action == "stop-agent":
            self._signal(s.agents.get(f.id), signal.SIGCONT)
        elif f.action == "restart-agent":
            s.restart_agent(f.id)
        elif f.action == "partition":
            s.relay_command(f"heal {f.id}")
        elif f.action == "rc-loss":
            s.vehicle_control(f.id, rc_line(f.id, ok=True))
        elif f.action == "restart-router" and not restarted:
            ready_wall = s.restart_router(f.id)
            now_s = s.clock_s()
        rec.ended_at_s = now_s
        rec.ended_wall = ready_wall if ready_wall is not None else time.monotonic()
        s.ignored.discard(f.id)

    def finish(self) -> list[dict]:
        """Stop the watches; write and return the records."""
        for rec in self.records:
            if rec.watch is not None:
                rec.watch.stop()
        return self._save()

    def _save(self) -> list[dict]:
        rows = [r.as_dict() for r in self.records]
        path = Path(self.log_dir) / FAULTS_FILE
        path.write_text("".join(json.dumps(r) + "\n" for r in rows))
        return rows


def read_fault_records(log_dir: Path) -> list[dict]:
    path = Path(log_dir) / FAULTS_FILE
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
