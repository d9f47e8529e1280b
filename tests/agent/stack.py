"""One aircraft's stack as real processes on 127.0.0.1: a `mission bus` router, a `mission vehicle`
(mock, two MAVLink links: the agent's and a ground station's) and `mission start` agents, all
signed with one passphrase file (as `mission swarm` does; `mission start`'s preflight wants it).

Readiness is what the processes announce (their first stdout line) or what the bus shows, never
a sleep. Every process is ended by its own pid.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path

from mission.bus import BusConfig, SwarmBus
from mission.link import MavlinkVehicleLink
from mission.scenario import load_scenario
from tests.bus.helpers import python_cmd, read_line, spawn, start_router, stop
from tests.waiting import wait_for
from vehicles.signing import read_key_file

SOLO = """
schema = 1
name = "solo"
[world]
target = [0.0, 0.0]
origin = { lat = 47.397742, lon = 8.545594, alt = 488.0 }
[guidance]
rate_hz = 20.0
[sim]
duration = 60.0
[defaults]
bank_limits_deg = [30.0, 30.0]
altitude = 100.0
[[vehicle]]
id = 1
role = "leader"
position = [300.0, 0.0]
course_deg = 0.0
speed = 25.0
orbit_radius = 300.0
orbit_direction = "ccw"
"""

TIME_SCALE = 4.0


@dataclass
class Stack:
    tmp: Path
    scenario_text: str = SOLO
    vehicle_args: tuple[str, ...] = ()
    procs: list = field(default_factory=list)
    swarm: str = field(default_factory=lambda: f"agentsafe{time.time_ns() % 10**9}")

    def __post_init__(self):
        self.scenario_path = self.tmp / "solo.toml"
        self.scenario_path.write_text(self.scenario_text)
        self.scenario = load_scenario(self.scenario_path)
        self.key_file = self.tmp / "signing.key"
        self.key_file.write_text("agentsafe test passphrase\n")
        self.router = start_router()
        self.procs.append(self.router.proc)
        self.observer = SwarmBus(BusConfig(swarm=self.swarm, connect=(self.router.endpoint,))).open()
        self.gcs_links: list[MavlinkVehicleLink] = []

    def start_vehicle(self, vehicle_id: int = 1) -> list[int]:
        args = ["--scenario", str(self.scenario_path), "--id", str(vehicle_id), "--backend", "mock"]
        args += ["--mavlink", "udpin:127.0.0.1:0", "--mavlink", "udpin:127.0.0.1:0"]
        args += ["--time-scale", f"{TIME_SCALE:g}", "--hold-until-armed", "--signing-key", str(self.key_file)]
        args += ["--tlog-dir", str(self.tmp / "vehicle-tlog"), *self.vehicle_args]
        proc = spawn(python_cmd("mission.cli.vehicle", *args))
        self.procs.append(proc)
        line = read_line(proc.stdout, 60.0)
        assert line, f"vehicle did not announce itself: {proc.stderr.read() if proc.poll() is not None else ''}"
        self.vehicle_ports = [int(p) for p in re.findall(r"udpin:[\d.]+:(\d+)", line)]
        assert len(self.vehicle_ports) == 2, line
        return self.vehicle_ports

    def start_agent(self, vehicle_id: int = 1, link: int = 0, log_dir: str = "agent", extra=(), swarm=None):
        args = [
            "--scenario", str(self.scenario_path), "--id", str(vehicle_id),
            "--vehicle", f"udpout:127.0.0.1:{self.vehicle_ports[link]}",
            "--bus", self.router.endpoint, "--swarm", swarm or self.swarm,
            "--log-dir", str(self.tmp / log_dir), "--formation-timeout", "1",
            "--signing-key", str(self.key_file),
            "--skip-preflight",  # these tests provoke what a preflight would refuse (tests/preflight covers it)
            *extra,
        ]  # fmt: skip
        proc = spawn(python_cmd("mission.cli.start", *args))
        self.procs.append(proc)
        return proc

    def wait_agent_flying(self, proc, vehicle_id: int = 1) -> str:
        """Until the agent's "flying" line (its pre-flight check lines come first)."""
        seen = []
        for _ in range(100):
            line = read_line(proc.stdout, 60.0)
            if not line or "flying" in line:
                break
            seen.append(line.strip())
        if not line:
            err = proc.stderr.read() if proc.poll() is not None else ""
            raise AssertionError(f"agent not flying: {seen} {err}")
        wait_for(lambda: self.state(vehicle_id) is not None, 30.0, "the agent's first state on the bus")
        return line

    def state(self, vehicle_id: int = 1):
        self.observer.poll()
        heard = self.observer.latest(vehicle_id)
        return None if heard is None else heard.msg

    def gcs(self, vehicle_id: int = 1, link: int = 1) -> MavlinkVehicleLink:
        """A ground station (system 255) on the vehicle's second link."""
        gcs = MavlinkVehicleLink(
            f"udpout:127.0.0.1:{self.vehicle_ports[link]}",
            vehicle_id,
            self.scenario.world.origin,
            source_system=255,
            source_component=190,
            signing_key=read_key_file(self.key_file),
        )
        self.gcs_links.append(gcs)
        gcs.connect(10.0)
        return gcs

    def close(self) -> None:
        for gcs in self.gcs_links:
            gcs.close()
        self.observer.close()
        for proc in reversed(self.procs):
            stop(proc)
