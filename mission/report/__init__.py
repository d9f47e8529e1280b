"""`mission report`: the summary and figures of a flight from its logs, wherever they were gathered.

The same code makes `mission swarm`'s summary (:func:`summarise`), so a report on a swarm's log
directory gives the same JSON. A run record (``swarm.json``, written by `mission swarm` next to
the logs) supplies what logs cannot know: the backend and the duration the runner flew; without
one (logs copied from real hosts) the duration is the longest flown span in the logs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mission.faults.inject import read_fault_records
from mission.faults.measure import apply_to_summary
from mission.report.logs import ReportError, gather
from mission.report.summary import load_tracks, swarm_summary

RUN_RECORD = "swarm.json"


@dataclass
class Report:
    summary: dict
    flown_plan: object
    tracks: dict
    time_scale: float


def write_run_record(log_dir: Path, **record) -> Path:
    """``<log_dir>/swarm.json``: swarm name, backend, duration flown, time scale, interrupted."""
    path = Path(log_dir) / RUN_RECORD
    path.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return path


def read_run_records(log_dirs) -> list[dict]:
    records = []
    for d in log_dirs:
        path = Path(d) / RUN_RECORD
        if path.is_file():
            try:
                records.append(json.loads(path.read_text(encoding="utf-8")))
            except (OSError, ValueError) as exc:
                raise ReportError(f"{path}: unreadable run record: {exc}") from None
    return records


def summarise(plan, log_dirs, swarm: str | None, backend: str, duration_s: float, interrupted: bool = False) -> Report:
    """The summary of one swarm run from its flight logs (what `mission swarm` prints)."""
    tracks = load_tracks(log_dirs, [v.id for v in plan.vehicles], swarm)
    summary, flown_plan = swarm_summary(plan, tracks, backend, duration_s)
    _faults(summary, log_dirs, tracks, plan)
    if interrupted:
        summary["interrupted"] = True
    return Report(summary, flown_plan, tracks, _time_scale(tracks))


def _faults(summary: dict, log_dirs, tracks, plan) -> None:
    """``faults`` (from the runs' fault records, ``faults.jsonl``) and ``lost``
    (docs/guides/hosts-and-faults.md#faults)."""
    dirs = [Path(d) for d in (log_dirs if isinstance(log_dirs, (list, tuple)) else [log_dirs])]
    records = [r for d in dirs for r in read_fault_records(d)]
    apply_to_summary(summary, records, tracks, plan, _time_scale(tracks))


def _time_scale(tracks) -> float:
    """Vehicle seconds per wall second, from the logs (for the figures' time axis)."""
    ratios = [
        (tr.t[-1] - tr.t[0]) / (tr.wall[-1] - tr.wall[0])
        for tr in tracks.values()
        if tr.t.size > 1 and tr.wall[-1] > tr.wall[0]
    ]
    return float(np.median(ratios)) if ratios else 1.0


def report(log_dirs, scenario_path: Path | None = None, swarm: str | None = None) -> Report:
    """`mission report LOGDIR...`: the scenario from ``scenario_path`` or the logs' headers."""
    from mission.plan import build_plan
    from mission.scenario import load_scenario, scenario_from_toml

    log_dirs = [Path(d) for d in log_dirs]
    records = read_run_records(log_dirs)
    if swarm is None and len({r.get("swarm") for r in records}) == 1:
        swarm = records[0].get("swarm")
    swarm, per = gather(log_dirs, swarm)
    record = next((r for r in records if r.get("swarm") == swarm), None)
    if scenario_path is not None:
        scenario = load_scenario(scenario_path)
    else:
        header = next((f.header for logs in per.values() for f in logs.files if f.header.get("scenario_toml")), None)
        if header is None:
            raise ReportError("the logs do not carry their scenario: give it with --scenario FILE")
        scenario = scenario_from_toml(
            header["scenario_toml"], header.get("source", "flight log"), header.get("scenario", "scenario")
        )
    unknown = sorted(set(per) - set(scenario.ids))
    if unknown:
        raise ReportError(f"logs of aircraft {unknown} that scenario {scenario.name!r} does not have")
    plan = build_plan(scenario)
    if record is not None:
        backend = record.get("backend", "swarm")
        duration = float(record["duration"])
        interrupted = bool(record.get("interrupted", False))
    else:
        backend = "logs"
        spans = [logs.ticks[-1]["t"] - logs.ticks[0]["t"] for logs in per.values() if logs.ticks]
        duration = max(spans) if spans else 0.0
        interrupted = False
    return summarise(plan, log_dirs, swarm, backend, duration, interrupted)
