"""A swarm of five aircraft flown by a script over the real bus, for the monitor's browser test.

Each aircraft is its own `SwarmBus` session (its own liveliness token), publishing at 10 Hz what
an aircraft on a circle about the built-in scenario's target would: position, heading, turn rate
and out-neighbour edges. The script can take an aircraft off its radius, out of GUIDED, close to
another or off the bus, so that every alert the monitor raises is seen on the page.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

from mission.bus import BusConfig, StateMessage, SwarmBus
from mission.monitor.view import ScenarioFacts

ORIGIN = (47.397742, 8.545594)
EDGES = {2: 1, 3: 2, 4: 1, 5: 4}  # follower -> the aircraft it steers from (all root at leader 1)
HOPS = {2: 1, 3: 2, 4: 1, 5: 2}
ALTITUDES = {1: 120.0, 2: 140.0, 3: 100.0, 4: 160.0, 5: 180.0}  # m above the origin, as builtin.toml


@dataclass
class Script:
    """What the flown swarm does now; change the fields while it flies."""

    radius_offset_m: dict[int, float] = field(default_factory=dict)  # id -> metres off its expected circle
    override: set[int] = field(default_factory=set)  # ids out of GUIDED
    beside: dict[int, int] = field(default_factory=dict)  # id -> the aircraft it flies right next to
    silent: set[int] = field(default_factory=set)  # ids that stop publishing (token kept)
    climb_m: dict[int, float] = field(default_factory=dict)  # id -> metres above its usual altitude


class ScriptedSwarm:
    """Publishes the five aircraft of ``facts`` on ``endpoint`` until closed."""

    def __init__(self, facts: ScenarioFacts, endpoint: str, swarm: str, time_offset_s: float = 100.0):
        self.facts = facts
        self.script = Script()
        self.config = BusConfig(swarm=swarm, connect=(endpoint,))
        self._buses: dict[int, SwarmBus] = {}
        self._t0 = time.monotonic() - time_offset_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="scripted-swarm", daemon=True)
        self._lock = threading.Lock()

    def __enter__(self) -> ScriptedSwarm:
        for i in sorted(self.facts.roles):
            self._buses[i] = SwarmBus(self.config, own_id=i, listen_all=False).open()
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(10.0)
        for i in list(self._buses):
            self.leave(i)

    def leave(self, aircraft_id: int) -> None:
        """Close that aircraft's session: its liveliness token goes, as when its agent is killed."""
        with self._lock:
            bus = self._buses.pop(aircraft_id, None)
        if bus is not None:
            bus.close()

    def say(self, aircraft_id: int, kind: str, text: str) -> None:
        """Publish an event of that aircraft (as its agent would: "vehicle", "mode" or "agent")."""
        with self._lock:
            bus = self._buses[aircraft_id]
        bus.publish_event(kind, text, time.monotonic() - self._t0)

    def state(self, aircraft_id: int, t: float) -> StateMessage:
        f = self.facts
        (radius, direction) = f.orbits[1]
        omega = direction * f.speed_mps[1] / radius
        speed = f.speed_mps[aircraft_id]
        r = speed / abs(omega) + self.script.radius_offset_m.get(aircraft_id, 0.0)
        theta = omega * t + 2.0 * math.pi * (aircraft_id - 1) / len(f.roles)
        x, y = f.target_m[0] + r * math.cos(theta), f.target_m[1] + r * math.sin(theta)
        alt = f.origin_alt_m + ALTITUDES[aircraft_id] + self.script.climb_m.get(aircraft_id, 0.0)
        other = self.script.beside.get(aircraft_id)
        if other is not None:  # right next to `other`: 25 m outside it, 5 m above
            near = self.state(other, t)
            x, y, alt = near.x_m + 25.0 * math.cos(theta), near.y_m + 25.0 * math.sin(theta), near.alt_m + 5.0
        lat = ORIGIN[0] + y / 111_320.0
        lon = ORIGIN[1] + x / (111_320.0 * math.cos(math.radians(ORIGIN[0])))
        leader = f.roles[aircraft_id] == "leader"
        return StateMessage(
            id=aircraft_id, role=f.roles[aircraft_id], time_s=t, x_m=x, y_m=y, lat_deg=lat, lon_deg=lon,
            alt_m=alt, gamma_rad=theta + direction * math.pi / 2, speed_mps=speed,
            turn_rate_radps=speed / r * direction, out_neighbour=None if leader else EDGES[aircraft_id],
            hops=0 if leader else HOPS[aircraft_id], root_leader=1,
            pilot_override=aircraft_id in self.script.override,
        )  # fmt: skip

    def _run(self) -> None:
        while not self._stop.wait(0.1):
            t = time.monotonic() - self._t0
            with self._lock:
                buses = dict(self._buses)
            for i, bus in buses.items():
                if i not in self.script.silent:
                    bus.publish_state(self.state(i, t))
