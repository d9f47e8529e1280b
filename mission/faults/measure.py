"""What the swarm did after each fault, measured from the flight logs (and the fault records the
orchestrator wrote): the ``faults`` and ``lost`` parts of the summary (docs/guides/hosts-and-faults.md#faults).

Per fault (times in vehicle seconds after the fault was carried out):
- ``loiter_after_s``: when the faulted aircraft flew a safe pattern: for an agent fault, the
  vehicle's own "loitering" STATUSTEXT (its 3 s setpoint timeout), heard by a ground-station
  watch; otherwise the agent's "safe hold" event (bus or neighbour gone);
- ``reselected_after_s``: when the last of its in-neighbours (aircraft whose out-neighbour it was
  at the fault) had an out-neighbour again: its first commit after dropping the faulted one (to
  anyone, the faulted one back included), 0 for one that never dropped it; null if it had no
  in-neighbours, or one dropped it and never committed again;
- ``rejoined``: the faulted aircraft flies with the swarm again at the end (a follower with an
  out-neighbour and a root leader); ``rejoined_after_s`` from the end of the fault;
- ``reconverged_after_s``: when every aircraft still flying was back in the 1% band of
docs/reference/summary.md#convergence
  for good (same smoothing as the summary); null if one never was.
"""

from __future__ import annotations

import numpy as np

from mission.faults.schedule import PERMANENT
from mission.sim.summary import convergence_from_log


def vehicle_time(tr, wall: float, time_scale: float) -> float:
    """Aircraft ``tr``'s vehicle time at monotonic ``wall``: read off its log's (wall, t) ticks;
    outside them (an agent killed or frozen), extrapolated at the time scale from the nearest end."""
    if tr.t.size == 0:
        return float("nan")
    if wall <= tr.wall[0]:
        return float(tr.t[0] - (tr.wall[0] - wall) * time_scale)
    if wall >= tr.wall[-1]:
        return float(tr.t[-1] + (wall - tr.wall[-1]) * time_scale)
    return float(np.interp(wall, tr.wall, tr.t))


def swarm_time(tracks, wall: float, time_scale: float, fallback) -> float:
    """The swarm's vehicle time at ``wall``: the median over the aircraft whose logs span it. A
    faulted aircraft's own log can lie just after the fault (a continued agent first works off
    the telemetry queued while it was frozen), the others' do not."""
    inside = [
        vehicle_time(tr, wall, time_scale) for tr in tracks.values() if tr.t.size and tr.wall[0] <= wall <= tr.wall[-1]
    ]
    return float(np.median(inside)) if inside else vehicle_time(fallback, wall, time_scale)


def _events(tr, prefix: str, after_s: float):
    return [e for e in tr.events if e["t"] > after_s and e["event"].startswith(prefix)]


def lost_aircraft(tracks) -> dict[int, dict]:
    """Aircraft that left the flight: vehicle link lost for good, or the agent's log ends with
    no 'stopped' line (killed). {id: {"at": t, "why": text}}."""
    lost = {}
    for i, tr in tracks.items():
        texts = [(e["t"], e["event"]) for e in tr.events]
        gone = [t for t, e in texts if e.startswith("vehicle link lost")]
        back = [t for t, e in texts if e.startswith("vehicle link back")]
        if gone and (not back or back[-1] < gone[-1]):
            lost[i] = {"at": round(gone[-1], 3), "why": "vehicle link lost"}
        elif not any(e == "stopped" for _, e in texts) and tr.t.size:
            lost[i] = {"at": round(float(tr.t[-1]), 3), "why": "agent stopped logging (killed)"}
    return lost


def _out_at(tr, t_s: float):
    if tr.outs is None or tr.t.size == 0:
        return None
    k = int(np.searchsorted(tr.t, t_s, side="right")) - 1
    return tr.outs[k] if k >= 0 else None


def _reselected_after(tr, fid: int, at_s: float, end_s: float) -> float | None:
    """How long after ``at_s`` in-neighbour ``tr`` flew with a committed out-neighbour again.

    0 when it never dropped ``fid`` (a router restart faster than the stale timeout and the
    liveliness lease costs it nothing); else its first commit after the drop, to anyone,
    ``fid`` included (back before the hold-down ran out: re-committing to it is the right
    choice, not a failure to re-select); None when it dropped ``fid`` and never committed again.
    Drops after ``end_s`` (the flight's end on this aircraft's clock) are the run breaking up.
    """
    drops = [e for e in _events(tr, f"dropped out-neighbour {fid}:", at_s) if e["t"] <= end_s]
    if not drops:
        return 0.0
    commits = _events(tr, "out-neighbour ", drops[0]["t"] - 1e-9)
    return commits[0]["t"] - at_s if commits else None


def flight_end_wall(tracks, lost) -> float:
    """When the swarm stopped flying together: the last tick of the first aircraft to stop
    normally. Ticks after it are the run breaking up (an aircraft whose neighbour's agent exited
    first logs a safe hold on its way out), not the flight, so "at the end" is judged before it."""
    ends = [float(tr.wall[-1]) for i, tr in tracks.items() if i not in lost and tr.t.size]
    return min(ends) if ends else float("inf")


def _last_flown(tr, end_wall: float) -> int:
    """Index of ``tr``'s last tick at or before ``end_wall`` (-1 if none)."""
    return int(np.searchsorted(tr.wall, end_wall, side="right")) - 1


def _reconverged(tracks, rows, survivors, at_wall: float, time_scale: float, target, end_wall: float) -> float | None:
    worst = 0.0
    for i in survivors:
        tr, row = tracks.get(i), rows.get(i)
        if tr is None or row is None or row.get("radius_expected") is None:
            return None
        at_s = vehicle_time(tr, at_wall, time_scale)
        keep = (tr.t >= at_s) & (tr.wall <= end_wall)
        if np.count_nonzero(keep) < 10:
            return None
        t = tr.t[keep]
        radius = np.hypot(tr.x[keep] - target[0], tr.y[keep] - target[1])
        ok, t_in = convergence_from_log(t, radius, tr.u[keep], row["radius_expected"], row["turn_rate_expected"])
        if not ok:
            return None
        worst = max(worst, t_in - at_s)
    return round(worst, 3)


def measure_faults(
    records: list[dict], tracks, rows: list[dict], target, roles: dict[int, str], time_scale: float
) -> list[dict]:
    """One summary entry per fault record (see the module docstring)."""
    by_id = {r["id"]: r for r in rows}
    lost = lost_aircraft(tracks)
    end_wall = flight_end_wall(tracks, lost)
    out = []
    for rec in records:
        fid, action = rec["id"], rec["action"]
        wall = rec.get("injected_wall")
        entry = {"at": rec["at"], "action": action, "id": fid}
        if rec.get("duration") is not None:
            entry["duration"] = rec["duration"]
        mine = tracks.get(fid)
        if wall is None or mine is None or mine.t.size == 0:
            out.append({**entry, "note": "not carried out (the flight ended first)" if wall is None else "no log"})
            continue
        at = vehicle_time(mine, wall, time_scale)  # on the faulted aircraft's own clock
        entry["injected_at"] = round(at, 3)
        end = None if rec.get("ended_wall") is None else swarm_time(tracks, rec["ended_wall"], time_scale, mine)
        if end is not None:
            entry["ended_at"] = round(end, 3)
        # Safe pattern of the faulted aircraft.
        loiter = None
        if action in ("kill-agent", "stop-agent", "restart-agent"):
            if rec.get("vehicle_loiter_at") is not None:
                loiter = rec["vehicle_loiter_at"] - at
        elif mine is not None and action != "kill-vehicle":
            holds = _events(mine, "safe hold:", at - 1e-6)
            if holds:
                loiter = holds[0]["t"] - at
        entry["loiter_after_s"] = None if loiter is None else round(loiter, 3)
        entry["presence_ended_after_wall_s"] = rec.get("presence_ended_after_wall_s")
        # In-neighbours' re-selection.
        ins = sorted(j for j, tr in tracks.items() if j != fid and _out_at(tr, at) == fid)
        entry["in_neighbours"] = ins
        times = [_reselected_after(tracks[j], fid, at, vehicle_time(tracks[j], end_wall, time_scale)) for j in ins]
        known = [x for x in times if x is not None]
        entry["reselected_after_s"] = round(max(known), 3) if times and len(known) == len(times) else None
        # The faulted aircraft back with the swarm.
        rejoined, rejoined_after = False, None
        if action not in PERMANENT and mine is not None and end is not None and mine.t.size and mine.t[-1] > end:
            if roles.get(fid) == "leader":
                rejoined = True
                after = mine.t[mine.t > end]
                rejoined_after = float(after[0]) - end if after.size else None
            else:
                last = _last_flown(mine, end_wall)
                rejoined = (
                    last >= 0
                    and mine.roots is not None
                    and mine.roots[last] is not None
                    and mine.outs[last] is not None
                )
                k = np.flatnonzero((mine.t > end) & np.array([o is not None for o in mine.outs]))
                rejoined_after = float(mine.t[k[0]]) - end if k.size else None
        entry["rejoined"] = bool(rejoined)
        entry["rejoined_after_s"] = None if rejoined_after is None else round(max(0.0, rejoined_after), 3)
        survivors = [i for i in by_id if i not in lost and not (action in PERMANENT and i == fid)]
        entry["reconverged_after_s"] = _reconverged(tracks, by_id, survivors, wall, time_scale, target, end_wall)
        out.append(entry)
    return out


def apply_to_summary(summary: dict, records: list[dict], tracks, plan, time_scale: float) -> dict:
    """Add ``faults`` and ``lost`` to a swarm summary; ``converged`` is then judged over the
    aircraft still flying (the lost ones are listed, never silently dropped)."""
    lost = lost_aircraft(tracks)
    rows = summary["vehicles"]
    for r in rows:
        if r["id"] in lost:
            r["lost"] = True
            r["converged"] = False  # it did not fly to the end (its row judges the part it flew)
            r["lost_at"] = lost[r["id"]]["at"]
            r["lost_why"] = lost[r["id"]]["why"]
    summary["lost"] = [{"id": i, **v} for i, v in sorted(lost.items())]
    if lost:
        summary["converged"] = all(r["converged"] for r in rows if r["id"] not in lost) and len(lost) < len(rows)
        summary["converged_note"] = (
            f"judged over the {len(rows) - len(lost)} aircraft still flying; lost: {sorted(lost)}"
        )
    if records:
        roles = {v.id: v.role for v in plan.vehicles}
        summary["faults"] = measure_faults(records, tracks, rows, plan.scenario.world.target_m, roles, time_scale)
    return summary
