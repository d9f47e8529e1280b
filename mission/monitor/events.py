"""The monitor's event log: what changed between two views, as lines an operator reads.

Pure: ``changes(before, after)`` compares two views' rows (``{id: row}`` as ``build_view``
makes them) and returns the events, oldest cause first. The feed stamps them with UTC and the
vehicle clock and keeps the last ``EVENT_LOG`` of them. Two sources, both the bus: what the
monitor sees change in the state messages and liveliness (``changes``), and what the agents say
on their event key (``from_agent``: the vehicle's STATUSTEXT, mode changes, the agent's own).
"""

from __future__ import annotations

from dataclasses import dataclass

EVENT_LOG = 300  # lines kept (the page shows the newest first and scrolls)


@dataclass(frozen=True)
class Event:
    aircraft: int | None  # None: about the bus or the monitor itself
    level: str  # "info" | "warn" | "bad"
    text: str


# How an agent's event reads in the log: the vehicle's own words are quoted, a mode change (who
# has the vehicle) is a warning, the agent's decisions are information.
_AGENT_KINDS = {"vehicle": ("warn", "says: "), "mode": ("warn", ""), "agent": ("info", "")}


def from_agent(aircraft_id: int, kind: str, text: str) -> Event:
    """An event an agent published (``mission.bus.EventMessage``) as a line of the log."""
    level, prefix = _AGENT_KINDS.get(kind, ("info", ""))
    if kind == "mode" and "back in GUIDED" in text:
        level = "info"
    return Event(aircraft_id, level, f"{aircraft_id} {prefix}{text}")


def _kinds(row: dict) -> dict[str, dict]:
    return {a["kind"]: a for a in row.get("alerts", [])}


def row_changes(before: dict | None, after: dict) -> list[Event]:
    """Events of one aircraft between two of its rows (``before`` None: first heard)."""
    i = after["id"]
    if before is None:  # first heard, with whatever it is already alerting about
        before = {**after, "stale": after["stale"], "mode": after["mode"], "alerts": []}
        out = [Event(i, "info", f"{i} heard ({after['role']}, {after['mode']})")]
    else:
        out = []
    if after["stale"] != before["stale"]:
        out.append(Event(i, "bad", f"{i} stale") if after["stale"] else Event(i, "info", f"{i} heard again"))
    if after["mode"] != before["mode"]:
        level = "info" if after["mode"] == "GUIDED" else "warn"
        out.append(Event(i, level, f"{i} mode {before['mode']} -> {after['mode']}"))
    old, new = _kinds(before), _kinds(after)
    for kind, alert in new.items():
        if kind not in old and kind != "stale":
            out.append(Event(i, alert["level"], f"{i} {alert['text']}"))
    for kind in old:
        if kind not in new and kind != "stale":
            out.append(Event(i, "info", f"{i} {kind} cleared"))
    return out


def changes(before: dict[int, dict], after: dict[int, dict]) -> list[Event]:
    """Events of every aircraft, by id, between two views' rows."""
    out = []
    for i in sorted(after):
        out.extend(row_changes(before.get(i), after[i]))
    return out
