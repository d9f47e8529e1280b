"""The swarm's summary (docs/reference/summary.md) and the figures' arrays, computed from the agents' flight logs.

Expected values follow the graph the swarm actually flew (read from the logs), not the plan's:
``omega_root`` is the final root leader's orbit rate ``s*v_L/R_L``, ``radius_expected`` is R for
a leader and ``v_i/|omega_root|`` for a follower.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from mission.report.autopilot_wind import estimated_wind
from mission.report.logs import AircraftLogs, bus_counters, completeness, gather
from mission.report.separation import min_separation
from mission.report.wind import WindTrace, wind_judgement
from mission.sim.problem import TURBULENCE_BAND
from mission.sim.summary import RATE_WINDOW_S, convergence_from_log, vehicle_summary


@dataclasses.dataclass
class Track:
    """One aircraft's flight logs (all its agent starts) as arrays (vehicle time ``t``, this
    host's monotonic ``wall``, ``clock`` the clock shared by all hosts: UTC when logged)."""

    id: int
    t: np.ndarray
    wall: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    sat: np.ndarray
    out: int | None
    root: int | None
    events: list[dict]
    late: int
    skipped: int
    ticks: int
    outs: list | None = None  # per tick: out-neighbour id or None
    roots: list | None = None  # per tick: root leader id or None
    z: np.ndarray | None = None
    clock: np.ndarray | None = None
    logs: AircraftLogs | None = None
    skips: np.ndarray | None = None  # per tick: ticks skipped before it
    airspeed: np.ndarray | None = None  # per tick: the vehicle's airspeed (m/s, VFR_HUD)
    bank: np.ndarray | None = None  # per tick: the bank the agent commanded (rad)


def _as_dirs(log_dirs) -> list[Path]:
    return [Path(log_dirs)] if isinstance(log_dirs, (str, Path)) else [Path(d) for d in log_dirs]


def autopilot_and_mode(events: list[dict]) -> tuple[str | None, str | None]:
    """The autopilot the agent flew ("arduplane", "px4": its link profile, logged when it took
    control) and the vehicle's last mode by that autopilot's names (logged when the agent stopped)."""
    autopilot = next((e["autopilot"] for e in events if e.get("autopilot")), None)
    mode = next((e["mode"] for e in reversed(events) if e.get("mode")), None)
    return autopilot, mode


def load_tracks(log_dirs, ids, swarm: str | None = None) -> dict[int, Track]:
    """Tracks of aircraft ``ids`` from the flight logs in ``log_dirs`` (a directory or several:
    logs gathered from hosts), of one swarm run (``swarm``, or the only one there)."""
    _, per = gather(_as_dirs(log_dirs), swarm)
    return tracks_from_logs(per, ids)


def tracks_from_logs(per: dict[int, AircraftLogs], ids) -> dict[int, Track]:
    tracks = {}
    for i in ids:
        logs = per.get(i)
        if logs is None:
            continue
        ticks = logs.ticks
        col = lambda k, d=0.0: np.array([r.get(k, d) if r.get(k) is not None else d for r in ticks], dtype=float)  # noqa: E731
        last = ticks[-1] if ticks else {}
        wall = col("wall")
        utc = col("utc", math.nan)
        tracks[i] = Track(
            i,
            col("t"),
            wall,
            col("x"),
            col("y"),
            col("u"),
            col("sat"),
            last.get("out"),
            last.get("root"),
            [e for f in logs.files for e in f.events],
            int(sum(bool(r.get("late")) for r in ticks)),
            int(sum(r.get("skipped", 0) for r in ticks)),
            len(ticks),
            [r.get("out") for r in ticks],
            [r.get("root") for r in ticks],
            z=col("z"),
            clock=wall if np.any(np.isnan(utc)) else utc,
            logs=logs,
            skips=col("skipped"),
            airspeed=col("speed", math.nan),
            bank=col("bank"),
        )
    return tracks


def truncated(tr: Track, duration_s: float) -> Track:
    """The part of a track inside the flown duration. Agents are stopped one after another, so
    the last ticks of a log can see its neighbours vanish: they are shutdown, not flight."""
    if tr.t.size == 0:
        return tr
    keep = tr.t <= tr.t[0] + duration_s + 1e-6
    n = int(np.count_nonzero(keep))
    if n == 0 or n == tr.t.size:
        return tr
    outs = tr.outs[:n] if tr.outs is not None else None
    roots = tr.roots[:n] if tr.roots is not None else None
    cut = lambda a: None if a is None else a[:n]  # noqa: E731
    return dataclasses.replace(
        tr,
        t=tr.t[:n],
        wall=tr.wall[:n],
        x=tr.x[:n],
        y=tr.y[:n],
        u=tr.u[:n],
        sat=tr.sat[:n],
        z=cut(tr.z),
        clock=cut(tr.clock),
        skips=cut(tr.skips),
        airspeed=cut(tr.airspeed),
        bank=cut(tr.bank),
        late=tr.late,
        out=outs[-1] if outs else tr.out,
        root=roots[-1] if roots else tr.root,
        outs=outs,
        roots=roots,
    )


def swarm_summary(plan, tracks: dict[int, Track], backend: str, duration_s: float) -> tuple[dict, object]:
    """(summary dict, plan with the flown graph) for ``tracks``."""
    tx, ty = plan.scenario.world.target_m
    flown = []
    rows = []
    kept: dict[int, Track] = {}
    complete = True
    for vp in plan.vehicles:
        spec = plan.scenario.vehicle(vp.id)
        tr = tracks.get(vp.id)
        if tr is not None:
            tr = truncated(tr, duration_s)
        logs = None if tr is None else tr.logs
        t0 = None if tr is None or tr.t.size == 0 else float(tr.t[0])
        done = completeness(logs, t0, None if t0 is None else t0 + duration_s)
        extra = {"ticks_missing": done.ticks_missing, **bus_counters(logs)}
        if done.issues:
            extra["log_issues"] = done.issues
        complete = complete and done.complete
        if tr is None or tr.t.size == 0:
            flown.append(vp)
            rows.append({**vehicle_summary(vp, None, None, False, None, None), "note": "no flight log", **extra})
            continue
        root = vp.id if vp.role == "leader" else tr.root
        omega = None
        if root is not None:
            lp = plan.vehicle(root)
            omega = lp.orbit_direction * plan.scenario.vehicle(root).speed_mps / lp.orbit_radius
        r_exp = None if omega is None else (vp.orbit_radius if vp.role == "leader" else spec.speed_mps / abs(omega))
        fv = dataclasses.replace(
            vp,
            out_neighbour=None if vp.role == "leader" else tr.out,
            root_leader=root,
            omega_root=omega,
            radius_expected=r_exp,
        )
        flown.append(fv)
        radius = np.hypot(tr.x - tx, tr.y - ty)
        conv, t_conv = convergence_from_log(tr.t - tr.t[0], radius, tr.u, r_exp, omega)
        dt = np.diff(tr.t, append=tr.t[-1])
        tail = tr.t >= tr.t[-1] - RATE_WINDOW_S  # final values: the same window as the judgement
        row = vehicle_summary(
            fv, float(np.mean(radius[tail])), float(np.mean(tr.u[tail])), conv, t_conv, float(np.sum(dt * (tr.sat > 0)))
        )
        if plan.scenario.wind is not None:
            _judge_in_wind(row, plan.scenario, tr, (tx, ty), r_exp, omega)
        row["deadlines_met"] = round(1.0 - tr.late / max(1, tr.ticks), 4)
        row["telemetry_gaps"] = int(np.sum(tr.skips)) if tr.skips is not None else tr.skipped
        row["autopilot"], row["mode"] = autopilot_and_mode(tr.events)
        row.update(extra)
        rows.append(row)
        kept[vp.id] = tr
    flown_plan = dataclasses.replace(plan, vehicles=tuple(flown))
    summary = {
        "scenario": plan.scenario.name,
        "backend": backend,
        "duration": round(float(duration_s), 3),
        "converged": all(r["converged"] for r in rows),
        "gains": plan.gains_summary(),
        **separation(kept, plan.scenario.guidance.rate_hz),
        "logs_complete": complete,
        "vehicles": rows,
    }
    if plan.scenario.wind is not None:
        summary["wind"] = wind_summary(plan.scenario)
    return summary, flown_plan


def wind_summary(scenario) -> dict:
    """The top-level ``wind`` object: the scenario's wind, the law's mode and the band judged by."""
    w = scenario.wind
    return {
        "speed": w.speed_mps,
        "from_deg": w.from_deg,
        "design_speed": w.design_speed_mps,
        "turbulence": w.turbulence,
        "seed": w.seed,
        "mode": scenario.guidance.wind_mode,
        "band": TURBULENCE_BAND[w.turbulence],
    }


def _judge_in_wind(row: dict, scenario, tr: Track, target, r_exp, omega) -> None:
    """A row judged by the wind rule (docs/guides/wind.md): its wind keys, and ``converged`` /
    ``t_converged`` from the settle window instead of the still-air 1% band."""
    t = tr.t - tr.t[0]
    n = t.size
    trace = WindTrace(
        t, tr.x, tr.y, tr.u,
        tr.airspeed if tr.airspeed is not None else np.full(n, math.nan),
        tr.bank if tr.bank is not None else np.zeros(n),
    )  # fmt: skip
    judged = wind_judgement(trace, target, r_exp, omega, float(t[-1]), TURBULENCE_BAND[scenario.wind.turbulence])
    start = judged.pop("t_window")
    row.update({k: (_rounded(v, 5 if "error" in k else 2) if isinstance(v, float) else v) for k, v in judged.items()})
    if not row["converged"]:
        row["t_converged"] = None
    elif row["t_converged"] is None and start is not None:
        row["t_converged"] = round(start, 2)
    if start is not None and tr.logs is not None:  # what the autopilot itself estimated meanwhile
        tlogs = [f.path.with_suffix(".tlog") for f in tr.logs.files]
        estimate = estimated_wind(tlogs, float(tr.t[0]) + start, float(tr.t[-1]))
        if estimate is not None:
            row["wind_estimated"] = estimate


def _rounded(value: float, digits: int) -> float | None:
    return round(value, digits) if math.isfinite(value) else None


def separation(tracks: dict[int, Track], rate_hz: float) -> dict:
    """``min_separation_m`` (closest 3-D approach of any pair over the flown tracks), its pair and
    its time (vehicle seconds since the first aircraft of the pair began its log)."""
    ids = sorted(i for i, tr in tracks.items() if tr.t.size >= 2)
    found = None
    clock_of: dict[int, np.ndarray] = {}
    if len(ids) >= 2:
        pos = []
        for i in ids:
            p, clock_of[i] = _position_and_clock(tracks[i])
            pos.append(p)
        clocks = [clock_of[i] for i in ids]
        period = 1.0 / rate_hz
        # Clock: the shared clock, in wall seconds; vehicle seconds run faster at a time scale K.
        scale = [max(1e-9, (tracks[i].t[-1] - tracks[i].t[0]) / max(1e-9, c[-1] - c[0])) for i, c in zip(ids, clocks)]
        k = float(np.median(scale))
        found = min_separation(ids, clocks, pos, step=period / k, max_gap=4.0 * period / k)
    if found is None:
        return {"min_separation_m": None, "min_separation_pair": None, "min_separation_t": None}
    dist, (a, b), at = found
    tr = tracks[a]
    t_at = float(np.interp(at, clock_of[a], tr.t)) - float(tr.t[0])
    return {"min_separation_m": round(dist, 3), "min_separation_pair": [a, b], "min_separation_t": round(t_at, 2)}


def _position_and_clock(tr: Track) -> tuple[np.ndarray, np.ndarray]:
    """(K, 3) positions and the shared clock of a track: those read from flight logs have both."""
    if tr.z is None or tr.clock is None:
        raise ValueError(f"aircraft {tr.id}: its track has no altitude or shared clock (tracks_from_logs gives both)")
    return np.column_stack([tr.x, tr.y, tr.z]), tr.clock


def common_traces(plan, tracks: dict[int, Track], time_scale: float, samples: int = 2000):
    """Arrays for :func:`mission.analysis.plots.write_figures`: every log resampled onto one time
    base (the shared wall clock times the time scale, so offsets between vehicle clocks vanish)."""
    grid = _common_grid(plan, tracks, samples)
    x, y, u = (_resampled(plan, tracks, grid, name) for name in ("x", "y", "u"))
    return (grid - grid[0]) * time_scale, x, y, u


def common_airspeed(plan, tracks: dict[int, Track], samples: int = 2000) -> np.ndarray:
    """The logged airspeeds ``(samples, N)`` on :func:`common_traces`' time base (for the wind
    figures' airspeed against ground speed)."""
    return _resampled(plan, tracks, _common_grid(plan, tracks, samples), "airspeed")


def _common_grid(plan, tracks: dict[int, Track], samples: int) -> np.ndarray:
    ids = [v.id for v in plan.vehicles if v.id in tracks and tracks[v.id].t.size > 1]
    w0 = min(tracks[i].wall[0] for i in ids)
    w1 = max(tracks[i].wall[-1] for i in ids)
    return np.linspace(w0, w1, samples)


def _resampled(plan, tracks: dict[int, Track], grid: np.ndarray, name: str) -> np.ndarray:
    """Track field ``name`` of every aircraft on the wall-clock ``grid`` (NaN outside its log)."""
    out = np.full((grid.size, len(plan.vehicles)), math.nan)
    for k, v in enumerate(plan.vehicles):
        tr = tracks.get(v.id)
        values = None if tr is None else getattr(tr, name)
        if tr is None or tr.t.size < 2 or values is None:
            continue
        inside = (grid >= tr.wall[0]) & (grid <= tr.wall[-1])
        out[inside, k] = np.interp(grid[inside], tr.wall, values)
    return out
